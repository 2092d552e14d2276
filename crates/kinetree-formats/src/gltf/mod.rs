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
mod container;
mod document;
mod extensions;
mod mesh;
mod model;
mod sampling;
mod scene;
mod write;

pub use document::parse_gltf;
pub use kinetree::animation::skinning::{SkinBinding, SkinMethod, Skinner};
pub use kinetree::math::{mul4, Mat4, IDENTITY4};
pub use model::GltfSkeleton;
pub use write::write_glb;

use crate::diagnostics::Warning;

/// A node's local transform.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Local {
    Matrix(Mat4),
    /// Translation, rotation `[x, y, z, w]`, scale.
    Trs([f64; 3], [f64; 4], [f64; 3]),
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

impl SkinnedPrimitive {
    /// The vertices and their influences, for [`Skinner`].
    pub fn binding(&self) -> SkinBinding<'_> {
        SkinBinding {
            positions: &self.positions,
            normals: &self.normals,
            joints: &self.joints,
            weights: &self.weights,
        }
    }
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
