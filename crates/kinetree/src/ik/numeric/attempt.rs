//! One attempt from a start: iterate steps (LM adapts its damping on the
//! gain ratio), keep within limits, stop on convergence, stall or the cap.

use std::time::Instant;

use super::{Eval, IkSolver, ATTEMPT_EXTENSION, CLOSING_IN};
use crate::ik::{Goal, IkOptions, Solver};
use crate::math::Real;

impl IkSolver<'_> {
    /// One attempt from `self.q`; leaves its best configuration in `self.q`.
    /// Returns its errors, whether it converged, whether time ran out.
    pub(super) fn attempt(
        &mut self,
        goals: &[Goal],
        o: &IkOptions,
        solver: Solver,
        cap: usize,
        iterations: &mut usize,
        start: Instant,
    ) -> (Eval, bool, bool) {
        let n = self.dofs.len();
        let q = std::mem::take(&mut self.q);
        let mut cur = self.evaluate(goals, &q, true);
        self.q = q;
        std::mem::swap(&mut self.jm, &mut self.jm_try);
        std::mem::swap(&mut self.e, &mut self.e_try);
        let tol = o.tolerance;
        let met = |e: &Eval| e.position <= tol && e.rotation <= tol;
        if met(&cur) {
            return (cur, true, false);
        }
        // Levenberg–Marquardt state.
        let mut lambda = {
            let mut d: Real = 0.0;
            for c in 0..n {
                let s: Real = self.jm[c * self.rows..(c + 1) * self.rows]
                    .iter()
                    .map(|x| x * x)
                    .sum();
                d = d.max(s);
            }
            1e-3 * d.max(1e-12)
        };
        let mut nu = 2.0;
        let mut stall = 0;
        // An attempt still closing in may run past the cap, up to ATTEMPT_EXTENSION times it.
        let mut it = 0;
        let mut last_cost = cur.cost;
        loop {
            if it >= ATTEMPT_EXTENSION * cap {
                break;
            }
            if it >= cap {
                let closing_in = cur.cost < CLOSING_IN * last_cost;
                if !closing_in {
                    break;
                }
            }
            if it % 4 == 0 {
                last_cost = cur.cost;
            }
            it += 1;
            *iterations += 1;
            // The clock every fourth iteration: reading it costs a few percent of one.
            if it % 4 == 1 && start.elapsed() >= o.max_time {
                return (cur, false, true);
            }
            self.frozen.iter_mut().for_each(|f| *f = false);
            let predicted = match self.compute_step(solver, lambda, o) {
                Some(p) => p,
                None => {
                    // The normal equations broke down: damp harder.
                    lambda *= 10.0;
                    continue;
                }
            };
            // Freeze joints that push against a limit, and step again once.
            if self.freeze_blocked() && self.compute_step(solver, lambda, o).is_none() {
                lambda *= 10.0;
                continue;
            }
            self.apply_step();
            let q_try = std::mem::take(&mut self.q_try);
            // Rejected trials (and the final one) need no Jacobian.
            let trial = self.evaluate(goals, &q_try, false);
            self.q_try = q_try;
            let accept_always = !matches!(solver, Solver::LevenbergMarquardt);
            if trial.cost < cur.cost || (accept_always && trial.cost.is_finite()) {
                if !met(&trial) {
                    self.jacobian_rows(goals);
                }
                let gain = cur.cost - trial.cost;
                if gain < 1e-14 * cur.cost.max(1e-300) || (accept_always && gain <= 0.0) {
                    stall += 1;
                } else {
                    stall = 0;
                }
                std::mem::swap(&mut self.q, &mut self.q_try);
                std::mem::swap(&mut self.jm, &mut self.jm_try);
                std::mem::swap(&mut self.e, &mut self.e_try);
                cur = trial;
                if met(&cur) {
                    return (cur, true, false);
                }
                if let Solver::LevenbergMarquardt = solver {
                    let rho = if predicted > 0.0 {
                        gain / predicted
                    } else {
                        0.0
                    };
                    lambda *= (1.0 - (2.0 * rho - 1.0).powi(3)).max(1.0 / 3.0);
                    nu = 2.0;
                }
            } else {
                lambda *= nu;
                nu *= 2.0;
                stall += 1;
            }
            if stall > 8 || lambda > 1e12 {
                break;
            }
        }
        (cur, false, start.elapsed() >= o.max_time)
    }
}
