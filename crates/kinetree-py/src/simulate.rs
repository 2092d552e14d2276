//! `kinetree.simulate`: the model stepped forward in time under a
//! controller, with contacts against the ground and the file's obstacles
//! when asked; the states every `every` steps as arrays.

use kinetree::collision::{bone_capsules, with_collider_inertias, Obstacle, Other};
use kinetree::dynamics::simulation::{
    ContactOptions, Controller, GravityCompensation, Integrator, Passive, Pd, Simulation,
    SimulationOptions,
};
use kinetree::math::Vec3;
use numpy::ndarray::Array2;
use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::call::rows;
use crate::errors::{error, Kind};
use crate::model::PyModel;

/// Capsules along the bones of a model without collision shapes: radius
/// this share of the bone's length (as `kinetree simulate`).
const CAPSULE_RADIUS_RATIO: f64 = 0.15;
/// Density of the shapes that give a massless model its masses (kg/m³, water).
const SHAPE_DENSITY: f64 = 1000.0;
/// Joint damping (N·m·s/rad) for a model whose file states none, with
/// contacts: light feet and fingers on free ball joints flop and spin without it.
const DEFAULT_JOINT_DAMPING: f64 = 0.05;
/// Longest simulation in steps (a guard against a mistyped duration).
const MAX_STEPS: f64 = 1e8;

/// Steps the model from (q0, v0) (default: neutral, at rest) for
/// `duration` s at `dt`. `controller`: "passive", "gravity_compensation" or
/// "pd" (τ = kp (target ⊖ q) − kd v + g(q), `target` default q0; gains
/// per joint critically damped at `omega` rad/s from M(q0), as the CLI's,
/// or the same `kp` and `kd` on every joint when given). Without
/// contacts the integrator is RK4; with `contacts=True`, semi-implicit
/// Euler with the file's collision shapes (capsules along the bones where it
/// has none; joint damping 0.05 N·m·s/rad where it states none) against its
/// obstacles and, with `ground`, the plane through the origin facing up (+z,
/// or +y for BVH and glTF), as `kinetree simulate` does. Returns a dict of
/// `t` (K,), `q` (K, nq), `v` (K, nv), `energy` (K,) every `every` steps,
/// and with contacts `contact_step`, `contact_collider` (names),
/// `contact_point`, `contact_normal`, `contact_force` (M, 3) and
/// `contact_depth` of the recorded steps.
#[pyfunction]
#[pyo3(signature = (model, q0 = None, v0 = None, duration = 1.0, dt = 0.001, controller = "passive", target = None, omega = 10.0, kp = None, kd = None, contacts = false, ground = true, friction = None, restitution = None, every = 1))]
#[allow(clippy::too_many_arguments)]
pub fn simulate<'py>(
    py: Python<'py>,
    model: &PyModel,
    q0: Option<Bound<'py, PyAny>>,
    v0: Option<Bound<'py, PyAny>>,
    duration: f64,
    dt: f64,
    controller: &str,
    target: Option<Bound<'py, PyAny>>,
    omega: f64,
    kp: Option<f64>,
    kd: Option<f64>,
    contacts: bool,
    ground: bool,
    friction: Option<f64>,
    restitution: Option<f64>,
    every: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let mut m = (*model.inner).clone();
    let (nq, nv) = (m.nq(), m.nv());
    let one = |x: Option<Bound<'py, PyAny>>,
               size: usize,
               what: &str,
               size_name: &str|
     -> PyResult<Option<Vec<f64>>> {
        let Some(x) = x.filter(|x| !x.is_none()) else {
            return Ok(None);
        };
        let r = rows(&x, size, what, size_name)?;
        if !r.single {
            return Err(error(
                Kind::Input,
                format!("{what}: one state of shape ({size},)"),
            ));
        }
        Ok(Some(r.values().to_vec()))
    };
    let q0 =
        one(q0, nq, "q0", "nq")?.unwrap_or_else(|| kinetree::model::configuration::neutral(&m));
    let v0 = one(v0, nv, "v0", "nv")?.unwrap_or_else(|| vec![0.0; nv]);
    let target = one(target, nq, "target", "nq")?.unwrap_or_else(|| q0.clone());
    for (what, x) in [("duration", duration), ("dt", dt)] {
        if !(x.is_finite() && x > 0.0) {
            return Err(error(
                Kind::Input,
                format!("{what}={x}: expected a positive finite number"),
            ));
        }
    }
    for (what, x) in [
        ("omega", omega),
        ("kp", kp.unwrap_or(0.0)),
        ("kd", kd.unwrap_or(0.0)),
    ] {
        if !(x.is_finite() && x >= 0.0) {
            return Err(error(
                Kind::Input,
                format!("{what}={x}: expected a finite gain ≥ 0"),
            ));
        }
    }
    let steps = (duration / dt).round();
    if steps > MAX_STEPS {
        return Err(error(
            Kind::Input,
            format!("duration / dt = {steps} steps; at most {MAX_STEPS}"),
        ));
    }
    let steps = steps.max(1.0) as usize;
    let every = every.max(1);
    let scene = &model.scene;
    let up = if scene.y_up { Vec3::Y } else { Vec3::Z };
    // Where the file has no shapes, capsules along the bones; no masses, solids of water.
    let mut geometry = scene.geometry.clone();
    if contacts {
        if geometry.colliders.is_empty() {
            geometry = bone_capsules(&m, CAPSULE_RADIUS_RATIO)
                .map_err(|e| error(Kind::Input, e.to_string()))?;
        }
        if m.total_mass() <= 0.0 {
            m = with_collider_inertias(&m, &geometry, SHAPE_DENSITY)
                .map_err(|e| error(Kind::Input, e.to_string()))?;
        }
        m.set_gravity(up.scale(-m.gravity().norm()))
            .map_err(|e| error(Kind::Input, e.to_string()))?;
        let moving = |j: &kinetree::model::Joint| j.kind != kinetree::model::JointKind::Floating;
        if m.joints()[1..]
            .iter()
            .all(|j| !moving(j) || j.damping == 0.0)
        {
            for j in 1..m.njoints() {
                let joint = &m.joints()[j];
                if moving(joint) {
                    let friction = joint.friction;
                    m.set_damping_friction(j, DEFAULT_JOINT_DAMPING, friction)
                        .map_err(|e| error(Kind::Input, e.to_string()))?;
                }
            }
        }
    }
    let mut pd;
    let mut passive = Passive;
    let mut compensation = GravityCompensation;
    let control: &mut dyn Controller = match controller {
        "passive" => &mut passive,
        "gravity_compensation" => &mut compensation,
        "pd" => {
            pd = match (kp, kd) {
                (None, None) => Pd::critically_damped(&m, &q0, target, omega, true)
                    .map_err(|e| error(Kind::Input, e.to_string()))?,
                (kp, kd) => {
                    let kp = kp.unwrap_or(0.0);
                    Pd::new(&m, target, kp, kd.unwrap_or(2.0 * kp.sqrt()), true)
                }
            };
            &mut pd
        }
        other => {
            return Err(error(
                Kind::Input,
                format!(
                "controller {other:?}: expected \"passive\", \"gravity_compensation\" or \"pd\""
            ),
            ))
        }
    };
    let options = if contacts {
        SimulationOptions::semi_implicit_euler(dt)
    } else {
        SimulationOptions {
            dt,
            integrator: Integrator::Rk4,
            ..SimulationOptions::default()
        }
    };
    let mut sim =
        Simulation::new(&m, options, q0, v0).map_err(|e| error(Kind::Input, e.to_string()))?;
    let colliders: Vec<String> = geometry.colliders.iter().map(|c| c.name.clone()).collect();
    if contacts {
        let mut obstacles = scene.obstacles.clone();
        if ground
            && !obstacles
                .iter()
                .any(|o| matches!(o, Obstacle::Plane { .. }))
        {
            obstacles.push(Obstacle::Plane {
                normal: up,
                offset: 0.0,
            });
        }
        let defaults = ContactOptions::default();
        let options = ContactOptions {
            friction: friction.unwrap_or(defaults.friction),
            restitution: restitution.unwrap_or(defaults.restitution),
            ..defaults
        };
        sim = sim
            .with_contacts(geometry, obstacles, options)
            .map_err(|e| error(Kind::Input, e.to_string()))?;
    }
    let records = steps / every + 1;
    let (mut t, mut qs, mut vs, mut energy) = (
        Vec::with_capacity(records),
        Vec::with_capacity(records * nq),
        Vec::with_capacity(records * nv),
        Vec::with_capacity(records),
    );
    let mut contact = Contacts::default();
    let mut record = |sim: &mut Simulation<'_>, step: usize| -> PyResult<()> {
        t.push(sim.t());
        qs.extend_from_slice(sim.q());
        vs.extend_from_slice(sim.v());
        energy.push(
            sim.energy()
                .map_err(|e| error(Kind::Computation, e.to_string()))?,
        );
        for c in sim.contacts() {
            contact.step.push(step as u64);
            contact.collider.push(
                colliders
                    .get(c.contact.collider)
                    .cloned()
                    .unwrap_or_default(),
            );
            contact.other.push(match c.contact.other {
                Other::Collider(k) => colliders.get(k).cloned().unwrap_or_default(),
                Other::Obstacle(k) => format!("obstacle {k}"),
            });
            contact.point.extend(c.contact.point.0);
            contact.normal.extend(c.contact.normal.0);
            contact.force.extend(c.force.0);
            contact.depth.push(c.contact.depth);
        }
        Ok(())
    };
    record(&mut sim, 0)?;
    for step in 1..=steps {
        sim.step(control)
            .map_err(|e| error(Kind::Computation, format!("t = {:.6} s: {e}", sim.t())))?;
        if step % every == 0 {
            record(&mut sim, step)?;
        }
    }
    let out = PyDict::new(py);
    let table = |values: Vec<f64>, width: usize| {
        Array2::from_shape_vec((values.len() / width.max(1), width), values)
            .map_err(|e| error(Kind::Computation, e.to_string()))
    };
    out.set_item("t", t.into_pyarray(py))?;
    out.set_item("q", table(qs, nq)?.into_pyarray(py))?;
    out.set_item("v", table(vs, nv)?.into_pyarray(py))?;
    out.set_item("energy", energy.into_pyarray(py))?;
    if contacts {
        out.set_item("contact_step", contact.step.into_pyarray(py))?;
        out.set_item("contact_collider", contact.collider)?;
        out.set_item("contact_other", contact.other)?;
        out.set_item("contact_point", table(contact.point, 3)?.into_pyarray(py))?;
        out.set_item("contact_normal", table(contact.normal, 3)?.into_pyarray(py))?;
        out.set_item("contact_force", table(contact.force, 3)?.into_pyarray(py))?;
        out.set_item("contact_depth", contact.depth.into_pyarray(py))?;
    }
    Ok(out)
}

/// The recorded steps' contacts, field by field.
#[derive(Default)]
struct Contacts {
    step: Vec<u64>,
    collider: Vec<String>,
    other: Vec<String>,
    point: Vec<f64>,
    normal: Vec<f64>,
    force: Vec<f64>,
    depth: Vec<f64>,
}
