//! A primitive's faces: its `indices` (or the vertices in order) read by its
//! `mode` as triangles, every index checked against the vertex count.

use serde_json::Value;

use super::accessor::Buffers;
use crate::diagnostics::{ParseError, Warning};

fn err(msg: impl Into<String>) -> ParseError {
    ParseError::new(None, msg)
}

/// glTF primitive modes (`mode`, default 4).
const POINTS: u64 = 0;
const LINE_STRIP: u64 = 3;
const TRIANGLES: u64 = 4;
const TRIANGLE_STRIP: u64 = 5;
const TRIANGLE_FAN: u64 = 6;

/// The triangles of primitive `prim` over `vertices` vertices, wound as the
/// file winds them (strips alternate so every face keeps the same side out).
/// Points and lines have none; `what` names the primitive in errors.
pub fn triangles(
    root: &Value,
    buffers: &Buffers,
    prim: &Value,
    vertices: usize,
    what: &str,
    warnings: &mut Vec<Warning>,
) -> Result<Vec<[usize; 3]>, ParseError> {
    let mode = match &prim["mode"] {
        Value::Null => TRIANGLES,
        m => m
            .as_u64()
            .filter(|&m| m <= TRIANGLE_FAN)
            .ok_or_else(|| err(format!("{what}.mode: expected 0 to 6, found {m}")))?,
    };
    let order: Vec<usize> = match &prim["indices"] {
        Value::Null => (0..vertices).collect(),
        index => {
            let a = buffers.read(root, index, &format!("{what}.indices"), false, warnings)?;
            if a.components != 1 {
                return Err(err(format!("{what}.indices: expected a SCALAR accessor")));
            }
            let mut order = Vec::with_capacity(a.count);
            for (k, &x) in a.values.iter().enumerate() {
                let v = x as usize;
                if x < 0.0 || x.fract() != 0.0 || v >= vertices {
                    return Err(err(format!(
                        "{what}.indices: index {k} is {x}, but the primitive has {vertices} vertices"
                    )));
                }
                order.push(v);
            }
            order
        }
    };
    let faces = match mode {
        POINTS..=LINE_STRIP => Vec::new(),
        TRIANGLES => order.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect(),
        TRIANGLE_STRIP => order
            .windows(3)
            .enumerate()
            .map(|(k, t)| {
                if k % 2 == 0 {
                    [t[0], t[1], t[2]]
                } else {
                    [t[1], t[0], t[2]]
                }
            })
            .collect(),
        _ => order
            .windows(2)
            .skip(1)
            .map(|t| [order[0], t[0], t[1]])
            .collect(),
    };
    if mode == TRIANGLES && !order.len().is_multiple_of(3) {
        warnings.push(Warning {
            position: None,
            message: format!(
                "{what}: {} indices do not make whole triangles; the last {} are left out",
                order.len(),
                order.len() % 3
            ),
        });
    }
    Ok(faces)
}

/// Validates every primitive of every mesh: attribute and index accessors
/// in range, indices below the vertex count, a known mode.
pub fn validate_meshes(
    root: &Value,
    buffers: &Buffers,
    warnings: &mut Vec<Warning>,
) -> Result<(), ParseError> {
    for (m, mesh) in root["meshes"].as_array().into_iter().flatten().enumerate() {
        for (p, prim) in mesh["primitives"]
            .as_array()
            .into_iter()
            .flatten()
            .enumerate()
        {
            let what = format!("meshes[{m}].primitives[{p}]");
            let position = &prim["attributes"]["POSITION"];
            if position.is_null() {
                continue;
            }
            let vertices = buffers
                .read(root, position, &format!("{what}.POSITION"), true, warnings)?
                .count;
            triangles(root, buffers, prim, vertices, &what, warnings)?;
        }
    }
    Ok(())
}
