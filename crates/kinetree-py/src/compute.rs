//! Kinematics and dynamics of one configuration or a stack of them, on the
//! batch path (a single call is a batch of one: the same bits as its row in
//! a stack), without the GIL for stacks. These are the package's functions
//! as users call them; their docstrings are these comments.

use kinetree::batch::{self, BatchError, BatchOptions};
use kinetree::kinematics::Reference;
use kinetree::math::affine;
use kinetree::spatial::Pose;
use kinetree::Model;
use pyo3::prelude::*;

use crate::arrays::{batch_error, batch_options};
use crate::call::{computed, frame, frames, rows, same_batch, threads, Rows};
use crate::errors::{error, Kind};
use crate::model::PyModel;

type Answer<'py> = PyResult<Bound<'py, PyAny>>;
type Arg<'py> = Bound<'py, PyAny>;

/// Poses as row-major 4×4 matrices into `out` (16 numbers each).
fn put_matrices(poses: &[Pose], out: &mut [f64]) {
    for (p, m) in poses.iter().zip(out.chunks_exact_mut(16)) {
        for (row, r) in affine(&p.rotation, p.translation)
            .iter()
            .zip(m.chunks_exact_mut(4))
        {
            r.copy_from_slice(row);
        }
    }
}

/// A function of the configurations alone: `compute(qs, n, options, out)`
/// on the rows of `q`, its numbers shaped `tail` per configuration.
fn of_q<'py>(
    py: Python<'py>,
    model: &Model,
    q: &Arg<'py>,
    threads: Option<Arg<'py>>,
    tail: &[usize],
    compute: impl FnOnce(&[f64], usize, &BatchOptions, &mut [f64]) -> Result<(), BatchError> + Send,
) -> Answer<'py> {
    let options = batch_options(self::threads(threads.as_ref())?);
    let q = q_rows(model, q)?;
    let (qs, n) = (q.values(), q.n);
    computed(
        py,
        &q,
        tail,
        |out| compute(qs, n, &options, out),
        batch_error,
    )
}

fn q_rows<'py>(model: &Model, q: &Arg<'py>) -> PyResult<Rows<'py>> {
    rows(q, model.nq(), "q", "nq")
}

fn v_rows<'py>(model: &Model, v: &Arg<'py>, what: &str) -> PyResult<Rows<'py>> {
    rows(v, model.nv(), what, "nv")
}

/// The world pose of `frame` (name or index) at `q`: a (4, 4) matrix,
/// `world_from_frame` (rotation upper-left, translation in the last column).
#[pyfunction]
pub fn frame_placement<'py>(
    py: Python<'py>,
    model: &PyModel,
    q: Arg<'py>,
    frame: Arg<'py>,
) -> Answer<'py> {
    let m = &model.inner;
    let q = q_rows(m, &q)?;
    if !q.single {
        return Err(error(
            Kind::Input,
            format!("q has shape ({}, {}); frame_placement takes one configuration (use frame_placements for (N, nq))", q.n, m.nq()),
        ));
    }
    placements(py, model, &q, &frame, 1)
}

/// The poses of one frame or a list of frames in each row of `q`.
fn placements<'py>(
    py: Python<'py>,
    model: &PyModel,
    q: &Rows<'_>,
    frame: &Arg<'py>,
    threads: usize,
) -> Answer<'py> {
    let m = &model.inner;
    let (frames, many) = frames(model, frame)?;
    let options = batch_options(threads);
    let qs = q.values();
    let n = q.n;
    let tail: &[usize] = if many { &[frames.len(), 4, 4] } else { &[4, 4] };
    computed(
        py,
        q,
        tail,
        |out| {
            let mut poses = vec![Pose::IDENTITY; n * frames.len()];
            batch::frame_placements(m, qs, &frames, &mut poses, &options)?;
            put_matrices(&poses, out);
            Ok(())
        },
        batch_error,
    )
}

/// World poses of `frame` for each row of `Q` (N, nq): (N, 4, 4). With a
/// list of frames, (N, len(frames), 4, 4). A single `q` gives (4, 4).
#[pyfunction]
#[pyo3(signature = (model, q, frame, threads = None))]
pub fn frame_placements<'py>(
    py: Python<'py>,
    model: &PyModel,
    q: Arg<'py>,
    frame: Arg<'py>,
    threads: Option<Arg<'py>>,
) -> Answer<'py> {
    let m = &model.inner;
    let threads = self::threads(threads.as_ref())?;
    let q = q_rows(m, &q)?;
    placements(py, model, &q, &frame, threads)
}

/// Every frame's world pose at `q`: (nframes, 4, 4) in `model.frame_names`
/// order; (N, nframes, 4, 4) for (N, nq).
#[pyfunction]
#[pyo3(signature = (model, q, threads = None))]
pub fn forward_kinematics<'py>(
    py: Python<'py>,
    model: &PyModel,
    q: Arg<'py>,
    threads: Option<Arg<'py>>,
) -> Answer<'py> {
    let m = &model.inner;
    let nf = m.frames().len();
    of_q(py, m, &q, threads, &[nf, 4, 4], |qs, n, options, out| {
        let mut poses = vec![Pose::IDENTITY; n * nf];
        batch::frames_forward_kinematics(m, qs, &mut poses, options)?;
        put_matrices(&poses, out);
        Ok(())
    })
}

/// The Jacobian of `frame` at `q`: (6, nv), rows [vx, vy, vz, wx, wy, wz].
/// `reference`: "local_world_aligned" (velocity of the frame's origin, world
/// axes), "world" (spatial velocity at the world origin) or "local" (frame
/// axes). (N, 6, nv) for (N, nq).
#[pyfunction]
#[pyo3(signature = (model, q, frame, reference = "local_world_aligned", threads = None))]
pub fn frame_jacobian<'py>(
    py: Python<'py>,
    model: &PyModel,
    q: Arg<'py>,
    frame: Arg<'py>,
    reference: &str,
    threads: Option<Arg<'py>>,
) -> Answer<'py> {
    let m = &model.inner;
    let f = self::frame(model, &frame, "frame")?;
    let reference = match reference {
        "world" => Reference::World,
        "local" => Reference::Local,
        "local_world_aligned" => Reference::LocalWorldAligned,
        other => {
            return Err(error(
                Kind::Input,
                format!(
                    "reference {other:?}: expected \"world\", \"local\" or \"local_world_aligned\""
                ),
            ))
        }
    };
    let nv = m.nv();
    of_q(py, m, &q, threads, &[6, nv], |qs, _, options, out| {
        batch::frame_jacobians(m, qs, f, reference, out, options)
    })
}

/// The whole model's centre of mass (m, world frame): (3,) or (N, 3).
#[pyfunction]
#[pyo3(signature = (model, q, threads = None))]
pub fn center_of_mass<'py>(
    py: Python<'py>,
    model: &PyModel,
    q: Arg<'py>,
    threads: Option<Arg<'py>>,
) -> Answer<'py> {
    let m = &model.inner;
    of_q(py, m, &q, threads, &[3], |qs, n, options, out| {
        let mut c = vec![kinetree::math::Vec3::ZERO; n];
        batch::centers_of_mass(m, qs, &mut c, options)?;
        for (p, o) in c.iter().zip(out.chunks_exact_mut(3)) {
            o.copy_from_slice(&p.0);
        }
        Ok(())
    })
}

/// Which inverse-dynamics terms a call asks for.
#[derive(Clone, Copy)]
enum Terms {
    Full,
    Gravity,
    Nonlinear,
}

fn torques<'py>(
    py: Python<'py>,
    model: &PyModel,
    args: [Option<Arg<'py>>; 3],
    terms: Terms,
    threads: Option<Arg<'py>>,
) -> Answer<'py> {
    let m = &model.inner;
    let options = batch_options(self::threads(threads.as_ref())?);
    let [q, v, a] = args;
    let q = match &q {
        Some(q) => q_rows(m, q)?,
        None => return Err(error(Kind::Input, "q is missing")),
    };
    let v = v.map(|v| v_rows(m, &v, "v")).transpose()?;
    let a = a.map(|a| v_rows(m, &a, "a")).transpose()?;
    let mut others = Vec::new();
    if let Some(v) = &v {
        others.push(("v", v));
    }
    if let Some(a) = &a {
        others.push(("a", a));
    }
    same_batch(&q, &others)?;
    let (qs, vs, accs) = (
        q.values(),
        v.as_ref().map_or(&[][..], |v| v.values()),
        a.as_ref().map_or(&[][..], |a| a.values()),
    );
    let compute = |tau: &mut [f64]| match terms {
        Terms::Full => batch::rnea(m, qs, vs, accs, tau, &options),
        Terms::Gravity => batch::gravity_torques(m, qs, tau, &options),
        Terms::Nonlinear => batch::nonlinear_effects(m, qs, vs, tau, &options),
    };
    computed(py, &q, &[m.nv()], compute, batch_error)
}

/// Inverse dynamics τ = M(q)·a + C(q, v)·v + g(q), gravity and rotor
/// inertias included: (nv,) or (N, nv).
#[pyfunction]
#[pyo3(signature = (model, q, v, a, threads = None))]
pub fn rnea<'py>(
    py: Python<'py>,
    model: &PyModel,
    q: Arg<'py>,
    v: Arg<'py>,
    a: Arg<'py>,
    threads: Option<Arg<'py>>,
) -> Answer<'py> {
    torques(py, model, [Some(q), Some(v), Some(a)], Terms::Full, threads)
}

/// The torques that hold `q` still against gravity, g(q): (nv,) or (N, nv).
#[pyfunction]
#[pyo3(signature = (model, q, threads = None))]
pub fn gravity_torque<'py>(
    py: Python<'py>,
    model: &PyModel,
    q: Arg<'py>,
    threads: Option<Arg<'py>>,
) -> Answer<'py> {
    torques(py, model, [Some(q), None, None], Terms::Gravity, threads)
}

/// Coriolis, centrifugal and gravity torques C(q, v)·v + g(q): (nv,) or (N, nv).
#[pyfunction]
#[pyo3(signature = (model, q, v, threads = None))]
pub fn nonlinear_effects<'py>(
    py: Python<'py>,
    model: &PyModel,
    q: Arg<'py>,
    v: Arg<'py>,
    threads: Option<Arg<'py>>,
) -> Answer<'py> {
    torques(
        py,
        model,
        [Some(q), Some(v), None],
        Terms::Nonlinear,
        threads,
    )
}

/// Forward dynamics: the accelerations that `tau` produces at (q, v): (nv,)
/// or (N, nv). Raises ComputationError where a joint's articulated inertia is
/// singular (a massless chain).
#[pyfunction]
#[pyo3(signature = (model, q, v, tau, threads = None))]
pub fn aba<'py>(
    py: Python<'py>,
    model: &PyModel,
    q: Arg<'py>,
    v: Arg<'py>,
    tau: Arg<'py>,
    threads: Option<Arg<'py>>,
) -> Answer<'py> {
    let m = &model.inner;
    let options = batch_options(self::threads(threads.as_ref())?);
    let q = q_rows(m, &q)?;
    let (v, tau) = (v_rows(m, &v, "v")?, v_rows(m, &tau, "tau")?);
    same_batch(&q, &[("v", &v), ("tau", &tau)])?;
    let (qs, vs, taus) = (q.values(), v.values(), tau.values());
    let compute = |acc: &mut [f64]| batch::aba(m, qs, vs, taus, acc, &options);
    computed(py, &q, &[m.nv()], compute, batch_error)
}

/// The joint-space mass matrix M(q), both triangles: (nv, nv) or (N, nv, nv).
#[pyfunction]
#[pyo3(signature = (model, q, threads = None))]
pub fn crba<'py>(
    py: Python<'py>,
    model: &PyModel,
    q: Arg<'py>,
    threads: Option<Arg<'py>>,
) -> Answer<'py> {
    let m = &model.inner;
    let nv = m.nv();
    of_q(py, m, &q, threads, &[nv, nv], |qs, _, options, mass| {
        batch::crba(m, qs, mass, options)
    })
}

/// Kinetic energy ½ vᵀ M(q) v (J): a float, or (N,) for stacked inputs.
#[pyfunction]
pub fn kinetic_energy<'py>(
    py: Python<'py>,
    model: &PyModel,
    q: Arg<'py>,
    v: Arg<'py>,
) -> Answer<'py> {
    let m = &model.inner;
    let q = q_rows(m, &q)?;
    let v = v_rows(m, &v, "v")?;
    same_batch(&q, &[("v", &v)])?;
    let (qs, vs) = (q.values(), v.values());
    let (nq, nv) = (m.nq(), m.nv());
    let compute = |out: &mut [f64]| {
        let mut data = kinetree::Data::new(m);
        for (k, e) in out.iter_mut().enumerate() {
            *e = kinetree::dynamics::kinetic_energy(
                m,
                &mut data,
                &qs[k * nq..(k + 1) * nq],
                &vs[k * nv..(k + 1) * nv],
            )?;
        }
        Ok(())
    };
    computed(
        py,
        &q,
        &[],
        compute,
        |e: kinetree::dynamics::DynamicsError| error(Kind::Input, e.to_string()),
    )
}
