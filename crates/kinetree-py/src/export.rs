//! Motion out to files: a model and stacked `q` as BVH (any viewer, any
//! animation tool) or binary glTF (the model's bones animated).

use kinetree::animation::{Clip, Interpolation};
use kinetree_formats::bvh::{write_bvh, Bvh, BvhFromModelOptions};
use kinetree_formats::gltf::write_glb;
use pyo3::prelude::*;

use crate::call::rows;
use crate::errors::{error, Kind};
use crate::model::PyModel;

/// Writes the configurations `q` (N, nq), one frame each at `fps`, as a
/// `.bvh` file (every moving joint a BVH joint; lengths × `scale`, e.g. 100
/// for centimetres) or a `.glb` (the model's links as animated nodes).
#[pyfunction]
#[pyo3(signature = (model, q, path, fps = 30.0, scale = 1.0))]
pub fn save_motion(
    model: &PyModel,
    q: Bound<'_, PyAny>,
    path: &str,
    fps: f64,
    scale: f64,
) -> PyResult<()> {
    let m = &model.inner;
    if !(fps.is_finite() && fps > 0.0) {
        return Err(error(
            Kind::Input,
            format!("fps={fps}: expected a positive frame rate"),
        ));
    }
    if !(scale.is_finite() && scale > 0.0) {
        return Err(error(
            Kind::Input,
            format!("scale={scale}: expected a positive factor"),
        ));
    }
    let q = rows(&q, m.nq(), "q", "nq")?;
    let clip = Clip::from_frames(m, "kinetree", 0.0, 1.0 / fps, q.values())
        .map_err(|e| error(Kind::Input, format!("q: {e}")))?;
    let lower = path.to_ascii_lowercase();
    let bytes = if lower.ends_with(".bvh") {
        let options = BvhFromModelOptions {
            frame_time: 1.0 / fps,
            interpolation: Interpolation::Linear,
            scale,
        };
        let bvh =
            Bvh::from_model(m, &clip, &options).map_err(|e| error(Kind::Input, e.to_string()))?;
        write_bvh(&bvh).into_bytes()
    } else if lower.ends_with(".glb") {
        if scale != 1.0 {
            return Err(error(
                Kind::Input,
                "scale applies to BVH; glTF is in metres",
            ));
        }
        write_glb(m, Some(&clip), fps).map_err(|e| error(Kind::Input, e.to_string()))?
    } else {
        return Err(error(
            Kind::Input,
            format!("{path}: expected a .bvh or .glb file"),
        ));
    };
    std::fs::write(path, bytes)
        .map_err(|e| error(Kind::FileNotFound, format!("{path}: cannot write: {e}")))
}
