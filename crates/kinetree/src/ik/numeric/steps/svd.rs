//! The SVD rules: the pseudo-inverse `Δq = Σ (uᵢᵀe / σᵢ) vᵢ` over the
//! singular values above a cut, and selectively damped least squares (Buss
//! and Kim), which clamps each singular direction's step by how far it
//! moves the effectors.

use crate::ik::numeric::IkSolver;
use crate::ik::IkOptions;
use crate::linalg::jacobi_svd;
use crate::math::tolerance::TINY;
use crate::math::Real;

/// Singular values below this share of the largest are left out.
const SINGULAR_CUT: Real = 1e-9;

impl IkSolver<'_> {
    /// The pseudo-inverse step, or with `selective` the SDLS one, into `self.step`.
    pub(super) fn svd_step(&mut self, selective: bool, o: &IkOptions) {
        let (m, n) = (self.rows, self.dofs.len());
        fn dot(a: &[Real], b: &[Real]) -> Real {
            a.iter().zip(b).map(|(x, y)| x * y).sum()
        }

        jacobi_svd(
            &self.jm_work,
            m,
            n,
            &mut self.svd_w,
            &mut self.svd_v,
            &mut self.sigma,
        );
        let smax = self.sigma[..n].iter().fold(0.0, |a: Real, b| a.max(*b));
        self.step[..n].iter_mut().for_each(|x| *x = 0.0);
        let gamma_max = o.max_step.min(std::f64::consts::FRAC_PI_4);
        for i in 0..n {
            let s = self.sigma[i];
            if s <= SINGULAR_CUT * smax.max(TINY) {
                continue;
            }
            let wi = &self.svd_w[i * m..(i + 1) * m];
            let vi = &self.svd_v[i * n..(i + 1) * n];
            // u_iᵀ e with u_i = w_i / σ_i.
            let alpha = dot(wi, &self.e[..m]) / s;
            let mut scale = alpha / s;
            if selective {
                // N_i: how far u_i moves the effectors; M_i: how far v_i, scaled by 1/σ_i, moves them.
                let mut big_n = 0.0;
                for &(r0, len) in &self.groups {
                    big_n += (wi[r0..r0 + len].iter().map(|x| x * x).sum::<Real>()).sqrt() / s;
                }
                let mut big_m = 0.0;
                for (j, vj) in vi.iter().enumerate() {
                    let cj = &self.jm_work[j * m..(j + 1) * m];
                    let rho: Real = self
                        .groups
                        .iter()
                        .map(|&(r0, len)| {
                            cj[r0..r0 + len].iter().map(|x| x * x).sum::<Real>().sqrt()
                        })
                        .sum();
                    big_m += vj.abs() * rho;
                }
                big_m /= s;
                let gamma = if big_m > 0.0 {
                    (big_n / big_m).min(1.0) * gamma_max
                } else {
                    gamma_max
                };
                let largest = vi.iter().map(|x| (scale * x).abs()).fold(0.0, Real::max);
                if largest > gamma {
                    scale *= gamma / largest;
                }
            }
            for (j, vj) in vi.iter().enumerate() {
                self.step[j] += scale * vj;
            }
        }
    }
}
