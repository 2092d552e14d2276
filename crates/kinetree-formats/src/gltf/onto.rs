//! A motion written onto a glTF asset of its own: the asset's nodes,
//! meshes, skins, materials and images kept as they are, its buffers and
//! images packed into one GLB binary chunk, and the motion as its only
//! animation, so that a retargeted character plays with its own skin in
//! any viewer.

use kinetree::math::Quat;
use kinetree::model::JointKind;
use serde_json::{json, Value};

use super::accessor::{base64, Buffers};
use super::container::{glb_bytes, split_any};
use super::document::err;
use super::write::{on_track_hemisphere, Bin};
use super::{GltfSkeleton, UriReader};
use crate::diagnostics::ParseError;

/// Bytes per component of a glTF component type.
fn component_size(kind: u64) -> Option<usize> {
    match kind {
        5120 | 5121 => Some(1),
        5122 | 5123 => Some(2),
        5125 | 5126 => Some(4),
        _ => None,
    }
}

/// Components per element of an accessor type.
fn components(kind: &str) -> Option<usize> {
    Some(match kind {
        "SCALAR" => 1,
        "VEC2" => 2,
        "VEC3" => 3,
        "VEC4" | "MAT2" => 4,
        "MAT3" => 9,
        "MAT4" => 16,
        _ => return None,
    })
}

/// Accessors that are not vertex attributes but sit in a view with a byte
/// stride get a tight copy of their elements in a view of their own.
fn tighten(root: &Value, packed: &mut Bin) -> Result<(), ParseError> {
    let mut vertex = vec![false; packed.accessors.len()];
    for mesh in root["meshes"].as_array().into_iter().flatten() {
        for prim in mesh["primitives"].as_array().into_iter().flatten() {
            let targets = prim["targets"].as_array().into_iter().flatten();
            for attrs in std::iter::once(&prim["attributes"]).chain(targets) {
                for a in attrs.as_object().into_iter().flat_map(|o| o.values()) {
                    if let Some(v) = a.as_u64().and_then(|a| vertex.get_mut(a as usize)) {
                        *v = true;
                    }
                }
            }
        }
    }
    for (i, &is_vertex) in vertex.iter().enumerate() {
        let a = &packed.accessors[i];
        let Some(view) = a["bufferView"].as_u64().map(|v| v as usize) else {
            continue;
        };
        let Some(stride) = packed
            .views
            .get(view)
            .and_then(|v| v["byteStride"].as_u64())
        else {
            continue;
        };
        if is_vertex {
            continue;
        }
        let what = || {
            err(format!(
                "accessors[{i}]: a type or component type glTF lacks"
            ))
        };
        let size = component_size(a["componentType"].as_u64().unwrap_or(0)).ok_or_else(what)?
            * components(a["type"].as_str().unwrap_or("")).ok_or_else(what)?;
        let count = a["count"].as_u64().unwrap_or(0) as usize;
        let start = packed.views[view]["byteOffset"].as_u64().unwrap_or(0) as usize
            + a["byteOffset"].as_u64().unwrap_or(0) as usize;
        let stride = stride as usize;
        let mut tight = Vec::with_capacity(count * size);
        for k in 0..count {
            let at = start + k * stride;
            let element = packed
                .bytes
                .get(at..at + size)
                .ok_or_else(|| err(format!("accessors[{i}]: element {k} lies past its buffer")))?;
            tight.extend_from_slice(element);
        }
        let new = packed.view(&tight);
        let a = &mut packed.accessors[i];
        a["bufferView"] = json!(new);
        if let Some(o) = a.as_object_mut() {
            o.remove("byteOffset");
        }
    }
    Ok(())
}

/// The media type of an image from its data URI or file extension.
fn mime_type(uri: &str) -> Option<&'static str> {
    let lower = uri.to_ascii_lowercase();
    if let Some(rest) = lower.strip_prefix("data:") {
        for m in ["image/png", "image/jpeg", "image/webp", "image/ktx2"] {
            if rest.starts_with(m) {
                return Some(m);
            }
        }
        return None;
    }
    let ext = lower.rsplit('.').next()?;
    match ext {
        "png" => Some("image/png"),
        "jpg" | "jpeg" => Some("image/jpeg"),
        "webp" => Some("image/webp"),
        "ktx2" => Some("image/ktx2"),
        _ => None,
    }
}

/// The asset `bytes` (a `.gltf` or `.glb`, its external files read by
/// `read`) as a GLB whose only animation is `frames` (configurations of
/// `skeleton.model`, `frame_time` seconds apart; one LINEAR key per frame)
/// named `name`. Nodes keep their own scale and, where the motion moves
/// only their rotation, their own translation.
pub fn write_glb_onto(
    bytes: &[u8],
    read: UriReader,
    skeleton: &GltfSkeleton,
    frames: &[f64],
    frame_time: f64,
    name: &str,
) -> Result<Vec<u8>, ParseError> {
    let model = &skeleton.model;
    let nq = model.nq();
    if nq == 0 || frames.is_empty() || !frames.len().is_multiple_of(nq) {
        return Err(err(format!(
            "the motion has {} values: expected whole frames of the skeleton's {nq}",
            frames.len()
        )));
    }
    if !(frame_time.is_finite() && frame_time > 0.0) {
        return Err(err(format!(
            "the frame time must be a positive number of seconds, not {frame_time}"
        )));
    }
    if let Some(i) = frames.iter().position(|x| !x.is_finite()) {
        return Err(err(format!(
            "frame {}: q[{}] is not finite",
            i / nq,
            i % nq
        )));
    }
    let (text, bin) = split_any(bytes)?;
    let mut root: Value =
        serde_json::from_str(text).map_err(|e| err(format!("invalid JSON: {e}")))?;
    if root["nodes"].as_array().map_or(0, Vec::len) != skeleton.joints.len() {
        return Err(err(
            "the asset's nodes are not those of the skeleton the motion is on",
        ));
    }
    let buffers = Buffers::load(&root, bin, read)?;
    // Every buffer into one, its views moved by where it now starts.
    let mut packed = Bin {
        bytes: Vec::new(),
        views: Vec::new(),
        accessors: Vec::new(),
    };
    let mut starts = Vec::new();
    for data in buffers.data() {
        packed.pad();
        starts.push(packed.bytes.len());
        packed.bytes.extend_from_slice(data);
    }
    let mut views: Vec<Value> = root["bufferViews"].as_array().cloned().unwrap_or_default();
    for (i, v) in views.iter_mut().enumerate() {
        let b = v["buffer"].as_u64().map(|b| b as usize);
        let start = b
            .and_then(|b| starts.get(b))
            .ok_or_else(|| err(format!("bufferViews[{i}]: no such buffer")))?;
        let offset = v["byteOffset"].as_u64().unwrap_or(0) as usize;
        v["buffer"] = json!(0);
        v["byteOffset"] = json!(start + offset);
    }
    packed.views = views;
    packed.accessors = root["accessors"].as_array().cloned().unwrap_or_default();
    // Images by URI into the chunk too: a GLB carries its own.
    if let Some(images) = root["images"].as_array_mut() {
        for (i, image) in images.iter_mut().enumerate() {
            let Some(uri) = image["uri"].as_str().map(str::to_string) else {
                continue;
            };
            let data = if uri.starts_with("data:") {
                let (_, payload) = uri
                    .split_once(";base64,")
                    .ok_or_else(|| err(format!("images[{i}]: a data URI that is not base64")))?;
                base64(payload)?
            } else {
                read(&uri).map_err(|e| err(format!("images[{i}]: cannot read `{uri}`: {e}")))?
            };
            let mime = image["mimeType"]
                .as_str()
                .map(str::to_string)
                .or_else(|| mime_type(&uri).map(str::to_string))
                .ok_or_else(|| {
                    err(format!(
                        "images[{i}]: `{uri}` is not a PNG, JPEG, WebP or KTX2 image"
                    ))
                })?;
            let view = packed.view(&data);
            let obj = image
                .as_object_mut()
                .ok_or_else(|| err(format!("images[{i}] is not an object")))?;
            obj.remove("uri");
            obj.insert("bufferView".into(), json!(view));
            obj.insert("mimeType".into(), json!(mime));
        }
    }
    // The old animations go; what else used a strided view where the spec
    // allows none (Fox's inverse bind matrices) is copied out tight.
    if let Some(o) = root.as_object_mut() {
        o.remove("animations");
    }
    tighten(&root, &mut packed)?;
    // The motion: one key per frame on every node a joint moves.
    let count = frames.len() / nq;
    let times: Vec<f32> = (0..count).map(|k| (k as f64 * frame_time) as f32).collect();
    let input = packed.add(&times, "SCALAR", 1, true);
    let (mut samplers, mut channels) = (Vec::new(), Vec::new());
    for (node, &j) in skeleton.joints.iter().enumerate() {
        if j == 0 {
            continue;
        }
        let joint = &model.joints()[j];
        let (rotation_at, translated) = match joint.kind {
            JointKind::Spherical => (joint.idx_q, false),
            JointKind::Floating => (joint.idx_q + 3, true),
            _ => continue,
        };
        let mut rotations: Vec<f64> = Vec::with_capacity(4 * count);
        for q in frames.chunks_exact(nq) {
            let r = Quat([0, 1, 2, 3].map(|k| q[rotation_at + k]))
                .normalized()
                .unwrap_or(Quat::IDENTITY);
            let r = on_track_hemisphere(&rotations, r.0);
            rotations.extend_from_slice(&r);
        }
        let rotations: Vec<f32> = rotations.iter().map(|&x| x as f32).collect();
        let out = packed.add(&rotations, "VEC4", 4, false);
        samplers.push(json!({"input": input, "output": out, "interpolation": "LINEAR"}));
        channels.push(
            json!({"sampler": samplers.len() - 1, "target": {"node": node, "path": "rotation"}}),
        );
        if translated {
            let t: Vec<f32> = frames
                .chunks_exact(nq)
                .flat_map(|q| q[joint.idx_q..joint.idx_q + 3].iter().map(|&x| x as f32))
                .collect();
            let out = packed.add(&t, "VEC3", 3, false);
            samplers.push(json!({"input": input, "output": out, "interpolation": "LINEAR"}));
            channels.push(
                json!({"sampler": samplers.len() - 1, "target": {"node": node, "path": "translation"}}),
            );
        }
    }
    root["animations"] = json!([{"name": name, "channels": channels, "samplers": samplers}]);
    packed.pad();
    root["buffers"] = json!([{"byteLength": packed.bytes.len()}]);
    root["bufferViews"] = json!(packed.views);
    root["accessors"] = json!(packed.accessors);
    Ok(glb_bytes(&root, packed.bytes))
}

#[cfg(test)]
mod tests {
    use super::mime_type;

    #[test]
    fn image_types_come_from_the_uri() {
        assert_eq!(mime_type("Texture.PNG"), Some("image/png"));
        assert_eq!(mime_type("a/b.jpeg"), Some("image/jpeg"));
        assert_eq!(mime_type("data:image/webp;base64,AAAA"), Some("image/webp"));
        assert_eq!(mime_type("data:application/octet-stream;base64,AA"), None);
        assert_eq!(mime_type("texture.bmp"), None);
    }
}
