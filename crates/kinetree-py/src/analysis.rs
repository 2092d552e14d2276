//! Workspace and manipulability: what a frame can reach, and how well it
//! can move there, as dicts of numbers and numpy arrays.

use kinetree::analysis::{
    conditioning, estimate_volume, Rows as ConditioningRows, VolumeOptions, WorkspaceOptions,
};
use numpy::ndarray::Array2;
use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::call::{frame, rows};
use crate::errors::{error, Kind};
use crate::model::PyModel;

/// How well `frame` can move at `q`: a dict of Yoshikawa's `manipulability`
/// √det(J Jᵀ), the `condition_number`, `min_singular_value`, the
/// `singular_values` (largest first) and the `weakest_direction` (unit,
/// rows [vx, vy, vz, wx, wy, wz]) of its local-world-aligned Jacobian.
/// `rows`: "all", "position" ([vx, vy, vz]) or "planar_xy" ([vx, vy]).
#[pyfunction]
#[pyo3(signature = (model, q, frame, rows = "all"))]
pub fn manipulability<'py>(
    py: Python<'py>,
    model: &PyModel,
    q: Bound<'py, PyAny>,
    frame: Bound<'py, PyAny>,
    rows: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let m = &model.inner;
    let f = self::frame(model, &frame, "frame")?;
    let which = match rows {
        "all" => ConditioningRows::All,
        "position" => ConditioningRows::Position,
        "planar_xy" => ConditioningRows::PlanarXy,
        other => {
            return Err(error(
                Kind::Input,
                format!("rows {other:?}: expected \"all\", \"position\" or \"planar_xy\""),
            ))
        }
    };
    let q = self::rows(&q, m.nq(), "q", "nq")?;
    if !q.single {
        return Err(error(
            Kind::Input,
            "manipulability takes one configuration q of shape (nq,)",
        ));
    }
    let mut data = kinetree::Data::new(m);
    let c = conditioning(m, &mut data, q.values(), f, which)
        .map_err(|e| error(Kind::Input, e.to_string()))?;
    let out = PyDict::new(py);
    out.set_item("manipulability", c.manipulability)?;
    out.set_item("condition_number", c.condition_number)?;
    out.set_item("min_singular_value", c.min_singular_value)?;
    out.set_item("singular_values", c.singular_values.into_pyarray(py))?;
    out.set_item(
        "weakest_direction",
        c.weakest_direction.to_vec().into_pyarray(py),
    )?;
    Ok(out)
}

/// Where `frame` can be: random configurations within the limits (the
/// same for a seed, whatever the thread count), the frame's positions
/// binned in voxels of `voxel` m (default 1 % of the reach bound), in the
/// `base` frame (the world by default). The samples double until the
/// volume changes by at most `precision` (up to `max_samples`). A dict:
/// `volume` (m³, unseen voxels estimated) and its `uncertainty`,
/// `reached_volume`, `converged`, `samples`, `voxel`, `reach` (m), `min` and
/// `max` corners, `voxels` (K, 3) integer voxel coordinates (floor(p / voxel))
/// with their sample `counts` and `dexterity` (orientation bins reached,
/// of 512), and `points` (N, 3) when `keep_points`.
#[pyfunction]
#[pyo3(signature = (model, frame, samples = 100_000, seed = 1, voxel = None, base = None, precision = 0.01, max_samples = 64_000_000, keep_points = false, threads = None))]
#[allow(clippy::too_many_arguments)]
pub fn workspace<'py>(
    py: Python<'py>,
    model: &PyModel,
    frame: Bound<'py, PyAny>,
    samples: usize,
    seed: u64,
    voxel: Option<f64>,
    base: Option<Bound<'py, PyAny>>,
    precision: f64,
    max_samples: usize,
    keep_points: bool,
    threads: Option<Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let m = &model.inner;
    let f = self::frame(model, &frame, "frame")?;
    let base = crate::call::optional_frame(model, base, "base")?;
    let threads = crate::call::threads(threads.as_ref())?;
    if !(precision.is_finite() && precision > 0.0) {
        return Err(error(
            Kind::Input,
            format!("precision={precision}: expected a positive fraction"),
        ));
    }
    let mut sampling = WorkspaceOptions {
        samples,
        voxel,
        seed,
        base,
        keep_points,
        ..WorkspaceOptions::default()
    };
    if threads > 0 {
        sampling.threads = threads;
    }
    let volume = VolumeOptions {
        precision,
        max_samples: max_samples.max(samples),
        adaptive: true,
    };
    let (map, estimate) = py
        .detach(|| estimate_volume(m, f, &sampling, &volume))
        .map_err(|e| error(Kind::Input, e.to_string()))?;
    let out = PyDict::new(py);
    out.set_item("volume", estimate.volume)?;
    out.set_item("uncertainty", estimate.uncertainty)?;
    out.set_item("reached_volume", estimate.reached)?;
    out.set_item("converged", estimate.converged)?;
    out.set_item("samples", estimate.samples)?;
    out.set_item("voxel", map.voxel)?;
    out.set_item("reach", map.reach)?;
    out.set_item("min", map.min.0.to_vec().into_pyarray(py))?;
    out.set_item("max", map.max.0.to_vec().into_pyarray(py))?;
    let cells: Vec<i64> = map
        .counts
        .iter()
        .flat_map(|(k, _)| k.map(i64::from))
        .collect();
    let voxels = Array2::from_shape_vec((map.counts.len(), 3), cells)
        .map_err(|e| error(Kind::Computation, e.to_string()))?;
    out.set_item("voxels", voxels.into_pyarray(py))?;
    let counts: Vec<u32> = map.counts.iter().map(|(_, c)| *c).collect();
    out.set_item("counts", counts.into_pyarray(py))?;
    let dexterity: Vec<u32> = map.dexterity.iter().map(|(_, c)| *c).collect();
    out.set_item("dexterity", dexterity.into_pyarray(py))?;
    if keep_points {
        let flat: Vec<f64> = map.points.iter().flat_map(|p| p.0).collect();
        let points = Array2::from_shape_vec((map.points.len(), 3), flat)
            .map_err(|e| error(Kind::Computation, e.to_string()))?;
        out.set_item("points", points.into_pyarray(py))?;
    }
    Ok(out)
}
