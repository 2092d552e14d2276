//! Damped least squares: `(JᵀJ + λI) Δq = Jᵀe`, or in the fixed-size task
//! space of one pose or position goal, `Δq = Jᵀ (JJᵀ + λI)⁻¹ e`.

use crate::ik::numeric::IkSolver;
use crate::linalg::{cholesky_factor, cholesky_substitute, row_space_step};
use crate::math::Real;

impl IkSolver<'_> {
    /// The damped step with damping `damping` into `self.step`; `None` when
    /// the system is not positive definite.
    pub(super) fn damped_step(&mut self, damping: Real) -> Option<()> {
        let (m, n) = (self.rows, self.dofs.len());
        // One pose or position goal: solve in its fixed-size task space
        // (the null-space pull needs the joint-space factor instead).
        if !self.refining && (m == 6 || m == 3) {
            let ok = if m == 6 {
                row_space_step::<6>(&self.jm_work, n, &self.e, damping, &mut self.step)
            } else {
                row_space_step::<3>(&self.jm_work, n, &self.e, damping, &mut self.step)
            };
            return ok.then_some(());
        }
        if !factor_normal_equations(&self.jm_work, m, n, damping, &mut self.a) {
            return None;
        }
        self.step[..n].copy_from_slice(&self.g[..n]);
        cholesky_substitute(&self.a, n, &mut self.step);
        Some(())
    }
}

/// `a = JᵀJ + damping·I` (J `m × n`, stored by columns), Cholesky-factored
/// in place; false if it is not positive definite.
pub(in crate::ik::numeric) fn factor_normal_equations(
    j: &[Real],
    m: usize,
    n: usize,
    damping: Real,
    a: &mut [Real],
) -> bool {
    for r in 0..n {
        for c in 0..=r {
            let x: Real = j[r * m..(r + 1) * m]
                .iter()
                .zip(&j[c * m..(c + 1) * m])
                .map(|(p, q)| p * q)
                .sum();
            a[r * n + c] = x;
            a[c * n + r] = x;
        }
        a[r * n + r] += damping;
    }
    cholesky_factor(a, n)
}
