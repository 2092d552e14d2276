//! glTF inputs built here byte by byte: every accessor, buffer view and index
//! is checked when the file is read; required extensions kinetree does not
//! implement are errors, used ones warnings; faces are read by mode.

#![allow(clippy::unwrap_used)]

use kinetree_formats::gltf::parse_gltf;
use serde_json::{json, Value};

fn base64(bytes: &[u8]) -> String {
    const ABC: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::new();
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            *chunk.get(1).unwrap_or(&0),
            *chunk.get(2).unwrap_or(&0),
        ];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for k in 0..4 {
            if k <= chunk.len() {
                out.push(ABC[((n >> (18 - 6 * k)) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

/// One joint skinning a quad of four vertices: positions (f32), joints
/// (u8), weights (f32) and `indices` (u16, two triangles).
fn quad(indices: &[u16]) -> Value {
    let mut bytes = Vec::new();
    for p in [
        [0.0f32, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
    ] {
        for x in p {
            bytes.extend_from_slice(&x.to_le_bytes());
        }
    }
    bytes.extend_from_slice(&[0u8; 16]); // JOINTS_0: joint 0 everywhere
    for _ in 0..4 {
        for w in [1.0f32, 0.0, 0.0, 0.0] {
            bytes.extend_from_slice(&w.to_le_bytes());
        }
    }
    for i in indices {
        bytes.extend_from_slice(&i.to_le_bytes());
    }
    while bytes.len() % 4 != 0 {
        bytes.push(0);
    }
    let n = indices.len();
    json!({
        "asset": {"version": "2.0"},
        "buffers": [{"uri": format!("data:application/octet-stream;base64,{}", base64(&bytes)), "byteLength": bytes.len()}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 48},
            {"buffer": 0, "byteOffset": 48, "byteLength": 16},
            {"buffer": 0, "byteOffset": 64, "byteLength": 64},
            {"buffer": 0, "byteOffset": 128, "byteLength": 2 * n}
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3"},
            {"bufferView": 1, "componentType": 5121, "count": 4, "type": "VEC4"},
            {"bufferView": 2, "componentType": 5126, "count": 4, "type": "VEC4"},
            {"bufferView": 3, "componentType": 5123, "count": n, "type": "SCALAR"}
        ],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "JOINTS_0": 1, "WEIGHTS_0": 2}, "indices": 3}]}],
        "nodes": [{"name": "root"}, {"mesh": 0, "skin": 0}],
        "skins": [{"joints": [0]}],
        "scenes": [{"nodes": [0, 1]}]
    })
}

fn none(uri: &str) -> Result<Vec<u8>, String> {
    Err(format!("no {uri}"))
}

fn parse(v: &Value) -> Result<kinetree_formats::gltf::LoadedGltf, String> {
    parse_gltf(v.to_string().as_bytes(), &none).map_err(|e| e.message)
}

#[track_caller]
fn refused(v: &Value, needles: &[&str]) {
    let e = parse(v).expect_err("should be refused");
    for n in needles {
        assert!(e.contains(n), "`{n}` not in `{e}`");
    }
}

#[test]
fn indexed_and_non_indexed_primitives_have_faces() {
    let g = parse(&quad(&[0, 1, 2, 0, 2, 3])).unwrap().gltf;
    let p = g.skinned.unwrap();
    assert_eq!(p.triangles, vec![[0, 1, 2], [0, 2, 3]]);
    // Without indices: the vertices in order, three a face.
    let mut v = quad(&[0, 1, 2]);
    v["meshes"][0]["primitives"][0]
        .as_object_mut()
        .unwrap()
        .remove("indices");
    let p = parse(&v).unwrap().gltf.skinned.unwrap();
    assert_eq!(p.triangles, vec![[0, 1, 2]]);
    // A strip and a fan over the same four indices.
    let mut v = quad(&[0, 1, 3, 2]);
    v["meshes"][0]["primitives"][0]["mode"] = json!(5);
    let p = parse(&v).unwrap().gltf.skinned.unwrap();
    assert_eq!(p.triangles, vec![[0, 1, 3], [3, 1, 2]], "strips alternate");
    let mut v = quad(&[0, 1, 2, 3]);
    v["meshes"][0]["primitives"][0]["mode"] = json!(6);
    let p = parse(&v).unwrap().gltf.skinned.unwrap();
    assert_eq!(p.triangles, vec![[0, 1, 2], [0, 2, 3]]);
    // Points have no faces.
    let mut v = quad(&[0, 1, 2, 3]);
    v["meshes"][0]["primitives"][0]["mode"] = json!(0);
    assert!(parse(&v)
        .unwrap()
        .gltf
        .skinned
        .unwrap()
        .triangles
        .is_empty());
    let mut v = quad(&[0, 1, 2]);
    v["meshes"][0]["primitives"][0]["mode"] = json!(9);
    refused(&v, &["mode", "0 to 6"]);
}

#[test]
fn every_accessor_view_and_index_is_checked_on_reading() {
    // An index past the vertices.
    refused(
        &quad(&[0, 1, 7]),
        &["indices", "index 2 is 7", "4 vertices"],
    );
    // The index accessor runs past its buffer view.
    let mut v = quad(&[0, 1, 2]);
    v["accessors"][3]["count"] = json!(6);
    refused(&v, &["accessors[3]", "past the end of its buffer view"]);
    // A buffer view past its buffer, used by nothing.
    let mut v = quad(&[0, 1, 2]);
    v["bufferViews"]
        .as_array_mut()
        .unwrap()
        .push(json!({"buffer": 0, "byteOffset": 100, "byteLength": 1000}));
    refused(&v, &["bufferViews[4]", "past the end of buffer 0"]);
    // An accessor no mesh uses, out of range, and one on a missing view.
    let mut v = quad(&[0, 1, 2]);
    v["accessors"]
        .as_array_mut()
        .unwrap()
        .push(json!({"bufferView": 0, "byteOffset": 40, "componentType": 5126, "count": 2, "type": "VEC3"}));
    refused(&v, &["accessors[4]", "past the end"]);
    let mut v = quad(&[0, 1, 2]);
    v["accessors"]
        .as_array_mut()
        .unwrap()
        .push(json!({"bufferView": 9, "componentType": 5126, "count": 1, "type": "VEC3"}));
    refused(&v, &["accessors[4]", "buffer view 9 does not exist"]);
    // Counts too large for any buffer are refused before anything is allocated.
    for count in [u64::MAX, 1 << 40] {
        let mut v = quad(&[0, 1, 2]);
        v["accessors"][0]["count"] = json!(count);
        refused(&v, &["accessors[0]"]);
        let mut v = quad(&[0, 1, 2]);
        v["accessors"]
            .as_array_mut()
            .unwrap()
            .push(json!({"componentType": 5126, "count": count, "type": "MAT4"}));
        refused(&v, &["accessors[4]", "without a buffer view"]);
    }
    // A huge byte offset does not wrap around.
    let mut v = quad(&[0, 1, 2]);
    v["accessors"][0]["byteOffset"] = json!(u64::MAX - 8);
    refused(&v, &["accessors[0]"]);
}

#[test]
fn required_extensions_kinetree_lacks_are_errors_used_ones_warnings() {
    for ext in ["KHR_draco_mesh_compression", "EXT_meshopt_compression"] {
        let mut v = quad(&[0, 1, 2]);
        v["extensionsUsed"] = json!([ext]);
        v["extensionsRequired"] = json!([ext]);
        refused(&v, &["extensionsRequired", ext, "not supported"]);
    }
    // Used but not required: read, with a warning naming it.
    let mut v = quad(&[0, 1, 2]);
    v["extensionsUsed"] = json!(["EXT_meshopt_compression", "KHR_materials_unlit"]);
    let loaded = parse(&v).unwrap();
    let w: Vec<&str> = loaded.warnings.iter().map(|w| w.message.as_str()).collect();
    assert_eq!(w.len(), 2, "{w:?}");
    assert!(w[0].contains("EXT_meshopt_compression") && w[0].contains("left out"));
    assert!(w[1].contains("KHR_materials_unlit") && w[1].contains("appearance"));
    // Quantized meshes are read (normalized and integer accessors), and
    // appearance-only extensions do not stop a file even when required.
    let mut v = quad(&[0, 1, 2]);
    v["extensionsUsed"] = json!(["KHR_mesh_quantization", "KHR_texture_transform"]);
    v["extensionsRequired"] = json!(["KHR_mesh_quantization", "KHR_texture_transform"]);
    let loaded = parse(&v).unwrap();
    assert_eq!(loaded.warnings.len(), 1, "{:?}", loaded.warnings);
    // Not a list of names.
    let mut v = quad(&[0, 1, 2]);
    v["extensionsRequired"] = json!("KHR_draco_mesh_compression");
    refused(&v, &["extensionsRequired", "list"]);
}
