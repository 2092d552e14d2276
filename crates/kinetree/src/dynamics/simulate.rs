//! Simulation over time: forward dynamics integrated on the configuration
//! space itself (quaternions stay unit), with joint damping, friction and
//! soft joint limits, driven by a [`Controller`].
//!
//! The passive joint effects are the stiff part: a light finger with a
//! limit spring of 10⁴ N/m, or dry friction, has time constants far below a
//! millisecond, and integrated explicitly they gain energy until the run
//! blows up. So each step integrates the smooth dynamics (gravity,
//! Coriolis, the controller) with the chosen integrator, then applies the
//! passive effects implicitly over the step: viscous damping by one linear
//! solve with the mass matrix, `(M + dt D) v⁺ = M v`, then joint limits as
//! hard, inelastic constraints (the step ends on the limit, not past it)
//! and dry friction as impulses bounded by `dt · friction`, both found by
//! projected Gauss–Seidel on `(M + dt D)⁻¹`. Each of these only removes
//! energy, so a passive damped run never gains any.

use super::{aba, gravity_torque, DynamicsError};
use crate::data::Data;
use crate::math::{DimError, Real};
use crate::model::{configuration, Model};

/// How to advance one step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Integrator {
    /// `v ← v + dt a(q, v)`, then `q ← q ⊕ dt v`: first order, symplectic, cheap.
    SemiImplicitEuler,
    /// Classical fourth-order Runge–Kutta, with increments taken in the tangent
    /// space and applied by `integrate` (exact on vector-space joints).
    Rk4,
}

impl Integrator {
    pub fn from_name(s: &str) -> Option<Integrator> {
        match s {
            "semi-implicit-euler" | "euler" => Some(Integrator::SemiImplicitEuler),
            "rk4" => Some(Integrator::Rk4),
            _ => None,
        }
    }
}

/// Passive joint effects and their strengths.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimulationOptions {
    pub dt: Real,
    pub integrator: Integrator,
    /// Apply each joint's viscous damping (`Joint::damping`).
    pub damping: bool,
    /// Apply each joint's dry friction (`Joint::friction`): an impulse that
    /// stops the joint if at most `dt · friction` can, else one of that size.
    pub friction: bool,
    /// Hold 1-DOF joints within their position limits (hard, inelastic stops).
    pub limits: bool,
}

/// Projected Gauss–Seidel sweeps for the joints' limits and dry friction in one step.
const FRICTION_SWEEPS: usize = 16;

/// Damping whose decay rate `damping · (M⁻¹)ᵢᵢ` times dt is below this is
/// integrated explicitly with the smooth forces (RK4 is stable on a decay
/// up to 2.78; the margin allows for configurations lighter than the start).
const EXPLICIT_DAMPING: Real = 0.1;

/// Speeds above this (m/s or rad/s) are a simulation running away.
const RUNAWAY_SPEED: Real = 1e6;

impl Default for SimulationOptions {
    fn default() -> Self {
        SimulationOptions {
            dt: 1e-3,
            integrator: Integrator::Rk4,
            damping: true,
            friction: true,
            limits: true,
        }
    }
}

/// What drives the joints: writes the actuator torques (nv) for time `t` at `(q, v)`.
pub trait Controller {
    fn torque(
        &mut self,
        model: &Model,
        data: &mut Data,
        t: Real,
        q: &[Real],
        v: &[Real],
        tau: &mut [Real],
    );
}

/// No actuation: the model moves under gravity and its passive effects.
pub struct Passive;

impl Controller for Passive {
    fn torque(
        &mut self,
        _: &Model,
        _: &mut Data,
        _: Real,
        _: &[Real],
        _: &[Real],
        tau: &mut [Real],
    ) {
        tau.iter_mut().for_each(|x| *x = 0.0);
    }
}

/// Torques given at times, interpolated linearly, held before the first and after the last.
pub struct TorqueSchedule {
    pub times: Vec<Real>,
    pub torques: Vec<Vec<Real>>,
}

impl Controller for TorqueSchedule {
    fn torque(
        &mut self,
        _: &Model,
        _: &mut Data,
        t: Real,
        _: &[Real],
        _: &[Real],
        tau: &mut [Real],
    ) {
        let n = self.times.len();
        if n == 0 {
            tau.iter_mut().for_each(|x| *x = 0.0);
            return;
        }
        let k = self.times.partition_point(|&s| s <= t);
        if k == 0 || k == n {
            tau.copy_from_slice(&self.torques[k.min(n - 1)]);
            return;
        }
        let (t0, t1) = (self.times[k - 1], self.times[k]);
        let w = if t1 > t0 { (t - t0) / (t1 - t0) } else { 1.0 };
        for (i, x) in tau.iter_mut().enumerate() {
            *x = (1.0 - w) * self.torques[k - 1][i] + w * self.torques[k][i];
        }
    }
}

/// Gravity compensation: the torques that cancel gravity at the current `q`.
pub struct GravityCompensation;

impl Controller for GravityCompensation {
    fn torque(
        &mut self,
        model: &Model,
        data: &mut Data,
        _: Real,
        q: &[Real],
        _: &[Real],
        tau: &mut [Real],
    ) {
        match gravity_torque(model, data, q) {
            Ok(g) => tau.copy_from_slice(g),
            Err(_) => tau.iter_mut().for_each(|x| *x = 0.0),
        }
    }
}

/// A PD controller tracking a target configuration, with optional gravity
/// compensation: `τ = kp (q* ⊖ q) - kd v (+ g(q))`, gains per entry of `v`.
/// A floating base is not actuated.
pub struct Pd {
    pub target: Vec<Real>,
    pub kp: Vec<Real>,
    pub kd: Vec<Real>,
    pub gravity_compensation: bool,
    error: Vec<Real>,
}

impl Pd {
    /// The same gains on every joint.
    pub fn new(
        model: &Model,
        target: Vec<Real>,
        kp: Real,
        kd: Real,
        gravity_compensation: bool,
    ) -> Pd {
        Pd::with_gains(
            model,
            target,
            vec![kp; model.nv],
            vec![kd; model.nv],
            gravity_compensation,
        )
    }

    /// Gains per entry of `v`.
    pub fn with_gains(
        model: &Model,
        target: Vec<Real>,
        kp: Vec<Real>,
        kd: Vec<Real>,
        gravity_compensation: bool,
    ) -> Pd {
        Pd {
            target,
            kp,
            kd,
            gravity_compensation,
            error: vec![0.0; model.nv],
        }
    }

    /// Gains scaled by the joint-space inertia at `q` so that each joint
    /// alone responds like a critically damped oscillator of angular
    /// frequency `omega` (rad/s): `kp = ω² M_ii`, `kd = 2 ω M_ii`. Light
    /// wrists get soft gains and heavy shoulders stiff ones, so one time step
    /// suits all.
    pub fn critically_damped(
        model: &Model,
        q: &[Real],
        target: Vec<Real>,
        omega: Real,
        gravity_compensation: bool,
    ) -> Result<Pd, DimError> {
        let mut data = Data::new(model);
        let m = super::crba(model, &mut data, q)?;
        let diag: Vec<Real> = (0..model.nv).map(|i| m[i * model.nv + i]).collect();
        let kp = diag.iter().map(|d| omega * omega * d).collect();
        let kd = diag.iter().map(|d| 2.0 * omega * d).collect();
        Ok(Pd::with_gains(model, target, kp, kd, gravity_compensation))
    }
}

impl Controller for Pd {
    fn torque(
        &mut self,
        model: &Model,
        data: &mut Data,
        _: Real,
        q: &[Real],
        v: &[Real],
        tau: &mut [Real],
    ) {
        if configuration::difference(model, q, &self.target, &mut self.error).is_err() {
            tau.iter_mut().for_each(|x| *x = 0.0);
            return;
        }
        for i in 0..model.nv {
            tau[i] = self.kp[i] * self.error[i] - self.kd[i] * v[i];
        }
        if self.gravity_compensation {
            if let Ok(g) = gravity_torque(model, data, q) {
                tau.iter_mut().zip(g).for_each(|(t, g)| *t += g);
            }
        }
        for j in &model.joints[1..] {
            if j.kind == crate::model::JointKind::Floating {
                tau[j.idx_v..j.idx_v + j.nv]
                    .iter_mut()
                    .for_each(|x| *x = 0.0);
            }
        }
    }
}

/// A running simulation: the state `(t, q, v)` and the scratch to advance it
/// without allocating.
pub struct Simulation<'m> {
    pub model: &'m Model,
    pub options: SimulationOptions,
    pub t: Real,
    /// Steps taken; `t = steps · dt`, computed so that rounding does not accumulate.
    pub steps: u64,
    pub q: Vec<Real>,
    pub v: Vec<Real>,
    data: Data,
    tau: Vec<Real>,
    // RK4 stages.
    k_v: [Vec<Real>; 4],
    k_a: [Vec<Real>; 4],
    q_stage: Vec<Real>,
    v_stage: Vec<Real>,
    step: Vec<Real>,
    passive: PassiveScratch,
    /// Per velocity: damping mild enough to integrate with the smooth forces
    /// (its decay rate times dt below [`EXPLICIT_DAMPING`] at the start),
    /// which keeps RK4's accuracy; the rest is applied implicitly.
    explicit_damping: Vec<bool>,
}

/// Scratch of the implicit passive stage, sized once.
struct PassiveScratch {
    /// The system matrix, then its Cholesky factor (nv × nv).
    system: Vec<Real>,
    /// Its inverse's columns, for the friction impulses (nv × nv).
    inverse: Vec<Real>,
    rhs: Vec<Real>,
    column: Vec<Real>,
    /// Bounds on each joint's velocity after the step that keep it within
    /// its limits.
    lower: Vec<Real>,
    upper: Vec<Real>,
    impulse: Vec<Real>,
}

impl PassiveScratch {
    /// The inverse of the factored system matrix, column by column.
    fn invert(&mut self, nv: usize) {
        for c in 0..nv {
            self.column.iter_mut().for_each(|x| *x = 0.0);
            self.column[c] = 1.0;
            crate::linalg::cholesky_substitute(&self.system, nv, &mut self.column);
            for r in 0..nv {
                self.inverse[r * nv + c] = self.column[r];
            }
        }
    }

    /// Adds the velocity change of an impulse `delta` at joint `i` to `rhs`.
    fn push(&mut self, i: usize, delta: Real, nv: usize) {
        if delta != 0.0 {
            for r in 0..nv {
                self.rhs[r] += self.inverse[r * nv + i] * delta;
            }
        }
    }
}

impl<'m> Simulation<'m> {
    /// Starts at `(q0, v0)` at time 0.
    pub fn new(
        model: &'m Model,
        options: SimulationOptions,
        q0: Vec<Real>,
        v0: Vec<Real>,
    ) -> Result<Self, DimError> {
        model.check_q(&q0)?;
        model.check_v("v0", &v0)?;
        let z = || vec![0.0; model.nv];
        let explicit_damping = mild_damping(model, &options, &q0)?;
        Ok(Simulation {
            explicit_damping,
            model,
            options,
            t: 0.0,
            steps: 0,
            q: q0,
            v: v0,
            data: Data::new(model),
            tau: z(),
            k_v: [z(), z(), z(), z()],
            k_a: [z(), z(), z(), z()],
            q_stage: vec![0.0; model.nq],
            v_stage: z(),
            step: z(),
            passive: PassiveScratch {
                system: vec![0.0; model.nv * model.nv],
                inverse: vec![0.0; model.nv * model.nv],
                rhs: z(),
                column: z(),
                lower: z(),
                upper: z(),
                impulse: z(),
            },
        })
    }

    /// The workspace, e.g. to evaluate energies at the current state.
    pub fn data(&mut self) -> &mut Data {
        &mut self.data
    }

    /// Accelerations at `(t, q, v)` with the controller and passive effects, into `out`.
    fn acceleration(
        &mut self,
        controller: &mut dyn Controller,
        t: Real,
        stage: Option<usize>,
        out: usize,
    ) -> Result<(), DynamicsError> {
        let model = self.model;
        let (q, v): (&[Real], &[Real]) = match stage {
            None => (&self.q, &self.v),
            Some(_) => (&self.q_stage, &self.v_stage),
        };
        controller.torque(model, &mut self.data, t, q, v, &mut self.tau);
        for j in &model.joints[1..] {
            if j.nv == 1 && self.explicit_damping[j.idx_v] {
                self.tau[j.idx_v] -= j.damping * v[j.idx_v];
            }
        }
        let a = aba(model, &mut self.data, q, v, &self.tau, None)?;
        self.k_a[out].copy_from_slice(a);
        self.k_v[out].copy_from_slice(v);
        Ok(())
    }

    /// Advances by `options.dt`.
    ///
    /// # Errors
    /// [`DynamicsError::Diverged`] when the state stops being finite or runs
    /// away (a singular matrix met on the way there is said as divergence
    /// too); a singular model at the first step as [`DynamicsError::Singular`].
    pub fn step(&mut self, controller: &mut dyn Controller) -> Result<(), DynamicsError> {
        let started = self.steps > 0;
        match self.advance(controller) {
            Err(DynamicsError::Singular { .. }) if started => {
                Err(DynamicsError::Diverged { t: self.t })
            }
            other => other,
        }
    }

    fn advance(&mut self, controller: &mut dyn Controller) -> Result<(), DynamicsError> {
        let dt = self.options.dt;
        let model = self.model;
        match self.options.integrator {
            Integrator::SemiImplicitEuler => {
                self.acceleration(controller, self.t, None, 0)?;
                for i in 0..model.nv {
                    self.v[i] += dt * self.k_a[0][i];
                    self.step[i] = dt * self.v[i];
                }
                configuration::integrate(model, &self.q, &self.step, &mut self.q_stage)?;
                std::mem::swap(&mut self.q, &mut self.q_stage);
            }
            Integrator::Rk4 => {
                self.acceleration(controller, self.t, None, 0)?;
                for (s, h) in [(1usize, 0.5), (2, 0.5), (3, 1.0)] {
                    for i in 0..model.nv {
                        self.step[i] = h * dt * self.k_v[s - 1][i];
                        self.v_stage[i] = self.v[i] + h * dt * self.k_a[s - 1][i];
                    }
                    configuration::integrate(model, &self.q, &self.step, &mut self.q_stage)?;
                    self.acceleration(controller, self.t + h * dt, Some(s), s)?;
                }
                for i in 0..model.nv {
                    let (kv, ka) = (&self.k_v, &self.k_a);
                    self.step[i] =
                        dt / 6.0 * (kv[0][i] + 2.0 * kv[1][i] + 2.0 * kv[2][i] + kv[3][i]);
                    self.v[i] += dt / 6.0 * (ka[0][i] + 2.0 * ka[1][i] + 2.0 * ka[2][i] + ka[3][i]);
                }
                configuration::integrate(model, &self.q, &self.step, &mut self.q_stage)?;
                std::mem::swap(&mut self.q, &mut self.q_stage);
            }
        }
        self.apply_passive()?;
        self.steps += 1;
        self.t = self.steps as Real * dt;
        let finite = self.q.iter().all(|x| x.is_finite())
            && self
                .v
                .iter()
                .all(|x| x.is_finite() && x.abs() < RUNAWAY_SPEED);
        if !finite {
            return Err(DynamicsError::Diverged { t: self.t });
        }
        Ok(())
    }

    /// Total mechanical energy (kinetic + potential, J) at the current state.
    ///
    /// # Errors
    /// Never for a simulation's own state (its sizes are the model's).
    pub fn energy(&mut self) -> Result<Real, DimError> {
        let ke = super::kinetic_energy(self.model, &mut self.data, &self.q, &self.v)?;
        let pe = super::potential_energy(self.model, &mut self.data, &self.q)?;
        Ok(ke + pe)
    }

    /// Damping, dry friction and limits over the step just taken,
    /// implicitly (see the module's notes): `v` and `q` are corrected.
    fn apply_passive(&mut self) -> Result<(), DynamicsError> {
        let model = self.model;
        let (o, dt, nv) = (self.options, self.options.dt, model.nv);
        let one_dof = |j: &&crate::model::Joint| j.nv == 1;
        let explicit = &self.explicit_damping;
        let stiff = |j: &crate::model::Joint| o.damping && j.damping > 0.0 && !explicit[j.idx_v];
        let damped = model.joints[1..].iter().filter(one_dof).any(&stiff);
        let rubbing = o.friction
            && model.joints[1..]
                .iter()
                .filter(one_dof)
                .any(|j| j.friction > 0.0);
        limit_bounds(model, &o, &self.q, &self.v, &mut self.passive);
        let p = &mut self.passive;
        let limited = (0..nv).any(|i| self.v[i] < p.lower[i] || self.v[i] > p.upper[i]);
        if !damped && !rubbing && !limited {
            return Ok(());
        }
        let m = super::crba(model, &mut self.data, &self.q)?;
        p.system.copy_from_slice(m);
        for r in 0..nv {
            p.rhs[r] = (0..nv).map(|c| m[r * nv + c] * self.v[c]).sum();
        }
        for j in model.joints[1..].iter().filter(one_dof) {
            if stiff(j) {
                p.system[j.idx_v * nv + j.idx_v] += dt * j.damping;
            }
        }
        if !crate::linalg::cholesky_factor(&mut p.system, nv) {
            return Err(DynamicsError::Diverged { t: self.t });
        }
        crate::linalg::cholesky_substitute(&p.system, nv, &mut p.rhs);
        let mut inverted = false;
        if rubbing {
            p.invert(nv);
            inverted = true;
        }
        if rubbing {
            p.impulse.iter_mut().for_each(|x| *x = 0.0);
            for _ in 0..FRICTION_SWEEPS {
                for j in model.joints[1..].iter().filter(one_dof) {
                    let i = j.idx_v;
                    let w = p.inverse[i * nv + i];
                    if j.friction <= 0.0 || w <= 0.0 {
                        continue;
                    }
                    let bound = dt * j.friction;
                    let wanted = (p.impulse[i] - p.rhs[i] / w).clamp(-bound, bound);
                    p.push(i, wanted - p.impulse[i], nv);
                    p.impulse[i] = wanted;
                }
            }
        }
        // Damping and friction act through the step: with RK4, whose q moved
        // with the step's mean velocity, half their velocity change moves q
        // (a joint held by friction stays put); with semi-implicit Euler,
        // whose q moved with the end velocity, all of it.
        let share = match o.integrator {
            Integrator::SemiImplicitEuler => 1.0,
            Integrator::Rk4 => 0.5,
        };
        for i in 0..nv {
            self.step[i] = share * dt * (p.rhs[i] - self.v[i]);
            self.v[i] = p.rhs[i];
        }
        configuration::integrate(model, &self.q, &self.step, &mut self.q_stage)?;
        std::mem::swap(&mut self.q, &mut self.q_stage);
        // Limits: inelastic stops, so that the step ends on the limit.
        limit_bounds(model, &o, &self.q, &self.v, &mut self.passive);
        let p = &mut self.passive;
        if (0..nv).all(|i| self.v[i] >= p.lower[i] && self.v[i] <= p.upper[i]) {
            return Ok(());
        }
        if !inverted {
            p.invert(nv);
        }
        p.rhs.copy_from_slice(&self.v);
        p.impulse.iter_mut().for_each(|x| *x = 0.0);
        for _ in 0..FRICTION_SWEEPS {
            for i in 0..nv {
                let (lo, hi) = (p.lower[i], p.upper[i].max(p.lower[i]));
                let w = p.inverse[i * nv + i];
                if !(lo.is_finite() || hi.is_finite()) || w <= 0.0 {
                    continue;
                }
                // A limit pushes only away from itself: the lower one up, the upper one down.
                let free = p.rhs[i] - w * p.impulse[i];
                let wanted = if free < lo {
                    (lo - free) / w
                } else if free > hi {
                    (hi - free) / w
                } else {
                    0.0
                };
                p.push(i, wanted - p.impulse[i], nv);
                p.impulse[i] = wanted;
            }
        }
        for i in 0..nv {
            self.step[i] = dt * (p.rhs[i] - self.v[i]);
            self.v[i] = p.rhs[i];
        }
        configuration::integrate(model, &self.q, &self.step, &mut self.q_stage)?;
        std::mem::swap(&mut self.q, &mut self.q_stage);
        Ok(())
    }
}

/// Which velocities' damping is mild at `q0` (see [`EXPLICIT_DAMPING`]).
fn mild_damping(model: &Model, o: &SimulationOptions, q0: &[Real]) -> Result<Vec<bool>, DimError> {
    let nv = model.nv;
    let mut mild = vec![false; nv];
    if !o.damping
        || !model.joints[1..]
            .iter()
            .any(|j| j.nv == 1 && j.damping > 0.0)
    {
        return Ok(mild);
    }
    let mut data = Data::new(model);
    let mut m = super::crba(model, &mut data, q0)?.to_vec();
    if !crate::linalg::cholesky_factor(&mut m, nv) {
        // A singular start is reported by the first step; nothing is mild here.
        return Ok(mild);
    }
    let mut column = vec![0.0; nv];
    for j in model.joints[1..]
        .iter()
        .filter(|j| j.nv == 1 && j.damping > 0.0)
    {
        let i = j.idx_v;
        column.iter_mut().for_each(|x| *x = 0.0);
        column[i] = 1.0;
        crate::linalg::cholesky_substitute(&m, nv, &mut column);
        mild[i] = j.damping * column[i] * o.dt < EXPLICIT_DAMPING;
    }
    Ok(mild)
}

/// Bounds on each 1-DOF joint's velocity that keep the next `dt · v` within
/// its limits (infinite where there is none), into `p.lower` and `p.upper`.
fn limit_bounds(
    model: &Model,
    o: &SimulationOptions,
    q: &[Real],
    v: &[Real],
    p: &mut PassiveScratch,
) {
    p.lower.iter_mut().for_each(|x| *x = Real::NEG_INFINITY);
    p.upper.iter_mut().for_each(|x| *x = Real::INFINITY);
    if !o.limits {
        return;
    }
    for j in model.joints[1..].iter().filter(|j| j.nv == 1) {
        let (iq, iv) = (j.idx_q, j.idx_v);
        let (lo, hi) = (model.lower[iq], model.upper[iq]);
        // Within: the step may end on the limit, not past it. Already past
        // (a start outside the limits): no deeper, but not thrown back
        // either, which would add energy.
        if lo.is_finite() {
            p.lower[iv] = if q[iq] < lo {
                v[iv].max(0.0)
            } else {
                v[iv] + (lo - q[iq]) / o.dt
            };
        }
        if hi.is_finite() {
            p.upper[iv] = if q[iq] > hi {
                v[iv].min(0.0)
            } else {
                v[iv] + (hi - q[iq]) / o.dt
            };
        }
    }
}
