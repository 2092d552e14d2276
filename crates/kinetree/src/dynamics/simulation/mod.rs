//! Simulation over time: one stepper with optional stages.
//!
//! A [`Simulation`] integrates forward dynamics on the configuration space
//! itself (quaternions stay unit), driven by a [`Controller`] (passive,
//! gravity compensation, PD, a torque schedule or any closure) in every
//! mode. Its [`SimulationOptions`] switch each joint's viscous damping, dry
//! friction and position limits on or off; they mean the same with or
//! without contacts:
//!
//! - **without contacts** (`smooth`): the smooth dynamics by semi-implicit
//!   Euler or RK4, then damping, friction and limits implicitly over the step;
//! - **with contacts** ([`Simulation::with_contacts`], [`contact`]): a
//!   semi-implicit Euler step on velocities, with contacts, limits and dry
//!   friction as impulses and damping implicit in the mass matrix. RK4 is
//!   refused there: impulses change the velocity within a step, which a
//!   higher-order method cannot integrate.
//!
//! `dt` is the simulation's one time step; `t = steps · dt`, computed so that
//! rounding does not accumulate.
//!
//! # Limitations
//! Dry friction and position limits act on one-coordinate joints (hinges,
//! sliders); a ball joint is damped but not limited. Contacts are rigid
//! (velocity-level impulses with a slow push-out of penetration, no
//! compliance) between the collision shapes of [`crate::collision`]; there
//! are no actuator limits beyond what a controller applies.

pub mod contact;
mod controller;
mod smooth;

use std::fmt;

pub use contact::{ContactForce, ContactOptions, Push};
pub use controller::{Controller, GravityCompensation, Passive, Pd, TorqueSchedule};

use super::{kinetic_energy, potential_energy, DynamicsError};
use crate::collision::{Geometry, GeometryError, Obstacle};
use crate::data::Data;
use crate::kinematics::forward_kinematics;
use crate::math::{DimError, Real};
use crate::model::{JointKind, Model};
use contact::ContactStage;
use smooth::SmoothStage;

/// How to advance one step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Integrator {
    /// `v ← v + dt a(q, v)`, then `q ← q ⊕ dt v`: first order, symplectic, cheap.
    SemiImplicitEuler,
    /// Classical fourth-order Runge–Kutta, with increments taken in the tangent
    /// space and applied by `integrate` (exact on vector-space joints).
    /// Without contacts only.
    Rk4,
}

impl Integrator {
    /// `semi-implicit-euler` (or `euler`) and `rk4`, as the CLI names them.
    pub fn from_name(s: &str) -> Option<Integrator> {
        match s {
            "semi-implicit-euler" | "euler" => Some(Integrator::SemiImplicitEuler),
            "rk4" => Some(Integrator::Rk4),
            _ => None,
        }
    }
}

/// The time step, the integrator and which passive joint effects apply.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimulationOptions {
    /// Time step (s), finite and positive. Default 1e-3.
    pub dt: Real,
    /// Default [`Integrator::Rk4`]; contacts need [`Integrator::SemiImplicitEuler`].
    pub integrator: Integrator,
    /// Each joint's viscous damping (`Joint::damping`, on every entry of
    /// `v` of the joint but a floating base's), implicit where it is stiff.
    /// Default true.
    pub joint_damping: bool,
    /// Each 1-DOF joint's dry friction (`Joint::friction`): an impulse that
    /// stops the joint if at most `dt · friction` can, else one of that size.
    /// Default true.
    pub joint_friction: bool,
    /// Hold 1-DOF joints within their position limits (hard, inelastic
    /// stops). Default true.
    pub joint_limits: bool,
}

impl SimulationOptions {
    /// Semi-implicit Euler at `dt`, every passive effect on: what contacts need.
    pub fn semi_implicit_euler(dt: Real) -> SimulationOptions {
        SimulationOptions {
            dt,
            integrator: Integrator::SemiImplicitEuler,
            ..Default::default()
        }
    }
}

impl Default for SimulationOptions {
    fn default() -> Self {
        SimulationOptions {
            dt: 1e-3,
            integrator: Integrator::Rk4,
            joint_damping: true,
            joint_friction: true,
            joint_limits: true,
        }
    }
}

/// Speeds above this (m/s or rad/s) are no motion a body makes: the
/// simulation has run away (said before a factorization fails on its numbers).
const RUNAWAY_SPEED: Real = 1e5;

/// Why a simulation could not be set up.
#[derive(Clone, Debug, PartialEq)]
pub enum SimulationError {
    /// A start state or a vector has the wrong size.
    Dim(DimError),
    /// An entry of the start state is not finite.
    NotFinite {
        /// `q0` or `v0`.
        what: &'static str,
        /// The entry.
        index: usize,
    },
    /// The time step is not finite and positive.
    TimeStep(Real),
    /// An option is outside its range.
    Option {
        /// The option's field name.
        name: &'static str,
        /// What it was.
        value: Real,
        /// Its allowed range, inclusive.
        lower: Real,
        /// See `lower`.
        upper: Real,
    },
    /// Contacts asked for with an integrator that cannot take impulses.
    IntegratorWithContacts(Integrator),
    /// The collision shapes do not fit the model.
    Geometry(GeometryError),
    /// An obstacle is malformed: a plane needs a unit normal and a finite
    /// offset, a box a finite pose and positive half extents.
    Obstacle {
        /// Its index in the obstacles given.
        index: usize,
    },
    /// A push is on the universe or a joint the model lacks.
    PushJoint(usize),
    /// A push's point, force or times are not finite, or it ends before it starts.
    PushValues,
    /// The call needs contacts, and the simulation has none.
    NoContacts,
}

impl fmt::Display for SimulationError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SimulationError::Dim(e) => e.fmt(f),
            SimulationError::NotFinite { what, index } => {
                write!(f, "{what}[{index}] is not a finite number")
            }
            SimulationError::TimeStep(dt) => {
                write!(f, "the time step dt must be finite and positive, got {dt}")
            }
            SimulationError::Option {
                name,
                value,
                lower,
                upper,
            } => write!(
                f,
                "the {name} must be finite and within [{lower}, {upper}], got {value}"
            ),
            SimulationError::IntegratorWithContacts(i) => write!(
                f,
                "contacts need the semi-implicit Euler integrator (impulses change velocities within a step), got {i:?}"
            ),
            SimulationError::Geometry(e) => e.fmt(f),
            SimulationError::Obstacle { index } => write!(
                f,
                "obstacle {index}: a plane needs a unit normal and a finite offset, a box a finite pose and positive half extents"
            ),
            SimulationError::PushJoint(j) => {
                write!(f, "a push needs a moving joint of the model, got joint {j}")
            }
            SimulationError::PushValues => f.write_str(
                "a push needs a finite point and force and a time interval start ≤ end",
            ),
            SimulationError::NoContacts => {
                f.write_str("the simulation has no contacts (see Simulation::with_contacts)")
            }
        }
    }
}

impl std::error::Error for SimulationError {}

impl From<DimError> for SimulationError {
    fn from(e: DimError) -> Self {
        SimulationError::Dim(e)
    }
}

/// The state and what every stage shares.
pub(crate) struct Core<'m> {
    model: &'m Model,
    options: SimulationOptions,
    t: Real,
    steps: u64,
    q: Vec<Real>,
    v: Vec<Real>,
    data: Data,
    /// The controller's torques (and, with contacts, the pushes).
    tau: Vec<Real>,
    /// `B`: each entry of `v`'s viscous damping, 0 where off.
    damping: Vec<Real>,
}

impl Core<'_> {
    fn damped(&self) -> bool {
        self.damping.iter().any(|b| *b > 0.0)
    }
}

enum Stage {
    Smooth(Box<SmoothStage>),
    Contact(Box<ContactStage>),
}

/// A running simulation: the state `(t, q, v)` and the scratch to advance it
/// without allocating.
pub struct Simulation<'m> {
    core: Core<'m>,
    stage: Stage,
}

impl<'m> Simulation<'m> {
    /// Starts at `(q0, v0)` at time 0, without contacts.
    ///
    /// # Errors
    /// Wrong sizes, entries that are not finite, or a time step that is not
    /// finite and positive.
    pub fn new(
        model: &'m Model,
        options: SimulationOptions,
        q0: Vec<Real>,
        v0: Vec<Real>,
    ) -> Result<Self, SimulationError> {
        model.check_q(&q0)?;
        model.check_v("v0", &v0)?;
        for (what, x) in [("q0", &q0), ("v0", &v0)] {
            if let Some(index) = x.iter().position(|x| !x.is_finite()) {
                return Err(SimulationError::NotFinite { what, index });
            }
        }
        if !(options.dt.is_finite() && options.dt > 0.0) {
            return Err(SimulationError::TimeStep(options.dt));
        }
        let mut damping = vec![0.0; model.nv];
        if options.joint_damping {
            for j in &model.joints[1..] {
                if j.kind != JointKind::Floating && j.damping.is_finite() {
                    damping[j.idx_v..j.idx_v + j.nv]
                        .iter_mut()
                        .for_each(|b| *b = j.damping.max(0.0));
                }
            }
        }
        let core = Core {
            model,
            options,
            t: 0.0,
            steps: 0,
            q: q0,
            v: v0,
            data: Data::new(model),
            tau: vec![0.0; model.nv],
            damping,
        };
        let stage = Stage::Smooth(Box::new(SmoothStage::new(&core)?));
        Ok(Simulation { core, stage })
    }

    /// The same simulation with contacts between the model's collision
    /// shapes (`geometry`) and static `obstacles`.
    ///
    /// # Errors
    /// An option out of range, shapes that do not fit the model, a
    /// malformed obstacle, or [`Integrator::Rk4`].
    pub fn with_contacts(
        mut self,
        geometry: Geometry,
        obstacles: Vec<Obstacle>,
        options: ContactOptions,
    ) -> Result<Self, SimulationError> {
        if self.core.options.integrator != Integrator::SemiImplicitEuler {
            return Err(SimulationError::IntegratorWithContacts(
                self.core.options.integrator,
            ));
        }
        let stage = ContactStage::new(self.core.model, geometry, obstacles, options)?;
        self.stage = Stage::Contact(Box::new(stage));
        Ok(self)
    }

    /// Advances by `options.dt`, with the controller's torques.
    ///
    /// # Errors
    /// [`DynamicsError::Dim`] when `q` or `v` were given another size;
    /// [`DynamicsError::Diverged`] when the state stops being finite or runs
    /// away (a singular matrix met on the way there is said as divergence
    /// too); a singular model at the first step as [`DynamicsError::Singular`].
    pub fn step(&mut self, controller: &mut dyn Controller) -> Result<(), DynamicsError> {
        let started = self.core.steps > 0;
        let result = match &mut self.stage {
            Stage::Smooth(s) => s.advance(&mut self.core, controller),
            Stage::Contact(c) => c.advance(&mut self.core, controller),
        };
        match result {
            Err(DynamicsError::Singular { .. }) if started => {
                return Err(DynamicsError::Diverged { t: self.core.t })
            }
            Err(e) => return Err(e),
            Ok(()) => {}
        }
        let core = &mut self.core;
        core.steps += 1;
        core.t = core.steps as Real * core.options.dt;
        let finite = core.q.iter().all(|x| x.is_finite())
            && core
                .v
                .iter()
                .all(|x| x.is_finite() && x.abs() < RUNAWAY_SPEED);
        if !finite {
            return Err(DynamicsError::Diverged { t: core.t });
        }
        Ok(())
    }

    /// The model simulated.
    pub fn model(&self) -> &'m Model {
        self.core.model
    }

    /// The options it was started with.
    pub fn options(&self) -> &SimulationOptions {
        &self.core.options
    }

    /// The time (s).
    pub fn t(&self) -> Real {
        self.core.t
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.core.steps
    }

    /// The configuration (nq).
    pub fn q(&self) -> &[Real] {
        &self.core.q
    }

    /// The velocity (nv).
    pub fn v(&self) -> &[Real] {
        &self.core.v
    }

    /// Replaces the state, keeping the time.
    ///
    /// # Errors
    /// Wrong sizes or entries that are not finite; the state is then unchanged.
    pub fn set_state(&mut self, q: &[Real], v: &[Real]) -> Result<(), SimulationError> {
        let model = self.core.model;
        model.check_q(q)?;
        model.check_v("v", v)?;
        for (what, x) in [("q", q), ("v", v)] {
            if let Some(index) = x.iter().position(|x| !x.is_finite()) {
                return Err(SimulationError::NotFinite { what, index });
            }
        }
        self.core.q.copy_from_slice(q);
        self.core.v.copy_from_slice(v);
        Ok(())
    }

    /// The workspace, e.g. to evaluate the poses of the current state.
    pub fn data(&mut self) -> &mut Data {
        &mut self.core.data
    }

    /// Kinetic energy (J) at the current state.
    ///
    /// # Errors
    /// Never for a simulation's own state (its sizes are the model's).
    pub fn kinetic_energy(&mut self) -> Result<Real, DimError> {
        let c = &mut self.core;
        kinetic_energy(c.model, &mut c.data, &c.q, &c.v)
    }

    /// Potential energy in gravity (J) at the current state.
    ///
    /// # Errors
    /// Never for a simulation's own state (its sizes are the model's).
    pub fn potential_energy(&mut self) -> Result<Real, DimError> {
        let c = &mut self.core;
        potential_energy(c.model, &mut c.data, &c.q)
    }

    /// Total mechanical energy (kinetic + potential, J) at the current state.
    ///
    /// # Errors
    /// Never for a simulation's own state (its sizes are the model's).
    pub fn energy(&mut self) -> Result<Real, DimError> {
        Ok(self.kinetic_energy()? + self.potential_energy()?)
    }

    fn contact_stage(&self) -> Option<&ContactStage> {
        match &self.stage {
            Stage::Contact(c) => Some(c),
            Stage::Smooth(_) => None,
        }
    }

    /// Adds a push after checking it.
    ///
    /// # Errors
    /// A push on the universe or a joint the model lacks, values that are
    /// not finite, or a simulation without contacts.
    pub fn add_push(&mut self, push: Push) -> Result<(), SimulationError> {
        let njoints = self.core.model.njoints();
        let Stage::Contact(c) = &mut self.stage else {
            return Err(SimulationError::NoContacts);
        };
        if push.joint == 0 || push.joint >= njoints {
            return Err(SimulationError::PushJoint(push.joint));
        }
        let finite = push.point.is_finite()
            && push.force.is_finite()
            && push.start.is_finite()
            && push.end.is_finite();
        if !(finite && push.start <= push.end) {
            return Err(SimulationError::PushValues);
        }
        c.pushes.push(push);
        Ok(())
    }

    /// Leaves out the self-collision pairs that overlap at the current `q`
    /// (capsules meeting at a joint are meant to).
    ///
    /// # Errors
    /// A simulation without contacts.
    pub fn drop_overlapping_pairs(&mut self) -> Result<(), SimulationError> {
        let Stage::Contact(c) = &mut self.stage else {
            return Err(SimulationError::NoContacts);
        };
        let core = &mut self.core;
        forward_kinematics(core.model, &mut core.data, &core.q)?;
        c.detector.drop_overlapping(&core.data, &c.geometry);
        Ok(())
    }

    /// The self-collision pairs tested (0 without contacts).
    pub fn pair_count(&self) -> usize {
        self.contact_stage().map_or(0, |c| c.detector.pairs.len())
    }

    /// The contacts of the last step with their forces (none without contacts).
    pub fn contacts(&self) -> &[ContactForce] {
        self.contact_stage().map_or(&[], |c| &c.forces)
    }

    /// The contact options, when the simulation has contacts.
    pub fn contact_options(&self) -> Option<&ContactOptions> {
        self.contact_stage().map(|c| &c.options)
    }

    /// The collision shapes, when the simulation has contacts.
    pub fn geometry(&self) -> Option<&Geometry> {
        self.contact_stage().map(|c| &c.geometry)
    }

    /// The obstacles (none without contacts).
    pub fn obstacles(&self) -> &[Obstacle] {
        self.contact_stage().map_or(&[], |c| &c.obstacles)
    }

    /// Work (J) the pushes have done so far.
    pub fn push_work(&self) -> Real {
        self.contact_stage().map_or(0.0, |c| c.push_work)
    }

    /// Gauss–Seidel sweeps of the last step (0 without constraints).
    pub fn sweeps(&self) -> usize {
        self.contact_stage().map_or(0, |c| c.sweeps)
    }
}
