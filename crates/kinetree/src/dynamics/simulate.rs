//! Simulation over time: forward dynamics integrated on the configuration
//! space itself (quaternions stay unit), with joint damping, friction and
//! soft joint limits, driven by a [`Controller`].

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
    /// Apply each joint's dry friction (`Joint::friction`), smoothed as
    /// `friction · tanh(v / friction_velocity)` so that it stays continuous.
    pub friction: bool,
    pub friction_velocity: Real,
    /// Position limits as a stiff spring–damper acting past the limit
    /// (N·m/rad or N/m, and N·m·s/rad or N·s/m).
    pub limit_stiffness: Real,
    pub limit_damping: Real,
}

impl Default for SimulationOptions {
    fn default() -> Self {
        SimulationOptions {
            dt: 1e-3,
            integrator: Integrator::Rk4,
            damping: true,
            friction: true,
            friction_velocity: 1e-2,
            limit_stiffness: 1e4,
            limit_damping: 1e2,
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
        Ok(Simulation {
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
        add_passive(model, &self.options, q, v, &mut self.tau);
        let a = aba(model, &mut self.data, q, v, &self.tau, None)?;
        self.k_a[out].copy_from_slice(a);
        self.k_v[out].copy_from_slice(v);
        Ok(())
    }

    /// Advances by `options.dt`.
    pub fn step(&mut self, controller: &mut dyn Controller) -> Result<(), DynamicsError> {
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
        self.steps += 1;
        self.t = self.steps as Real * dt;
        if !(self.q.iter().chain(&self.v).all(|x| x.is_finite())) {
            return Err(DynamicsError::Diverged { t: self.t });
        }
        Ok(())
    }

    /// Total mechanical energy (kinetic + potential, J) at the current state.
    pub fn energy(&mut self) -> Result<Real, DimError> {
        let ke = super::kinetic_energy(self.model, &mut self.data, &self.q, &self.v)?;
        let pe = super::potential_energy(self.model, &mut self.data, &self.q)?;
        Ok(ke + pe)
    }
}

/// Adds damping, friction and soft-limit torques to `tau`.
fn add_passive(model: &Model, o: &SimulationOptions, q: &[Real], v: &[Real], tau: &mut [Real]) {
    for j in &model.joints[1..] {
        if j.nv != 1 {
            continue;
        }
        let (iq, iv) = (j.idx_q, j.idx_v);
        if o.damping {
            tau[iv] -= j.damping * v[iv];
        }
        if o.friction && j.friction > 0.0 {
            tau[iv] -= j.friction * (v[iv] / o.friction_velocity).tanh();
        }
        let (lo, hi) = (model.lower[iq], model.upper[iq]);
        if q[iq] < lo {
            tau[iv] += o.limit_stiffness * (lo - q[iq]) - o.limit_damping * v[iv].min(0.0);
        } else if q[iq] > hi {
            tau[iv] -= o.limit_stiffness * (q[iq] - hi) + o.limit_damping * v[iv].max(0.0);
        }
    }
}
