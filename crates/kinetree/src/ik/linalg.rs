//! Small dense linear algebra for the IK solvers: Cholesky solves and a
//! one-sided Jacobi SVD, on row-major slices, allocation-free.

use crate::math::Real;

/// Solves `A x = b` for symmetric positive definite `A` (n × n, row-major,
/// overwritten by its Cholesky factor); `b` becomes `x`. False when `A` is
/// not positive definite enough to trust.
#[cfg(test)]
pub(crate) fn cholesky_solve(a: &mut [Real], n: usize, b: &mut [Real]) -> bool {
    if !cholesky_factor(a, n) {
        return false;
    }
    cholesky_substitute(a, n, b);
    true
}

/// Overwrites the lower triangle of `a` with `L`, `A = L Lᵀ`.
pub(crate) fn cholesky_factor(a: &mut [Real], n: usize) -> bool {
    for c in 0..n {
        let mut d = a[c * n + c];
        for k in 0..c {
            d -= a[c * n + k] * a[c * n + k];
        }
        if !(d > 1e-300 && d.is_finite()) {
            return false;
        }
        let d = d.sqrt();
        a[c * n + c] = d;
        for r in c + 1..n {
            let mut x = a[r * n + c];
            for k in 0..c {
                x -= a[r * n + k] * a[c * n + k];
            }
            a[r * n + c] = x / d;
        }
    }
    true
}

/// `b ← A⁻¹ b` with `a` factored by [`cholesky_factor`].
pub(crate) fn cholesky_substitute(a: &[Real], n: usize, b: &mut [Real]) {
    for r in 0..n {
        let mut x = b[r];
        for k in 0..r {
            x -= a[r * n + k] * b[k];
        }
        b[r] = x / a[r * n + r];
    }
    for r in (0..n).rev() {
        let mut x = b[r];
        for k in r + 1..n {
            x -= a[k * n + r] * b[k];
        }
        b[r] = x / a[r * n + r];
    }
}

/// Singular value decomposition `J = U Σ Vᵀ` of an m × n matrix stored by
/// columns (column `c` at `j[c·m .. (c+1)·m]`), by one-sided Jacobi
/// rotations on its columns. On return `w` (same layout) holds the columns
/// `σ_i u_i`, `v` (n × n, by columns) the right singular vectors, and `sigma`
/// the singular values (unsorted).
pub(crate) fn jacobi_svd(
    j: &[Real],
    m: usize,
    n: usize,
    w: &mut [Real],
    v: &mut [Real],
    sigma: &mut [Real],
) {
    w[..m * n].copy_from_slice(&j[..m * n]);
    for c in 0..n {
        for r in 0..n {
            v[c * n + r] = if r == c { 1.0 } else { 0.0 };
        }
    }
    for _sweep in 0..30 {
        let mut rotated = false;
        for p in 0..n {
            for q in p + 1..n {
                let (cp, cq) = (&w[p * m..(p + 1) * m], &w[q * m..(q + 1) * m]);
                let alpha: Real = cp.iter().map(|x| x * x).sum();
                let beta: Real = cq.iter().map(|x| x * x).sum();
                let gamma: Real = cp.iter().zip(cq).map(|(x, y)| x * y).sum();
                if gamma == 0.0 || gamma.abs() <= 1e-15 * (alpha * beta).sqrt() {
                    continue;
                }
                rotated = true;
                let zeta = (beta - alpha) / (2.0 * gamma);
                let t = if zeta == 0.0 {
                    1.0
                } else {
                    zeta.signum() / (zeta.abs() + (1.0 + zeta * zeta).sqrt())
                };
                let c = 1.0 / (1.0 + t * t).sqrt();
                let s = c * t;
                for r in 0..m {
                    let (x, y) = (w[p * m + r], w[q * m + r]);
                    w[p * m + r] = c * x - s * y;
                    w[q * m + r] = s * x + c * y;
                }
                for r in 0..n {
                    let (x, y) = (v[p * n + r], v[q * n + r]);
                    v[p * n + r] = c * x - s * y;
                    v[q * n + r] = s * x + c * y;
                }
            }
        }
        if !rotated {
            break;
        }
    }
    for (c, s) in sigma.iter_mut().enumerate().take(n) {
        *s = w[c * m..(c + 1) * m]
            .iter()
            .map(|x| x * x)
            .sum::<Real>()
            .sqrt();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cholesky_solves_and_refuses_indefinite() {
        let mut a = [4.0, 1.0, 1.0, 3.0];
        let mut b = [1.0, 2.0];
        assert!(cholesky_solve(&mut a, 2, &mut b));
        assert!((4.0 * b[0] + b[1] - 1.0).abs() < 1e-14 && (b[0] + 3.0 * b[1] - 2.0).abs() < 1e-14);
        let mut a = [1.0, 2.0, 2.0, 1.0];
        assert!(!cholesky_solve(&mut a, 2, &mut [0.0, 0.0]));
    }

    #[test]
    fn svd_reconstructs_the_matrix() {
        let (m, n) = (3, 4);
        // By columns.
        let j = [1.0, 0.5, 0.0, 2.0, -1.0, 1.0, 0.0, 3.0, 1.0, -1.0, 2.0, 1.0];
        let (mut w, mut v, mut s) = ([0.0; 12], [0.0; 16], [0.0; 4]);
        jacobi_svd(&j, m, n, &mut w, &mut v, &mut s);
        // J = W Vᵀ: J[r][c] = Σ_k W[r][k] V[c][k].
        for r in 0..m {
            for c in 0..n {
                let x: f64 = (0..n).map(|k| w[k * m + r] * v[k * n + c]).sum();
                assert!((x - j[c * m + r]).abs() < 1e-12);
            }
        }
        // One singular value is zero (rank 3 of 4 columns).
        let zeros = s.iter().filter(|x| **x < 1e-10).count();
        assert_eq!(zeros, 1);
    }
}
