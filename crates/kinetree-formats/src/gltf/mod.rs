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
mod onto;
mod sampling;
mod scene;
mod write;

pub use document::parse_gltf;
pub use kinetree::animation::skinning::{SkinBinding, SkinMethod, Skinner};
pub use kinetree::math::{mul4, Mat4, IDENTITY4};
pub use model::GltfSkeleton;
pub use onto::write_glb_onto;
pub use write::write_glb;

use crate::diagnostics::Warning;

/// A node's local transform.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Local {
    /// A `matrix`, row-major here (the file's is column-major).
    Matrix(Mat4),
    /// Translation, rotation `[x, y, z, w]`, scale.
    Trs([f64; 3], [f64; 4], [f64; 3]),
}

/// A node of the scene graph.
#[derive(Clone, Debug, PartialEq)]
pub struct Node {
    /// Its `name`, when it has one.
    pub name: Option<String>,
    /// Its local transform at rest.
    pub local: Local,
    /// Its children, by node index.
    pub children: Vec<usize>,
    /// The mesh it carries, by index.
    pub mesh: Option<usize>,
    /// The skin its mesh is bound with, by index.
    pub skin: Option<usize>,
}

/// What an animation channel drives.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Path {
    /// The node's translation (3 numbers).
    Translation,
    /// Its rotation, `[x, y, z, w]` (4 numbers).
    Rotation,
    /// Its scale (3 numbers).
    Scale,
}

/// How a sampler interpolates.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interp {
    /// The previous key's value.
    Step,
    /// Linear (slerp on the short path for rotations).
    Linear,
    /// The spec's cubic Hermite form, tangents scaled by the key interval.
    CubicSpline,
}

/// One animated property of one node.
#[derive(Clone, Debug, PartialEq)]
pub struct Channel {
    /// The node, by index.
    pub node: usize,
    /// The property.
    pub path: Path,
    /// How values between keys are found.
    pub interpolation: Interp,
    /// Key times (s), increasing.
    pub times: Vec<f64>,
    /// Per key: the value (3 or 4 numbers); CUBICSPLINE: in-tangent, value, out-tangent.
    pub values: Vec<f64>,
}

/// A named set of channels played together.
#[derive(Clone, Debug, PartialEq)]
pub struct Animation {
    /// Its `name`, when it has one.
    pub name: Option<String>,
    /// Its channels.
    pub channels: Vec<Channel>,
}

impl Animation {
    /// The last key time over its channels (s).
    pub fn duration(&self) -> f64 {
        self.channels
            .iter()
            .filter_map(|c| c.times.last().copied())
            .fold(0.0, f64::max)
    }
}

/// Joints bound to a mesh and their inverse bind matrices.
#[derive(Clone, Debug, PartialEq)]
pub struct Skin {
    /// Its `name`, when it has one.
    pub name: Option<String>,
    /// Its joints, by node index.
    pub joints: Vec<usize>,
    /// Per joint: the mesh frame in the joint frame at bind time (identity by default).
    pub inverse_bind: Vec<Mat4>,
}

/// A primitive of a skinned mesh: positions and up to four influences each.
#[derive(Clone, Debug, PartialEq)]
pub struct SkinnedPrimitive {
    /// The node that carries the mesh.
    pub node: usize,
    /// The skin, by index.
    pub skin: usize,
    /// The mesh, by index.
    pub mesh: usize,
    /// The primitive within the mesh.
    pub primitive: usize,
    /// POSITION, in the mesh frame.
    pub positions: Vec<[f64; 3]>,
    /// JOINTS_0: indices into the skin's joints.
    pub joints: Vec<[usize; 4]>,
    /// Renormalised to sum to one.
    pub weights: Vec<[f64; 4]>,
    /// NORMAL, when the primitive has them (else empty).
    pub normals: Vec<[f64; 3]>,
    /// Faces as vertex indices, from `indices` (or the vertices in order)
    /// and the primitive's mode; empty for points and lines.
    pub triangles: Vec<[usize; 3]>,
    /// TEXCOORD_0, when the primitive has them (else empty).
    pub uvs: Vec<[f64; 2]>,
    /// Its material's base colour factor (linear RGBA; white without a material).
    pub base_color: [f64; 4],
    /// Its material's base colour texture: the image file's bytes and MIME
    /// type, shared by the primitives that use it.
    pub texture: Option<Image>,
}

/// An image file's bytes and MIME type, shared by the primitives that use it.
pub type Image = std::sync::Arc<(Vec<u8>, String)>;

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
    /// Every node.
    pub nodes: Vec<Node>,
    /// Each node's parent (None for a root).
    pub parents: Vec<Option<usize>>,
    /// Nodes parents first.
    pub order: Vec<usize>,
    /// Every skin.
    pub skins: Vec<Skin>,
    /// Every animation.
    pub animations: Vec<Animation>,
    /// The first skinned primitive (what `skin` deforms by default).
    pub skinned: Option<SkinnedPrimitive>,
    /// Every skinned primitive, mesh by mesh.
    pub all_skinned: Vec<SkinnedPrimitive>,
    /// Every triangle primitive of the meshes of nodes without a skin.
    pub rigid: Vec<RigidPrimitive>,
}

/// A primitive of a mesh a node carries without a skin: it moves with the node.
#[derive(Clone, Debug, PartialEq)]
pub struct RigidPrimitive {
    /// The node that carries it.
    pub node: usize,
    /// POSITION, in the node's frame.
    pub positions: Vec<[f64; 3]>,
    /// Faces as vertex indices.
    pub triangles: Vec<[usize; 3]>,
    /// Its material's base colour factor (white without a material).
    pub base_color: [f64; 4],
}

/// A glTF asset and what reading it warned about.
#[derive(Clone, Debug)]
pub struct LoadedGltf {
    /// The asset.
    pub gltf: Gltf,
    /// Unsupported or repaired content (lenient reads), with where it is.
    pub warnings: Vec<Warning>,
}

/// Reads a file that `uri` names (an external buffer), for the caller to open.
pub type UriReader<'a> = &'a dyn Fn(&str) -> Result<Vec<u8>, String>;
