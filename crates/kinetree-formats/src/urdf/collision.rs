//! URDF `<collision>`: shapes on the model's joints, meshes standing in as
//! capsules until their files are read for their convex hulls.

use std::collections::HashMap;
use std::sync::Arc;

use kinetree::collision::{capsule_between, Collider, ConvexHull, Geometry, Shape};
use kinetree::math::{Real, Vec3};
use kinetree::mesh::TriangleMesh;
use kinetree::model::Model;
use kinetree::spatial::Pose;
use roxmltree::Node;

use super::Reader;
use crate::diagnostics::{ParseError, Position, Warning};

/// Bone capsules are this thick for their length where a mesh stands in.
const MESH_CAPSULE_RATIO: Real = 0.15;
/// A flat mesh's box is this thick for its size (relative, and at least in metres).
const FLAT_MESH_THICKNESS: Real = 1e-3;

/// The links' shapes on the model's joints. A mesh (not read: kinetree
/// reads no mesh files) stands in as capsules from the link's origin to
/// the joints below it, with a warning.
pub(super) fn collision_geometry(
    model: &Model,
    collisions: &[LinkCollision],
    warnings: &mut Vec<Warning>,
    meshes: &mut Vec<MeshCollision>,
) -> Geometry {
    let mut geometry = Geometry::default();
    for c in collisions {
        let Some(f) = model.frame_id(&c.link) else {
            continue;
        };
        let frame = &model.frames()[f];
        let joint = frame.parent_joint;
        match &c.shape {
            Some(shape) => {
                let mut collider = Collider::new(
                    &c.name,
                    joint,
                    frame.placement.compose(&c.origin),
                    shape.clone(),
                );
                collider.link = Some(f);
                geometry.colliders.push(collider);
            }
            None => {
                let start = frame.placement.translation;
                let first = geometry.colliders.len();
                let mut added = 0;
                for child in model
                    .joints()
                    .iter()
                    .filter(|j| j.parent == joint && joint != 0)
                {
                    let name = format!("{}→{}", c.name, child.name);
                    let end = child.placement.translation;
                    if let Some(mut collider) =
                        capsule_between(&name, joint, start, end, MESH_CAPSULE_RATIO)
                    {
                        collider.link = Some(f);
                        geometry.colliders.push(collider);
                        added += 1;
                    }
                }
                let message = if added > 0 {
                    format!(
                        "link `{}`: collision mesh not read; {added} capsule(s) along the link stand in",
                        c.link
                    )
                } else {
                    format!(
                        "link `{}`: collision mesh not read and no joint below it to span; it does not collide",
                        c.link
                    )
                };
                if let Some((filename, scale)) = &c.mesh {
                    meshes.push(MeshCollision {
                        filename: filename.clone(),
                        scale: *scale,
                        joint,
                        placement: frame.placement.compose(&c.origin),
                        link: f,
                        name: c.name.clone(),
                        stand_in: first..geometry.colliders.len(),
                        warning: warnings.len(),
                    });
                }
                warnings.push(Warning {
                    position: Some(c.position),
                    message,
                });
            }
        }
    }
    geometry
}

/// What a `<geometry>` holds.
pub(super) enum GeometrySpec {
    Shape(Shape),
    Mesh { filename: String, scale: Vec3 },
}

pub(super) struct LinkCollision {
    pub(super) link: String,
    pub(super) name: String,
    pub(super) shape: Option<Shape>,
    /// For a mesh: its file name and scale.
    pub(super) mesh: Option<(String, Vec3)>,
    pub(super) origin: Pose,
    pub(super) position: Position,
}

/// A collision mesh of a URDF, and the capsules standing in for it until
/// [`read_collision_meshes`] puts its convex hull in their place.
#[derive(Clone, Debug)]
pub struct MeshCollision {
    /// The mesh's file name as the URDF states it (`package://` and all).
    pub filename: String,
    /// Its `scale`.
    pub scale: Vec3,
    /// The joint whose body carries it.
    pub joint: usize,
    /// `joint_from_mesh`.
    pub placement: Pose,
    /// Its link, by frame index.
    pub link: usize,
    /// The collider name its shapes get.
    pub name: String,
    /// The stand-in colliders, `geometry.colliders[range]`.
    pub stand_in: std::ops::Range<usize>,
    /// Its entry in `collision_warnings`.
    pub warning: usize,
}

/// Each mesh file at each scale (its bits), read once: its shape and where
/// the shape sits in the mesh's frame, or why it could not be read.
type MeshShapes = HashMap<(String, [u64; 3]), Result<(Shape, Pose), String>>;

/// Replaces each mesh's stand-in capsules by the mesh's convex hull (its
/// bounding box for a flat mesh, which has none), for the meshes `read`
/// can open (`read` gets the file name as the URDF states it,
/// `package://` and all); the others keep their stand-ins and warnings.
/// A file used at the same scale by several links is read once.
pub fn read_collision_meshes(
    geometry: &mut Geometry,
    warnings: &mut [Warning],
    meshes: &[MeshCollision],
    read: &dyn Fn(&str) -> Result<Vec<u8>, String>,
) {
    let mut shapes: MeshShapes = HashMap::new();
    for m in meshes.iter().rev() {
        let key = (m.filename.clone(), m.scale.0.map(f64::to_bits));
        let shape = shapes
            .entry(key)
            .or_insert_with(|| {
                let bytes = read(&m.filename)?;
                let file =
                    crate::mesh::read_mesh(&bytes, &m.filename).map_err(|e| e.to_string())?;
                Ok(mesh_shape(file.mesh.scaled(m.scale)))
            })
            .clone();
        let Some(warning) = warnings.get_mut(m.warning) else {
            continue;
        };
        match shape {
            Ok((shape, offset)) => {
                warning.message = match &shape {
                    Shape::Hull(h) => format!(
                        "collision mesh `{}` collides as its convex hull ({} corners)",
                        m.filename,
                        h.vertices.len()
                    ),
                    Shape::Box { half_extents: h } => format!(
                        "collision mesh `{}` is flat and collides as its bounding box ({:.3} × {:.3} × {:.3} m)",
                        m.filename,
                        2.0 * h.0[0],
                        2.0 * h.0[1],
                        2.0 * h.0[2]
                    ),
                    _ => format!("collision mesh `{}` collides as {shape:?}", m.filename),
                };
                let mut c = Collider::new(&m.name, m.joint, m.placement.compose(&offset), shape);
                c.link = Some(m.link);
                if m.stand_in.end <= geometry.colliders.len() {
                    geometry.colliders.splice(m.stand_in.clone(), [c]);
                }
            }
            Err(e) => warning.message = format!("{} ({e})", warning.message),
        }
    }
}

/// The convex hull of a mesh, or for a flat mesh its bounding box with some
/// thickness, and where that shape sits in the mesh's frame.
fn mesh_shape(mesh: TriangleMesh) -> (Shape, Pose) {
    if let Some(hull) = ConvexHull::new(&mesh.vertices) {
        return (Shape::Hull(Arc::new(hull)), Pose::IDENTITY);
    }
    let (lo, hi) = mesh.bounds().unwrap_or((Vec3::ZERO, Vec3::ZERO));
    let half = (hi - lo).scale(0.5);
    let floor = FLAT_MESH_THICKNESS * half.norm().max(FLAT_MESH_THICKNESS);
    let half = Vec3::new(
        half.0[0].max(floor),
        half.0[1].max(floor),
        half.0[2].max(floor),
    );
    (
        Shape::Box { half_extents: half },
        Pose::from_translation((lo + hi).scale(0.5)),
    )
}

impl Reader<'_, '_> {
    pub(super) fn read_collision(&mut self, node: Node, link: &str) -> Result<(), ParseError> {
        let mut origin = Pose::IDENTITY;
        let mut geometry = None;
        for child in node.children().filter(Node::is_element) {
            match child.tag_name().name() {
                "origin" => origin = self.read_origin(child)?,
                "geometry" => geometry = Some(child),
                other => self.warn(child, format!("ignored element <{other}> in <collision>")),
            }
        }
        let Some(g) = geometry else {
            self.warn(
                node,
                format!("link `{link}`: <collision> without <geometry>"),
            );
            return Ok(());
        };
        let (shape, mesh) = match self.read_geometry(g, link, "collision")? {
            Some(GeometrySpec::Shape(shape)) => (Some(shape), None),
            Some(GeometrySpec::Mesh { filename, scale }) => (None, Some((filename, scale))),
            None => return Ok(()),
        };
        let name = node.attribute("name").map_or_else(
            || format!("{link}/collision{}", self.collisions.len()),
            str::to_string,
        );
        let position = self.pos(node);
        self.collisions.push(LinkCollision {
            link: link.to_string(),
            name,
            shape,
            mesh,
            origin,
            position,
        });
        Ok(())
    }

    /// A `<geometry>`'s shape or mesh file; `None` (with a warning) for a
    /// shape kinetree does not know.
    pub(super) fn read_geometry(
        &mut self,
        g: Node,
        link: &str,
        what: &str,
    ) -> Result<Option<GeometrySpec>, ParseError> {
        let Some(shape_node) = g.children().find(Node::is_element) else {
            return Err(self.error(g, "<geometry> names no shape"));
        };
        let positive = |this: &Self, attr: &str| -> Result<Real, ParseError> {
            let v = this.number_attr(shape_node, attr)?;
            if v > 0.0 {
                Ok(v)
            } else {
                Err(this.error(
                    shape_node,
                    format!(
                        "<{}> attribute `{attr}`: expected a positive number, got {v}",
                        shape_node.tag_name().name()
                    ),
                ))
            }
        };
        Ok(Some(match shape_node.tag_name().name() {
            "sphere" => GeometrySpec::Shape(Shape::Sphere {
                radius: positive(self, "radius")?,
            }),
            "cylinder" => GeometrySpec::Shape(Shape::Cylinder {
                radius: positive(self, "radius")?,
                half_length: 0.5 * positive(self, "length")?,
            }),
            "capsule" => GeometrySpec::Shape(Shape::Capsule {
                radius: positive(self, "radius")?,
                half_length: 0.5 * positive(self, "length")?,
            }),
            "box" => {
                let size = self
                    .optional_vec3(shape_node, "size")?
                    .ok_or_else(|| self.error(shape_node, "<box> has no `size` attribute"))?;
                if size.0.iter().any(|x| *x <= 0.0) {
                    return Err(self.error(
                        shape_node,
                        format!(
                            "<box> attribute `size`: expected positive sizes, got {:?}",
                            size.0
                        ),
                    ));
                }
                GeometrySpec::Shape(Shape::Box {
                    half_extents: size.scale(0.5),
                })
            }
            "mesh" => {
                let filename = self.required_attr(shape_node, "filename")?.to_string();
                let scale = self
                    .optional_vec3(shape_node, "scale")?
                    .unwrap_or(Vec3::new(1.0, 1.0, 1.0));
                if scale.0.iter().any(|x| !x.is_finite() || *x == 0.0) {
                    return Err(self.error(
                        shape_node,
                        format!(
                            "<mesh> attribute `scale`: expected non-zero sizes, got {:?}",
                            scale.0
                        ),
                    ));
                }
                GeometrySpec::Mesh { filename, scale }
            }
            other => {
                self.warn(
                    shape_node,
                    format!("link `{link}`: unknown {what} geometry <{other}> was not read"),
                );
                return Ok(None);
            }
        }))
    }
}
