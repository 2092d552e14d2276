//! glTF 2.0: `.gltf` (external or data-URI buffers) and `.glb`; the node
//! hierarchy, skins, animations and skinned meshes, evaluated as the spec
//! (and three.js) reads them.
//!
//! Read: nodes with `matrix` or TRS, the default scene, accessors of every
//! component type (normalized integers, byte strides, sparse accessors),
//! animation samplers (STEP, LINEAR with slerp on the short path,
//! CUBICSPLINE as the spec's Hermite form with tangents scaled by the key
//! interval, rotations renormalised; clamped outside the keys), skins
//! (joints, inverse bind matrices, identity by default), and the first
//! primitive's POSITION, JOINTS_0 and WEIGHTS_0. Lenient: weights that do
//! not sum to one are renormalised, a byte stride where the spec forbids
//! one is read anyway (both with a warning). Strict: an accessor past its
//! buffer, a dangling node or joint index, a node loop, a truncated GLB.
//!
//! Matrices are 4×4, row-major (`m[row][col]`); the file's are column-major.

mod accessor;
mod extensions;
mod mesh;
mod model;
mod write;

pub use write::write_glb;

pub use model::GltfSkeleton;

use serde_json::Value;

use crate::diagnostics::{ParseError, Warning};
use accessor::Buffers;

pub type Mat4 = [[f64; 4]; 4];

pub const IDENTITY4: Mat4 = [
    [1.0, 0.0, 0.0, 0.0],
    [0.0, 1.0, 0.0, 0.0],
    [0.0, 0.0, 1.0, 0.0],
    [0.0, 0.0, 0.0, 1.0],
];

/// A matrix from 16 numbers by columns, as glTF stores them.
fn from_column_major(m: &[f64]) -> Mat4 {
    let mut out = [[0.0; 4]; 4];
    for (c, col) in m.chunks(4).enumerate() {
        for (r, x) in col.iter().enumerate() {
            out[r][c] = *x;
        }
    }
    out
}

pub fn mul4(a: &Mat4, b: &Mat4) -> Mat4 {
    let mut m = [[0.0; 4]; 4];
    for (r, row) in m.iter_mut().enumerate() {
        for (c, x) in row.iter_mut().enumerate() {
            *x = (0..4).map(|k| a[r][k] * b[k][c]).sum();
        }
    }
    m
}

/// A node's local transform.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Local {
    Matrix(Mat4),
    /// Translation, rotation `[x, y, z, w]`, scale.
    Trs([f64; 3], [f64; 4], [f64; 3]),
}

impl Local {
    pub fn matrix(&self) -> Mat4 {
        match *self {
            Local::Matrix(m) => m,
            Local::Trs(t, q, s) => {
                let [x, y, z, w] = q;
                let r = [
                    [
                        1.0 - 2.0 * (y * y + z * z),
                        2.0 * (x * y - w * z),
                        2.0 * (x * z + w * y),
                    ],
                    [
                        2.0 * (x * y + w * z),
                        1.0 - 2.0 * (x * x + z * z),
                        2.0 * (y * z - w * x),
                    ],
                    [
                        2.0 * (x * z - w * y),
                        2.0 * (y * z + w * x),
                        1.0 - 2.0 * (x * x + y * y),
                    ],
                ];
                let mut m = IDENTITY4;
                for row in 0..3 {
                    for col in 0..3 {
                        m[row][col] = r[row][col] * s[col];
                    }
                    m[row][3] = t[row];
                }
                m
            }
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Node {
    pub name: Option<String>,
    pub local: Local,
    pub children: Vec<usize>,
    pub mesh: Option<usize>,
    pub skin: Option<usize>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Path {
    Translation,
    Rotation,
    Scale,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interp {
    Step,
    Linear,
    CubicSpline,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Channel {
    pub node: usize,
    pub path: Path,
    pub interpolation: Interp,
    pub times: Vec<f64>,
    /// Per key: the value (3 or 4 numbers); CUBICSPLINE: in-tangent, value, out-tangent.
    pub values: Vec<f64>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Animation {
    pub name: Option<String>,
    pub channels: Vec<Channel>,
}

impl Animation {
    pub fn duration(&self) -> f64 {
        self.channels
            .iter()
            .filter_map(|c| c.times.last().copied())
            .fold(0.0, f64::max)
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Skin {
    pub name: Option<String>,
    pub joints: Vec<usize>,
    pub inverse_bind: Vec<Mat4>,
}

/// A primitive of a skinned mesh: positions and up to four influences each.
#[derive(Clone, Debug, PartialEq)]
pub struct SkinnedPrimitive {
    pub node: usize,
    pub skin: usize,
    pub mesh: usize,
    pub primitive: usize,
    pub positions: Vec<[f64; 3]>,
    pub joints: Vec<[usize; 4]>,
    /// Renormalised to sum to one.
    pub weights: Vec<[f64; 4]>,
    /// NORMAL, when the primitive has them (else empty).
    pub normals: Vec<[f64; 3]>,
    /// Faces as vertex indices, from `indices` (or the vertices in order)
    /// and the primitive's mode; empty for points and lines.
    pub triangles: Vec<[usize; 3]>,
}

/// A glTF asset's scene graph.
#[derive(Clone, Debug, PartialEq)]
pub struct Gltf {
    pub nodes: Vec<Node>,
    pub parents: Vec<Option<usize>>,
    /// Nodes parents first.
    pub order: Vec<usize>,
    pub skins: Vec<Skin>,
    pub animations: Vec<Animation>,
    pub skinned: Option<SkinnedPrimitive>,
    /// Every skinned primitive, mesh by mesh.
    pub all_skinned: Vec<SkinnedPrimitive>,
}

#[derive(Clone, Debug)]
pub struct LoadedGltf {
    pub gltf: Gltf,
    pub warnings: Vec<Warning>,
}

/// Reads a file that `uri` names (an external buffer), for the caller to open.
pub type UriReader<'a> = &'a dyn Fn(&str) -> Result<Vec<u8>, String>;

fn err(msg: impl Into<String>) -> ParseError {
    ParseError::new(None, msg)
}

fn index(v: &Value, what: &str, len: usize) -> Result<usize, ParseError> {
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

fn floats(v: &Value, n: usize, what: &str) -> Result<Vec<f64>, ParseError> {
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

/// Splits a GLB into its JSON and its binary chunk.
fn split_glb(bytes: &[u8]) -> Result<(&str, Option<&[u8]>), ParseError> {
    let u32_at = |i: usize| -> Result<u32, ParseError> {
        bytes
            .get(i..i + 4)
            .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
            .ok_or_else(|| {
                err(format!(
                    "truncated GLB: ends at byte {} of a header",
                    bytes.len()
                ))
            })
    };
    if bytes.get(..4) != Some(b"glTF") {
        return Err(err("not a GLB file: bad magic (expected `glTF`)"));
    }
    if u32_at(4)? != 2 {
        return Err(err(format!("GLB version {} (expected 2)", u32_at(4)?)));
    }
    let total = u32_at(8)? as usize;
    if total > bytes.len() {
        return Err(err(format!(
            "truncated GLB: header says {total} bytes, file has {}",
            bytes.len()
        )));
    }
    let (mut at, mut json, mut bin) = (12usize, None, None);
    while at + 8 <= total {
        let (len, kind) = (u32_at(at)? as usize, u32_at(at + 4)?);
        let data = bytes.get(at + 8..at + 8 + len).ok_or_else(|| {
            err(format!(
                "truncated GLB: chunk at byte {at} runs past the end"
            ))
        })?;
        match kind {
            0x4E4F_534A => {
                json = Some(
                    std::str::from_utf8(data).map_err(|_| err("GLB JSON chunk is not UTF-8"))?,
                )
            }
            0x004E_4942 => bin = Some(data),
            _ => {}
        }
        at += 8 + len;
    }
    Ok((json.ok_or_else(|| err("GLB without a JSON chunk"))?, bin))
}

/// Reads a `.gltf` (text) or `.glb` (binary) asset.
pub fn parse_gltf(bytes: &[u8], read: UriReader) -> Result<LoadedGltf, ParseError> {
    if bytes.is_empty() {
        return Err(err("empty file: expected glTF JSON or a GLB"));
    }
    // JSON text starts with `{` (after a BOM or white space); anything else must be a GLB.
    let text_start = bytes
        .iter()
        .position(|b| !b" \t\r\n\xEF\xBB\xBF".contains(b));
    let is_json = text_start.is_some_and(|i| bytes[i] == b'{');
    let (json, bin) = if !is_json {
        split_glb(bytes)?
    } else {
        (
            std::str::from_utf8(bytes)
                .map_err(|_| err("not a glTF file: neither JSON text nor GLB"))?,
            None,
        )
    };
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
            let normals = if attr["NORMAL"].is_null() {
                Vec::new()
            } else {
                let n = buffers.read(
                    &root,
                    &attr["NORMAL"],
                    &format!("{what}.NORMAL"),
                    true,
                    &mut warnings,
                )?;
                if n.components != 3 || n.count != pos.count {
                    return Err(err(format!("{what}: NORMAL does not match POSITION")));
                }
                n.values.chunks(3).map(|v| [v[0], v[1], v[2]]).collect()
            };
            let triangles =
                mesh::triangles(&root, &buffers, prim, pos.count, &what, &mut warnings)?;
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
            });
        }
    }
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
        },
        warnings,
    })
}

/// Slerp on the short path between two unit keys.
fn slerp4(a: [f64; 4], b: [f64; 4], u: f64) -> [f64; 4] {
    use kinetree::math::Quat;
    kinetree::animation::clip::slerp(Quat(a), Quat(b), u).0
}

impl Channel {
    /// The channel's value at time `t` (clamped outside the keys): three
    /// numbers (translation, scale) or four (rotation), the rest zero.
    pub fn sample(&self, t: f64) -> [f64; 4] {
        let w = if self.path == Path::Rotation { 4 } else { 3 };
        let n = self.times.len();
        let cubic = self.interpolation == Interp::CubicSpline;
        let value = |k: usize| -> [f64; 4] {
            let base = if cubic { k * 3 * w + w } else { k * w };
            let mut v = [0.0; 4];
            v[..w].copy_from_slice(&self.values[base..base + w]);
            v
        };
        if n == 0 {
            return [0.0; 4];
        }
        if t <= self.times[0] || n == 1 {
            return value(0);
        }
        if t >= self.times[n - 1] {
            return value(n - 1);
        }
        let k = self
            .times
            .partition_point(|&x| x <= t)
            .saturating_sub(1)
            .min(n - 2);
        let (t0, t1) = (self.times[k], self.times[k + 1]);
        let dt = t1 - t0;
        let u = if dt > 0.0 { (t - t0) / dt } else { 0.0 };
        let mut out = [0.0; 4];
        match self.interpolation {
            Interp::Step => out = value(k),
            Interp::Linear if w == 4 => out = slerp4(value(k), value(k + 1), u),
            Interp::Linear => {
                let (a, b) = (value(k), value(k + 1));
                for c in 0..w {
                    out[c] = a[c] + u * (b[c] - a[c]);
                }
            }
            Interp::CubicSpline => {
                let at =
                    |key: usize, part: usize, c: usize| self.values[key * 3 * w + part * w + c];
                let (u2, u3) = (u * u, u * u * u);
                for (c, o) in out.iter_mut().enumerate().take(w) {
                    *o = (2.0 * u3 - 3.0 * u2 + 1.0) * at(k, 1, c)
                        + (u3 - 2.0 * u2 + u) * dt * at(k, 2, c)
                        + (-2.0 * u3 + 3.0 * u2) * at(k + 1, 1, c)
                        + (u3 - u2) * dt * at(k + 1, 0, c);
                }
                if w == 4 {
                    let n2: f64 = out.iter().map(|x| x * x).sum::<f64>().sqrt();
                    if n2 > 0.0 {
                        out = out.map(|x| x / n2);
                    }
                }
            }
        }
        out
    }
}

impl Gltf {
    /// Local transforms with animation `animation` applied at time `t`
    /// (`None`: the rest pose). A channel on a node given by a matrix turns
    /// that node into TRS (its matrix decomposed is not needed: glTF forbids it).
    pub fn locals_at(&self, animation: Option<usize>, t: f64) -> Vec<Local> {
        let mut locals: Vec<Local> = self.nodes.iter().map(|n| n.local).collect();
        let Some(a) = animation.and_then(|a| self.animations.get(a)) else {
            return locals;
        };
        for c in &a.channels {
            let v = c.sample(t);
            if let Local::Trs(tr, r, s) = &mut locals[c.node] {
                match c.path {
                    Path::Translation => *tr = [v[0], v[1], v[2]],
                    Path::Rotation => *r = [v[0], v[1], v[2], v[3]],
                    Path::Scale => *s = [v[0], v[1], v[2]],
                }
            }
        }
        locals
    }

    /// World matrices of every node from local transforms.
    pub fn world(&self, locals: &[Local]) -> Vec<Mat4> {
        let mut world = vec![IDENTITY4; self.nodes.len()];
        for &i in &self.order {
            let local = locals[i].matrix();
            world[i] = match self.parents[i] {
                Some(p) => mul4(&world[p], &local),
                None => local,
            };
        }
        world
    }

    /// `world(joint) · inverseBind(joint)` for each joint of `skin`.
    pub fn joint_matrices(&self, skin: usize, world: &[Mat4]) -> Vec<Mat4> {
        let s = &self.skins[skin];
        s.joints
            .iter()
            .zip(&s.inverse_bind)
            .map(|(&j, ib)| mul4(&world[j], ib))
            .collect()
    }
}

/// How a skinned vertex is deformed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SkinMethod {
    /// `v = Σ wᵢ Jᵢ p`.
    Linear,
    /// Blend the joints' rigid motions as dual quaternions (keeps volume where
    /// joints twist; equal to linear where a vertex has one influence).
    DualQuaternion,
}

/// Skinned positions of `prim` with joint matrices `joints`, into `out`
/// (one per vertex). Dual-quaternion skinning needs a [`Skinner`] to keep
/// its per-joint dual quaternions; this convenience allocates them.
pub fn skin(prim: &SkinnedPrimitive, joints: &[Mat4], method: SkinMethod, out: &mut [[f64; 3]]) {
    Skinner::default().skin(prim, joints, method, out);
}

/// Reusable skinning state: allocation-free once warm.
#[derive(Clone, Debug, Default)]
pub struct Skinner {
    duals: Vec<([f64; 4], [f64; 4])>,
}

impl Skinner {
    /// Skinned positions of `prim` with joint matrices `joints`, into `out`.
    pub fn skin(
        &mut self,
        prim: &SkinnedPrimitive,
        joints: &[Mat4],
        method: SkinMethod,
        out: &mut [[f64; 3]],
    ) {
        let vertices = prim
            .positions
            .iter()
            .zip(prim.joints.iter().zip(&prim.weights))
            .zip(out.iter_mut());
        match method {
            SkinMethod::Linear => {
                for ((p, (js, ws)), o) in vertices {
                    let mut acc = [0.0; 3];
                    for (&j, &w) in js.iter().zip(ws) {
                        if w == 0.0 {
                            continue;
                        }
                        let m = &joints[j];
                        for (r, a) in acc.iter_mut().enumerate() {
                            *a += w * (m[r][0] * p[0] + m[r][1] * p[1] + m[r][2] * p[2] + m[r][3]);
                        }
                    }
                    *o = acc;
                }
            }
            SkinMethod::DualQuaternion => {
                self.duals.clear();
                self.duals.extend(joints.iter().map(to_dual));
                for ((p, (js, ws)), o) in vertices {
                    *o = dual_quaternion_point(&self.duals, js, ws, *p);
                }
            }
        }
    }
}

impl Skinner {
    /// Skinned normals of `prim` into `out` (one per vertex; nothing when the
    /// primitive has none): the joints' rotations blended as the positions are
    /// (the linear blend of the matrices' 3×3 parts, or the blended dual
    /// quaternion's rotation), renormalised.
    pub fn skin_normals(
        &mut self,
        prim: &SkinnedPrimitive,
        joints: &[Mat4],
        method: SkinMethod,
        out: &mut [[f64; 3]],
    ) {
        if method == SkinMethod::DualQuaternion {
            self.duals.clear();
            self.duals.extend(joints.iter().map(to_dual));
        }
        let vertices = prim
            .normals
            .iter()
            .zip(prim.joints.iter().zip(&prim.weights))
            .zip(out.iter_mut());
        for ((n, (js, ws)), o) in vertices {
            let v = match method {
                SkinMethod::Linear => {
                    let mut acc = [0.0; 3];
                    for (&j, &w) in js.iter().zip(ws) {
                        if w == 0.0 {
                            continue;
                        }
                        let m = &joints[j];
                        for (r, a) in acc.iter_mut().enumerate() {
                            *a += w * (m[r][0] * n[0] + m[r][1] * n[1] + m[r][2] * n[2]);
                        }
                    }
                    acc
                }
                SkinMethod::DualQuaternion => {
                    // A direction: the blended motion's rotation only (the translation cancels).
                    let moved = dual_quaternion_point(&self.duals, js, ws, *n);
                    let origin = dual_quaternion_point(&self.duals, js, ws, [0.0; 3]);
                    [
                        moved[0] - origin[0],
                        moved[1] - origin[1],
                        moved[2] - origin[2],
                    ]
                }
            };
            let len = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            *o = if len > 0.0 { v.map(|x| x / len) } else { *n };
        }
    }
}

/// A rigid joint matrix as a dual quaternion `(real, dual)`, both `[x, y, z, w]`.
fn to_dual(m: &Mat4) -> ([f64; 4], [f64; 4]) {
    use kinetree::math::{Mat3, Quat};
    let r = Mat3([
        [m[0][0], m[0][1], m[0][2]],
        [m[1][0], m[1][1], m[1][2]],
        [m[2][0], m[2][1], m[2][2]],
    ]);
    let q = Quat::from_rotation(&r).0;
    let t = [m[0][3], m[1][3], m[2][3], 0.0];
    // dual = ½ t ⊗ q
    let d = Quat(t).mul(&Quat(q)).0.map(|x| 0.5 * x);
    (q, d)
}

fn dual_quaternion_point(
    duals: &[([f64; 4], [f64; 4])],
    js: &[usize; 4],
    ws: &[f64; 4],
    p: [f64; 3],
) -> [f64; 3] {
    use kinetree::math::Quat;
    let (mut real, mut dual) = ([0.0; 4], [0.0; 4]);
    let mut first: Option<[f64; 4]> = None;
    for (&j, &w) in js.iter().zip(ws) {
        if w == 0.0 {
            continue;
        }
        let (q, d) = duals[j];
        // Keep every rotation on the first one's hemisphere.
        let s = match first {
            None => {
                first = Some(q);
                1.0
            }
            Some(f) => {
                if (0..4).map(|k| f[k] * q[k]).sum::<f64>() < 0.0 {
                    -1.0
                } else {
                    1.0
                }
            }
        };
        for k in 0..4 {
            real[k] += w * s * q[k];
            dual[k] += w * s * d[k];
        }
    }
    let n = real.iter().map(|x| x * x).sum::<f64>().sqrt();
    if n == 0.0 {
        return p;
    }
    let (real, dual) = (real.map(|x| x / n), dual.map(|x| x / n));
    let r = Quat(real).to_rotation();
    // t = 2 dual ⊗ conj(real)
    let t = Quat(dual).mul(&Quat(real).conjugate()).0;
    let v = r.mul_vec(kinetree::math::Vec3(p));
    [
        v.0[0] + 2.0 * t[0],
        v.0[1] + 2.0 * t[1],
        v.0[2] + 2.0 * t[2],
    ]
}
