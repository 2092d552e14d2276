//! URDF: parse the XML into a [`ModelBuilder`], then build the model, so that
//! every error, from the XML's or from the tree's, names the line it is about.
//!
//! Read: `<link>` (`<inertial>`), `<joint>` (`origin`, `parent`, `child`,
//! `axis`, `limit`, `mimic`, `dynamics`), every joint type, `<collision>`
//! shapes (box, cylinder, sphere, capsule; a mesh stands in as capsules
//! along the link until [`read_collision_meshes`] puts its convex hull
//! there; either way with a warning), `<visual>` and `<material>` (meshes
//! read by [`read_visuals`]). Ignored quietly: transmissions, gazebo and
//! calibration tags. Anything else is a warning.

mod collision;
mod files;
mod visual;

use kinetree::collision::{Geometry, Obstacle};
use kinetree::math::{Mat3, Real, Vec3};
use kinetree::model::{
    JointKind, JointLimits, JointSpec, LinkSpec, MimicSpec, Model, ModelBuilder,
};
use kinetree::spatial::{Inertia, Pose};
use roxmltree::{Document, Node};

use crate::diagnostics::{ParseError, Position, Warning};
use collision::{collision_geometry, LinkCollision};
pub use collision::{read_collision_meshes, MeshCollision};
pub use files::read_urdf_file;
pub use visual::{read_visuals, VisualGeometry, VisualSpec};

/// How to read a URDF.
#[derive(Clone, Debug, Default)]
pub struct UrdfOptions {
    /// Put a floating joint named `root_joint` between the world and the root link.
    pub floating_base: bool,
}

/// A model read from a file, with what was read but not used.
#[derive(Clone, Debug)]
pub struct Loaded {
    /// The model.
    pub model: Model,
    /// What was not read, with where.
    pub warnings: Vec<Warning>,
    /// Collision shapes on the model's joints.
    pub geometry: Geometry,
    /// Fixed obstacles the file states (MJCF planes and boxes of the world body).
    pub obstacles: Vec<Obstacle>,
    /// What collision shapes stand in for (URDF meshes): shown by the tools
    /// that collide, not by every reader of the file.
    pub collision_warnings: Vec<Warning>,
    /// Collision meshes, for [`read_collision_meshes`].
    pub meshes: Vec<MeshCollision>,
    /// What the links look like (URDF `<visual>`), for [`read_visuals`].
    pub visuals: Vec<VisualSpec>,
    /// Shapes to draw, read with their meshes (MJCF, where asked for by
    /// [`crate::mjcf::parse_mjcf_with_visuals`]).
    pub shapes: Vec<kinetree::visual::Visual>,
    /// The configuration the file starts from where it states one (MJCF:
    /// free bodies where `pos` and `quat` put them); otherwise neutral.
    pub initial_q: Option<Vec<Real>>,
}

/// Reads a URDF document.
pub fn parse_urdf(text: &str, options: &UrdfOptions) -> Result<Loaded, ParseError> {
    let doc = Document::parse(text).map_err(|e| {
        let position = if matches!(e, roxmltree::Error::UnexpectedEndOfStream) {
            // roxmltree places this error at the start; the end is where it is.
            end_of(text)
        } else {
            let p = e.pos();
            Position {
                line: p.row,
                column: p.col,
            }
        };
        ParseError::new(Some(position), format!("malformed XML: {e}"))
    })?;
    let mut reader = Reader {
        doc: &doc,
        warnings: Vec::new(),
        collisions: Vec::new(),
        visuals: Vec::new(),
        materials: std::collections::HashMap::new(),
        pending_materials: Vec::new(),
    };
    let (mut builder, link_nodes, joint_nodes) = reader.read_robot()?;
    if options.floating_base {
        builder = builder.floating_base();
    }
    let model = builder.build().map_err(|e| {
        let node = e
            .joint
            .and_then(|j| joint_nodes.get(j))
            .or_else(|| e.link.and_then(|l| link_nodes.get(l)));
        ParseError::new(node.map(|n| reader.pos(*n)), e.problem.to_string())
    })?;
    reader.resolve_materials();
    let (mut collision_warnings, mut meshes) = (Vec::new(), Vec::new());
    let geometry = collision_geometry(
        &model,
        &reader.collisions,
        &mut collision_warnings,
        &mut meshes,
    );
    Ok(Loaded {
        model,
        warnings: reader.warnings,
        geometry,
        obstacles: Vec::new(),
        collision_warnings,
        meshes,
        visuals: reader.visuals,
        shapes: Vec::new(),
        initial_q: None,
    })
}

/// The position just after the last character of `text`.
fn end_of(text: &str) -> Position {
    let line = 1 + text.matches('\n').count() as u32;
    let last = text.rsplit('\n').next().unwrap_or("");
    Position {
        line,
        column: 1 + last.chars().count() as u32,
    }
}

struct Reader<'a, 'input> {
    doc: &'a Document<'input>,
    warnings: Vec<Warning>,
    /// `<collision>` shapes per link, in the link frame; `None` for a mesh.
    collisions: Vec<LinkCollision>,
    /// `<visual>`s, in file order.
    visuals: Vec<VisualSpec>,
    /// Top-level `<material>` colours by name.
    materials: std::collections::HashMap<String, Option<kinetree::visual::Rgba>>,
    /// Visuals naming a material not yet defined: index, name, where.
    pending_materials: Vec<(usize, String, Position)>,
}

type Robot<'a, 'input> = (ModelBuilder, Vec<Node<'a, 'input>>, Vec<Node<'a, 'input>>);

impl<'a, 'input> Reader<'a, 'input> {
    fn pos(&self, node: Node) -> Position {
        let p = self.doc.text_pos_at(node.range().start);
        Position {
            line: p.row,
            column: p.col,
        }
    }

    fn error(&self, node: Node, message: impl Into<String>) -> ParseError {
        ParseError::new(Some(self.pos(node)), message)
    }

    fn warn(&mut self, node: Node, message: impl Into<String>) {
        let position = Some(self.pos(node));
        self.warnings.push(Warning {
            position,
            message: message.into(),
        });
    }

    fn read_robot(&mut self) -> Result<Robot<'a, 'input>, ParseError> {
        let root = self.doc.root_element();
        if root.tag_name().name() != "robot" {
            return Err(self.error(
                root,
                format!(
                    "expected a <robot> element, found <{}>",
                    root.tag_name().name()
                ),
            ));
        }
        let mut builder = ModelBuilder::new(root.attribute("name").unwrap_or("robot"));
        builder.children_by_name = true;
        let (mut links, mut joints) = (Vec::new(), Vec::new());
        for node in root.children().filter(Node::is_element) {
            match node.tag_name().name() {
                "link" => {
                    builder.links.push(self.read_link(node)?);
                    links.push(node);
                }
                "joint" => {
                    builder.joints.push(self.read_joint(node)?);
                    joints.push(node);
                }
                "material" => self.read_material(node)?,
                "transmission" | "gazebo" => {}
                other => self.warn(
                    node,
                    format!("ignored element <{other}>: not part of kinetree's URDF"),
                ),
            }
        }
        if builder.links.is_empty() {
            return Err(self.error(root, "the robot has no <link>"));
        }
        self.free_mimics_of_missing_joints(&mut builder, &joints);
        Ok((builder, links, joints))
    }

    /// A `<mimic>` naming a joint the file does not have leaves its joint
    /// independent, as urdfdom and Pinocchio read it; said as a warning.
    fn free_mimics_of_missing_joints(&mut self, builder: &mut ModelBuilder, nodes: &[Node]) {
        let names: std::collections::HashSet<String> =
            builder.joints.iter().map(|j| j.name.clone()).collect();
        for (spec, node) in builder.joints.iter_mut().zip(nodes) {
            let Some(mimic) = &spec.mimic else { continue };
            if names.contains(&mimic.joint) {
                continue;
            }
            let message = format!(
                "joint `{}` mimics joint `{}`, which the file does not have: it moves independently",
                spec.name, mimic.joint
            );
            spec.mimic = None;
            let at = node
                .children()
                .find(|c| c.has_tag_name("mimic"))
                .unwrap_or(*node);
            self.warn(at, message);
        }
    }

    fn read_link(&mut self, node: Node) -> Result<LinkSpec, ParseError> {
        let name = self.required_attr(node, "name")?.to_string();
        let mut inertia = Inertia::ZERO;
        let mut seen_inertial = false;
        for child in node.children().filter(Node::is_element) {
            match child.tag_name().name() {
                "inertial" => {
                    if seen_inertial {
                        self.warn(
                            child,
                            format!("link `{name}` has a second <inertial>; it is ignored"),
                        );
                        continue;
                    }
                    seen_inertial = true;
                    inertia = self.read_inertial(child)?;
                }
                "collision" => self.read_collision(child, &name)?,
                "visual" => self.read_visual(child, &name)?,
                "self_collision_checking" => {}
                other => self.warn(child, format!("ignored element <{other}> in link `{name}`")),
            }
        }
        Ok(LinkSpec { name, inertia })
    }

    fn read_inertial(&mut self, node: Node) -> Result<Inertia, ParseError> {
        let mut origin = Pose::IDENTITY;
        let mut mass = 0.0;
        let mut inertia = Mat3::ZERO;
        for child in node.children().filter(Node::is_element) {
            match child.tag_name().name() {
                "origin" => origin = self.read_origin(child)?,
                "mass" => mass = self.number_attr(child, "value")?,
                "inertia" => {
                    let mut v = [0.0; 6];
                    for (k, attr) in ["ixx", "ixy", "ixz", "iyy", "iyz", "izz"]
                        .iter()
                        .enumerate()
                    {
                        v[k] = self.optional_number(child, attr)?.unwrap_or(0.0);
                    }
                    let [ixx, ixy, ixz, iyy, iyz, izz] = v;
                    inertia = Mat3([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]]);
                }
                other => self.warn(child, format!("ignored element <{other}> in <inertial>")),
            }
        }
        // The inertia is about the center of mass, in the axes of <origin>.
        Ok(Inertia::new(mass, Vec3::ZERO, inertia).transformed(&origin))
    }

    fn read_joint(&mut self, node: Node) -> Result<JointSpec, ParseError> {
        let name = self.required_attr(node, "name")?.to_string();
        let type_name = self.required_attr(node, "type")?;
        let kind = match type_name {
            "revolute" | "continuous" | "prismatic" | "fixed" | "floating" | "planar" => {
                JointKind::from_name(type_name)
            }
            _ => None,
        }
        .ok_or_else(|| {
            self.error(
                node,
                format!(
                    "joint `{name}` has unknown type `{type_name}`; expected revolute, continuous, prismatic, fixed, floating or planar"
                ),
            )
        })?;
        let mut spec = JointSpec::new(&name, kind, "", "", Pose::IDENTITY, Vec3::X);
        let (mut parent, mut child, mut has_limit) = (None, None, false);
        for el in node.children().filter(Node::is_element) {
            match el.tag_name().name() {
                "origin" => spec.origin = self.read_origin(el)?,
                "parent" => parent = Some(self.required_attr(el, "link")?.to_string()),
                "child" => child = Some(self.required_attr(el, "link")?.to_string()),
                "axis" => {
                    if let Some(v) = self.optional_vec3(el, "xyz")? {
                        spec.axis = v;
                    }
                }
                "limit" => {
                    has_limit = true;
                    spec.limits = JointLimits {
                        lower: self.optional_number(el, "lower")?.unwrap_or(0.0),
                        upper: self.optional_number(el, "upper")?.unwrap_or(0.0),
                        velocity: self
                            .optional_number(el, "velocity")?
                            .unwrap_or(Real::INFINITY),
                        effort: self
                            .optional_number(el, "effort")?
                            .unwrap_or(Real::INFINITY),
                    };
                    if kind == JointKind::Continuous {
                        spec.limits.lower = Real::NEG_INFINITY;
                        spec.limits.upper = Real::INFINITY;
                    }
                }
                "mimic" => {
                    let source = self.required_attr(el, "joint")?.to_string();
                    let multiplier = self.optional_number(el, "multiplier")?.unwrap_or(1.0);
                    let offset = self.optional_number(el, "offset")?.unwrap_or(0.0);
                    if kind == JointKind::Fixed {
                        self.warn(el, format!("<mimic> on fixed joint `{name}` is ignored: a fixed joint has no value"));
                    } else {
                        spec.mimic = Some(MimicSpec {
                            joint: source,
                            multiplier,
                            offset,
                        });
                    }
                }
                "dynamics" => {
                    spec.damping = self.optional_number(el, "damping")?.unwrap_or(0.0);
                    spec.friction = self.optional_number(el, "friction")?.unwrap_or(0.0);
                }
                "calibration" | "safety_controller" => {}
                other => self.warn(el, format!("ignored element <{other}> in joint `{name}`")),
            }
        }
        spec.parent = parent
            .ok_or_else(|| self.error(node, format!("joint `{name}` has no <parent link=…>")))?;
        spec.child = child
            .ok_or_else(|| self.error(node, format!("joint `{name}` has no <child link=…>")))?;
        if !has_limit && matches!(kind, JointKind::Revolute | JointKind::Prismatic) {
            self.warn(
                node,
                format!("{type_name} joint `{name}` has no <limit>; it is treated as unbounded"),
            );
        }
        Ok(spec)
    }

    fn read_origin(&mut self, node: Node) -> Result<Pose, ParseError> {
        let xyz = self.optional_vec3(node, "xyz")?.unwrap_or(Vec3::ZERO);
        let rpy = self.optional_vec3(node, "rpy")?.unwrap_or(Vec3::ZERO);
        Ok(Pose::from_xyz_rpy(xyz, rpy))
    }

    fn required_attr<'n>(&self, node: Node<'n, 'input>, name: &str) -> Result<&'n str, ParseError>
    where
        'input: 'n,
    {
        node.attribute(name).ok_or_else(|| {
            self.error(
                node,
                format!("<{}> has no `{name}` attribute", node.tag_name().name()),
            )
        })
    }

    fn number(&self, node: Node, attr: &str, text: &str) -> Result<Real, ParseError> {
        let bad = || {
            self.error(
                node,
                format!(
                    "<{}> attribute `{attr}`: `{text}` is not a finite number",
                    node.tag_name().name()
                ),
            )
        };
        let v: Real = text.trim().parse().map_err(|_| bad())?;
        if v.is_finite() {
            Ok(v)
        } else {
            Err(bad())
        }
    }

    fn number_attr(&self, node: Node, attr: &str) -> Result<Real, ParseError> {
        let text = self.required_attr(node, attr)?;
        self.number(node, attr, text)
    }

    fn optional_number(&self, node: Node, attr: &str) -> Result<Option<Real>, ParseError> {
        node.attribute(attr)
            .map(|t| self.number(node, attr, t))
            .transpose()
    }

    fn optional_vec3(&self, node: Node, attr: &str) -> Result<Option<Vec3>, ParseError> {
        let Some(text) = node.attribute(attr) else {
            return Ok(None);
        };
        let parts: Vec<&str> = text.split_whitespace().collect();
        if parts.len() != 3 {
            return Err(self.error(
                node,
                format!(
                    "<{}> attribute `{attr}`: expected 3 numbers, found {} in `{text}`",
                    node.tag_name().name(),
                    parts.len()
                ),
            ));
        }
        let mut v = Vec3::ZERO;
        for (k, p) in parts.iter().enumerate() {
            v.0[k] = self.number(node, attr, p)?;
        }
        Ok(Some(v))
    }
}
