//! The step without contacts: the smooth dynamics (gravity, Coriolis, the
//! controller) by the chosen integrator, then the stiff passive effects
//! implicitly over the step.
//!
//! A light finger on a limit, or dry friction, has time constants far below
//! a millisecond; integrated explicitly they gain energy until the run blows
//! up. So viscous damping is one linear solve with the mass matrix,
//! `(M + dt B) v⁺ = M v`, then joint limits are hard, inelastic constraints
//! (the step ends on the limit, not past it) and dry friction impulses
//! bounded by `dt · friction`, both found by projected Gauss–Seidel on
//! `(M + dt B)⁻¹`. Each of these only removes energy, so a passive damped
//! run never gains any.

use super::{Core, Integrator};
use crate::data::Data;
use crate::dynamics::{aba, crba, DynamicsError};
use crate::linalg::{cholesky_factor, cholesky_substitute};
use crate::math::{DimError, Real};
use crate::model::{configuration, Model};

use super::controller::Controller;

/// Projected Gauss–Seidel sweeps for the joints' limits and dry friction in one step.
const PASSIVE_SWEEPS: usize = 16;

/// Damping whose decay rate `damping · (M⁻¹)ᵢᵢ` times dt is below this is
/// integrated explicitly with the smooth forces (RK4 is stable on a decay
/// up to 2.78; the margin allows for configurations lighter than the start).
const EXPLICIT_DAMPING: Real = 0.1;

/// The scratch of the smooth step, sized once.
pub(super) struct SmoothStage {
    // RK4 stages.
    k_v: [Vec<Real>; 4],
    k_a: [Vec<Real>; 4],
    q_stage: Vec<Real>,
    v_stage: Vec<Real>,
    step: Vec<Real>,
    /// Per entry of `v`: damping mild enough to integrate with the smooth
    /// forces (its decay rate times dt below [`EXPLICIT_DAMPING`] at the
    /// start), which keeps RK4's accuracy; the rest is applied implicitly.
    explicit_damping: Vec<bool>,
    /// The system matrix, then its Cholesky factor (nv × nv).
    system: Vec<Real>,
    /// Its inverse's columns, for the friction and limit impulses (nv × nv).
    inverse: Vec<Real>,
    rhs: Vec<Real>,
    column: Vec<Real>,
    /// Bounds on each joint's velocity after the step that keep it within its limits.
    lower: Vec<Real>,
    upper: Vec<Real>,
    impulse: Vec<Real>,
}

impl SmoothStage {
    pub(super) fn new(core: &Core) -> Result<SmoothStage, DimError> {
        let model = core.model;
        let z = || vec![0.0; model.nv];
        Ok(SmoothStage {
            explicit_damping: mild_damping(model, &core.damping, core.options.dt, &core.q)?,
            k_v: [z(), z(), z(), z()],
            k_a: [z(), z(), z(), z()],
            q_stage: vec![0.0; model.nq],
            v_stage: z(),
            step: z(),
            system: vec![0.0; model.nv * model.nv],
            inverse: vec![0.0; model.nv * model.nv],
            rhs: z(),
            column: z(),
            lower: z(),
            upper: z(),
            impulse: z(),
        })
    }

    /// Accelerations at `t` and the state (the current one, or the stage's) into stage `out`.
    fn acceleration(
        &mut self,
        core: &mut Core,
        controller: &mut dyn Controller,
        t: Real,
        staged: bool,
        out: usize,
    ) -> Result<(), DynamicsError> {
        let model = core.model;
        let (q, v): (&[Real], &[Real]) = if staged {
            (&self.q_stage, &self.v_stage)
        } else {
            (&core.q, &core.v)
        };
        controller.torque(model, &mut core.data, t, q, v, &mut core.tau);
        for (i, (tau, b)) in core.tau.iter_mut().zip(&core.damping).enumerate() {
            if self.explicit_damping[i] {
                *tau -= b * v[i];
            }
        }
        let a = aba(model, &mut core.data, q, v, &core.tau, None)?;
        self.k_a[out].copy_from_slice(a);
        self.k_v[out].copy_from_slice(v);
        Ok(())
    }

    /// Advances `core` by one step.
    pub(super) fn advance(
        &mut self,
        core: &mut Core,
        controller: &mut dyn Controller,
    ) -> Result<(), DynamicsError> {
        let dt = core.options.dt;
        let model = core.model;
        let nv = model.nv;
        match core.options.integrator {
            Integrator::SemiImplicitEuler => {
                self.acceleration(core, controller, core.t, false, 0)?;
                for i in 0..nv {
                    core.v[i] += dt * self.k_a[0][i];
                    self.step[i] = dt * core.v[i];
                }
            }
            Integrator::Rk4 => {
                self.acceleration(core, controller, core.t, false, 0)?;
                for (s, h) in [(1usize, 0.5), (2, 0.5), (3, 1.0)] {
                    for i in 0..nv {
                        self.step[i] = h * dt * self.k_v[s - 1][i];
                        self.v_stage[i] = core.v[i] + h * dt * self.k_a[s - 1][i];
                    }
                    configuration::integrate(model, &core.q, &self.step, &mut self.q_stage)?;
                    self.acceleration(core, controller, core.t + h * dt, true, s)?;
                }
                let (kv, ka) = (&self.k_v, &self.k_a);
                for i in 0..nv {
                    self.step[i] =
                        dt / 6.0 * (kv[0][i] + 2.0 * kv[1][i] + 2.0 * kv[2][i] + kv[3][i]);
                    core.v[i] += dt / 6.0 * (ka[0][i] + 2.0 * ka[1][i] + 2.0 * ka[2][i] + ka[3][i]);
                }
            }
        }
        self.move_q(core)?;
        self.apply_passive(core)
    }

    /// `q ← q ⊕ step`.
    fn move_q(&mut self, core: &mut Core) -> Result<(), DimError> {
        configuration::integrate(core.model, &core.q, &self.step, &mut self.q_stage)?;
        std::mem::swap(&mut core.q, &mut self.q_stage);
        Ok(())
    }

    /// The inverse of the factored system matrix, column by column.
    fn invert(&mut self, nv: usize) {
        for c in 0..nv {
            self.column.iter_mut().for_each(|x| *x = 0.0);
            self.column[c] = 1.0;
            cholesky_substitute(&self.system, nv, &mut self.column);
            for r in 0..nv {
                self.inverse[r * nv + c] = self.column[r];
            }
        }
    }

    /// Adds the velocity change of an impulse `delta` at entry `i` of `v` to `rhs`.
    fn push(&mut self, i: usize, delta: Real, nv: usize) {
        if delta != 0.0 {
            for r in 0..nv {
                self.rhs[r] += self.inverse[r * nv + i] * delta;
            }
        }
    }

    /// Damping, dry friction and limits over the step just taken,
    /// implicitly (see the module's notes): `v` and `q` are corrected.
    fn apply_passive(&mut self, core: &mut Core) -> Result<(), DynamicsError> {
        let model = core.model;
        let (o, dt, nv) = (core.options, core.options.dt, model.nv);
        let stiff = |explicit: &[bool], i: usize| core.damping[i] > 0.0 && !explicit[i];
        let damped = (0..nv).any(|i| stiff(&self.explicit_damping, i));
        let rubbing = o.joint_friction && scalar_joints(model).any(|j| j.friction > 0.0);
        self.limit_bounds(core);
        let limited = (0..nv).any(|i| core.v[i] < self.lower[i] || core.v[i] > self.upper[i]);
        if !damped && !rubbing && !limited {
            return Ok(());
        }
        let m = crba(model, &mut core.data, &core.q)?;
        self.system.copy_from_slice(m);
        for r in 0..nv {
            self.rhs[r] = (0..nv).map(|c| m[r * nv + c] * core.v[c]).sum();
        }
        for i in 0..nv {
            if stiff(&self.explicit_damping, i) {
                self.system[i * nv + i] += dt * core.damping[i];
            }
        }
        if !cholesky_factor(&mut self.system, nv) {
            return Err(DynamicsError::Diverged { t: core.t });
        }
        cholesky_substitute(&self.system, nv, &mut self.rhs);
        let mut inverted = false;
        if rubbing {
            self.invert(nv);
            inverted = true;
            self.impulse.iter_mut().for_each(|x| *x = 0.0);
            for _ in 0..PASSIVE_SWEEPS {
                for j in scalar_joints(model) {
                    let i = j.idx_v;
                    let w = self.inverse[i * nv + i];
                    if j.friction <= 0.0 || w <= 0.0 {
                        continue;
                    }
                    let bound = dt * j.friction;
                    let wanted = (self.impulse[i] - self.rhs[i] / w).clamp(-bound, bound);
                    self.push(i, wanted - self.impulse[i], nv);
                    self.impulse[i] = wanted;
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
            self.step[i] = share * dt * (self.rhs[i] - core.v[i]);
            core.v[i] = self.rhs[i];
        }
        self.move_q(core)?;
        // Limits: inelastic stops, so that the step ends on the limit.
        self.limit_bounds(core);
        if (0..nv).all(|i| core.v[i] >= self.lower[i] && core.v[i] <= self.upper[i]) {
            return Ok(());
        }
        if !inverted {
            self.invert(nv);
        }
        self.rhs.copy_from_slice(&core.v);
        self.impulse.iter_mut().for_each(|x| *x = 0.0);
        for _ in 0..PASSIVE_SWEEPS {
            for i in 0..nv {
                let (lo, hi) = (self.lower[i], self.upper[i].max(self.lower[i]));
                let w = self.inverse[i * nv + i];
                if !(lo.is_finite() || hi.is_finite()) || w <= 0.0 {
                    continue;
                }
                // A limit pushes only away from itself: the lower one up, the upper one down.
                let free = self.rhs[i] - w * self.impulse[i];
                let wanted = if free < lo {
                    (lo - free) / w
                } else if free > hi {
                    (hi - free) / w
                } else {
                    0.0
                };
                self.push(i, wanted - self.impulse[i], nv);
                self.impulse[i] = wanted;
            }
        }
        for i in 0..nv {
            self.step[i] = dt * (self.rhs[i] - core.v[i]);
            core.v[i] = self.rhs[i];
        }
        self.move_q(core)?;
        Ok(())
    }

    /// Bounds on each scalar joint's velocity that keep the next `dt · v`
    /// within its limits (infinite where there is none).
    fn limit_bounds(&mut self, core: &Core) {
        self.lower.iter_mut().for_each(|x| *x = Real::NEG_INFINITY);
        self.upper.iter_mut().for_each(|x| *x = Real::INFINITY);
        if !core.options.joint_limits {
            return;
        }
        let (model, q, v, dt) = (core.model, &core.q, &core.v, core.options.dt);
        for j in scalar_joints(model) {
            let (iq, iv) = (j.idx_q, j.idx_v);
            let (lo, hi) = (model.lower[iq], model.upper[iq]);
            // Within: the step may end on the limit, not past it. Already past
            // (a start outside the limits): no deeper, but not thrown back
            // either, which would add energy.
            if lo.is_finite() {
                self.lower[iv] = if q[iq] < lo {
                    v[iv].max(0.0)
                } else {
                    v[iv] + (lo - q[iq]) / dt
                };
            }
            if hi.is_finite() {
                self.upper[iv] = if q[iq] > hi {
                    v[iv].min(0.0)
                } else {
                    v[iv] + (hi - q[iq]) / dt
                };
            }
        }
    }
}

/// The joints with one coordinate and one velocity: those with scalar
/// limits and dry friction.
pub(super) fn scalar_joints(model: &Model) -> impl Iterator<Item = &crate::model::Joint> {
    model.joints[1..].iter().filter(|j| j.nq == 1 && j.nv == 1)
}

/// Which entries of `v` have damping mild at `q0` (see [`EXPLICIT_DAMPING`]).
fn mild_damping(
    model: &Model,
    damping: &[Real],
    dt: Real,
    q0: &[Real],
) -> Result<Vec<bool>, DimError> {
    let nv = model.nv;
    let mut mild = vec![false; nv];
    if damping.iter().all(|b| *b == 0.0) {
        return Ok(mild);
    }
    let mut data = Data::new(model);
    let mut m = crba(model, &mut data, q0)?.to_vec();
    if !cholesky_factor(&mut m, nv) {
        // A singular start is reported by the first step; nothing is mild here.
        return Ok(mild);
    }
    let mut column = vec![0.0; nv];
    for i in (0..nv).filter(|&i| damping[i] > 0.0) {
        column.iter_mut().for_each(|x| *x = 0.0);
        column[i] = 1.0;
        cholesky_substitute(&m, nv, &mut column);
        mild[i] = damping[i] * column[i] * dt < EXPLICIT_DAMPING;
    }
    Ok(mild)
}
