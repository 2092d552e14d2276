//! The contact set-up of `kinetree simulate`: ground, static boxes,
//! self-collision, pushes, shapes and masses for models without them, and
//! ragdolls from a clip's pose.

use anyhow::{anyhow, bail};
use clap::ArgMatches;
use kinetree::animation::Interpolation;
use kinetree::collision::{
    bone_capsules, detect_contacts, with_collider_inertias, Detector, Geometry, Obstacle, Other,
};
use kinetree::dynamics::simulation::{ContactOptions, Push, Simulation};
use kinetree::math::{Mat3, Real, Vec3};
use kinetree::model::{FrameKind, JointKind};
use kinetree::spatial::Pose;
use kinetree::Model;
use kinetree_formats::bvh::Bvh;
use kinetree_formats::json::{q_from_json, v_from_json};
use serde_json::{json, Value};

use crate::source::{self, Source};

/// Capsules generated along bones have this radius × the bone's length.
pub const CAPSULE_RADIUS_RATIO: Real = 0.15;
/// The density (kg/m³) of the shapes of a model without masses: water's,
/// about a human body's.
pub const SHAPE_DENSITY: Real = 1000.0;
/// Joint damping (N·m·s/rad) given to a model whose file states none.
pub const DEFAULT_JOINT_DAMPING: Real = 0.05;

/// The flags that apply with contacts only.
pub const CONTACT_FLAGS: &[&str] = &[
    "up",
    "restitution",
    "friction",
    "capsule-radius",
    "density",
    "joint-damping",
    "drop",
    "from-clip",
    "scale",
];

/// What a simulation with contacts starts from.
pub struct ContactSetup {
    /// The model as simulated: masses from the shapes where it had none,
    /// joint damping, gravity against `up`.
    pub model: Model,
    pub geometry: Geometry,
    pub obstacles: Vec<Obstacle>,
    pub options: ContactOptions,
    pub q0: Vec<Real>,
    pub v0: Vec<Real>,
    /// A BVH source rescaled to metres, and the scale.
    pub bvh: Option<(Bvh, Real)>,
}

fn number(m: &ArgMatches, name: &str, lo: Real, hi: Real) -> anyhow::Result<Option<Real>> {
    match m.get_one::<f64>(name) {
        None => Ok(None),
        Some(&x) if x.is_finite() && x >= lo && x <= hi => Ok(Some(x)),
        Some(x) => bail!("--{name} must be a number within [{lo}, {hi}], got {x}"),
    }
}

/// Three comma-separated finite numbers.
fn vec3_text(text: &str, what: &str) -> anyhow::Result<Vec3> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        bail!("{what}: expected three numbers X,Y,Z, got `{text}`");
    }
    let mut v = Vec3::ZERO;
    for (k, p) in parts.iter().enumerate() {
        let x: Real = p
            .parse()
            .map_err(|_| anyhow!("{what}: `{p}` is not a number"))?;
        if !x.is_finite() {
            bail!("{what}: `{p}` is not a finite number");
        }
        v.0[k] = x;
    }
    Ok(v)
}

/// `LINK:FX,FY,FZ@T0-T1`: a force (N, world axes) on a link's origin.
fn parse_push(model: &Model, label: &str, text: &str) -> anyhow::Result<Push> {
    let what = format!("--push `{text}`");
    let (link, rest) = text
        .split_once(':')
        .ok_or_else(|| anyhow!("{what}: expected LINK:FX,FY,FZ@T0-T1"))?;
    let (force, times) = rest
        .split_once('@')
        .ok_or_else(|| anyhow!("{what}: expected LINK:FX,FY,FZ@T0-T1 (no @T0-T1)"))?;
    let force = vec3_text(force, &what)?;
    let (t0, t1) = times
        .split_once('-')
        .ok_or_else(|| anyhow!("{what}: expected a time interval T0-T1"))?;
    let time = |t: &str| -> anyhow::Result<Real> {
        let x: Real = t
            .trim()
            .parse()
            .map_err(|_| anyhow!("{what}: `{t}` is not a time"))?;
        if !(x.is_finite() && x >= 0.0) {
            bail!("{what}: times must be finite and non-negative, got `{t}`");
        }
        Ok(x)
    };
    let (start, end) = (time(t0)?, time(t1)?);
    if end < start {
        bail!("{what}: the interval ends before it starts");
    }
    let f = source::frame_named(model, label, link)?;
    let frame = &model.frames()[f];
    if frame.parent_joint == 0 {
        bail!("{what}: `{link}` is fixed to the world; a push needs a moving link");
    }
    Ok(Push {
        joint: frame.parent_joint,
        point: frame.placement.translation,
        force,
        start,
        end,
    })
}

/// `CX,CY,CZ,HX,HY,HZ`: a static box by its center and half extents.
fn parse_box(text: &str) -> anyhow::Result<Obstacle> {
    let what = format!("--box `{text}`");
    let parts: Vec<&str> = text.split(',').collect();
    if parts.len() != 6 {
        bail!("{what}: expected CX,CY,CZ,HX,HY,HZ (center and half extents, m)");
    }
    let c = vec3_text(&parts[..3].join(","), &what)?;
    let h = vec3_text(&parts[3..].join(","), &what)?;
    if h.0.iter().any(|x| *x <= 0.0) {
        bail!("{what}: half extents must be positive");
    }
    Ok(Obstacle::Box {
        pose: Pose::new(Mat3::IDENTITY, c),
        half_extents: h,
    })
}

/// The link a collider was given on (else its joint's first body frame).
pub fn link_of<'a>(model: &'a Model, c: &kinetree::collision::Collider) -> &'a str {
    c.link
        .and_then(|f| model.frames().get(f))
        .or_else(|| {
            model
                .frames()
                .iter()
                .find(|f| f.parent_joint == c.joint && f.kind == FrameKind::Body)
        })
        .map_or(model.joints()[c.joint].name.as_str(), |f| f.name.as_str())
}

/// A BVH source in metres: the file's own units are rescaled by `--scale`,
/// or, for a figure taller than 3 units, to 1.7 m (with a warning).
fn bvh_in_metres(src: &mut Source, m: &ArgMatches) -> anyhow::Result<Option<(Bvh, Real)>> {
    let Some(b) = src.bvh.as_ref() else {
        return Ok(None);
    };
    let mut bvh = b.0.clone();
    let extent = bvh.rest_extent();
    let scale = match number(m, "scale", 1e-9, 1e9)? {
        Some(s) => s,
        None if extent > 3.0 => {
            let s = 1.7 / extent;
            eprintln!(
                "warning: {}: the skeleton is {extent:.1} units tall; taken as 1.7 m (scale {s:.5}); give --scale to choose",
                src.label
            );
            s
        }
        None => 1.0,
    };
    bvh.scale(scale);
    let skeleton = bvh
        .skeleton(1.0)
        .map_err(|e| anyhow!("{}: {e}", src.label))?;
    src.model = skeleton.model.clone();
    src.bvh = Some(Box::new((bvh.clone(), skeleton)));
    Ok(Some((bvh, scale)))
}

/// Shapes, masses, damping, gravity, obstacles and the start state from the
/// flags (`--q0` and `--v0` over a clip's state over the file's start).
pub fn prepare(m: &ArgMatches, src: &mut Source) -> anyhow::Result<ContactSetup> {
    let label = src.label.clone();
    let meshes = std::mem::take(&mut src.meshes);
    kinetree_formats::urdf::read_collision_meshes(
        &mut src.geometry,
        &mut src.collision_warnings,
        &meshes,
        &|name| kinetree_formats::urdf::read_urdf_file(&label, name),
    );
    for w in &src.collision_warnings {
        eprintln!("warning: {label}: {w}");
    }
    let bvh = bvh_in_metres(src, m)?;
    let mut model = src.model.clone();
    let ratio = number(m, "capsule-radius", 0.0, 10.0)?.unwrap_or(CAPSULE_RADIUS_RATIO);
    let density = number(m, "density", 1e-9, 1e9)?.unwrap_or(SHAPE_DENSITY);
    let mut geometry = src.geometry.clone();
    if geometry.colliders.is_empty() {
        geometry = bone_capsules(&model, ratio).map_err(|e| anyhow!("{label}: {e}"))?;
        eprintln!(
            "warning: {label}: no collision shapes; {} capsules along the bones (radius {ratio} × length)",
            geometry.colliders.len()
        );
    }
    let mut joint_damping = number(m, "joint-damping", 0.0, 1e9)?;
    if model.total_mass() <= 0.0 {
        model = with_collider_inertias(&model, &geometry, density)
            .map_err(|e| anyhow!("{label}: {e}"))?;
        eprintln!(
            "warning: {label}: no masses; the shapes are solids of {density} kg/m³ ({:.2} kg in all)",
            model.total_mass()
        );
    }
    let undamped = model.joints()[1..]
        .iter()
        .all(|j| j.kind == JointKind::Floating || j.damping == 0.0);
    if undamped && joint_damping.is_none() {
        // Light feet and fingers on free ball joints flop and spin without it.
        eprintln!(
            "warning: {label}: no joint damping; {DEFAULT_JOINT_DAMPING} N·m·s/rad taken (--joint-damping 0 for none)"
        );
        joint_damping = Some(DEFAULT_JOINT_DAMPING);
    }
    if let Some(d) = joint_damping {
        for j in 1..model.njoints() {
            let joint = &model.joints()[j];
            if joint.kind != JointKind::Floating {
                let friction = joint.friction;
                model
                    .set_damping_friction(j, d, friction)
                    .map_err(|e| anyhow!("--joint-damping: {e}"))?;
            }
        }
    }
    // BVH and glTF are y-up; robots and MJCF z-up.
    let y_up = src.y_up(m.get_one::<String>("up").map(String::as_str));
    let up = if y_up { Vec3::Y } else { Vec3::Z };
    model
        .set_gravity(up.scale(-model.gravity().norm()))
        .map_err(|e| anyhow!("{label}: {e}"))?;
    let mut obstacles = src.obstacles.clone();
    let has_plane = obstacles
        .iter()
        .any(|o| matches!(o, Obstacle::Plane { .. }));
    if m.get_flag("ground") && !has_plane {
        obstacles.push(Obstacle::Plane {
            normal: up,
            offset: 0.0,
        });
    }
    for b in m.get_many::<String>("box").into_iter().flatten() {
        obstacles.push(parse_box(b)?);
    }
    let defaults = ContactOptions::default();
    let options = ContactOptions {
        self_collision: m.get_flag("self-collision"),
        friction: number(m, "friction", 0.0, 1e3)?.unwrap_or(defaults.friction),
        restitution: number(m, "restitution", 0.0, 1.0)?.unwrap_or(defaults.restitution),
        ..defaults
    };
    let (mut q0, mut v0) = match (m.get_one::<f64>("from-clip"), &bvh) {
        (Some(&t), Some(_)) => {
            let (b, skeleton) = src.bvh.as_deref().ok_or_else(|| anyhow!("no BVH"))?;
            let clip = b.clip(skeleton).map_err(|e| anyhow!("{label}: {e}"))?;
            clip.state_at(&model, t, Interpolation::Linear, 1.0 / 120.0)
                .map_err(|e| anyhow!("{e}"))?
        }
        (Some(_), None) => bail!("--from-clip needs a BVH file as the model"),
        (None, _) => (src.start_q(None), vec![0.0; model.nv()]),
    };
    if let Some(v) = crate::batch::json_flag(m, "q0")? {
        q0 = q_from_json(&model, &v).map_err(|e| anyhow!("--q0: {e}"))?;
    }
    if let Some(v) = crate::batch::json_flag(m, "v0")? {
        v0 = v_from_json(&model, "v0", &v).map_err(|e| anyhow!("--v0: {e}"))?;
    }
    let drop = number(m, "drop", -1e6, 1e6)?;
    if let Some(h) = drop {
        let Some(root) = model
            .joints()
            .iter()
            .find(|j| j.kind == JointKind::Floating)
        else {
            bail!("--drop needs a floating base (--floating-base, or a free joint in the file)");
        };
        q0[root.idx_q + if y_up { 1 } else { 2 }] += h;
    }
    warn_if_starting_inside(&label, &model, &geometry, &obstacles, &q0, drop);
    Ok(ContactSetup {
        model,
        geometry,
        obstacles,
        options,
        q0,
        v0,
        bvh,
    })
}

/// Starting deeper than this (m) inside an obstacle is worth a warning: the
/// contact throws the model out at once, as a spring wound that far would.
const START_DEPTH_WARNING: Real = 0.01;
/// The clearance (m) the suggested `--drop` leaves under the deepest shape.
const DROP_CLEARANCE: Real = 0.01;

/// Says so when a shape starts inside an obstacle (a model standing with
/// its feet below the floor), and what `--drop` would start it clear.
fn warn_if_starting_inside(
    label: &str,
    model: &Model,
    geometry: &Geometry,
    obstacles: &[Obstacle],
    q0: &[Real],
    drop: Option<Real>,
) {
    if obstacles.is_empty() || geometry.colliders.is_empty() {
        return;
    }
    let mut data = kinetree::Data::new(model);
    if kinetree::kinematics::forward_kinematics(model, &mut data, q0).is_err() {
        return;
    }
    let mut detector = Detector::new(model, geometry, false);
    let mut contacts = Vec::new();
    detect_contacts(
        &mut detector,
        &data,
        geometry,
        obstacles,
        0.0,
        &mut contacts,
    );
    let Some(deepest) = contacts
        .iter()
        .filter(|c| matches!(c.other, Other::Obstacle(_)))
        .max_by(|a, b| a.depth.total_cmp(&b.depth))
    else {
        return;
    };
    // A NaN depth is not a reason to warn.
    if deepest.depth.is_nan() || deepest.depth <= START_DEPTH_WARNING {
        return;
    }
    let link = geometry
        .colliders
        .get(deepest.collider)
        .map_or("?", |c| link_of(model, c));
    let floating = model.joints().iter().any(|j| j.kind == JointKind::Floating);
    let hint = if floating {
        let clear = drop.unwrap_or(0.0) + deepest.depth + DROP_CLEARANCE;
        format!(
            "--drop {:.2} starts it clear",
            (clear * 100.0).ceil() / 100.0
        )
    } else {
        "a fixed base cannot be raised: move the obstacle or the pose".to_string()
    };
    eprintln!(
        "warning: {label}: `{link}` starts {:.3} m inside an obstacle and will be thrown out of it; {hint}",
        deepest.depth
    );
}

/// Adds the `--push` flags to `sim`, and leaves out the self-collision
/// pairs that overlap at the start.
pub fn add_pushes(m: &ArgMatches, sim: &mut Simulation, label: &str) -> anyhow::Result<()> {
    let model = sim.model();
    for p in m.get_many::<String>("push").into_iter().flatten() {
        sim.add_push(parse_push(model, label, p)?)
            .map_err(|e| anyhow!("--push `{p}`: {e}"))?;
    }
    if m.get_flag("self-collision") {
        // Shapes that overlap at the start (capsules meeting at a joint) are
        // meant to: they are not tested against each other.
        sim.drop_overlapping_pairs().map_err(|e| anyhow!("{e}"))?;
    }
    Ok(())
}

/// The contacts of the last step: `[{"link", "shape", "other", "point", "normal", "depth", "force"}]`.
pub fn contacts_json(sim: &Simulation) -> Value {
    let model = sim.model();
    let (Some(geometry), Some(options)) = (sim.geometry(), sim.contact_options()) else {
        return json!([]);
    };
    let slop = options.slop;
    let contacts: Vec<Value> = sim
        .contacts()
        .iter()
        .filter(|c| c.contact.depth > -slop || c.force.norm() > 0.0)
        .map(|c| {
            let k = &c.contact;
            let collider = &geometry.colliders[k.collider];
            let other = match k.other {
                Other::Collider(o) => {
                    let oc = &geometry.colliders[o];
                    json!({"link": link_of(model, oc), "shape": oc.name})
                }
                Other::Obstacle(o) => match sim.obstacles()[o] {
                    Obstacle::Plane { .. } => json!({"obstacle": o, "kind": "plane"}),
                    Obstacle::Box { .. } => json!({"obstacle": o, "kind": "box"}),
                },
            };
            json!({
                "link": link_of(model, collider),
                "shape": collider.name,
                "other": other,
                "point": k.point.0,
                "normal": k.normal.0,
                "depth": k.depth,
                "force": c.force.0,
            })
        })
        .collect();
    Value::Array(contacts)
}
