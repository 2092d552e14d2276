//! MJCF (MuJoCo's XML): bodies, joints, geoms and inertials → a kinetree
//! [`Model`], read as MuJoCo's compiler reads them.
//!
//! Read: `<compiler angle eulerseq inertiafromgeom settotalmass coordinate>`,
//! `<default>` classes (nested, `class`, `childclass`), `<include>` (through
//! a caller-given file reader), `<worldbody>` bodies with every orientation
//! form (`quat`, `axisangle`, `euler`, `xyaxes`, `zaxis`), joints (hinge,
//! slide, ball, free, `<freejoint>`; several in one body, each about its own
//! anchor) with `range`, `ref`, `armature`, `damping`, `frictionloss`;
//! `<inertial>` and inertia computed from geoms (sphere, capsule, cylinder,
//! box, ellipsoid; `fromto`; `density` or `mass`); sites as frames. Listed as
//! warnings: tendons, actuators, sensors, equality constraints, contact
//! exclusions, keyframes, mesh and plane geoms in bodies.
//!
//! Conventions: MuJoCo's quaternions are `w x y z` in the file; kinetree's
//! `q` holds `[x, y, z, w]`. A free joint's `q` is the body's world pose.
//! An unnamed joint is `joint<N>` (N its index in file order from 0), an
//! unnamed body `body<N>`.

use std::collections::HashMap;

use kinetree::collision::{Collider, Geometry, Obstacle, Shape};
use kinetree::math::{Mat3, Quat, Real, Vec3};
use kinetree::model::{JointKind, JointSpec, Model, ModelBuilder};
use kinetree::spatial::{Inertia, Pose};

use crate::diagnostics::{ParseError, Position, Warning};
use crate::urdf::Loaded;

/// An element with its include files expanded: what the compiler walks.
#[derive(Clone, Debug)]
struct El {
    tag: String,
    attrs: Vec<(String, String)>,
    children: Vec<El>,
    /// Line in its file, and the file (empty: the main file).
    line: u32,
    file: String,
}

impl El {
    fn get(&self, name: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|(k, _)| k == name)
            .map(|(_, v)| v.as_str())
    }
    fn pos(&self) -> Option<Position> {
        Some(Position {
            line: self.line,
            column: 1,
        })
    }
    fn err(&self, msg: impl Into<String>) -> ParseError {
        let m = msg.into();
        let m = if self.file.is_empty() {
            m
        } else {
            format!("{} (in {})", m, self.file)
        };
        ParseError::new(self.pos(), m)
    }
}

/// Reads an included file by the name the `file` attribute gives.
pub type IncludeReader<'a> = &'a dyn Fn(&str) -> Result<String, String>;

fn parse_tree(text: &str, file: &str, read: IncludeReader, depth: usize) -> Result<El, ParseError> {
    let doc = roxmltree::Document::parse(text).map_err(|e| {
        let p = e.pos();
        let msg = if file.is_empty() {
            format!("malformed XML: {e}")
        } else {
            format!("malformed XML in {file}: {e}")
        };
        ParseError::new(
            Some(Position {
                line: p.row,
                column: p.col,
            }),
            msg,
        )
    })?;
    convert(&doc, doc.root_element(), file, read, depth)
}

fn convert(
    doc: &roxmltree::Document,
    node: roxmltree::Node,
    file: &str,
    read: IncludeReader,
    depth: usize,
) -> Result<El, ParseError> {
    let line = doc.text_pos_at(node.range().start).row;
    let mut el = El {
        tag: node.tag_name().name().to_string(),
        attrs: node
            .attributes()
            .map(|a| (a.name().to_string(), a.value().to_string()))
            .collect(),
        children: Vec::new(),
        line,
        file: file.to_string(),
    };
    for child in node.children().filter(|c| c.is_element()) {
        if child.tag_name().name() == "include" {
            let here = Some(Position {
                line: doc.text_pos_at(child.range().start).row,
                column: 1,
            });
            let Some(name) = child.attribute("file") else {
                return Err(ParseError::new(here, "<include> without a `file`"));
            };
            if depth > 16 {
                return Err(ParseError::new(here, "includes nested too deep (a loop?)"));
            }
            let text = read(name)
                .map_err(|e| ParseError::new(here, format!("cannot include `{name}`: {e}")))?;
            let inc = parse_tree(&text, name, read, depth + 1)?;
            // The included file's root (`<mujoco>`) stands for its children.
            el.children.extend(inc.children);
        } else {
            el.children.push(convert(doc, child, file, read, depth)?);
        }
    }
    Ok(el)
}

/// How the compiler reads numbers.
struct Compiler {
    degrees: bool,
    /// Euler sequence: axes (0, 1, 2) and whether each rotates with the frame.
    euler: [(usize, bool); 3],
    inertia_from_geom: Option<bool>,
    total_mass: Option<Real>,
}

fn numbers(el: &El, name: &str, n: usize) -> Result<Option<Vec<Real>>, ParseError> {
    let Some(text) = el.get(name) else {
        return Ok(None);
    };
    let mut v = Vec::new();
    for t in text.split_whitespace() {
        match t.parse::<Real>() {
            Ok(x) if x.is_finite() => v.push(x),
            _ => {
                return Err(el.err(format!(
                    "<{}> {name}=\"{text}\": `{t}` is not a finite number",
                    el.tag
                )))
            }
        }
    }
    if n > 0 && v.len() != n {
        return Err(el.err(format!(
            "<{}> {name}=\"{text}\": expected {n} numbers, found {}",
            el.tag,
            v.len()
        )));
    }
    Ok(Some(v))
}

fn vec3(v: &[Real]) -> Vec3 {
    Vec3([v[0], v[1], v[2]])
}

/// The rotation taking `z` to `d` by the shortest turn.
fn z_to(d: Vec3) -> Option<Mat3> {
    let d = d.normalized()?;
    let axis = Vec3::Z.cross(d);
    let s = axis.norm();
    let c = Vec3::Z.dot(d);
    if s < 1e-14 {
        return Some(if c > 0.0 {
            Mat3::IDENTITY
        } else {
            Mat3::from_axis_angle(Vec3::X, std::f64::consts::PI)
        });
    }
    Some(Mat3::from_axis_angle(axis.scale(1.0 / s), s.atan2(c)))
}

impl Compiler {
    fn angle(&self, a: Real) -> Real {
        if self.degrees {
            a.to_radians()
        } else {
            a
        }
    }

    /// The orientation an element states, by any of MuJoCo's forms.
    fn orientation(&self, el: &El) -> Result<Mat3, ParseError> {
        if let Some(q) = numbers(el, "quat", 4)? {
            let r = Quat([q[1], q[2], q[3], q[0]])
                .normalized()
                .ok_or_else(|| el.err("quat is zero"))?;
            return Ok(r.to_rotation());
        }
        if let Some(a) = numbers(el, "axisangle", 4)? {
            let axis = vec3(&a)
                .normalized()
                .ok_or_else(|| el.err("axisangle has a zero axis"))?;
            return Ok(Mat3::from_axis_angle(axis, self.angle(a[3])));
        }
        if let Some(e) = numbers(el, "euler", 3)? {
            let mut r = Mat3::IDENTITY;
            for (k, &(axis, intrinsic)) in self.euler.iter().enumerate() {
                let step = Mat3::from_axis_angle(
                    kinetree::animation::euler::Axis::from_index(axis).unit(),
                    self.angle(e[k]),
                );
                r = if intrinsic {
                    r.mul_mat(&step)
                } else {
                    step.mul_mat(&r)
                };
            }
            return Ok(r);
        }
        if let Some(x) = numbers(el, "xyaxes", 6)? {
            let ex = vec3(&x[..3])
                .normalized()
                .ok_or_else(|| el.err("xyaxes: zero x axis"))?;
            let y = vec3(&x[3..]);
            let ey = (y - ex.scale(ex.dot(y)))
                .normalized()
                .ok_or_else(|| el.err("xyaxes: y axis parallel to x"))?;
            return Ok(Mat3::from_cols(ex, ey, ex.cross(ey)));
        }
        if let Some(z) = numbers(el, "zaxis", 3)? {
            return z_to(vec3(&z)).ok_or_else(|| el.err("zaxis is zero"));
        }
        Ok(Mat3::IDENTITY)
    }

    fn frame(&self, el: &El) -> Result<Pose, ParseError> {
        let pos = numbers(el, "pos", 3)?.map_or(Vec3::ZERO, |p| vec3(&p));
        Ok(Pose::new(self.orientation(el)?, pos))
    }
}

/// Attributes by element tag, as one default class sets them.
type TagDefaults = HashMap<String, Vec<(String, String)>>;

/// Default classes: per class, its parent and per element tag its attributes.
struct Defaults {
    classes: HashMap<String, (Option<String>, TagDefaults)>,
}

impl Defaults {
    fn read(root: &El) -> Defaults {
        let mut d = Defaults {
            classes: HashMap::new(),
        };
        for el in root.children.iter().filter(|c| c.tag == "default") {
            d.add(el, None);
        }
        d
    }
    fn add(&mut self, el: &El, parent: Option<&str>) {
        let name = el.get("class").unwrap_or("main").to_string();
        let mut tags: TagDefaults = HashMap::new();
        for c in el.children.iter().filter(|c| c.tag != "default") {
            tags.entry(c.tag.clone())
                .or_default()
                .extend(c.attrs.clone());
        }
        self.classes
            .insert(name.clone(), (parent.map(str::to_string), tags));
        for c in el.children.iter().filter(|c| c.tag == "default") {
            self.add(c, Some(&name));
        }
    }
    /// `el` with the attributes its class gives (its own win).
    fn apply(&self, el: &El, class: &str) -> El {
        let mut chain = Vec::new();
        let mut c = Some(class.to_string());
        while let Some(name) = c {
            if chain.contains(&name) || chain.len() > 64 {
                break;
            }
            let parent = self.classes.get(&name).and_then(|(p, _)| p.clone());
            chain.push(name);
            c = parent;
        }
        let mut out = el.clone();
        for name in &chain {
            if let Some((_, tags)) = self.classes.get(name) {
                for (k, v) in tags.get(&el.tag).into_iter().flatten() {
                    if !out.attrs.iter().any(|(a, _)| a == k) {
                        out.attrs.push((k.clone(), v.clone()));
                    }
                }
            }
        }
        out
    }
}

/// A geom's type, sizes (with `fromto` turned into a half length) and frame in its body.
fn geom_shape<'g>(g: &'g El, c: &Compiler) -> Result<(&'g str, Vec<Real>, Pose), ParseError> {
    let kind = g.get("type").unwrap_or("sphere");
    let size = numbers(g, "size", 0)?.unwrap_or_default();
    let mut frame = c.frame(g)?;
    let mut size = size;
    if let Some(ft) = numbers(g, "fromto", 6)? {
        let (a, b) = (vec3(&ft[..3]), vec3(&ft[3..]));
        let d = b - a;
        frame = Pose::new(
            z_to(d).ok_or_else(|| g.err("fromto: the two points coincide"))?,
            (a + b).scale(0.5),
        );
        if size.len() < 2 {
            size.resize(2, 0.0);
        }
        size[1] = 0.5 * d.norm();
    }
    Ok((kind, size, frame))
}

/// The mass and the inertia about its own center of a geom, in the geom's frame.
fn geom_inertia(g: &El, c: &Compiler) -> Result<Option<(Inertia, Pose)>, ParseError> {
    let (kind, size, frame) = geom_shape(g, c)?;
    let need = |n: usize| -> Result<(), ParseError> {
        if size.len() < n || size[..n].iter().any(|&x| x < 0.0) {
            Err(g.err(format!("{kind} geom needs {n} non-negative sizes")))
        } else {
            Ok(())
        }
    };
    use std::f64::consts::PI;
    // Volume and the inertia per unit mass (diagonal, in the geom frame).
    let (volume, unit) = match kind {
        "sphere" => {
            need(1)?;
            let r = size[0];
            let i = 0.4 * r * r;
            (4.0 / 3.0 * PI * r * r * r, [i, i, i])
        }
        "capsule" => {
            need(2)?;
            let (r, h) = (size[0], 2.0 * size[1]);
            let (vs, vc) = (4.0 / 3.0 * PI * r * r * r, PI * r * r * h);
            let v = vs + vc;
            let (ms, mc) = (vs / v, vc / v);
            let side = mc * (3.0 * r * r + h * h) / 12.0
                + ms * 0.4 * r * r
                + ms * h * (3.0 * r + 2.0 * h) / 8.0;
            let axial = mc * r * r / 2.0 + ms * 0.4 * r * r;
            (v, [side, side, axial])
        }
        "cylinder" => {
            need(2)?;
            let (r, h) = (size[0], 2.0 * size[1]);
            let side = (3.0 * r * r + h * h) / 12.0;
            (PI * r * r * h, [side, side, r * r / 2.0])
        }
        "box" => {
            need(3)?;
            let (a, b, cz) = (size[0], size[1], size[2]);
            (
                8.0 * a * b * cz,
                [
                    (b * b + cz * cz) / 3.0,
                    (a * a + cz * cz) / 3.0,
                    (a * a + b * b) / 3.0,
                ],
            )
        }
        "ellipsoid" => {
            need(3)?;
            let (a, b, cz) = (size[0], size[1], size[2]);
            (
                4.0 / 3.0 * PI * a * b * cz,
                [
                    (b * b + cz * cz) / 5.0,
                    (a * a + cz * cz) / 5.0,
                    (a * a + b * b) / 5.0,
                ],
            )
        }
        _ => return Ok(None),
    };
    let mass = match numbers(g, "mass", 1)? {
        Some(m) => m[0],
        None => numbers(g, "density", 1)?.map_or(1000.0, |d| d[0]) * volume,
    };
    if mass < 0.0 {
        return Err(g.err(format!("negative geom mass {mass}")));
    }
    let d = unit.map(|x| x * mass);
    let inertia = Inertia::new(
        mass,
        Vec3::ZERO,
        Mat3([[d[0], 0.0, 0.0], [0.0, d[1], 0.0], [0.0, 0.0, d[2]]]),
    );
    Ok(Some((inertia, frame)))
}

/// A geom as a collision shape in its body's frame, with a warning where
/// the shape stands in for the geom; `Err(reason)` for types that do not collide.
type GeomCollider = Result<(Shape, Pose, Option<String>), String>;

fn geom_collider(g: &El, c: &Compiler) -> Result<GeomCollider, ParseError> {
    let (kind, size, frame) = geom_shape(g, c)?;
    let at = |k: usize| size.get(k).copied().unwrap_or(0.0);
    let positive = |n: usize| (0..n).all(|k| at(k).is_finite() && at(k) > 0.0);
    let shape = match kind {
        "sphere" if positive(1) => Shape::Sphere { radius: at(0) },
        "capsule" if positive(1) && at(1) >= 0.0 => Shape::Capsule {
            radius: at(0),
            half_length: at(1),
        },
        "cylinder" if positive(2) => Shape::Cylinder {
            radius: at(0),
            half_length: at(1),
        },
        "box" if positive(3) => Shape::Box {
            half_extents: Vec3::new(at(0), at(1), at(2)),
        },
        "ellipsoid" if positive(3) => {
            let radius = at(0).max(at(1)).max(at(2));
            let note = "an ellipsoid geom collides as its bounding sphere".to_string();
            return Ok(Ok((Shape::Sphere { radius }, frame, Some(note))));
        }
        "sphere" | "capsule" | "cylinder" | "box" | "ellipsoid" => {
            return Err(g.err(format!("{kind} geom: sizes must be positive, got {size:?}")))
        }
        other => return Ok(Err(format!("{other} geoms do not collide in kinetree"))),
    };
    Ok(Ok((shape, frame, None)))
}

/// The inertia an `<inertial>` states, in the body frame.
fn inertial(el: &El, c: &Compiler) -> Result<Inertia, ParseError> {
    let mass = numbers(el, "mass", 1)?.ok_or_else(|| el.err("<inertial> without a mass"))?[0];
    if mass < 0.0 {
        return Err(el.err(format!("negative mass {mass}")));
    }
    let frame = c.frame(el)?;
    let local = if let Some(d) = numbers(el, "diaginertia", 3)? {
        Mat3([[d[0], 0.0, 0.0], [0.0, d[1], 0.0], [0.0, 0.0, d[2]]])
    } else if let Some(f) = numbers(el, "fullinertia", 6)? {
        // ixx iyy izz ixy ixz iyz
        Mat3([[f[0], f[3], f[4]], [f[3], f[1], f[5]], [f[4], f[5], f[2]]])
    } else {
        return Err(el.err("<inertial> needs diaginertia or fullinertia"));
    };
    Ok(Inertia::new(mass, Vec3::ZERO, local).transformed(&frame))
}

/// Elements MuJoCo has that kinetree reads nothing from (warned about once each).
const IGNORED: [&str; 9] = [
    "tendon",
    "actuator",
    "sensor",
    "equality",
    "keyframe",
    "custom",
    "extension",
    "deformable",
    "flexcomp",
];
/// Elements that carry nothing for kinematics or dynamics (read quietly).
const QUIET: [&str; 5] = ["option", "visual", "asset", "statistic", "size"];

struct Reader {
    compiler: Compiler,
    defaults: Defaults,
    builder: ModelBuilder,
    warnings: Vec<Warning>,
    joint_count: usize,
    body_count: usize,
    /// Per body link: its inertia (summed), for `settotalmass`.
    masses: Vec<(String, Inertia)>,
    sites: Vec<(String, String, Pose)>,
    /// Collision geoms of bodies: the geom, its body and where it sits in it.
    geoms: Vec<(Collider, String)>,
    obstacles: Vec<Obstacle>,
    /// Whether the unread joint stiffness was warned about (once a file).
    warned_stiffness: bool,
    /// Free joints and the world pose their body is stated at (MJCF's qpos0).
    free_poses: Vec<(String, Pose)>,
    /// `<contact><exclude>` body pairs, with where they were stated.
    excludes: Vec<(String, String, Option<Position>)>,
}

/// Reads an MJCF document; `read` opens the files `<include>` names.
pub fn parse_mjcf(text: &str, read: IncludeReader) -> Result<Loaded, ParseError> {
    let root = parse_tree(text, "", read, 0)?;
    if root.tag != "mujoco" {
        return Err(root.err(format!(
            "expected a <mujoco> document, found <{}>",
            root.tag
        )));
    }
    let mut compiler = Compiler {
        degrees: true,
        euler: [(0, true), (1, true), (2, true)],
        inertia_from_geom: None,
        total_mass: None,
    };
    let mut warnings = Vec::new();
    for c in root.children.iter().filter(|c| c.tag == "compiler") {
        if let Some(a) = c.get("angle") {
            compiler.degrees = match a {
                "degree" => true,
                "radian" => false,
                _ => return Err(c.err(format!("angle=\"{a}\": expected degree or radian"))),
            };
        }
        if let Some(seq) = c.get("eulerseq") {
            let b = seq.as_bytes();
            if b.len() != 3 {
                return Err(c.err(format!("eulerseq=\"{seq}\": expected three of xyzXYZ")));
            }
            for (k, ch) in b.iter().enumerate() {
                let axis = match ch.to_ascii_lowercase() {
                    b'x' => 0,
                    b'y' => 1,
                    b'z' => 2,
                    _ => return Err(c.err(format!("eulerseq=\"{seq}\": expected three of xyzXYZ"))),
                };
                compiler.euler[k] = (axis, ch.is_ascii_lowercase());
            }
        }
        if let Some(v) = c.get("inertiafromgeom") {
            compiler.inertia_from_geom = match v {
                "true" => Some(true),
                "false" => Some(false),
                "auto" => None,
                _ => {
                    return Err(c.err(format!(
                        "inertiafromgeom=\"{v}\": expected true, false or auto"
                    )))
                }
            };
        }
        if let Some(m) = numbers(c, "settotalmass", 1)? {
            if m[0] > 0.0 {
                compiler.total_mass = Some(m[0]);
            }
        }
        if c.get("coordinate") == Some("global") {
            return Err(c.err("coordinate=\"global\" is not supported (MuJoCo dropped it too)"));
        }
        for (k, _) in &c.attrs {
            if ![
                "angle",
                "eulerseq",
                "inertiafromgeom",
                "settotalmass",
                "coordinate",
                "autolimits",
                "meshdir",
                "texturedir",
                "assetdir",
                "discardvisual",
                "strippath",
            ]
            .contains(&k.as_str())
            {
                warnings.push(Warning {
                    position: c.pos(),
                    message: format!("<compiler {k}> is not applied"),
                });
            }
        }
    }
    let mut reader = Reader {
        compiler,
        defaults: Defaults::read(&root),
        builder: ModelBuilder::new(root.get("model").unwrap_or("mjcf")),
        warnings,
        joint_count: 0,
        body_count: 0,
        masses: Vec::new(),
        sites: Vec::new(),
        geoms: Vec::new(),
        obstacles: Vec::new(),
        warned_stiffness: false,
        free_poses: Vec::new(),
        excludes: Vec::new(),
    };
    reader.builder = std::mem::take(&mut reader.builder).link("world");
    let mut seen_world = false;
    for c in &root.children {
        match c.tag.as_str() {
            "worldbody" => {
                seen_world = true;
                for b in c.children.iter() {
                    reader.element(b, "world", "main")?;
                }
            }
            "compiler" | "default" => {}
            "contact" => reader.contact(c),
            t if IGNORED.contains(&t) => reader.warnings.push(Warning {
                position: c.pos(),
                message: format!("<{t}> is not supported and was not read"),
            }),
            t if QUIET.contains(&t) => {}
            t => reader.warnings.push(Warning {
                position: c.pos(),
                message: format!("unknown element <{t}> was not read"),
            }),
        }
    }
    if !seen_world {
        return Err(root.err("no <worldbody>"));
    }
    reader.finish()
}

impl Reader {
    /// A child of a body (or of the world): body, geom, site, …
    fn element(&mut self, el: &El, parent: &str, childclass: &str) -> Result<(), ParseError> {
        match el.tag.as_str() {
            "body" => self.body(el, parent, childclass),
            "site" => {
                let s = self
                    .defaults
                    .apply(el, el.get("class").unwrap_or(childclass));
                if let Some(name) = s.get("name") {
                    let pose = self.compiler.frame(&s)?;
                    self.sites
                        .push((name.to_string(), parent.to_string(), pose));
                }
                Ok(())
            }
            "geom" => self.geom(el, parent, childclass),
            // Cameras and lights carry nothing.
            _ => Ok(()),
        }
    }

    /// A geom as a collider of its body, or as an obstacle where it is a
    /// plane or a box of the world body.
    fn geom(&mut self, el: &El, parent: &str, childclass: &str) -> Result<(), ParseError> {
        let g = self
            .defaults
            .apply(el, el.get("class").unwrap_or(childclass));
        let name = g
            .get("name")
            .map_or_else(|| format!("geom{}", self.geoms.len()), str::to_string);
        let kind = g.get("type").unwrap_or("sphere");
        let bits = |key: &str| -> Result<u32, ParseError> {
            match numbers(&g, key, 1)? {
                None => Ok(1),
                Some(v) if v[0] >= 0.0 && v[0] <= u32::MAX as Real && v[0].fract() == 0.0 => {
                    Ok(v[0] as u32)
                }
                Some(v) => Err(g.err(format!(
                    "{key}=\"{}\": expected a non-negative integer",
                    v[0]
                ))),
            }
        };
        let (group, mask) = (bits("contype")?, bits("conaffinity")?);
        if parent == "world" && (kind == "plane" || kind == "box") {
            let frame = self.compiler.frame(&g)?;
            if kind == "plane" {
                let normal = frame.rotation.col(2);
                self.obstacles.push(Obstacle::Plane {
                    normal,
                    offset: normal.dot(frame.translation),
                });
                return Ok(());
            }
            if let Ok((Shape::Box { half_extents }, pose, _)) = geom_collider(&g, &self.compiler)? {
                self.obstacles.push(Obstacle::Box { pose, half_extents });
                return Ok(());
            }
        }
        match geom_collider(&g, &self.compiler)? {
            Ok((shape, pose, note)) => {
                if let Some(note) = note {
                    self.warnings.push(Warning {
                        position: g.pos(),
                        message: format!("geom `{name}`: {note}"),
                    });
                }
                let mut c = Collider::new(&name, 0, pose, shape);
                c.group = group;
                c.mask = mask;
                c.frictionless = numbers(&g, "condim", 1)?.is_some_and(|d| d[0] == 1.0);
                self.geoms.push((c, parent.to_string()));
            }
            Err(reason) => self.warnings.push(Warning {
                position: g.pos(),
                message: format!("geom `{name}`: {reason}"),
            }),
        }
        Ok(())
    }

    /// `<contact>`: excluded body pairs; explicit pairs are not read.
    fn contact(&mut self, el: &El) {
        for c in &el.children {
            match (c.tag.as_str(), c.get("body1"), c.get("body2")) {
                ("exclude", Some(a), Some(b)) => {
                    self.excludes.push((a.to_string(), b.to_string(), c.pos()))
                }
                (t, _, _) => self.warnings.push(Warning {
                    position: c.pos(),
                    message: format!("<contact><{t}> is not supported and was not read"),
                }),
            }
        }
    }

    fn next_name(&mut self, el: &El, what: &str) -> String {
        let n = if what == "joint" {
            let n = self.joint_count;
            self.joint_count += 1;
            n
        } else {
            let n = self.body_count;
            self.body_count += 1;
            n
        };
        el.get("name")
            .map_or_else(|| format!("{what}{n}"), str::to_string)
    }

    fn body(&mut self, el: &El, parent: &str, inherited: &str) -> Result<(), ParseError> {
        let name = self.next_name(el, "body");
        let childclass = el.get("childclass").unwrap_or(inherited).to_string();
        let body_frame = self.compiler.frame(el)?;
        // Joints in order, each about its own anchor in the body frame.
        let joints: Vec<El> = el
            .children
            .iter()
            .filter(|c| c.tag == "joint" || c.tag == "freejoint")
            .map(|c| {
                let mut j = self
                    .defaults
                    .apply(c, c.get("class").unwrap_or(&childclass));
                if c.tag == "freejoint" {
                    j.attrs.retain(|(k, _)| k == "name");
                    j.attrs.push(("type".into(), "free".into()));
                }
                j
            })
            .collect();
        let mut link = parent.to_string();
        let mut origin = body_frame;
        for (k, j) in joints.iter().enumerate() {
            let jname = self.next_name(j, "joint");
            let kind = match j.get("type").unwrap_or("hinge") {
                "hinge" => JointKind::Revolute,
                "slide" => JointKind::Prismatic,
                "ball" => JointKind::Spherical,
                "free" => JointKind::Floating,
                other => {
                    return Err(j.err(format!(
                    "joint `{jname}`: unknown type `{other}`; expected hinge, slide, ball or free"
                )))
                }
            };
            let anchor = numbers(j, "pos", 3)?.map_or(Vec3::ZERO, |p| vec3(&p));
            let axis = numbers(j, "axis", 3)?.map_or(Vec3::Z, |a| vec3(&a));
            if kind.uses_axis() && axis.normalized().is_none() {
                return Err(j.err(format!("joint `{jname}`: zero axis")));
            }
            let axis = axis.normalized().unwrap_or(Vec3::Z);
            let reference = numbers(j, "ref", 1)?.map_or(0.0, |r| r[0]);
            let mut placement = match kind {
                JointKind::Floating => {
                    if parent != "world" || k > 0 {
                        return Err(j.err(format!(
                            "joint `{jname}`: a free joint must be the only joint of a body on the world"
                        )));
                    }
                    // Its q is the body's world pose: the placement is the world.
                    self.free_poses.push((jname.clone(), body_frame));
                    Pose::IDENTITY
                }
                _ => origin.compose(&Pose::from_translation(anchor)),
            };
            // `ref` is the joint value of the body as stated: turn (or slide) back by it.
            match kind {
                JointKind::Revolute => {
                    placement = placement.compose(&Pose::new(
                        Mat3::from_axis_angle(axis, -self.compiler.angle(reference)),
                        Vec3::ZERO,
                    ))
                }
                JointKind::Prismatic => {
                    placement = placement.compose(&Pose::from_translation(axis.scale(-reference)))
                }
                _ => {}
            }
            let child = format!("{name}/{jname}");
            let mut spec = JointSpec::new(&jname, kind, &link, &child, placement, axis);
            let limited = match j.get("limited") {
                Some("true") => true,
                Some("false") => false,
                _ => j.get("range").is_some(),
            };
            if limited && matches!(kind, JointKind::Revolute | JointKind::Prismatic) {
                let r = numbers(j, "range", 2)?
                    .ok_or_else(|| j.err(format!("joint `{jname}`: limited without a range")))?;
                let (lo, hi) = if kind == JointKind::Revolute {
                    (self.compiler.angle(r[0]), self.compiler.angle(r[1]))
                } else {
                    (r[0], r[1])
                };
                if lo > hi {
                    return Err(j.err(format!(
                        "joint `{jname}`: range [{}, {}] is inverted",
                        r[0], r[1]
                    )));
                }
                spec = spec.with_limits(lo, hi);
            } else if kind == JointKind::Revolute {
                spec.kind = JointKind::Continuous;
            }
            spec.armature = numbers(j, "armature", 1)?.map_or(0.0, |a| a[0]);
            spec.damping = numbers(j, "damping", 1)?.map_or(0.0, |a| a[0]);
            spec.friction = numbers(j, "frictionloss", 1)?.map_or(0.0, |a| a[0]);
            if numbers(j, "stiffness", 1)?.is_some_and(|k| k[0] != 0.0) && !self.warned_stiffness {
                self.warned_stiffness = true;
                self.warnings.push(Warning {
                    position: j.pos(),
                    message: format!(
                        "joint `{jname}` (and maybe others): joint stiffness (springs) is not read"
                    ),
                });
            }
            if spec.armature < 0.0 || spec.damping < 0.0 {
                return Err(j.err(format!("joint `{jname}`: negative armature or damping")));
            }
            self.builder = std::mem::take(&mut self.builder)
                .link(&child)
                .joint_spec(spec);
            link = child;
            // The next joint (or the body) sits back at the body frame.
            origin = match kind {
                // A free joint's child is the body frame itself.
                JointKind::Floating => Pose::IDENTITY,
                _ => Pose::from_translation(-anchor),
            };
        }
        // The body itself, welded after its joints.
        let inertia = self.body_inertia(el, &name, &childclass)?;
        self.masses.push((name.clone(), inertia));
        self.builder = std::mem::take(&mut self.builder)
            .link_with_inertia(&name, inertia)
            .joint(
                &format!("{name}/weld"),
                JointKind::Fixed,
                &link,
                &name,
                origin,
                Vec3::Z,
            );
        for c in &el.children {
            if c.tag != "joint" && c.tag != "freejoint" {
                self.element(c, &name, &childclass)?;
            }
        }
        for c in &el.children {
            let t = c.tag.as_str();
            if ![
                "body",
                "joint",
                "freejoint",
                "geom",
                "site",
                "inertial",
                "camera",
                "light",
                "frame",
                "plugin",
                "composite",
                "flexcomp",
            ]
            .contains(&t)
            {
                self.warnings.push(Warning {
                    position: c.pos(),
                    message: format!("unknown element <{t}> in body `{name}` was not read"),
                });
            }
        }
        Ok(())
    }

    fn body_inertia(
        &mut self,
        el: &El,
        name: &str,
        childclass: &str,
    ) -> Result<Inertia, ParseError> {
        let stated = el.children.iter().find(|c| c.tag == "inertial");
        let from_geoms = match self.compiler.inertia_from_geom {
            Some(v) => v,
            None => stated.is_none(),
        };
        if !from_geoms {
            return match stated {
                Some(i) => {
                    let inertia = inertial(i, &self.compiler)?;
                    if inertia.mass <= 0.0 && self.compiler.inertia_from_geom == Some(false) {
                        return Err(i.err(format!(
                            "body `{name}`: zero mass with inertiafromgeom=\"false\""
                        )));
                    }
                    Ok(inertia)
                }
                None if self.compiler.inertia_from_geom == Some(false) => Err(el.err(format!(
                    "body `{name}` has no <inertial> and inertiafromgeom=\"false\""
                ))),
                None => Ok(Inertia::ZERO),
            };
        }
        let mut total = Inertia::ZERO;
        for g in el.children.iter().filter(|c| c.tag == "geom") {
            let g = self.defaults.apply(g, g.get("class").unwrap_or(childclass));
            match geom_inertia(&g, &self.compiler)? {
                Some((i, frame)) => total = total.combined(&i.transformed(&frame)),
                None => {
                    let kind = g.get("type").unwrap_or("sphere");
                    if kind != "plane" {
                        self.warnings.push(Warning {
                            position: g.pos(),
                            message: format!(
                                "{kind} geom of body `{name}` adds no inertia (not supported)"
                            ),
                        });
                    }
                }
            }
        }
        Ok(total)
    }

    fn finish(mut self) -> Result<Loaded, ParseError> {
        if let Some(target) = self.compiler.total_mass {
            let sum: Real = self.masses.iter().map(|(_, i)| i.mass).sum();
            if sum > 0.0 {
                let k = target / sum;
                for l in self.builder.links.iter_mut() {
                    l.inertia = Inertia::new(
                        l.inertia.mass * k,
                        l.inertia.com,
                        l.inertia.inertia_com.scale(k),
                    );
                }
            }
        }
        let mut model: Model = self
            .builder
            .build()
            .map_err(|e| ParseError::new(None, e.problem.to_string()))?;
        for (name, parent, pose) in &self.sites {
            let f = model.frame_id(parent).ok_or_else(|| {
                ParseError::new(
                    None,
                    format!("site `{name}`: its body `{parent}` is not in the model"),
                )
            })?;
            model
                .add_operational_frame(name, f, *pose)
                .map_err(|e| ParseError::new(None, format!("site `{name}`: {e}")))?;
        }
        let mut geometry = Geometry::default();
        for (mut c, body) in self.geoms {
            if let Some(f) = model.frame_id(&body) {
                let frame = &model.frames()[f];
                c.joint = frame.parent_joint;
                c.placement = frame.placement.compose(&c.placement);
                c.link = Some(f);
                geometry.colliders.push(c);
            }
        }
        for (a, b, position) in self.excludes {
            let joint = |name: &str| model.frame_id(name).map(|f| model.frames()[f].parent_joint);
            match (joint(&a), joint(&b)) {
                (Some(ja), Some(jb)) => geometry.excluded.push((ja, jb)),
                _ => self.warnings.push(Warning {
                    position,
                    message: format!("<exclude body1=\"{a}\" body2=\"{b}\">: no such body"),
                }),
            }
        }
        let mut initial = kinetree::model::configuration::neutral(&model);
        for (name, pose) in &self.free_poses {
            if let Some(j) = model.joint_id(name) {
                let i = model.joints()[j].idx_q;
                let r = Quat::from_rotation(&pose.rotation);
                initial[i..i + 3].copy_from_slice(&pose.translation.0);
                initial[i + 3..i + 7].copy_from_slice(&r.0);
            }
        }
        Ok(Loaded {
            model,
            warnings: self.warnings,
            geometry,
            obstacles: self.obstacles,
            collision_warnings: Vec::new(),
            meshes: Vec::new(),
            initial_q: Some(initial),
        })
    }
}
