//! Wavefront OBJ: `v x y z` vertices and `f` faces (`i`, `i/t`, `i/t/n`,
//! `i//n`, negative indices counting back), polygons split into fans;
//! `usemtl` groups coloured by their MTL library's `Kd` and `d`.

use std::collections::HashMap;

use kinetree::mesh::TriangleMesh;
use kinetree::visual::Rgba;

use super::{lines, three, unsigned, words, MeshError, MeshFile, MeshPart};

/// Digits of a vertex index read at most (more could not index a real file
/// and would overflow).
const MAX_INDEX_DIGITS: usize = 12;

pub(super) fn read(bytes: &[u8]) -> Result<MeshFile, MeshError> {
    std::str::from_utf8(bytes).map_err(|_| MeshError::ObjNotText)?;
    let mut mesh = TriangleMesh::default();
    let mut first_object = None;
    let mut materials = Vec::new();
    let mut material_libraries = Vec::new();
    // One face's corners, its buffer kept from face to face.
    let mut corners = Vec::with_capacity(4);
    for (n, line) in lines(bytes).enumerate() {
        let mut it = words(line);
        match it.next() {
            Some(b"v") => mesh.vertices.push(three(it, n + 1)?),
            Some(b"usemtl") => materials.push((
                mesh.triangles.len(),
                it.map(String::from_utf8_lossy)
                    .collect::<Vec<_>>()
                    .join(" "),
            )),
            Some(b"mtllib") => {
                material_libraries.extend(it.map(|w| String::from_utf8_lossy(w).into_owned()))
            }
            // A new object once faces were read ends the first one.
            Some(b"o") | Some(b"g") if !mesh.triangles.is_empty() && first_object.is_none() => {
                first_object = Some(mesh.triangles.len());
            }
            Some(b"f") => {
                corners.clear();
                for token in it {
                    corners.push(index(token, mesh.vertices.len(), n + 1)?);
                }
                if corners.len() < 3 {
                    return Err(MeshError::BadFace {
                        line: n + 1,
                        reason: format!("a face needs 3 vertices, found {}", corners.len()),
                    });
                }
                for k in 1..corners.len() - 1 {
                    mesh.triangles
                        .push([corners[0], corners[k], corners[k + 1]]);
                }
            }
            _ => {}
        }
    }
    let first_object_triangles = first_object.filter(|&k| k < mesh.triangles.len());
    Ok(MeshFile {
        mesh,
        first_object_triangles,
        materials,
        material_libraries,
    })
}

/// The OBJ's triangles split by material, each coloured from its library
/// (read through `read`); notes name libraries and materials not found.
pub(super) fn colour_groups(
    file: MeshFile,
    read: &dyn Fn(&str) -> Result<Vec<u8>, String>,
) -> (Vec<MeshPart>, Vec<String>) {
    let mut notes = Vec::new();
    let mut colours: HashMap<String, Rgba> = HashMap::new();
    for lib in &file.material_libraries {
        match read(lib) {
            Ok(bytes) => colours.extend(mtl_colours(&String::from_utf8_lossy(&bytes))),
            Err(e) => notes.push(format!("material library `{lib}` not read: {e}")),
        }
    }
    let mut bounds: Vec<(usize, Option<String>)> = vec![(0, None)];
    bounds.extend(file.materials.iter().map(|(k, m)| (*k, Some(m.clone()))));
    let total = file.mesh.triangles.len();
    let mut parts = Vec::new();
    for (i, (start, material)) in bounds.iter().enumerate() {
        let end = bounds.get(i + 1).map_or(total, |b| b.0);
        if end <= *start {
            continue;
        }
        let color = material.as_ref().and_then(|m| {
            let c = colours.get(m).copied();
            if c.is_none() && !file.material_libraries.is_empty() {
                notes.push(format!("material `{m}` is in no library read"));
            }
            c
        });
        parts.push(MeshPart {
            name: material.clone().unwrap_or_default(),
            mesh: TriangleMesh {
                vertices: file.mesh.vertices.clone(),
                triangles: file.mesh.triangles[*start..end].to_vec(),
            },
            color,
        });
    }
    (parts, notes)
}

/// Each `newmtl`'s diffuse colour (`Kd`) and opacity (`d`, or `1 - Tr`).
fn mtl_colours(text: &str) -> HashMap<String, Rgba> {
    let mut out = HashMap::new();
    let mut current: Option<(String, Rgba)> = None;
    for line in text.lines() {
        let mut it = line.split_whitespace();
        let number = |s: Option<&str>| {
            s.and_then(|v| v.parse::<f32>().ok())
                .filter(|x| x.is_finite())
        };
        match it.next() {
            Some("newmtl") => {
                if let Some((name, c)) = current.take() {
                    out.insert(name, c);
                }
                current = Some((
                    it.collect::<Vec<_>>().join(" "),
                    kinetree::visual::DEFAULT_COLOR,
                ));
            }
            Some("Kd") => {
                if let (Some((_, c)), Some(r), Some(g), Some(b)) = (
                    current.as_mut(),
                    number(it.next()),
                    number(it.next()),
                    number(it.next()),
                ) {
                    c[..3].copy_from_slice(&[r, g, b].map(|x| x.clamp(0.0, 1.0)));
                }
            }
            Some("d") => {
                if let (Some((_, c)), Some(d)) = (current.as_mut(), number(it.next())) {
                    c[3] = d.clamp(0.0, 1.0);
                }
            }
            Some("Tr") => {
                if let (Some((_, c)), Some(t)) = (current.as_mut(), number(it.next())) {
                    c[3] = (1.0 - t).clamp(0.0, 1.0);
                }
            }
            _ => {}
        }
    }
    if let Some((name, c)) = current {
        out.insert(name, c);
    }
    out
}

/// The vertex index of a face corner (`7`, `7/2`, `7/2/3`, `7//3`, `-1`).
fn index(token: &[u8], vertices: usize, line: usize) -> Result<u32, MeshError> {
    let bad = |why: String| MeshError::BadFace { line, reason: why };
    // The vertex is the part before the first `/`, read digit by digit
    // (faces are most of an OBJ file's text).
    let (negative, digits) = match token.first() {
        Some(b'-') => (true, &token[1..]),
        Some(b'+') => (false, &token[1..]),
        _ => (false, token),
    };
    let end = digits
        .iter()
        .position(|&b| b == b'/')
        .unwrap_or(digits.len());
    let Some(magnitude) = unsigned(&digits[..end], MAX_INDEX_DIGITS) else {
        return Err(bad(format!(
            "`{}` is not a vertex index",
            String::from_utf8_lossy(token)
        )));
    };
    let magnitude = magnitude as i64;
    let i = if negative { -magnitude } else { magnitude };
    let resolved = if i > 0 { i - 1 } else { vertices as i64 + i };
    if i == 0 || resolved < 0 || resolved >= vertices as i64 {
        return Err(bad(format!(
            "vertex {i} does not exist ({vertices} vertices so far)"
        )));
    }
    Ok(resolved as u32)
}
