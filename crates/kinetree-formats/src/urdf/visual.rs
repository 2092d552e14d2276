//! URDF `<visual>` and `<material>`: what each link looks like. The parse
//! keeps each visual's geometry and colour; [`read_visuals`] reads the mesh
//! files (STL, OBJ, COLLADA), each once, into the core's visuals.

use std::collections::HashMap;
use std::sync::Arc;

use kinetree::math::Vec3;
use kinetree::model::Model;
use kinetree::spatial::Pose;
use kinetree::visual::{Rgba, Visual, VisualShape, DEFAULT_COLOR};
use roxmltree::Node;

use super::collision::GeometrySpec;
use super::Reader;
use crate::diagnostics::{ParseError, Position, Warning};
use crate::mesh::{read_visual_mesh, MeshPart};

/// One `<visual>` as the file states it.
#[derive(Clone, Debug)]
pub struct VisualSpec {
    /// Its link's name.
    pub link: String,
    /// Its name, or `LINK/visualN`.
    pub name: String,
    /// `link_from_visual`.
    pub origin: Pose,
    /// A primitive, or a mesh file (`package://` and all) with its scale.
    pub geometry: VisualGeometry,
    /// Its colour: inline, or from a named `<material>`; `None` where the
    /// file gives none (a mesh's own colours then show).
    pub color: Option<Rgba>,
    /// Where it is in the file.
    pub position: Position,
}

/// What a visual draws.
#[derive(Clone, Debug)]
pub enum VisualGeometry {
    /// A box, cylinder, sphere or capsule.
    Shape(VisualShape),
    /// A mesh file and its scale.
    Mesh {
        /// As the URDF names it.
        filename: String,
        /// Its `scale`.
        scale: Vec3,
    },
}

/// Each mesh file at each scale (its bits), read once.
type MeshParts = HashMap<(String, [u64; 3]), ReadMesh>;

/// A file's parts, scaled, and its notes; or why it could not be read.
type ReadMesh = Result<
    (
        Vec<(Arc<kinetree::mesh::TriangleMesh>, Option<Rgba>)>,
        Vec<String>,
    ),
    String,
>;

/// Reads and parses one mesh file at one scale.
fn read_one(
    filename: &str,
    scale: Vec3,
    read: &(dyn Fn(&str) -> Result<Vec<u8>, String> + Sync),
) -> ReadMesh {
    let bytes = read(filename)?;
    let beside = |lib: &str| read(&sibling(filename, lib));
    let file = read_visual_mesh(&bytes, filename, &beside).map_err(|e| e.to_string())?;
    let parts = file
        .parts
        .into_iter()
        .map(|MeshPart { mesh, color, .. }| (Arc::new(mesh.scaled(scale)), color))
        .collect();
    Ok((parts, file.notes))
}

/// The visuals of `specs` on `model`'s joints, their meshes read through
/// `read` (given the file name as the URDF states it, or an OBJ's material
/// library beside it), each file at each scale once, on every core. A mesh
/// that cannot be read is left out with a warning naming the file and why;
/// the rest still show.
pub fn read_visuals(
    model: &Model,
    specs: &[VisualSpec],
    read: &(dyn Fn(&str) -> Result<Vec<u8>, String> + Sync),
) -> (Vec<Visual>, Vec<Warning>) {
    // The distinct files, in the order the URDF first uses them.
    let mut keys: Vec<(String, Vec3)> = Vec::new();
    for spec in specs {
        if let VisualGeometry::Mesh { filename, scale } = &spec.geometry {
            if !keys
                .iter()
                .any(|(f, s)| f == filename && s.0.map(f64::to_bits) == scale.0.map(f64::to_bits))
            {
                keys.push((filename.clone(), *scale));
            }
        }
    }
    // Files differ in size by a hundred times: each core takes the next.
    let results = crate::parallel::map_on_every_core(&keys, |(filename, scale)| {
        read_one(filename, *scale, read)
    });
    let mut meshes: MeshParts = HashMap::new();
    for ((filename, scale), result) in keys.into_iter().zip(results) {
        meshes.insert(
            (filename, scale.0.map(f64::to_bits)),
            result.unwrap_or_else(|| Err("not read".into())),
        );
    }
    let mut out = Vec::new();
    let mut warnings = Vec::new();
    let mut noted = std::collections::HashSet::new();
    for spec in specs {
        let Some(f) = model.frame_id(&spec.link) else {
            continue;
        };
        let frame = &model.frames()[f];
        let placement = frame.placement.compose(&spec.origin);
        let mut push = |name: String, shape: VisualShape, color: Rgba| {
            out.push(Visual {
                name,
                joint: frame.parent_joint,
                link: Some(f),
                placement,
                shape,
                color,
            });
        };
        match &spec.geometry {
            VisualGeometry::Shape(shape) => {
                push(
                    spec.name.clone(),
                    shape.clone(),
                    spec.color.unwrap_or(DEFAULT_COLOR),
                );
            }
            VisualGeometry::Mesh { filename, scale } => {
                let key = (filename.clone(), scale.0.map(f64::to_bits));
                match meshes.get(&key) {
                    Some(Ok((parts, notes))) => {
                        if noted.insert(key.clone()) {
                            for note in notes {
                                warnings.push(Warning {
                                    position: Some(spec.position),
                                    message: format!("mesh `{filename}`: {note}"),
                                });
                            }
                        }
                        for (k, (mesh, color)) in parts.iter().enumerate() {
                            // RViz's rule: the mesh's own colours, else the URDF's.
                            let color = color.or(spec.color).unwrap_or(DEFAULT_COLOR);
                            let name = if parts.len() > 1 {
                                format!("{}#{k}", spec.name)
                            } else {
                                spec.name.clone()
                            };
                            push(name, VisualShape::Mesh(Arc::clone(mesh)), color);
                        }
                    }
                    Some(Err(e)) => warnings.push(Warning {
                        position: Some(spec.position),
                        message: format!(
                            "link `{}`: visual mesh `{filename}` not shown: {e}",
                            spec.link
                        ),
                    }),
                    None => {}
                }
            }
        }
    }
    (out, warnings)
}

/// `name` relative to the folder of mesh `mesh` (as the URDF names it).
fn sibling(mesh: &str, name: &str) -> String {
    match mesh.rsplit_once('/') {
        Some((dir, _)) if !name.starts_with('/') => format!("{dir}/{name}"),
        _ => name.to_string(),
    }
}

impl Reader<'_, '_> {
    /// A top-level `<material name>` with its colour, for visuals to name.
    pub(super) fn read_material(&mut self, node: Node) -> Result<(), ParseError> {
        let Some(name) = node.attribute("name") else {
            self.warn(node, "a <material> without a name cannot be used");
            return Ok(());
        };
        let color = self.material_color(node)?;
        self.materials.insert(name.to_string(), color);
        Ok(())
    }

    /// A `<material>`'s `<color rgba>`; a `<texture>` is reported, not drawn.
    fn material_color(&mut self, node: Node) -> Result<Option<Rgba>, ParseError> {
        let mut color = None;
        for c in node.children().filter(Node::is_element) {
            match c.tag_name().name() {
                "color" => {
                    let text = self.required_attr(c, "rgba")?;
                    let v: Vec<f32> = text
                        .split_whitespace()
                        .map(|s| s.parse::<f32>().ok().filter(|x| x.is_finite()))
                        .collect::<Option<_>>()
                        .filter(|v: &Vec<f32>| v.len() == 4)
                        .ok_or_else(|| {
                            self.error(
                                c,
                                format!(
                                    "<color rgba=\"{text}\">: expected four numbers from 0 to 1"
                                ),
                            )
                        })?;
                    color = Some([v[0], v[1], v[2], v[3]].map(|x| x.clamp(0.0, 1.0)));
                }
                "texture" => self.warn(c, "a <material> texture is not drawn; its colour is"),
                other => self.warn(c, format!("ignored element <{other}> in <material>")),
            }
        }
        Ok(color)
    }

    pub(super) fn read_visual(&mut self, node: Node, link: &str) -> Result<(), ParseError> {
        let mut origin = Pose::IDENTITY;
        let mut geometry = None;
        let mut color = None;
        for child in node.children().filter(Node::is_element) {
            match child.tag_name().name() {
                "origin" => origin = self.read_origin(child)?,
                "geometry" => geometry = Some(child),
                "material" => {
                    let own = self.material_color(child)?;
                    color = match (own, child.attribute("name")) {
                        (Some(c), _) => Some(c),
                        (None, Some(name)) => match self.materials.get(name) {
                            Some(c) => *c,
                            // Materials may come after the links that use them.
                            None => {
                                self.pending_materials.push((
                                    self.visuals.len(),
                                    name.to_string(),
                                    self.pos(child),
                                ));
                                None
                            }
                        },
                        (None, None) => None,
                    };
                }
                other => self.warn(child, format!("ignored element <{other}> in <visual>")),
            }
        }
        let Some(g) = geometry else {
            self.warn(node, format!("link `{link}`: <visual> without <geometry>"));
            return Ok(());
        };
        let geometry = match self.read_geometry(g, link, "visual")? {
            Some(GeometrySpec::Shape(s)) => match VisualShape::of_collision(&s) {
                Some(shape) => VisualGeometry::Shape(shape),
                None => return Ok(()),
            },
            Some(GeometrySpec::Mesh { filename, scale }) => {
                VisualGeometry::Mesh { filename, scale }
            }
            None => return Ok(()),
        };
        let name = node.attribute("name").map_or_else(
            || format!("{link}/visual{}", self.visuals.len()),
            str::to_string,
        );
        let position = self.pos(node);
        self.visuals.push(VisualSpec {
            link: link.to_string(),
            name,
            origin,
            geometry,
            color,
            position,
        });
        Ok(())
    }

    /// Colours of visuals that named a material defined further down.
    pub(super) fn resolve_materials(&mut self) {
        for (i, name, position) in std::mem::take(&mut self.pending_materials) {
            match self.materials.get(&name) {
                Some(c) => self.visuals[i].color = *c,
                None => self.warnings.push(Warning {
                    position: Some(position),
                    message: format!("material `{name}` is not defined; the visual is grey"),
                }),
            }
        }
    }
}
