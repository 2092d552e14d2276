//! The Jacobian transpose: `Δq = α Jᵀe` with the step length
//! `α = |Jᵀe|² / |JJᵀe|²` that minimises the error along that direction.

use crate::ik::numeric::IkSolver;
use crate::math::Real;

impl IkSolver<'_> {
    /// The transpose step into `self.step` (from `self.g = Jᵀe`).
    pub(super) fn transpose_step(&mut self) {
        let (m, n) = (self.rows, self.dofs.len());
        let g2: Real = self.g[..n].iter().map(|x| x * x).sum();
        self.scratch_rows[..m].iter_mut().for_each(|x| *x = 0.0);
        for c in 0..n {
            let gc = self.g[c];
            for r in 0..m {
                self.scratch_rows[r] += self.jm_work[c * m + r] * gc;
            }
        }
        let jg2: Real = self.scratch_rows[..m].iter().map(|x| x * x).sum();
        let alpha = if jg2 > 0.0 { g2 / jg2 } else { 0.0 };
        for c in 0..n {
            self.step[c] = alpha * self.g[c];
        }
    }
}
