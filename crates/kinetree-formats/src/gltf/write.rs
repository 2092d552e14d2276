//! Writing `.glb`: any model's hierarchy as nodes (one per moving joint, one
//! per link frame hanging from it) and a clip as one animation, LINEAR
//! samplers at a fixed frame rate, so that kinetree's motions open in
//! Blender, three.js and game engines.

use kinetree::animation::{AnimationError, Clip, Interpolation, Wrap};
use kinetree::kinematics::forward_kinematics;
use kinetree::math::Quat;
use kinetree::model::{FrameKind, JointKind, Model};
use kinetree::Data;
use serde_json::{json, Value};

/// A GLB's binary chunk being built, with the buffer views and accessors
/// into it; each view starts 4-byte aligned.
pub(super) struct Bin {
    pub bytes: Vec<u8>,
    pub views: Vec<Value>,
    pub accessors: Vec<Value>,
}

/// `r` (a quaternion) or its negation, whichever lies on the hemisphere of
/// the track's last key (`track`'s last four values), so that LINEAR
/// interpolation takes the short path.
pub(super) fn on_track_hemisphere(track: &[f64], r: [f64; 4]) -> [f64; 4] {
    match track.len().checked_sub(4) {
        Some(k) if (0..4).map(|i| track[k + i] * r[i]).sum::<f64>() < 0.0 => r.map(|x| -x),
        _ => r,
    }
}

impl Bin {
    /// Pads the chunk to the next multiple of 4 bytes (the largest
    /// component an accessor has), where the next view starts.
    pub fn pad(&mut self) {
        while !self.bytes.len().is_multiple_of(4) {
            self.bytes.push(0);
        }
    }

    /// Appends `data` as a new buffer view; returns its index.
    pub fn view(&mut self, data: &[u8]) -> usize {
        self.pad();
        let offset = self.bytes.len();
        self.bytes.extend_from_slice(data);
        self.views
            .push(json!({"buffer": 0, "byteOffset": offset, "byteLength": data.len()}));
        self.views.len() - 1
    }

    /// Adds `values` (count × width floats) as an accessor, with each
    /// component's bounds when `bounds`; returns its index.
    pub fn add(&mut self, values: &[f32], kind: &str, width: usize, bounds: bool) -> usize {
        let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        let view = self.view(&bytes);
        let count = values.len() / width.max(1);
        let mut a = json!({
            "bufferView": view,
            "componentType": 5126,
            "count": count,
            "type": kind,
        });
        if bounds && count > 0 {
            // Per component, across the elements.
            let column = |start: f32, pick: fn(f32, f32) -> f32| -> Vec<f32> {
                (0..width)
                    .map(|c| {
                        values
                            .iter()
                            .skip(c)
                            .step_by(width)
                            .copied()
                            .fold(start, pick)
                    })
                    .collect()
            };
            let lo = column(f32::INFINITY, f32::min);
            let hi = column(f32::NEG_INFINITY, f32::max);
            a["min"] = json!(lo);
            a["max"] = json!(hi);
        }
        self.accessors.push(a);
        self.accessors.len() - 1
    }
}

/// A binary glTF of `model`, with `clip` (when given) sampled every
/// `1 / fps` seconds as its one animation.
pub fn write_glb(model: &Model, clip: Option<&Clip>, fps: f64) -> Result<Vec<u8>, AnimationError> {
    let mut data = Data::new(model);
    let rest = clip.map_or_else(
        || kinetree::model::configuration::neutral(model),
        |c| c.rest().to_vec(),
    );
    let mut q = rest.clone();
    if let Some(c) = clip {
        c.sample(model, c.start(), Interpolation::Linear, Wrap::Clamp, &mut q)?;
    }
    forward_kinematics(model, &mut data, &q)?;
    let f32s = |v: &[f64]| v.iter().map(|&x| x as f32).collect::<Vec<f32>>();
    // Nodes: joint i → node i - 1, then link frames.
    let mut nodes: Vec<Value> = Vec::new();
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); model.njoints()];
    let mut roots = Vec::new();
    for (i, j) in model.joints().iter().enumerate().skip(1) {
        let local = &data.parent_from_joint[i];
        let r = Quat::from_rotation(&local.rotation).0;
        nodes.push(json!({
            "name": j.name,
            "translation": f32s(&local.translation.0),
            "rotation": f32s(&r),
        }));
        if j.parent == 0 {
            roots.push(i - 1);
        } else {
            children[j.parent].push(i - 1);
        }
    }
    for f in model
        .frames()
        .iter()
        .filter(|f| f.kind == FrameKind::Body && !f.placement.is_identity())
    {
        let r = Quat::from_rotation(&f.placement.rotation).0;
        let k = nodes.len();
        nodes.push(json!({
            "name": f.name,
            "translation": f32s(&f.placement.translation.0),
            "rotation": f32s(&r),
        }));
        if f.parent_joint == 0 {
            roots.push(k);
        } else {
            children[f.parent_joint].push(k);
        }
    }
    for (i, c) in children.iter().enumerate().skip(1) {
        if !c.is_empty() {
            nodes[i - 1]["children"] = json!(c);
        }
    }
    let mut bin = Bin {
        bytes: Vec::new(),
        views: Vec::new(),
        accessors: Vec::new(),
    };
    let mut animations = Vec::new();
    if let Some(c) = clip {
        if !(fps.is_finite() && fps > 0.0) {
            return Err(AnimationError::BadTimes {
                joint: "glTF".into(),
                reason: format!("need a positive frame rate, not {fps}"),
            });
        }
        let count = (c.duration() * fps + 1e-9).floor() as usize + 1;
        let times: Vec<f64> = (0..count).map(|k| k as f64 / fps).collect();
        let moving: Vec<usize> = (1..model.njoints()).collect();
        let (mut rotations, mut translations) = (
            vec![Vec::new(); model.njoints()],
            vec![Vec::new(); model.njoints()],
        );
        for &t in &times {
            c.sample(
                model,
                c.start() + t,
                Interpolation::Linear,
                Wrap::Clamp,
                &mut q,
            )?;
            forward_kinematics(model, &mut data, &q)?;
            for &i in &moving {
                let local = &data.parent_from_joint[i];
                let r = Quat::from_rotation(&local.rotation).0;
                let r = on_track_hemisphere(&rotations[i], r);
                rotations[i].extend_from_slice(&r);
                translations[i].extend_from_slice(&local.translation.0);
            }
        }
        let input = bin.add(&f32s(&times), "SCALAR", 1, true);
        let (mut channels, mut samplers) = (Vec::new(), Vec::new());
        for &i in &moving {
            let out = bin.add(&f32s(&rotations[i]), "VEC4", 4, false);
            samplers.push(json!({"input": input, "output": out, "interpolation": "LINEAR"}));
            channels.push(json!({"sampler": samplers.len() - 1, "target": {"node": i - 1, "path": "rotation"}}));
            if matches!(
                model.joints()[i].kind,
                JointKind::Floating | JointKind::Prismatic | JointKind::Planar
            ) {
                let out = bin.add(&f32s(&translations[i]), "VEC3", 3, false);
                samplers.push(json!({"input": input, "output": out, "interpolation": "LINEAR"}));
                channels.push(json!({"sampler": samplers.len() - 1, "target": {"node": i - 1, "path": "translation"}}));
            }
        }
        animations.push(json!({"name": c.name, "channels": channels, "samplers": samplers}));
    }
    let mut doc = json!({
        "asset": {"version": "2.0", "generator": "kinetree"},
        "scene": 0,
        "scenes": [{"nodes": roots}],
        "nodes": nodes,
    });
    if !animations.is_empty() {
        doc["animations"] = json!(animations);
    }
    if !bin.bytes.is_empty() {
        doc["buffers"] = json!([{"byteLength": bin.bytes.len()}]);
        doc["bufferViews"] = json!(bin.views);
        doc["accessors"] = json!(bin.accessors);
    }
    Ok(super::container::glb_bytes(&doc, bin.bytes))
}
