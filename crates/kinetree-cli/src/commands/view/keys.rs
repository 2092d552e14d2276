//! Keyframes set in the page: whole poses at times, played as a spline
//! (continuous velocity, rotations on the sphere) and exported as BVH or
//! binary glTF, the files `kinetree sample` reads back.

use kinetree::animation::keyframe::{clip_from_joint_keys, JointKeys, Smoothness};
use kinetree::animation::{Clip, Interpolation, Wrap};
use kinetree::math::Real;
use kinetree::model::configuration;
use kinetree::Model;
use kinetree_formats::bvh::{write_bvh, BvhFromModelOptions};

/// The most keys one request may carry.
pub const MAX_KEYS: usize = 1000;
/// The most lines of a motion file the viewer plays (an hour at 1 kHz).
pub const MAX_MOTION_LINES: usize = 3_600_000;
/// The slowest and fastest frame rates an export may ask for.
const FPS_RANGE: (Real, Real) = (1.0, 240.0);

/// One key: a whole configuration at a time.
#[derive(Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Key {
    pub t: f64,
    pub q: Vec<f64>,
}

/// A clip through `keys` (at least one; times distinct and finite, each
/// `q` the model's size). Joints take every key.
pub fn clip_through(model: &Model, keys: &[Key]) -> Result<Clip, String> {
    if keys.len() > MAX_KEYS {
        return Err(format!("at most {MAX_KEYS} keys, got {}", keys.len()));
    }
    clip_through_lines(model, keys)
}

/// [`clip_through`] without the cap on keys (a motion file's lines).
pub fn clip_through_lines(model: &Model, keys: &[Key]) -> Result<Clip, String> {
    if keys.is_empty() {
        return Err("\"keys\" is empty: set a key first".into());
    }
    let nq = model.nq();
    let mut sorted: Vec<(f64, Vec<Real>)> = Vec::with_capacity(keys.len());
    for (k, key) in keys.iter().enumerate() {
        if !key.t.is_finite() || key.t < 0.0 {
            return Err(format!(
                "keys[{k}].t must be a finite time ≥ 0, got {}",
                key.t
            ));
        }
        if key.q.len() != nq || key.q.iter().any(|x| !x.is_finite()) {
            return Err(format!(
                "keys[{k}].q must hold {nq} finite numbers, got {}",
                key.q.len()
            ));
        }
        let mut q = key.q.clone();
        configuration::normalize(model, &mut q).map_err(|e| format!("keys[{k}].q: {e}"))?;
        sorted.push((key.t, q));
    }
    sorted.sort_by(|a, b| a.0.total_cmp(&b.0));
    if let Some(w) = sorted.windows(2).find(|w| w[1].0 - w[0].0 <= 0.0) {
        return Err(format!("two keys at {} s: move one", w[0].0));
    }
    let rest = sorted[0].1.clone();
    let times: Vec<Real> = sorted.iter().map(|(t, _)| *t).collect();
    let tracks: Vec<JointKeys> = model
        .joints()
        .iter()
        .enumerate()
        .skip(1)
        .filter(|(_, j)| j.nq > 0)
        .map(|(i, j)| JointKeys {
            joint: i,
            times: times.clone(),
            values: sorted
                .iter()
                .flat_map(|(_, q)| q[j.idx_q..j.idx_q + j.nq].iter().copied())
                .collect(),
        })
        .collect();
    clip_from_joint_keys(model, "keys", rest, tracks, Smoothness::C1).map_err(|e| e.to_string())
}

/// The keyed spline at `t` (held before the first key and after the last).
pub fn sample(model: &Model, clip: &Clip, t: Real) -> Result<Vec<Real>, String> {
    let mut q = vec![0.0; model.nq()];
    clip.sample(model, t, Interpolation::Cubic, Wrap::Clamp, &mut q)
        .map_err(|e| e.to_string())?;
    Ok(q)
}

/// The clip as a file: `bvh` (text, metres) or `glb`, at `fps`.
pub fn export(model: &Model, clip: &Clip, format: &str, fps: Real) -> Result<Vec<u8>, String> {
    if !(FPS_RANGE.0..=FPS_RANGE.1).contains(&fps) {
        return Err(format!(
            "fps must be from {} to {}, got {fps}",
            FPS_RANGE.0, FPS_RANGE.1
        ));
    }
    match format {
        "bvh" => {
            let options = BvhFromModelOptions {
                frame_time: 1.0 / fps,
                interpolation: Interpolation::Cubic,
                scale: 1.0,
            };
            let bvh = kinetree_formats::bvh::Bvh::from_model(model, clip, &options)
                .map_err(|e| e.to_string())?;
            Ok(write_bvh(&bvh).into_bytes())
        }
        "glb" => {
            kinetree_formats::gltf::write_glb(model, Some(clip), fps).map_err(|e| e.to_string())
        }
        other => Err(format!(
            "format must be bvh or glb, not `{}`",
            super::http::quote(other)
        )),
    }
}
