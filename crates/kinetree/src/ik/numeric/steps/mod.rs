//! The step rules, one file each: damped least squares in its three forms
//! (Levenberg–Marquardt, fixed damping, damping from the error), the
//! Jacobian transpose, and the SVD rules (pseudo-inverse, selectively
//! damped). This file zeroes frozen columns, dispatches and caps the step.

mod damped;
mod svd;
mod transpose;

use super::IkSolver;
use crate::ik::{IkOptions, Solver};
use crate::math::Real;

pub(super) use damped::factor_normal_equations;

impl IkSolver<'_> {
    /// Fills `self.step` (over the active DOFs) by the solver's rule from
    /// `jm` and `e`; returns the predicted cost reduction (for LM).
    pub(super) fn compute_step(
        &mut self,
        solver: Solver,
        lambda: Real,
        o: &IkOptions,
    ) -> Option<Real> {
        let (m, n) = (self.rows, self.dofs.len());
        // J by columns, frozen columns zeroed: column c is jm_work[c·m .. (c+1)·m].
        self.jm_work[..m * n].copy_from_slice(&self.jm[..m * n]);
        for (c, &dof) in self.dofs.iter().enumerate() {
            if self.frozen[dof] {
                self.jm_work[c * m..(c + 1) * m]
                    .iter_mut()
                    .for_each(|x| *x = 0.0);
            }
        }
        // g = Jᵀ e
        for c in 0..n {
            self.g[c] = dot(&self.jm_work[c * m..(c + 1) * m], &self.e[..m]);
        }
        let mut predicted = 0.0;
        match solver {
            Solver::Auto | Solver::ClosedForm | Solver::LevenbergMarquardt => {
                self.damped_step(lambda)?;
                predicted = 0.5
                    * (0..n)
                        .map(|c| self.step[c] * (lambda * self.step[c] + self.g[c]))
                        .sum::<Real>();
            }
            Solver::DampedLeastSquares { damping } => self.damped_step(damping * damping)?,
            Solver::AdaptiveDampedLeastSquares => {
                let e2: Real = self.e[..m].iter().map(|x| x * x).sum();
                self.damped_step(0.5 * e2 + ADAPTIVE_DAMPING_FLOOR)?;
            }
            Solver::JacobianTranspose => self.transpose_step(),
            Solver::PseudoInverse => self.svd_step(false, o),
            Solver::SelectivelyDamped => self.svd_step(true, o),
        }
        // Redundancy: pull towards the rest pose within the goals' null space
        // (once the goals are met, see `refine_towards_rest`).
        if let (Some(rest), true) = (&o.rest_pose, self.refining) {
            self.null_space_pull(rest, o.rest_weight);
        }
        // Cap the step.
        let largest = self.step[..n].iter().fold(0.0, |a: Real, b| a.max(b.abs()));
        if largest > o.max_step {
            let k = o.max_step / largest;
            self.step[..n].iter_mut().for_each(|x| *x *= k);
            predicted *= k;
        }
        if self.step[..n].iter().any(|x| !x.is_finite()) {
            return None;
        }
        Some(predicted)
    }
}

/// Adaptive DLS damps by half the squared error plus this, so that a met
/// goal still gets a well-posed step.
const ADAPTIVE_DAMPING_FLOOR: Real = 1e-6;

fn dot(a: &[Real], b: &[Real]) -> Real {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}
