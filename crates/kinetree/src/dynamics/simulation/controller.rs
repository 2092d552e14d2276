//! Controllers: what drives the joints of a simulation, in every mode.

use crate::data::Data;
use crate::dynamics::{crba, gravity_torque};
use crate::math::{DimError, Real};
use crate::model::{configuration, JointKind, Model};

/// What drives the joints: writes the actuator torques (nv) for time `t` at `(q, v)`.
pub trait Controller {
    /// Writes the actuator torques (N·m or N, one per entry of `v`) for time `t` (s) at `(q, v)`; `data` is scratch the controller may use.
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
    /// Times (s), increasing.
    pub times: Vec<Real>,
    /// The torques at each time (nv each).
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
    /// The configuration to reach.
    pub target: Vec<Real>,
    /// Stiffness per entry of `v` (N·m/rad or N/m).
    pub kp: Vec<Real>,
    /// Damping per entry of `v` (N·m·s/rad or N·s/m).
    pub kd: Vec<Real>,
    /// Whether gravity torques are added.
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
        let m = crba(model, &mut data, q)?;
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
            if j.kind == JointKind::Floating {
                tau[j.idx_v..j.idx_v + j.nv]
                    .iter_mut()
                    .for_each(|x| *x = 0.0);
            }
        }
    }
}

/// Any closure with the controller's arguments is a controller:
/// `|model, data, t, q, v, tau| …` writes the torques into `tau`.
impl<F> Controller for F
where
    F: FnMut(&Model, &mut Data, Real, &[Real], &[Real], &mut [Real]),
{
    fn torque(
        &mut self,
        model: &Model,
        data: &mut Data,
        t: Real,
        q: &[Real],
        v: &[Real],
        tau: &mut [Real],
    ) {
        self(model, data, t, q, v, tau)
    }
}
