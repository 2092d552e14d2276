//! Kinematics and dynamics of N configurations (N = 1 for a single call), on
//! the batch path without the GIL: a single call and the same configuration
//! in a batch are computed alike, bit for bit.

use kinetree::batch;
use kinetree::kinematics::Reference;
use kinetree::spatial::Pose;
use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;

use crate::arrays::{array, batch_error, batch_options, slice};
use crate::errors::{error, Kind};
use crate::model::PyModel;

type Array<'py> = Bound<'py, PyArray1<f64>>;
type Input<'py> = PyReadonlyArray1<'py, f64>;

/// Poses as row-major 4×4 matrices.
fn matrices(poses: &[Pose]) -> Vec<f64> {
    let mut out = Vec::with_capacity(16 * poses.len());
    for p in poses {
        for r in 0..3 {
            out.extend_from_slice(&p.rotation.0[r]);
            out.push(p.translation.0[r]);
        }
        out.extend_from_slice(&[0.0, 0.0, 0.0, 1.0]);
    }
    out
}

fn frame_index(model: &kinetree::Model, frame: usize) -> PyResult<usize> {
    if frame < model.frames().len() {
        Ok(frame)
    } else {
        Err(error(
            Kind::Name,
            format!("no frame {frame}: the model has {}", model.frames().len()),
        ))
    }
}

/// World poses of `frames` in each configuration: N × len(frames) × 16.
#[pyfunction]
pub fn frame_placements<'py>(
    py: Python<'py>,
    model: &PyModel,
    qs: Input<'py>,
    frames: Vec<usize>,
    threads: usize,
) -> PyResult<Array<'py>> {
    let m = &model.inner;
    for &f in &frames {
        frame_index(m, f)?;
    }
    let qs = slice(&qs, "q", model.inner.nq())?;
    let out = py.detach(|| {
        let n = qs.len() / m.nq().max(1);
        let mut poses = vec![Pose::IDENTITY; n * frames.len()];
        batch::frame_placements(m, qs, &frames, &mut poses, &batch_options(threads))
            .map(|()| matrices(&poses))
    });
    Ok(array(py, out.map_err(batch_error)?))
}

/// Every frame's world pose in each configuration: N × nframes × 16.
#[pyfunction]
pub fn forward_kinematics<'py>(
    py: Python<'py>,
    model: &PyModel,
    qs: Input<'py>,
    threads: usize,
) -> PyResult<Array<'py>> {
    let m = &model.inner;
    let qs = slice(&qs, "q", model.inner.nq())?;
    let out = py.detach(|| {
        let n = qs.len() / m.nq().max(1);
        let mut poses = vec![Pose::IDENTITY; n * m.frames().len()];
        batch::frames_forward_kinematics(m, qs, &mut poses, &batch_options(threads))
            .map(|()| matrices(&poses))
    });
    Ok(array(py, out.map_err(batch_error)?))
}

/// One frame's Jacobian (6 × nv, rows [v; ω]) in each configuration.
#[pyfunction]
pub fn frame_jacobians<'py>(
    py: Python<'py>,
    model: &PyModel,
    qs: Input<'py>,
    frame: usize,
    reference: &str,
    threads: usize,
) -> PyResult<Array<'py>> {
    let m = &model.inner;
    frame_index(m, frame)?;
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
    let qs = slice(&qs, "q", model.inner.nq())?;
    let out = py.detach(|| {
        let n = qs.len() / m.nq().max(1);
        let mut j = vec![0.0; n * 6 * m.nv()];
        batch::frame_jacobians(m, qs, frame, reference, &mut j, &batch_options(threads)).map(|()| j)
    });
    Ok(array(py, out.map_err(batch_error)?))
}

/// The centre of mass (world, m) in each configuration: N × 3.
#[pyfunction]
pub fn centers_of_mass<'py>(
    py: Python<'py>,
    model: &PyModel,
    qs: Input<'py>,
    threads: usize,
) -> PyResult<Array<'py>> {
    let m = &model.inner;
    let qs = slice(&qs, "q", model.inner.nq())?;
    let out = py.detach(|| {
        let n = qs.len() / m.nq().max(1);
        let mut c = vec![kinetree::math::Vec3::ZERO; n];
        batch::centers_of_mass(m, qs, &mut c, &batch_options(threads))
            .map(|()| c.iter().flat_map(|p| p.0).collect::<Vec<f64>>())
    });
    Ok(array(py, out.map_err(batch_error)?))
}

/// Which velocity-sized terms an inverse-dynamics call takes.
enum Torques {
    Full,
    Gravity,
    Nonlinear,
}

fn torques<'py>(
    py: Python<'py>,
    model: &PyModel,
    inputs: [&[f64]; 3],
    which: Torques,
    threads: usize,
) -> PyResult<Array<'py>> {
    let m = &model.inner;
    let [qs, vs, accs] = inputs;
    let out = py.detach(|| {
        let n = qs.len() / m.nq().max(1);
        let mut tau = vec![0.0; n * m.nv()];
        let o = batch_options(threads);
        match which {
            Torques::Full => batch::rnea(m, qs, vs, accs, &mut tau, &o),
            Torques::Gravity => batch::gravity_torques(m, qs, &mut tau, &o),
            Torques::Nonlinear => batch::nonlinear_effects(m, qs, vs, &mut tau, &o),
        }
        .map(|()| tau)
    });
    Ok(array(py, out.map_err(batch_error)?))
}

/// τ = ID(q, v, a) in each configuration: N × nv.
#[pyfunction]
pub fn rnea<'py>(
    py: Python<'py>,
    model: &PyModel,
    qs: Input<'py>,
    vs: Input<'py>,
    accs: Input<'py>,
    threads: usize,
) -> PyResult<Array<'py>> {
    let inputs = [
        slice(&qs, "q", model.inner.nq())?,
        slice(&vs, "v", model.inner.nv())?,
        slice(&accs, "a", model.inner.nv())?,
    ];
    torques(py, model, inputs, Torques::Full, threads)
}

/// The torques that hold each configuration against gravity: N × nv.
#[pyfunction]
pub fn gravity_torques<'py>(
    py: Python<'py>,
    model: &PyModel,
    qs: Input<'py>,
    threads: usize,
) -> PyResult<Array<'py>> {
    let inputs = [slice(&qs, "q", model.inner.nq())?, &[][..], &[][..]];
    torques(py, model, inputs, Torques::Gravity, threads)
}

/// Coriolis, centrifugal and gravity torques ID(q, v, 0): N × nv.
#[pyfunction]
pub fn nonlinear_effects<'py>(
    py: Python<'py>,
    model: &PyModel,
    qs: Input<'py>,
    vs: Input<'py>,
    threads: usize,
) -> PyResult<Array<'py>> {
    let inputs = [
        slice(&qs, "q", model.inner.nq())?,
        slice(&vs, "v", model.inner.nv())?,
        &[][..],
    ];
    torques(py, model, inputs, Torques::Nonlinear, threads)
}

/// a = FD(q, v, τ) in each configuration: N × nv.
#[pyfunction]
pub fn aba<'py>(
    py: Python<'py>,
    model: &PyModel,
    qs: Input<'py>,
    vs: Input<'py>,
    taus: Input<'py>,
    threads: usize,
) -> PyResult<Array<'py>> {
    let m = &model.inner;
    let (qs, vs, taus) = (
        slice(&qs, "q", model.inner.nq())?,
        slice(&vs, "v", model.inner.nv())?,
        slice(&taus, "tau", model.inner.nv())?,
    );
    let out = py.detach(|| {
        let n = qs.len() / m.nq().max(1);
        let mut a = vec![0.0; n * m.nv()];
        batch::aba(m, qs, vs, taus, &mut a, &batch_options(threads)).map(|()| a)
    });
    Ok(array(py, out.map_err(batch_error)?))
}

/// The mass matrix M(q) in each configuration: N × nv × nv.
#[pyfunction]
pub fn crba<'py>(
    py: Python<'py>,
    model: &PyModel,
    qs: Input<'py>,
    threads: usize,
) -> PyResult<Array<'py>> {
    let m = &model.inner;
    let qs = slice(&qs, "q", model.inner.nq())?;
    let out = py.detach(|| {
        let n = qs.len() / m.nq().max(1);
        let mut mass = vec![0.0; n * m.nv() * m.nv()];
        batch::crba(m, qs, &mut mass, &batch_options(threads)).map(|()| mass)
    });
    Ok(array(py, out.map_err(batch_error)?))
}

/// Kinetic energy (J) in each configuration: N numbers.
#[pyfunction]
pub fn kinetic_energies<'py>(
    py: Python<'py>,
    model: &PyModel,
    qs: Input<'py>,
    vs: Input<'py>,
) -> PyResult<Array<'py>> {
    let m = &model.inner;
    let (qs, vs) = (
        slice(&qs, "q", model.inner.nq())?,
        slice(&vs, "v", model.inner.nv())?,
    );
    let (nq, nv) = (m.nq(), m.nv());
    let n = qs.len() / nq.max(1);
    if qs.len() != n * nq || vs.len() != n * nv {
        return Err(error(
            Kind::Input,
            format!(
                "{} numbers of q and {} of v are not {n} configurations of nq {nq} and nv {nv}",
                qs.len(),
                vs.len()
            ),
        ));
    }
    let out = py.detach(|| {
        let mut data = kinetree::Data::new(m);
        (0..n)
            .map(|k| {
                let (q, v) = (&qs[k * nq..(k + 1) * nq], &vs[k * nv..(k + 1) * nv]);
                kinetree::dynamics::kinetic_energy(m, &mut data, q, v)
            })
            .collect::<Result<Vec<f64>, _>>()
    });
    Ok(array(
        py,
        out.map_err(|e| error(Kind::Input, e.to_string()))?,
    ))
}
