//! Redundancy, once the goals are met: secondary goals in the goals' null
//! space (task priority), or the pull towards a rest pose.

use std::time::Instant;

use super::{factor_normal_equations, goal_error, Eval, IkSolver};
use crate::ik::{finite_norm, Goal, IkOptions, Solver};
use crate::linalg::{cholesky_factor, cholesky_substitute};
use crate::math::Real;

impl IkSolver<'_> {
    /// The secondary goals' errors at `q`, with their weighted residuals in
    /// `sec_e` and Jacobian rows (each over the active DOFs) in `sec_j`.
    pub(super) fn secondary_rows(&mut self, secondary: &[Goal], q: &[Real]) -> Eval {
        let m = self.model;
        let n = self.dofs.len();
        self.sec_j.clear();
        self.sec_e.clear();
        let (mut cost, mut worst_p, mut worst_r): (Real, Real, Real) = (0.0, 0.0, 0.0);
        for g in secondary {
            let f = &m.frames[g.frame];
            self.place_with_jacobian(q, g);
            let pose = self.data.world_from_joint[f.parent_joint].compose(&f.placement);
            let (err, np, nr) = goal_error(g, &pose);
            for (k, &x) in err.iter().enumerate() {
                if !g.mask[k] {
                    continue;
                }
                let w = g.weight;
                self.sec_e.push(w * x);
                cost += 0.5 * (w * x) * (w * x);
                let start = self.sec_j.len();
                self.sec_j
                    .extend(self.dofs.iter().map(|&dof| w * self.jac.cols[dof][k]));
                for &(mimic, c, mult) in &self.mimic_cols {
                    self.sec_j[start + c] += w * mult * self.jac.cols[mimic][k];
                }
            }
            debug_assert_eq!(self.sec_j.len(), self.sec_e.len() * n);
            worst_p = worst_p.max(finite_norm(np, &err[..3]));
            worst_r = worst_r.max(nr.sqrt());
        }
        Eval {
            cost,
            position: worst_p,
            rotation: worst_r,
        }
    }

    /// Task priority, after convergence: each step is the primary correction
    /// `A⁻¹J₁ᵀe₁` plus `P J₂ᵀ (J₂ P J₂ᵀ + μI)⁻¹ r₂` (P the primary goals'
    /// null-space projector, r₂ the secondary residual the correction
    /// leaves), followed by up to four Gauss–Newton corrections of the
    /// primary goals alone (the projection is first order). A step is kept
    /// when every primary goal is back within tolerance and the secondary
    /// cost fell; μ adapts as in Levenberg–Marquardt.
    pub(super) fn refine_secondary(
        &mut self,
        goals: &[Goal],
        secondary: &[Goal],
        o: &IkOptions,
        start: Instant,
    ) {
        let (m, n) = (self.rows, self.dofs.len());
        let tol = o.tolerance;
        let max_step = o.max_step.min(0.3);
        let mut mu_scale: Real = 1e-3;
        for _ in 0..100 {
            if start.elapsed() >= o.max_time {
                break;
            }
            // The anchor: the best configuration so far, every primary goal met.
            self.q.copy_from_slice(&self.q_best);
            let q = std::mem::take(&mut self.q);
            self.set_current(goals, q);
            let q = std::mem::take(&mut self.q);
            let here = self.secondary_rows(secondary, &q);
            self.q = q;
            if here.position <= tol && here.rotation <= tol {
                break;
            }
            // The anchor is the last kept step, so `here` is the cost to beat.
            let current_cost = here.cost;
            // A = J₁ᵀJ₁ + λI, factored; the primary correction A⁻¹J₁ᵀe₁.
            if !factor_normal_equations(&self.jm, m, n, 1e-9, &mut self.a) {
                break;
            }
            for c in 0..n {
                self.step[c] = (0..m).map(|k| self.jm[c * m + k] * self.e[k]).sum();
            }
            cholesky_substitute(&self.a, n, &mut self.step[..n]);
            // p_r = P J₂[r]ᵀ = J₂[r]ᵀ - A⁻¹J₁ᵀJ₁ J₂[r]ᵀ, and r₂ = e₂ - J₂ (primary correction).
            let m2 = self.sec_e.len();
            self.sec_p.clear();
            self.sec_r.clear();
            for r in 0..m2 {
                let row = &self.sec_j[r * n..(r + 1) * n];
                for k in 0..m {
                    self.scratch_rows[k] = (0..n).map(|c| self.jm[c * m + k] * row[c]).sum();
                }
                for c in 0..n {
                    self.scratch_n[c] = (0..m)
                        .map(|k| self.jm[c * m + k] * self.scratch_rows[k])
                        .sum();
                }
                cholesky_substitute(&self.a, n, &mut self.scratch_n[..n]);
                self.sec_p
                    .extend(row.iter().zip(&self.scratch_n[..n]).map(|(a, b)| a - b));
                let done: Real = row.iter().zip(&self.step[..n]).map(|(a, b)| a * b).sum();
                self.sec_r.push(self.sec_e[r] - done);
            }
            // G = J₂ P J₂ᵀ + μI, μ relative to its largest diagonal entry.
            self.sec_g.clear();
            let mut largest: Real = 0.0;
            for r in 0..m2 {
                for s in 0..m2 {
                    let x: Real = (0..n)
                        .map(|c| self.sec_j[r * n + c] * self.sec_p[s * n + c])
                        .sum();
                    self.sec_g.push(x);
                }
                largest = largest.max(self.sec_g[r * m2 + r]);
            }
            if largest <= 1e-18 {
                // The primary goals leave no freedom that moves the secondary ones.
                break;
            }
            for r in 0..m2 {
                self.sec_g[r * m2 + r] += mu_scale * largest + 1e-12;
            }
            if !cholesky_factor(&mut self.sec_g, m2) {
                break;
            }
            cholesky_substitute(&self.sec_g, m2, &mut self.sec_r);
            for c in 0..n {
                self.step[c] += (0..m2)
                    .map(|r| self.sec_r[r] * self.sec_p[r * n + c])
                    .sum::<Real>();
            }
            let largest_step = self.step[..n].iter().fold(0.0, |a: Real, b| a.max(b.abs()));
            if largest_step > max_step {
                let k = max_step / largest_step;
                self.step[..n].iter_mut().for_each(|x| *x *= k);
            }
            if self.step[..n].iter().any(|x| !x.is_finite()) {
                break;
            }
            self.apply_step();
            std::mem::swap(&mut self.q, &mut self.q_try);
            // Back onto the primary goals.
            let mut back = false;
            for _ in 0..4 {
                let q = std::mem::take(&mut self.q);
                let primary = self.evaluate(goals, &q, true);
                self.q = q;
                if primary.position <= tol && primary.rotation <= tol {
                    back = true;
                    break;
                }
                std::mem::swap(&mut self.jm, &mut self.jm_try);
                std::mem::swap(&mut self.e, &mut self.e_try);
                self.frozen.iter_mut().for_each(|f| *f = false);
                if self
                    .compute_step(Solver::LevenbergMarquardt, 1e-12, o)
                    .is_none()
                {
                    break;
                }
                self.apply_step();
                std::mem::swap(&mut self.q, &mut self.q_try);
            }
            let q = std::mem::take(&mut self.q);
            let trial = self.secondary_rows(secondary, &q);
            self.q = q;
            if back && trial.cost < current_cost * (1.0 - 1e-9) {
                self.q_best.copy_from_slice(&self.q);
                let gain = 1.0 - trial.cost / current_cost;
                mu_scale = (mu_scale * 0.3).max(1e-9);
                if gain < 1e-9 {
                    break;
                }
            } else {
                mu_scale *= 10.0;
                if mu_scale > 1e6 {
                    break;
                }
            }
        }
    }

    /// Redundancy, after convergence: steps in the goals' null space towards
    /// the rest pose, kept only while every goal stays within tolerance.
    pub(super) fn refine_towards_rest(&mut self, goals: &[Goal], o: &IkOptions, start: Instant) {
        let Some(rest) = &o.rest_pose else { return };
        let distance =
            |q: &[Real]| -> Real { q.iter().zip(rest).map(|(a, b)| (a - b) * (a - b)).sum() };
        self.q.copy_from_slice(&self.q_best);
        self.refining = true;
        for _ in 0..20 {
            if start.elapsed() >= o.max_time {
                break;
            }
            let q = std::mem::take(&mut self.q);
            self.set_current(goals, q);
            self.frozen.iter_mut().for_each(|f| *f = false);
            // Only the null-space part: no task step (e = 0), tiny damping.
            self.e.iter_mut().for_each(|x| *x = 0.0);
            if self
                .compute_step(Solver::LevenbergMarquardt, 1e-9, o)
                .is_none()
            {
                break;
            }
            self.apply_step();
            let q_try = std::mem::take(&mut self.q_try);
            let trial = self.evaluate(goals, &q_try, false);
            let better = distance(&q_try) < distance(&self.q) - 1e-18;
            let ok = trial.position <= o.tolerance && trial.rotation <= o.tolerance;
            self.q_try = q_try;
            if !(ok && better) {
                break;
            }
            std::mem::swap(&mut self.q, &mut self.q_try);
            self.q_best.copy_from_slice(&self.q);
        }
        self.refining = false;
    }

    /// `step += (I - A⁻¹ JᵀJ) k (q_rest - q)`, with `a` holding the factor of A.
    pub(super) fn null_space_pull(&mut self, rest: &[Real], weight: Real) {
        let (m, n) = (self.rows, self.dofs.len());
        let model = self.model;
        // z = k (q_rest - q) over the active DOFs (1-DOF joints; others untouched).
        for (c, &dof) in self.dofs.iter().enumerate() {
            self.z[c] = 0.0;
            if let Some(j) = model.joints.iter().find(|j| j.nv == 1 && j.idx_v == dof) {
                self.z[c] = weight * (rest[j.idx_q] - self.q[j.idx_q]);
            }
        }
        // y = A⁻¹ Jᵀ J z
        for r in 0..m {
            self.scratch_rows[r] = (0..n).map(|c| self.jm_work[c * m + r] * self.z[c]).sum();
        }
        for c in 0..n {
            self.scratch_n[c] = (0..m)
                .map(|r| self.jm_work[c * m + r] * self.scratch_rows[r])
                .sum();
        }
        cholesky_substitute(&self.a, n, &mut self.scratch_n[..n]);
        for c in 0..n {
            self.step[c] += self.z[c] - self.scratch_n[c];
        }
    }
}
