//! Small dense linear algebra for the solvers (ABA's joint blocks, IK): Cholesky solves and a
//! one-sided Jacobi SVD, on row-major slices, allocation-free.

use crate::math::tolerance::TINY;
use crate::math::Real;

/// Solves `A x = b` for symmetric positive definite `A` (n × n, row-major,
/// overwritten by its Cholesky factor); `b` becomes `x`. False when `A` is
/// not positive definite enough to trust.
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
        if !(d > TINY && d.is_finite()) {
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

/// `step = Jᵀ (J Jᵀ + damping·I)⁻¹ e` for an M × n matrix `J` stored by
/// columns (`jw[c·M .. (c+1)·M]`): the damped least-squares step solved in
/// the M-dimensional task space, with M fixed so that the compiler unrolls
/// it. Equal to `(JᵀJ + damping·I)⁻¹ Jᵀ e`. False if not positive definite.
#[allow(clippy::needless_range_loop)] // Index arithmetic reads as the textbook LDLᵀ.
pub(crate) fn row_space_step<const M: usize>(
    jw: &[Real],
    n: usize,
    e: &[Real],
    damping: Real,
    step: &mut [Real],
) -> bool {
    let mut a = [[0.0; M]; M];
    for col in jw[..n * M].chunks_exact(M) {
        for r in 0..M {
            for c in 0..=r {
                a[r][c] += col[r] * col[c];
            }
        }
    }
    for (r, row) in a.iter_mut().enumerate() {
        row[r] += damping;
    }
    // A = L D Lᵀ in place (unit L below the diagonal, D on it): no square
    // roots, one division a row.
    let mut inv_d = [0.0; M];
    for c in 0..M {
        let mut d = a[c][c];
        for k in 0..c {
            d -= a[c][k] * a[c][k] * a[k][k];
        }
        if !(d > TINY && d.is_finite()) {
            return false;
        }
        a[c][c] = d;
        inv_d[c] = 1.0 / d;
        for r in c + 1..M {
            let mut x = a[r][c];
            for k in 0..c {
                x -= a[r][k] * a[c][k] * a[k][k];
            }
            a[r][c] = x * inv_d[c];
        }
    }
    let mut y = [0.0; M];
    y.copy_from_slice(&e[..M]);
    for r in 0..M {
        for k in 0..r {
            y[r] -= a[r][k] * y[k];
        }
    }
    for r in 0..M {
        y[r] *= inv_d[r];
    }
    for r in (0..M).rev() {
        for k in r + 1..M {
            y[r] -= a[k][r] * y[k];
        }
    }
    for (s, col) in step[..n].iter_mut().zip(jw[..n * M].chunks_exact(M)) {
        *s = col.iter().zip(&y).map(|(j, y)| j * y).sum();
    }
    true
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
    fn row_space_step_equals_the_joint_space_solution() {
        // J: 3 × 4 by columns.
        let j = [1.0, 0.5, 0.0, 2.0, -1.0, 1.0, 0.0, 3.0, 1.0, -1.0, 2.0, 1.0];
        let e = [0.3, -0.2, 0.5];
        let mut step = [0.0; 4];
        assert!(row_space_step::<3>(&j, 4, &e, 0.1, &mut step));
        // (JᵀJ + 0.1 I) step = Jᵀ e
        for r in 0..4 {
            let lhs: f64 = (0..4)
                .map(|c| (0..3).map(|k| j[r * 3 + k] * j[c * 3 + k]).sum::<f64>() * step[c])
                .sum::<f64>()
                + 0.1 * step[r];
            let rhs: f64 = (0..3).map(|k| j[r * 3 + k] * e[k]).sum();
            assert!((lhs - rhs).abs() < 1e-12);
        }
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
