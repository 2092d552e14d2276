//! `kinetree.retarget`: a clip's frames onto another model, as the CLI's
//! `retarget` does; the frames come in as an (N, nq) stack sampled by the
//! Python half, the answer goes out as arrays and the report as a dict.

use kinetree::math::Vec3;
use kinetree::retarget::{retarget as run, Body, Mode, RetargetOptions, Scale};
use kinetree_formats::retarget_map::{report_json, MapFile};
use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;

use crate::arrays::slice;
use crate::errors::{error, Kind};
use crate::model::PyModel;

fn up(model: &PyModel) -> Vec3 {
    if model.scene.y_up {
        Vec3::Y
    } else {
        Vec3::Z
    }
}

/// Retargets `frames` (N × source.nq, every `frame_time` s) onto `target`;
/// returns `(q (N·target.nq,), report as JSON text)`.
#[pyfunction]
#[pyo3(signature = (source, frames, frame_time, target, map_json = None, scale = "auto", mode = "auto", contacts = true))]
#[allow(clippy::too_many_arguments)]
pub fn retarget<'py>(
    py: Python<'py>,
    source: &PyModel,
    frames: PyReadonlyArray1<'py, f64>,
    frame_time: f64,
    target: &PyModel,
    map_json: Option<&str>,
    scale: &str,
    mode: &str,
    contacts: bool,
) -> PyResult<(Bound<'py, PyArray1<f64>>, String)> {
    let (ms, mt) = (&*source.inner, &*target.inner);
    let frames = slice(&frames, "frames", ms.nq().max(1))?;
    let mode = match mode {
        "auto" => Mode::Auto,
        "character" => Mode::Character,
        "robot" => Mode::Robot,
        other => {
            return Err(error(
                Kind::Input,
                format!("mode {other:?}: expected \"auto\", \"character\" or \"robot\""),
            ))
        }
    };
    let map = match map_json {
        Some(text) => Some(
            kinetree_formats::input::from_str::<MapFile>(text)
                .map_err(|e| error(Kind::Input, format!("map: {e}")))?,
        ),
        None => None,
    };
    let mut scale = match scale {
        "auto" => Scale::Auto,
        s => match s.parse::<f64>() {
            Ok(x) if x.is_finite() && x > 0.0 => Scale::Uniform(x),
            _ => {
                return Err(error(
                    Kind::Input,
                    format!("scale {s:?}: expected \"auto\" or a positive number"),
                ))
            }
        },
    };
    if let Some(s) = map.as_ref().and_then(|m| m.scale.as_ref()) {
        if scale == Scale::Auto {
            scale = s
                .scale()
                .map_err(|e| error(Kind::Input, format!("map: {e}")))?;
        }
    }
    let source_rest = kinetree::model::configuration::neutral(ms);
    let target_rest = kinetree::model::configuration::neutral(mt);
    let s = Body {
        model: ms,
        rest: &source_rest,
        up: map
            .as_ref()
            .and_then(|m| m.source_up)
            .map_or(up(source), |u| u.axis()),
        geometry: None,
    };
    let t = Body {
        model: mt,
        rest: &target_rest,
        up: map
            .as_ref()
            .and_then(|m| m.target_up)
            .map_or(up(target), |u| u.axis()),
        geometry: Some(&target.scene.geometry),
    };
    let mapping = kinetree_formats::retarget_map::mapping(map.as_ref(), &s, &t, mode).map_err(
        |e| match &map {
            Some(_) if e.contains("has no bone or link") => error(Kind::Name, format!("map: {e}")),
            Some(_) => error(Kind::Input, format!("map: {e}")),
            None => error(Kind::Input, e),
        },
    )?;
    let options = RetargetOptions {
        mode,
        scale,
        contacts,
        ..RetargetOptions::default()
    };
    let done = py
        .detach(|| run(&s, &t, &mapping, frames, frame_time, &options))
        .map_err(|e| error(Kind::Input, e.to_string()))?;
    let report = report_json(&done.report, ms, mt, &mapping).to_string();
    Ok((PyArray1::from_vec(py, done.frames), report))
}
