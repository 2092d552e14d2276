//! The glTF document: the JSON (from a `.gltf` or a GLB's chunk) read into
//! nodes, skins, animations and skinned primitives, every index checked.

use serde_json::Value;

use super::accessor::{self, Buffers};
use super::container::split_any;
use super::scene::from_column_major;
use super::{extensions, mesh};
use super::{
    Animation, Channel, Gltf, Interp, LoadedGltf, Local, Node, Path, Skin, SkinnedPrimitive,
    UriReader,
};
use crate::diagnostics::{ParseError, Warning};
use kinetree::math::IDENTITY4;

pub(super) fn err(msg: impl Into<String>) -> ParseError {
    ParseError::new(None, msg)
}

pub(super) fn index(v: &Value, what: &str, len: usize) -> Result<usize, ParseError> {
    let i = v
        .as_u64()
        .ok_or_else(|| err(format!("{what}: expected an index, found {v}")))? as usize;
    if i >= len {
        return Err(err(format!(
            "{what}: index {i} does not exist (there are {len})"
        )));
    }
    Ok(i)
}

pub(super) fn floats(v: &Value, n: usize, what: &str) -> Result<Vec<f64>, ParseError> {
    let a = v
        .as_array()
        .filter(|a| a.len() == n)
        .ok_or_else(|| err(format!("{what}: expected {n} numbers")))?;
    a.iter()
        .map(|x| {
            x.as_f64()
                .filter(|f| f.is_finite())
                .ok_or_else(|| err(format!("{what}: `{x}` is not a finite number")))
        })
        .collect()
}

/// Reads a `.gltf` (text) or `.glb` (binary) asset.
pub fn parse_gltf(bytes: &[u8], read: UriReader) -> Result<LoadedGltf, ParseError> {
    let (json, bin) = split_any(bytes)?;
    let root: Value = serde_json::from_str(json).map_err(|e| {
        ParseError::new(
            Some(crate::diagnostics::Position {
                line: e.line() as u32,
                column: e.column() as u32,
            }),
            format!("invalid JSON: {e}"),
        )
    })?;
    let mut warnings = extensions::check(&root)?;
    let buffers = Buffers::load(&root, bin, read)?;
    buffers.validate_all(&root)?;
    mesh::validate_meshes(&root, &buffers, &mut warnings)?;
    let empty = Vec::new();
    let list = |k: &str| root[k].as_array().unwrap_or(&empty);
    // Nodes.
    let jnodes = list("nodes");
    let mut nodes = Vec::with_capacity(jnodes.len());
    for (i, n) in jnodes.iter().enumerate() {
        let what = format!("nodes[{i}]");
        let local = if !n["matrix"].is_null() {
            let m = floats(&n["matrix"], 16, &format!("{what}.matrix"))?;
            Local::Matrix(from_column_major(&m))
        } else {
            let t = match &n["translation"] {
                Value::Null => vec![0.0; 3],
                v => floats(v, 3, &format!("{what}.translation"))?,
            };
            let r = match &n["rotation"] {
                Value::Null => vec![0.0, 0.0, 0.0, 1.0],
                v => floats(v, 4, &format!("{what}.rotation"))?,
            };
            let s = match &n["scale"] {
                Value::Null => vec![1.0; 3],
                v => floats(v, 3, &format!("{what}.scale"))?,
            };
            Local::Trs(
                [t[0], t[1], t[2]],
                [r[0], r[1], r[2], r[3]],
                [s[0], s[1], s[2]],
            )
        };
        let children = n["children"]
            .as_array()
            .unwrap_or(&empty)
            .iter()
            .map(|c| index(c, &format!("{what}.children"), jnodes.len()))
            .collect::<Result<Vec<_>, _>>()?;
        nodes.push(Node {
            name: n["name"].as_str().map(str::to_string),
            local,
            children,
            mesh: n["mesh"].as_u64().map(|m| m as usize),
            skin: n["skin"].as_u64().map(|s| s as usize),
        });
    }
    // Parents and an order with parents first; a node with two parents or a loop is an error.
    let mut parents = vec![None; nodes.len()];
    for (i, n) in nodes.iter().enumerate() {
        for &c in &n.children {
            if parents[c].is_some() || c == i {
                return Err(err(format!(
                    "node {c} has two parents or is its own child: the hierarchy is not a tree"
                )));
            }
            parents[c] = Some(i);
        }
    }
    let mut order = Vec::with_capacity(nodes.len());
    let mut stack: Vec<usize> = (0..nodes.len())
        .filter(|&i| parents[i].is_none())
        .rev()
        .collect();
    while let Some(i) = stack.pop() {
        order.push(i);
        stack.extend(nodes[i].children.iter().rev());
    }
    if order.len() != nodes.len() {
        return Err(err(
            "the node hierarchy has a loop (nodes that are their own ancestors)",
        ));
    }
    // Skins.
    let mut skins = Vec::new();
    for (i, s) in list("skins").iter().enumerate() {
        let what = format!("skins[{i}]");
        let joints = s["joints"]
            .as_array()
            .ok_or_else(|| err(format!("{what}: no joints")))?
            .iter()
            .map(|j| index(j, &format!("{what}.joints"), nodes.len()))
            .collect::<Result<Vec<_>, _>>()?;
        let inverse_bind = match &s["inverseBindMatrices"] {
            Value::Null => vec![IDENTITY4; joints.len()],
            v => {
                let a = buffers.read(
                    &root,
                    v,
                    &format!("{what}.inverseBindMatrices"),
                    false,
                    &mut warnings,
                )?;
                if a.components != 16 || a.count < joints.len() {
                    return Err(err(format!(
                        "{what}.inverseBindMatrices: expected {} MAT4",
                        joints.len()
                    )));
                }
                a.values
                    .chunks(16)
                    .take(joints.len())
                    .map(from_column_major)
                    .collect()
            }
        };
        skins.push(Skin {
            name: s["name"].as_str().map(str::to_string),
            joints,
            inverse_bind,
        });
    }
    for (i, n) in nodes.iter().enumerate() {
        if let Some(s) = n.skin {
            if s >= skins.len() {
                return Err(err(format!(
                    "nodes[{i}].skin: index {s} does not exist (there are {})",
                    skins.len()
                )));
            }
        }
    }
    // Animations.
    let mut animations = Vec::new();
    for (ai, a) in list("animations").iter().enumerate() {
        let what = format!("animations[{ai}]");
        let samplers = a["samplers"].as_array().unwrap_or(&empty);
        let mut channels = Vec::new();
        for (ci, c) in a["channels"]
            .as_array()
            .unwrap_or(&empty)
            .iter()
            .enumerate()
        {
            let cw = format!("{what}.channels[{ci}]");
            let path = match c["target"]["path"].as_str() {
                Some("translation") => Path::Translation,
                Some("rotation") => Path::Rotation,
                Some("scale") => Path::Scale,
                Some("weights") => {
                    warnings.push(Warning {
                        position: None,
                        message: format!("{cw}: morph target weights are not animated"),
                    });
                    continue;
                }
                other => return Err(err(format!("{cw}: unknown target path {other:?}"))),
            };
            let Some(node) = c["target"]["node"].as_u64() else {
                continue;
            };
            let node = index(
                &Value::from(node),
                &format!("{cw}.target.node"),
                nodes.len(),
            )?;
            let s = &samplers[index(&c["sampler"], &format!("{cw}.sampler"), samplers.len())?];
            let interpolation = match s["interpolation"].as_str().unwrap_or("LINEAR") {
                "LINEAR" => Interp::Linear,
                "STEP" => Interp::Step,
                "CUBICSPLINE" => Interp::CubicSpline,
                other => return Err(err(format!("{cw}: unknown interpolation `{other}`"))),
            };
            let input = buffers.read(
                &root,
                &s["input"],
                &format!("{cw} input"),
                false,
                &mut warnings,
            )?;
            let output = buffers.read(
                &root,
                &s["output"],
                &format!("{cw} output"),
                false,
                &mut warnings,
            )?;
            let width = if path == Path::Rotation { 4 } else { 3 };
            let per_key = if interpolation == Interp::CubicSpline {
                3 * width
            } else {
                width
            };
            if output.components != width || output.values.len() < input.count * per_key {
                return Err(err(format!(
                    "{cw}: {} output values for {} keys",
                    output.values.len(),
                    input.count
                )));
            }
            if input.values.windows(2).any(|w| w[1] < w[0]) {
                return Err(err(format!("{cw}: key times decrease")));
            }
            let mut values = output.values[..input.count * per_key].to_vec();
            if path == Path::Rotation && interpolation != Interp::CubicSpline {
                // Keys written as rounded decimals are not quite unit: interpolate unit ones.
                for q in values.chunks_mut(4) {
                    let n = q.iter().map(|x| x * x).sum::<f64>().sqrt();
                    if n > 0.0 {
                        q.iter_mut().for_each(|x| *x /= n);
                    }
                }
            }
            channels.push(Channel {
                node,
                path,
                interpolation,
                times: input.values,
                values,
            });
        }
        animations.push(Animation {
            name: a["name"].as_str().map(str::to_string),
            channels,
        });
    }
    // Every primitive of every skinned mesh (the first is `skinned`).
    let mut all_skinned = Vec::new();
    let mut images: Images = std::collections::HashMap::new();
    let meshes = list("meshes");
    for (ni, n) in nodes.iter().enumerate() {
        let (Some(m), Some(s)) = (n.mesh, n.skin) else {
            continue;
        };
        let mesh = meshes
            .get(m)
            .ok_or_else(|| err(format!("nodes[{ni}].mesh: index {m} does not exist")))?;
        for (pi, prim) in mesh["primitives"]
            .as_array()
            .into_iter()
            .flatten()
            .enumerate()
        {
            let attr = &prim["attributes"];
            if attr["JOINTS_0"].is_null() || attr["WEIGHTS_0"].is_null() {
                continue;
            }
            let attr = &prim["attributes"];
            let what = format!("meshes[{m}].primitives[{pi}]");
            let pos = buffers.read(
                &root,
                &attr["POSITION"],
                &format!("{what}.POSITION"),
                true,
                &mut warnings,
            )?;
            let jts = buffers.read(
                &root,
                &attr["JOINTS_0"],
                &format!("{what}.JOINTS_0"),
                true,
                &mut warnings,
            )?;
            let wts = buffers.read(
                &root,
                &attr["WEIGHTS_0"],
                &format!("{what}.WEIGHTS_0"),
                true,
                &mut warnings,
            )?;
            if pos.components != 3
                || jts.components != 4
                || wts.components != 4
                || jts.count != pos.count
                || wts.count != pos.count
            {
                return Err(err(format!(
                    "{what}: POSITION, JOINTS_0 and WEIGHTS_0 do not match"
                )));
            }
            let normals = optional_attribute(
                &root,
                &buffers,
                attr,
                "NORMAL",
                3,
                pos.count,
                &what,
                &mut warnings,
            )?
            .chunks(3)
            .map(|v| [v[0], v[1], v[2]])
            .collect();
            let triangles =
                mesh::triangles(&root, &buffers, prim, pos.count, &what, &mut warnings)?;
            let uvs = optional_attribute(
                &root,
                &buffers,
                attr,
                "TEXCOORD_0",
                2,
                pos.count,
                &what,
                &mut warnings,
            )?
            .chunks(2)
            .map(|v| [v[0], v[1]])
            .collect();
            let (base_color, texture) = material(
                &root,
                &buffers,
                read,
                prim,
                &what,
                &mut images,
                &mut warnings,
            );
            let nj = skins[s].joints.len();
            let mut joints = Vec::with_capacity(pos.count);
            let mut weights = Vec::with_capacity(pos.count);
            let mut off = 0usize;
            for v in 0..pos.count {
                let j = [0, 1, 2, 3].map(|k| jts.values[4 * v + k] as usize);
                let mut w = [0, 1, 2, 3].map(|k| wts.values[4 * v + k]);
                let sum: f64 = w.iter().sum();
                if (sum - 1.0).abs() > 2e-3 {
                    off += 1;
                }
                if sum > 0.0 {
                    w = w.map(|x| x / sum);
                }
                if j.iter().zip(&w).any(|(&jj, &ww)| ww != 0.0 && jj >= nj) {
                    return Err(err(format!(
                        "{what}: vertex {v} names joint {} of a skin with {nj}",
                        j.iter().max().unwrap_or(&0)
                    )));
                }
                joints.push(j);
                weights.push(w);
            }
            if off > 0 {
                warnings.push(Warning {
                    position: None,
                    message: format!(
                        "{what}: the weights of {off} vertices do not sum to one; renormalised"
                    ),
                });
            }
            all_skinned.push(SkinnedPrimitive {
                node: ni,
                skin: s,
                mesh: m,
                primitive: pi,
                positions: pos.values.chunks(3).map(|p| [p[0], p[1], p[2]]).collect(),
                joints,
                weights,
                normals,
                triangles,
                uvs,
                base_color,
                texture,
            });
        }
    }
    let rigid = rigid_primitives(&root, &buffers, &nodes, read, &mut images, &mut warnings)?;
    let skinned = all_skinned.first().cloned();
    // One warning per cause, however many accessors share it.
    let mut seen = std::collections::HashSet::new();
    warnings.retain(|w| seen.insert(w.message.clone()));
    Ok(LoadedGltf {
        gltf: Gltf {
            nodes,
            parents,
            order,
            skins,
            animations,
            skinned,
            all_skinned,
            rigid,
        },
        warnings,
    })
}

/// An optional vertex attribute's values, `components` a vertex for each
/// of the `count` vertices (empty where the primitive lacks it).
#[allow(clippy::too_many_arguments)]
fn optional_attribute(
    root: &Value,
    buffers: &Buffers,
    attr: &Value,
    name: &str,
    components: usize,
    count: usize,
    what: &str,
    warnings: &mut Vec<Warning>,
) -> Result<Vec<f64>, ParseError> {
    if attr[name].is_null() {
        return Ok(Vec::new());
    }
    let a = buffers.read(root, &attr[name], &format!("{what}.{name}"), true, warnings)?;
    if a.components != components || a.count != count {
        return Err(err(format!("{what}: {name} does not match POSITION")));
    }
    Ok(a.values)
}

/// Images read so far, by index (an image that could not be read: `None`).
type Images = std::collections::HashMap<usize, Option<super::Image>>;

/// A primitive's base colour factor and base colour texture (its image
/// read once, from a URI, a data URI or a buffer view); a texture that
/// cannot be read is a warning, and the colour stays.
fn material(
    root: &Value,
    buffers: &Buffers,
    read: UriReader,
    prim: &Value,
    what: &str,
    images: &mut Images,
    warnings: &mut Vec<Warning>,
) -> ([f64; 4], Option<super::Image>) {
    let Some(m) = prim["material"].as_u64() else {
        return ([1.0; 4], None);
    };
    let pbr = &root["materials"][m as usize]["pbrMetallicRoughness"];
    let mut color = [1.0; 4];
    if let Some(f) = pbr["baseColorFactor"].as_array() {
        for (k, c) in f.iter().take(4).enumerate() {
            color[k] = c
                .as_f64()
                .filter(|x| x.is_finite())
                .unwrap_or(1.0)
                .clamp(0.0, 1.0);
        }
    }
    let Some(t) = pbr["baseColorTexture"]["index"].as_u64() else {
        return (color, None);
    };
    let Some(source) = root["textures"][t as usize]["source"].as_u64() else {
        return (color, None);
    };
    let source = source as usize;
    let image = images
        .entry(source)
        .or_insert_with(|| {
            let img = &root["images"][source];
            let mime = img["mimeType"].as_str().unwrap_or("");
            let bytes = match (img["uri"].as_str(), img["bufferView"].as_u64()) {
                (Some(uri), _) if uri.starts_with("data:") => uri
                    .split_once(";base64,")
                    .and_then(|(_, b)| accessor::base64(b).ok()),
                (Some(uri), _) => read(uri)
                    .map_err(|e| {
                        warnings.push(Warning {
                            position: None,
                            message: format!("images[{source}]: `{uri}` not read ({e}); {what} is drawn without its texture"),
                        })
                    })
                    .ok(),
                (None, Some(v)) => buffers.view_bytes(root, v as usize).map(<[u8]>::to_vec),
                _ => None,
            }?;
            let mime = if mime.is_empty() {
                if bytes.starts_with(b"\x89PNG") { "image/png" } else { "image/jpeg" }
            } else {
                mime
            };
            Some(std::sync::Arc::new((bytes, mime.to_string())))
        })
        .clone();
    (color, image)
}

/// The triangle primitives of meshes on nodes without a skin.
fn rigid_primitives(
    root: &Value,
    buffers: &Buffers,
    nodes: &[super::Node],
    read: UriReader,
    images: &mut Images,
    warnings: &mut Vec<Warning>,
) -> Result<Vec<super::RigidPrimitive>, ParseError> {
    let mut out = Vec::new();
    for (ni, n) in nodes.iter().enumerate() {
        let (Some(m), None) = (n.mesh, n.skin) else {
            continue;
        };
        let prims = root["meshes"][m]["primitives"]
            .as_array()
            .cloned()
            .unwrap_or_default();
        for (pi, prim) in prims.iter().enumerate() {
            let what = format!("meshes[{m}].primitives[{pi}]");
            let attr = &prim["attributes"];
            if attr["POSITION"].is_null() {
                continue;
            }
            let pos = buffers.read(
                root,
                &attr["POSITION"],
                &format!("{what}.POSITION"),
                true,
                warnings,
            )?;
            if pos.components != 3 {
                return Err(err(format!(
                    "{what}: POSITION is not three numbers a vertex"
                )));
            }
            let triangles = mesh::triangles(root, buffers, prim, pos.count, &what, warnings)?;
            if triangles.is_empty() {
                continue;
            }
            let (base_color, _) = material(root, buffers, read, prim, &what, images, warnings);
            out.push(super::RigidPrimitive {
                node: ni,
                positions: pos.values.chunks(3).map(|p| [p[0], p[1], p[2]]).collect(),
                triangles,
                base_color,
            });
        }
    }
    Ok(out)
}
