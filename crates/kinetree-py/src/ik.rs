//! Inverse kinematics of one frame for N targets, solved in parallel
//! (contiguous chunks, one solver per thread: the answers do not depend on
//! the thread count).

use std::time::Duration;

use kinetree::ik::{Goal, GoalKind, IkOptions, IkReport, IkSolver, Solver};
use kinetree::math::{Mat3, Vec3};
use kinetree::spatial::Pose;
use numpy::PyReadonlyArray1;
use pyo3::prelude::*;

use crate::arrays::slice;
use crate::call;
use crate::errors::{error, Kind};
use crate::model::PyModel;

/// The answers of N solves, field by field: q, converged, status, position
/// and rotation errors, iterations, restarts.
type Reports<Q> = (
    Q,
    Vec<bool>,
    Vec<String>,
    Vec<f64>,
    Vec<f64>,
    Vec<usize>,
    Vec<usize>,
);

/// One target: a row-major 4×4 pose, or a position (3 numbers).
pub(crate) fn target(values: &[f64]) -> Pose {
    if values.len() == 3 {
        return Pose::from_translation(Vec3::new(values[0], values[1], values[2]));
    }
    let row = |r: usize| [values[4 * r], values[4 * r + 1], values[4 * r + 2]];
    Pose {
        rotation: Mat3([row(0), row(1), row(2)]),
        translation: Vec3::new(values[3], values[7], values[11]),
    }
}

/// The settings every solve of one call shares.
struct Problem<'a> {
    model: &'a kinetree::Model,
    frame: usize,
    base: Option<usize>,
    kind: GoalKind,
    options: IkOptions,
}

impl Problem<'_> {
    fn solve_all(&self, targets: &[f64], per: usize, seeds: &[f64]) -> Vec<IkReport> {
        let mut solver = IkSolver::new(self.model);
        solver.set_base(self.base);
        let nq = self.model.nq();
        targets
            .chunks_exact(per)
            .zip(seeds.chunks_exact(nq.max(1)))
            .map(|(t, seed)| {
                let world_from_base = solver.world_from_base(seed);
                let goal = Goal::new(self.frame, world_from_base.compose(&target(t)), self.kind);
                solver.solve(&[goal], seed, &self.options)
            })
            .collect()
    }
}

/// Solves `frame` onto each target (N × 16 pose rows or N × 3 positions)
/// from each seed (N × nq), on `threads` threads (None: every core);
/// `frame` and `base` by name or index.
#[pyfunction]
#[pyo3(signature = (model, frame, targets, per_target, seeds, base, tolerance, max_time_ms, solver, position_only, max_restarts, threads))]
#[allow(clippy::too_many_arguments)]
pub fn solve_ik<'py>(
    py: Python<'py>,
    model: &PyModel,
    frame: Bound<'py, PyAny>,
    targets: PyReadonlyArray1<'py, f64>,
    per_target: usize,
    seeds: PyReadonlyArray1<'py, f64>,
    base: Option<Bound<'py, PyAny>>,
    tolerance: f64,
    max_time_ms: f64,
    solver: &str,
    position_only: bool,
    max_restarts: Option<usize>,
    threads: Option<Bound<'py, PyAny>>,
) -> PyResult<Reports<Bound<'py, PyAny>>> {
    let m = &model.inner;
    let frame = call::frame(model, &frame, "frame")?;
    let base = call::optional_frame(model, base, "base")?;
    let threads = call::threads(threads.as_ref())?;
    let solver = Solver::from_name(solver).ok_or_else(|| {
        error(
            Kind::Input,
            format!(
                "solver {solver:?}: expected one of {}",
                Solver::NAMES.join(", ")
            ),
        )
    })?;
    let positive = |x: f64| x.is_finite() && x > 0.0;
    if !(positive(tolerance) && positive(max_time_ms)) {
        return Err(error(
            Kind::Input,
            "tolerance and max_time_ms must be positive finite numbers",
        ));
    }
    if per_target != 3 && per_target != 16 {
        return Err(error(
            Kind::Input,
            "a target is a (4, 4) pose or a (3,) position",
        ));
    }
    let targets = slice(&targets, "target", per_target)?;
    let seeds = slice(&seeds, "seed", model.inner.nq())?;
    let nq = m.nq();
    let n = targets.len() / per_target;
    if targets.len() != n * per_target || seeds.len() != n * nq {
        return Err(error(
            Kind::Input,
            format!("{n} targets need {n} seeds of nq {nq}"),
        ));
    }
    let kind = if position_only || per_target == 3 {
        GoalKind::Position
    } else {
        GoalKind::Pose
    };
    let problem = Problem {
        model: m,
        frame,
        base,
        kind,
        options: IkOptions {
            solver,
            tolerance,
            max_time: Duration::from_secs_f64(max_time_ms * 1e-3),
            max_restarts: max_restarts.unwrap_or(usize::MAX),
            ..IkOptions::default()
        },
    };
    let threads = if threads == 0 {
        std::thread::available_parallelism().map_or(1, |c| c.get())
    } else {
        threads
    }
    .clamp(1, n.max(1));
    let reports: Vec<IkReport> = py.detach(|| {
        let per = n.div_ceil(threads).max(1);
        if threads == 1 {
            return problem.solve_all(targets, per_target, seeds);
        }
        std::thread::scope(|s| {
            let handles: Vec<_> = targets
                .chunks(per * per_target)
                .zip(seeds.chunks(per * nq.max(1)))
                .map(|(t, q)| {
                    let problem = &problem;
                    s.spawn(move || problem.solve_all(t, per_target, q))
                })
                .collect();
            handles
                .into_iter()
                .flat_map(|h| h.join().unwrap_or_else(|e| std::panic::resume_unwind(e)))
                .collect()
        })
    });
    let mut out: Reports<Vec<f64>> = Default::default();
    for r in reports {
        out.0.extend_from_slice(&r.q);
        out.1.push(r.converged);
        out.2.push(match &r.status {
            kinetree::ik::IkStatus::InvalidInput(e) => format!("invalid_input: {e}"),
            s => s.name().to_string(),
        });
        out.3.push(r.position_error);
        out.4.push(r.rotation_error);
        out.5.push(r.iterations);
        out.6.push(r.restarts);
    }
    Ok((
        numpy::PyArray1::from_vec(py, out.0).into_any(),
        out.1,
        out.2,
        out.3,
        out.4,
        out.5,
        out.6,
    ))
}
