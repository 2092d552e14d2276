//! MJCF (MuJoCo's XML): bodies, joints, geoms and inertials → a kinetree
//! [`kinetree::Model`], read as MuJoCo's compiler reads them.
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

mod bodies;
mod compiler;
mod defaults;
mod frames;
mod geoms;
mod meshes;
mod xml;

use kinetree::collision::{Collider, Obstacle};
use kinetree::model::ModelBuilder;
use kinetree::spatial::{Inertia, Pose};

use crate::diagnostics::{ParseError, Position, Warning};
use crate::urdf::Loaded;
use compiler::{numbers, Compiler};
use defaults::Defaults;
use meshes::Meshes;
use xml::parse_tree;
pub use xml::FileReader;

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

struct Reader<'a> {
    compiler: Compiler,
    read: FileReader<'a>,
    meshes: Meshes,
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
    /// Mesh geoms that would collide but do not (warned about once).
    mesh_colliders_dropped: usize,
    /// Colliding mesh geoms whose hull is still to be computed: the index
    /// of their placeholder in `geoms`, the mesh, and the geom's name and
    /// position (the hulls are computed together, on every core).
    pending_hulls: Vec<(
        usize,
        std::rc::Rc<meshes::ProcessedMesh>,
        String,
        Option<Position>,
    )>,
    /// Whether the unread joint stiffness was warned about (once a file).
    warned_stiffness: bool,
    /// Free joints and the world pose their body is stated at (MJCF's qpos0).
    free_poses: Vec<(String, Pose)>,
    /// `<contact><exclude>` body pairs, with where they were stated.
    excludes: Vec<(String, String, Option<Position>)>,
    /// Shapes to draw and their bodies, when asked for (else `None`).
    visuals: Option<Vec<(kinetree::visual::Visual, String)>>,
}

/// Reads an MJCF document; `read` opens the files it names (`<include>`,
/// mesh files), by their path relative to the model's folder.
pub fn parse_mjcf(text: &str, read: FileReader) -> Result<Loaded, ParseError> {
    parse(text, read, false)
}

/// [`parse_mjcf`], also reading what MuJoCo's viewer shows: the geoms of
/// groups 0 to 2 with their colours (`rgba`, else their material's), mesh
/// geoms with all their triangles, into [`Loaded::shapes`]. Visual-only
/// meshes are read for this, so it is slower than `parse_mjcf`.
pub fn parse_mjcf_with_visuals(text: &str, read: FileReader) -> Result<Loaded, ParseError> {
    parse(text, read, true)
}

fn parse(text: &str, read: FileReader, visuals: bool) -> Result<Loaded, ParseError> {
    let mut root = parse_tree(text, "", read, 0)?;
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
        fit_aabb: false,
        inertia_groups: (0, 5),
    };
    let mut warnings = Vec::new();
    let mut meshes = Meshes::default();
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
        if let Some(v) = c.get("fitaabb") {
            compiler.fit_aabb = flag(c, "fitaabb", v)?;
        }
        if let Some(v) = c.get("strippath") {
            meshes.strip_path = flag(c, "strippath", v)?;
        }
        if let Some(dir) = c.get("meshdir").or(c.get("assetdir")) {
            if c.get("meshdir").is_some() || meshes.dir.is_empty() {
                meshes.dir = dir.to_string();
            }
        }
        if let Some(r) = numbers(c, "inertiagrouprange", 2)? {
            if r.iter().any(|x| x.fract() != 0.0) || r[0] > r[1] {
                return Err(c.err(format!(
                    "inertiagrouprange=\"{} {}\": expected two integers, lowest first",
                    r[0], r[1]
                )));
            }
            compiler.inertia_groups = (r[0] as i64, r[1] as i64);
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
                "fitaabb",
                "inertiagrouprange",
                // Bodies without joints stay bodies here, welded: the same
                // kinematics and dynamics as fused, with every frame kept.
                "fusestatic",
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
    let defaults = Defaults::read(&root);
    for c in root.children.iter_mut().filter(|c| c.tag == "worldbody") {
        frames::flatten(c, &compiler, &defaults, "main")?;
    }
    meshes.read(&root, &defaults, &mut warnings);
    let mut reader = Reader {
        compiler,
        read,
        meshes,
        defaults,
        builder: ModelBuilder::new(root.get("model").unwrap_or("mjcf")),
        warnings,
        joint_count: 0,
        body_count: 0,
        masses: Vec::new(),
        sites: Vec::new(),
        geoms: Vec::new(),
        obstacles: Vec::new(),
        mesh_colliders_dropped: 0,
        pending_hulls: Vec::new(),
        warned_stiffness: false,
        free_poses: Vec::new(),
        excludes: Vec::new(),
        visuals: visuals.then(Vec::new),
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

/// A `true`/`false` attribute.
fn flag(el: &xml::El, name: &str, v: &str) -> Result<bool, ParseError> {
    match v {
        "true" => Ok(true),
        "false" => Ok(false),
        _ => Err(el.err(format!("{name}=\"{v}\": expected true or false"))),
    }
}

/// Reads the MJCF file at `path` with the files it names, relative to its folder.
pub fn parse_mjcf_file(path: &std::path::Path) -> Result<Loaded, ParseError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| ParseError::new(None, format!("cannot read {}: {e}", path.display())))?;
    let dir = path
        .parent()
        .map(std::path::Path::to_path_buf)
        .unwrap_or_default();
    let read = |name: &str| {
        let p = dir.join(name);
        std::fs::read(&p).map_err(|e| format!("{}: {e}", p.display()))
    };
    parse_mjcf(&text, &read)
}
