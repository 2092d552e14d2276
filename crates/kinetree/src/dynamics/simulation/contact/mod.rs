//! The step with contacts: time stepping on velocities with impulses.
//!
//! Each step (semi-implicit Euler):
//! 1. the controller's torques at `(t, q, v)`; contacts at `q` (shapes
//!    within `margin` of touching count, so an approach is stopped at the
//!    surface instead of one step inside it: a speculative contact allows
//!    the closing speed `gap / dt` and no more);
//! 2. the free velocity `v* = v + dt M̃⁻¹ (τ - c - B v)` under gravity, the
//!    controller and pushes, with joint damping `B` taken implicitly
//!    (`M̃ = M + dt B`, as MuJoCo does), so that light bodies on damped
//!    joints stay stable; ABA when nothing is damped or constrained;
//! 3. impulses `λ` with `v⁺ = v* + M⁻¹ Jᵀ λ` such that every contact's normal
//!    speed is at least its target (0, the restitution bounce `e·u`, or a
//!    slow push-out of the depth beyond `slop`), the normal impulse is
//!    non-negative and complementary to that speed, and the friction impulse
//!    lies in the Coulomb disc `|λ_t| ≤ μ λ_n` opposing the sliding.
//!    Joint limits are one-sided rows of the same kind, joint dry friction a
//!    row bounded by `dt · friction` on each side (`rows`). Solved by
//!    projected Gauss–Seidel on `A = J M̃⁻¹ Jᵀ`, worked in velocity space with
//!    the tree-sparse factor of `M̃`, warm-started from the last step's
//!    impulses (`solver`);
//! 4. `q ← q ⊕ dt v⁺`.
//!
//! Each Gauss–Seidel update minimises the kinetic energy of `v⁺` over one
//! impulse within its bounds, so without push-out and bounce the impulses
//! never add energy; the push-out adds at most `m g` times the depth beyond
//! `slop` that it removes.

mod rows;
mod solver;

use super::controller::Controller;
use super::smooth::scalar_joints;
use super::{Core, SimulationError};
use crate::collision::{detect_contacts, Contact, Detector, Geometry, Obstacle, Other};
use crate::dynamics::DynamicsError;
use crate::dynamics::{aba, crba, mass_matrix_factor, mass_matrix_solve, nonlinear_effects};
use crate::kinematics::{for_each_point_column, forward_kinematics};
use crate::math::{Real, Vec3};
use crate::model::{configuration, JointId, Model};

use rows::point_row;

/// How contacts behave. The time step, joint limits, damping and friction
/// are the simulation's ([`super::SimulationOptions`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactOptions {
    /// Coulomb friction coefficient μ (≥ 0) between shapes. Default 0.8.
    pub friction: Real,
    /// Coefficient of restitution e in [0, 1]: the ratio of separating to
    /// approaching normal speed at an impact. Default 0.
    pub restitution: Real,
    /// Impacts slower than this (m/s) do not bounce, so that resting
    /// contacts rest. Default 0.2.
    pub bounce_velocity: Real,
    /// Penetration (m) left alone; deeper is pushed out. Default 5e-4.
    pub slop: Real,
    /// Fraction of the depth beyond `slop` removed per step. Default 0.2.
    pub correction: Real,
    /// Gaps (m) below which a pair is a (speculative) contact. Default 0.02.
    pub margin: Real,
    /// Test the model's links against each other. Default false.
    pub self_collision: bool,
    /// Gauss–Seidel sweeps at most. Default 100.
    pub iterations: usize,
    /// The impulse change (relative to the largest impulse) that ends the
    /// sweeps. Default 1e-5.
    pub tolerance: Real,
}

impl Default for ContactOptions {
    fn default() -> Self {
        ContactOptions {
            friction: 0.8,
            restitution: 0.0,
            bounce_velocity: 0.2,
            slop: 5e-4,
            correction: 0.2,
            margin: 0.02,
            self_collision: false,
            iterations: 100,
            tolerance: 1e-5,
        }
    }
}

impl ContactOptions {
    fn check(&self) -> Result<(), SimulationError> {
        let o = self;
        for (name, value, lo, hi) in [
            ("friction", o.friction, 0.0, Real::INFINITY),
            ("restitution", o.restitution, 0.0, 1.0),
            ("bounce_velocity", o.bounce_velocity, 0.0, Real::INFINITY),
            ("slop", o.slop, 0.0, Real::INFINITY),
            ("correction", o.correction, 0.0, 1.0),
            ("margin", o.margin, 0.0, Real::INFINITY),
            ("tolerance", o.tolerance, 0.0, Real::INFINITY),
        ] {
            if !(value.is_finite() && value >= lo && value <= hi) {
                return Err(SimulationError::Option {
                    name,
                    value,
                    lower: lo,
                    upper: hi,
                });
            }
        }
        Ok(())
    }
}

/// A force on a point of a body from `start` to `end`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Push {
    /// The body's joint (not the universe).
    pub joint: JointId,
    /// The point, in the joint's frame (m).
    pub point: Vec3,
    /// The force (N, world axes).
    pub force: Vec3,
    /// When it starts and ends (s); it acts for `start ≤ t < end`.
    pub start: Real,
    /// See `start`.
    pub end: Real,
}

/// A contact of the last step and the force it exerted.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactForce {
    /// Where and between what.
    pub contact: Contact,
    /// The force (N, world axes) on `contact.collider`, normal and friction together.
    pub force: Vec3,
}

/// One constraint row: `J v⁺ ≥ target` with `λ ≥ 0`, a friction row of a
/// contact, or a joint's dry friction.
#[derive(Clone, Copy, Debug)]
struct Row {
    target: Real,
    /// Friction rows follow their normal row: Some(index of the normal row).
    friction_of: Option<usize>,
    /// What the row holds.
    source: Source,
    /// Its entries of `v` that can be non-zero: `paths[path.0..path.1]`,
    /// ascending, closed under `Model::dof_parent` (the supports of its bodies).
    path: (usize, usize),
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Source {
    /// A contact's index.
    Contact(usize),
    /// The entry of `v` and the side (+1 lower, -1 upper).
    Limit(usize, i8),
    /// The entry of `v` of a joint with dry friction, and the impulse's bound.
    JointFriction(usize, Real),
}

/// An impulse of the last step, kept to start the next step's solve from.
#[derive(Clone, Copy, Debug)]
enum Previous {
    Contact {
        collider: usize,
        other: Other,
        point: Vec3,
        impulse: Vec3,
    },
    Limit(usize, i8, Real),
    JointFriction(usize, Real),
}

/// The shapes, obstacles and pushes of a simulation with contacts, and the
/// scratch to step without allocating once the contact count has peaked.
pub(super) struct ContactStage {
    pub(super) geometry: Geometry,
    pub(super) obstacles: Vec<Obstacle>,
    pub(super) options: ContactOptions,
    pub(super) pushes: Vec<Push>,
    /// Work (J) the pushes have done so far.
    pub(super) push_work: Real,
    /// Gauss–Seidel sweeps of the last step (0 without constraints).
    pub(super) sweeps: usize,
    pub(super) detector: Detector,
    contacts: Vec<Contact>,
    pub(super) forces: Vec<ContactForce>,
    rows: Vec<Row>,
    paths: Vec<usize>,
    previous: Vec<Previous>,
    jac: Vec<Real>,
    /// `Z = D^(-1/2) L⁻ᵀ Jᵀ`, row by row (nv each).
    minv_jt: Vec<Real>,
    diagonal: Vec<Real>,
    coupling: Vec<Real>,
    /// `D^(-1/2)` of the factor, per entry of `v`.
    inv_sqrt_d: Vec<Real>,
    ends: Vec<usize>,
    lambda: Vec<Real>,
    free_speed: Vec<Real>,
    v_free: Vec<Real>,
    step: Vec<Real>,
    q_next: Vec<Real>,
}

impl ContactStage {
    /// Checks the shapes, obstacles and options against `model`.
    pub(super) fn new(
        model: &Model,
        geometry: Geometry,
        obstacles: Vec<Obstacle>,
        options: ContactOptions,
    ) -> Result<ContactStage, SimulationError> {
        options.check()?;
        geometry.check(model).map_err(SimulationError::Geometry)?;
        for (index, o) in obstacles.iter().enumerate() {
            let ok = match o {
                Obstacle::Plane { normal, offset } => {
                    (normal.norm() - 1.0).abs() < UNIT_NORMAL_TOLERANCE && offset.is_finite()
                }
                Obstacle::Box { pose, half_extents } => {
                    pose.translation.is_finite()
                        && pose.rotation.is_finite()
                        && half_extents.0.iter().all(|h| h.is_finite() && *h > 0.0)
                }
            };
            if !ok {
                return Err(SimulationError::Obstacle { index });
            }
        }
        let detector = Detector::new(model, &geometry, options.self_collision);
        let z = || vec![0.0; model.nv];
        Ok(ContactStage {
            geometry,
            obstacles,
            options,
            pushes: Vec::new(),
            push_work: 0.0,
            sweeps: 0,
            detector,
            contacts: Vec::new(),
            forces: Vec::new(),
            rows: Vec::new(),
            paths: Vec::new(),
            previous: Vec::new(),
            jac: Vec::new(),
            minv_jt: Vec::new(),
            diagonal: Vec::new(),
            coupling: Vec::new(),
            inv_sqrt_d: z(),
            ends: Vec::new(),
            lambda: Vec::new(),
            free_speed: Vec::new(),
            v_free: z(),
            step: z(),
            q_next: vec![0.0; model.nq],
        })
    }

    /// Advances `core` by one step (see the module's notes).
    pub(super) fn advance(
        &mut self,
        core: &mut Core,
        controller: &mut dyn Controller,
    ) -> Result<(), DynamicsError> {
        let model = core.model;
        let o = self.options;
        let dt = core.options.dt;
        let nv = model.nv;
        // The controller first: it may use `data`, which then holds the poses at `q`.
        controller.torque(
            model,
            &mut core.data,
            core.t,
            &core.q,
            &core.v,
            &mut core.tau,
        );
        forward_kinematics(model, &mut core.data, &core.q)?;
        detect_contacts(
            &mut self.detector,
            &core.data,
            &self.geometry,
            &self.obstacles,
            o.margin,
            &mut self.contacts,
        );
        self.applied_torque(core);
        if self.contacts.is_empty() && !core.damped() && !self.near_limit(core) && !rubbing(core) {
            let a = aba(model, &mut core.data, &core.q, &core.v, &core.tau, None)?;
            for ((free, v), a) in self.v_free.iter_mut().zip(&core.v).zip(a) {
                *free = v + dt * a;
            }
        } else {
            // The impulses need M̃'s factor: with it, M̃⁻¹ (τ - c - B v) is cheaper than ABA.
            crba(model, &mut core.data, &core.q)?;
            for (k, b) in core.damping.iter().enumerate() {
                core.data.mass_matrix[k * nv + k] += dt * b;
            }
            mass_matrix_factor(model, &mut core.data)?;
            let c = nonlinear_effects(model, &mut core.data, &core.q, &core.v)?;
            for ((free, tau), c) in self.v_free.iter_mut().zip(&core.tau).zip(c) {
                *free = tau - c;
            }
            mass_matrix_solve(model, &core.data, &mut self.v_free)?;
            for (free, v) in self.v_free.iter_mut().zip(&core.v) {
                *free = v + dt * *free;
            }
        }
        self.build_rows(core);
        core.v.copy_from_slice(&self.v_free);
        if !self.rows.is_empty() {
            self.solve_impulses(core)?;
        }
        self.record_push_work(core);
        for i in 0..nv {
            self.step[i] = dt * core.v[i];
        }
        configuration::integrate(model, &core.q, &self.step, &mut self.q_next)?;
        std::mem::swap(&mut core.q, &mut self.q_next);
        Ok(())
    }

    /// Adds the pushes (`Jᵀ F`) and the damping torque `-B v` to `tau`, from the poses in `data`.
    fn applied_torque(&mut self, core: &mut Core) {
        let model = core.model;
        for p in &self.pushes {
            if core.t < p.start || core.t >= p.end {
                continue;
            }
            let point = core.data.world_from_joint[p.joint].transform_point(p.point);
            point_row(
                model,
                &core.data,
                p.joint,
                point,
                p.force,
                1.0,
                &mut core.tau,
            );
        }
        for (t, (b, v)) in core.tau.iter_mut().zip(core.damping.iter().zip(&core.v)) {
            *t -= b * v;
        }
    }

    /// Adds the pushes' work over the step to `push_work`.
    fn record_push_work(&mut self, core: &mut Core) {
        let dt = core.options.dt;
        for p in &self.pushes {
            if core.t < p.start || core.t >= p.end {
                continue;
            }
            let point = core.data.world_from_joint[p.joint].transform_point(p.point);
            let mut work = 0.0;
            // F · (J v), one column at a time.
            for_each_point_column(core.model, &core.data, p.joint, point, |iv, col, _| {
                work += p.force.dot(col) * core.v[iv];
            });
            self.push_work += work * dt;
        }
    }
}

/// How far from 1 a plane's normal's length may be.
const UNIT_NORMAL_TOLERANCE: Real = 1e-9;

/// Whether some joint's dry friction takes part in the step.
fn rubbing(core: &Core) -> bool {
    core.options.joint_friction && scalar_joints(core.model).any(|j| j.friction > 0.0)
}
