//! What a model looks like: each link's visual shapes (primitives and
//! meshes, with colours) and, as a second layer, its collision shapes, as
//! data for pictures and the viewer. Reading mesh files is the job of
//! `kinetree-formats`; this module holds shapes, turns primitives into
//! triangles and gives skeletons without geometry shaded bones.

mod bones;
mod tessellate;

pub use bones::bone_visuals;
pub use tessellate::{shape_triangles, CIRCLE_SEGMENTS};

use std::sync::Arc;

use crate::collision::{Geometry, Shape};
use crate::math::{Real, Vec3};
use crate::mesh::{hull_triangles, TriangleMesh};
use crate::model::{FrameId, JointId};
use crate::spatial::Pose;

/// A colour: red, green, blue and opacity, each from 0 to 1 (sRGB, as
/// URDF, MJCF and COLLADA files state colours).
pub type Rgba = [f32; 4];

/// The grey of a shape no file gives a colour.
pub const DEFAULT_COLOR: Rgba = [0.7, 0.7, 0.72, 1.0];

/// A shape in its own frame.
#[derive(Clone, Debug, PartialEq)]
pub enum VisualShape {
    /// A box centred on the origin, edges along the axes.
    Box {
        /// Half its edge lengths (m).
        half_extents: Vec3,
    },
    /// A sphere about the origin.
    Sphere {
        /// Its radius (m).
        radius: Real,
    },
    /// A cylinder along z, centred on the origin.
    Cylinder {
        /// Its radius (m).
        radius: Real,
        /// Half its length (m).
        half_length: Real,
    },
    /// A segment along z of length `2 half_length`, swept by a sphere.
    Capsule {
        /// Its radius (m).
        radius: Real,
        /// Half the core segment's length (m).
        half_length: Real,
    },
    /// Triangles in metres (scale applied), shared by the visuals that use
    /// the same file at the same scale.
    Mesh(Arc<TriangleMesh>),
}

/// One shape fixed to a joint's body, with its colour.
#[derive(Clone, Debug, PartialEq)]
pub struct Visual {
    /// The file's name for it, or one made from its link.
    pub name: String,
    /// The joint whose body carries it.
    pub joint: JointId,
    /// The link (body frame) it was given on.
    pub link: Option<FrameId>,
    /// `joint_from_shape`.
    pub placement: Pose,
    /// The shape.
    pub shape: VisualShape,
    /// Its colour.
    pub color: Rgba,
}

/// A model's look: what it shows and what it collides with.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Visuals {
    /// The visual layer (URDF `<visual>`, MJCF visual geoms, glTF meshes).
    pub visual: Vec<Visual>,
    /// The collision layer.
    pub collision: Vec<Visual>,
}

impl VisualShape {
    /// A collision shape drawn as it collides (a hull as its faces); `None`
    /// for a hull without faces.
    pub fn of_collision(shape: &Shape) -> Option<VisualShape> {
        Some(match shape {
            Shape::Sphere { radius } => VisualShape::Sphere { radius: *radius },
            Shape::Capsule {
                radius,
                half_length,
            } => VisualShape::Capsule {
                radius: *radius,
                half_length: *half_length,
            },
            Shape::Box { half_extents } => VisualShape::Box {
                half_extents: *half_extents,
            },
            Shape::Cylinder {
                radius,
                half_length,
            } => VisualShape::Cylinder {
                radius: *radius,
                half_length: *half_length,
            },
            Shape::Hull(h) => VisualShape::Mesh(Arc::new(TriangleMesh {
                triangles: hull_triangles(&h.vertices)?,
                vertices: h.vertices.clone(),
            })),
        })
    }
}

/// The collision shapes of `geometry` as visuals, in `color`.
pub fn collision_visuals(geometry: &Geometry, color: Rgba) -> Vec<Visual> {
    geometry
        .colliders
        .iter()
        .filter_map(|c| {
            Some(Visual {
                name: c.name.clone(),
                joint: c.joint,
                link: c.link,
                placement: c.placement,
                shape: VisualShape::of_collision(&c.shape)?,
                color,
            })
        })
        .collect()
}
