//! Closed-form IK: every solution of a 6-axis arm's pose (7-axis with one
//! joint swept), and the structure of a chain.

use kinetree::ik::closed_form::{
    analyse_chain, ArmChain, ArmOptions, ArmSolutions, RelationKind, StructureTolerance,
};
use kinetree::model::configuration;
use numpy::{IntoPyArray, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays::slice;
use crate::call;
use crate::errors::{error, Kind};
use crate::model::PyModel;

/// Every solution of `target` (16 numbers, a row-major pose of `frame` in
/// `base`'s axes): a dict of `q` (k × nq), `position_error`,
/// `rotation_error` (k each), `family`, `singular`, `singularities`,
/// `reachable`, `outside_limits`, `time_us`.
#[pyfunction]
#[pyo3(signature = (model, frame, target, base, seed, all_turns, free_samples))]
#[allow(clippy::too_many_arguments)]
pub fn ik_all_solutions<'py>(
    py: Python<'py>,
    model: &PyModel,
    frame: Bound<'py, PyAny>,
    target: PyReadonlyArray1<'py, f64>,
    base: Option<Bound<'py, PyAny>>,
    seed: Option<PyReadonlyArray1<'py, f64>>,
    all_turns: bool,
    free_samples: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let m = &model.inner;
    let frame = call::frame(model, &frame, "frame")?;
    let base = call::optional_frame(model, base, "base")?;
    let values = slice(&target, "target", 16)?;
    let pose = crate::ik::target(values);
    let seed = seed
        .map(|s| slice(&s, "seed", m.nq()).map(<[f64]>::to_vec))
        .transpose()?;
    let arm = ArmChain::new(m, base, frame).map_err(|e| error(Kind::Input, e.to_string()))?;
    let options = ArmOptions {
        all_turns,
        free_samples: free_samples.max(1),
        ..ArmOptions::default()
    };
    let mut out = ArmSolutions::default();
    let start = std::time::Instant::now();
    py.detach(|| arm.solve(&pose, seed.as_deref(), &options, &mut out));
    let time_us = start.elapsed().as_secs_f64() * 1e6;
    let nq = m.nq();
    let base_q = seed.unwrap_or_else(|| configuration::neutral(m));
    let mut qs = Vec::with_capacity(out.solutions.len() * nq);
    for s in &out.solutions {
        let mut q = base_q.clone();
        arm.set_q(s, &mut q);
        configuration::apply_mimic(m, &mut q);
        qs.extend_from_slice(&q);
    }
    let k = out.solutions.len();
    let q = numpy::ndarray::Array2::from_shape_vec((k, nq), qs)
        .map_err(|e| error(Kind::Computation, e.to_string()))?;
    let d = PyDict::new(py);
    d.set_item("q", q.into_pyarray(py))?;
    d.set_item(
        "position_error",
        out.solutions
            .iter()
            .map(|s| s.position_error)
            .collect::<Vec<_>>()
            .into_pyarray(py),
    )?;
    d.set_item(
        "rotation_error",
        out.solutions
            .iter()
            .map(|s| s.rotation_error)
            .collect::<Vec<_>>()
            .into_pyarray(py),
    )?;
    d.set_item("family", arm.family().name())?;
    d.set_item("singular", out.singular.any())?;
    d.set_item("singularities", out.singular.names())?;
    d.set_item("continuum", out.singular.continuum)?;
    d.set_item("reachable", out.reachable)?;
    d.set_item("outside_limits", out.outside_limits)?;
    d.set_item("time_us", time_us)?;
    Ok(d)
}

/// The structure of the chain `base → tip`: its joints, axes, the axes that
/// meet or are parallel, and its closed-form family or the reason it has none.
#[pyfunction]
#[pyo3(signature = (model, base, tip, length_tolerance, angle_tolerance))]
pub fn chain_structure<'py>(
    py: Python<'py>,
    model: &PyModel,
    base: Option<Bound<'py, PyAny>>,
    tip: Bound<'py, PyAny>,
    length_tolerance: f64,
    angle_tolerance: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let m = &model.inner;
    let tip = call::frame(model, &tip, "tip")?;
    let base = call::optional_frame(model, base, "base")?;
    let usable = |x: f64| x.is_finite() && x >= 0.0;
    if !usable(length_tolerance) || !usable(angle_tolerance) {
        return Err(error(
            Kind::Input,
            "length_tolerance and angle_tolerance must be finite and not negative",
        ));
    }
    let tolerance = StructureTolerance {
        length: length_tolerance,
        angle: angle_tolerance,
    };
    let report = analyse_chain(m, base, tip, &tolerance).map_err(|e| error(Kind::Input, e))?;
    let name = |i: usize| m.joints()[report.joints[i]].name.clone();
    let d = PyDict::new(py);
    d.set_item(
        "joints",
        (0..report.joints.len()).map(name).collect::<Vec<_>>(),
    )?;
    d.set_item(
        "axes",
        report
            .axes
            .iter()
            .map(|(h, _)| h.0.to_vec())
            .collect::<Vec<_>>(),
    )?;
    d.set_item(
        "points",
        report
            .axes
            .iter()
            .map(|(_, p)| p.0.to_vec())
            .collect::<Vec<_>>(),
    )?;
    let relations = pyo3::types::PyList::empty(py);
    for r in &report.relations {
        let rd = PyDict::new(py);
        rd.set_item(
            "joints",
            r.joints.iter().map(|&i| name(i)).collect::<Vec<_>>(),
        )?;
        rd.set_item(
            "relation",
            match r.kind {
                RelationKind::Meet => "meet",
                RelationKind::Parallel => "parallel",
            },
        )?;
        rd.set_item("miss", r.miss)?;
        relations.append(rd)?;
    }
    d.set_item("relations", relations)?;
    match &report.family {
        Ok(f) => {
            d.set_item("closed_form", true)?;
            d.set_item("family", f.name())?;
            d.set_item("description", f.describe())?;
        }
        Err(why) => {
            d.set_item("closed_form", false)?;
            d.set_item("family", py.None())?;
            d.set_item("description", format!("not closed-form: {why}"))?;
        }
    }
    Ok(d)
}
