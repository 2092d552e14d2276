//! Sines and cosines: one argument reduction for both. The batch lanes
//! (`crate::batch`) run the same reduction and polynomials. And an
//! arctangent written without branches, for lanes.

use super::Real;

/// `(sin x, cos x)`, within 2 ulp of the exact values for |x| < 2²⁰, where the
/// joint angles of FK live; larger or non-finite arguments go to the standard
/// library. One argument reduction serves both, which makes it about twice
/// as fast as the library's `sin_cos` on the forward-kinematics hot path.
#[inline]
pub fn sin_cos(x: Real) -> (Real, Real) {
    if !reduces_fast(x) {
        return x.sin_cos();
    }
    let k = quadrant(x);
    let (s, c) = sin_cos_polynomials(reduce(x, k), |x| x);
    match (k as i64) & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

/// Whether [`sin_cos`] reduces `x` itself: finite and |x| < 2²⁰ (NaN fails
/// every comparison). Larger or non-finite arguments go to the library.
#[inline(always)]
pub(crate) fn reduces_fast(x: Real) -> bool {
    x.abs() < 1048576.0
}

/// The nearest multiple `k` of π/2 to `x`, as a float.
#[inline(always)]
pub(crate) fn quadrant(x: Real) -> Real {
    // Round to nearest by truncating x·2/π ± ½ (a single instruction, unlike `round`).
    let t = x * std::f64::consts::FRAC_2_PI;
    (t + 0.5_f64.copysign(t)) as i64 as Real
}

/// `x - k·π/2` with |result| ≤ π/4, π/2 split in three so that `k·P1` and
/// `k·P2` are exact.
#[inline(always)]
pub(crate) fn reduce(x: Real, k: Real) -> Real {
    const P1: Real = 1.5707963267341256;
    const P2: Real = 6.077100506303966e-11;
    const P3: Real = 2.0222662487959506e-21;
    ((x - k * P1) - k * P2) - k * P3
}

/// Sine and cosine of `r` (|r| ≤ π/4) by minimax polynomials (the classic
/// fdlibm coefficients), evaluated in two halves (Estrin) so that the
/// multiplications overlap. Generic so that the batch lanes run the very
/// same operations on several numbers at once.
#[inline(always)]
pub(crate) fn sin_cos_polynomials<T>(r: T, k: impl Fn(Real) -> T) -> (T, T)
where
    T: Copy + std::ops::Add<Output = T> + std::ops::Mul<Output = T>,
{
    let r2 = r * r;
    let (r4, r6) = (r2 * r2, r2 * r2 * r2);
    let s_lo = k(-1.666_666_666_666_663_2e-1)
        + r2 * k(8.333_333_333_322_49e-3)
        + r4 * k(-1.984_126_982_985_795e-4);
    let s_hi = k(2.755_731_370_707_007e-6)
        + r2 * k(-2.505_076_025_340_686_3e-8)
        + r4 * k(1.589_690_995_211_55e-10);
    let s = r + r * r2 * (s_lo + r6 * s_hi);
    let c_lo = k(0.0416666666666666)
        + r2 * k(-1.388_888_888_887_411e-3)
        + r4 * k(2.480_158_728_947_673e-5);
    let c_hi = k(-2.755_731_435_139_066_3e-7)
        + r2 * k(2.087_572_321_298_175e-9)
        + r4 * k(-1.135_964_755_778_819_5e-11);
    let c = k(1.0) + k(-0.5) * r2 + r4 * (c_lo + r6 * c_hi);
    (s, c)
}

/// `atan(t)/t` on `t² ∈ [0, (√2 − 1)²]`, highest power first: a Chebyshev
/// fit (degree 12 in t², mpmath, 40 digits) whose error is 5e-20; evaluated
/// in doubles it is within 1 ulp of `atan`.
const ATAN_OVER_T: [Real; 13] = [
    0.015113765096600925,
    -0.03338782450121195,
    0.04499500728984032,
    -0.05217312574061591,
    0.05876834004614161,
    -0.06666205259976526,
    0.07692281099937744,
    -0.09090908059031191,
    0.11111111085322109,
    -0.1428571428532971,
    0.19999999999997015,
    -0.33333333333333326,
    1.0,
];

/// `atan2(y, x)` for finite arguments, within 2 ulp of the library's, with
/// no branches (selects only), in three steps the batch lanes run on
/// several numbers at once: [`atan2_reduce`], [`atan_polynomial`],
/// [`atan2_finish`].
#[cfg(test)]
#[inline(always)]
pub(crate) fn atan2_branchless(y: Real, x: Real) -> Real {
    let (t, offset) = atan2_reduce(y, x);
    atan2_finish(y, x, atan_polynomial(t, |c| c) + offset)
}

/// `|y|/|x|` or its inverse, in `[0, 1]`, reduced by
/// `atan a = π/4 + atan((a − 1)/(a + 1))` to `|t| ≤ √2 − 1`: returns `t`
/// and the offset (0 or π/4) to add to its arctangent.
#[cfg(test)]
#[inline(always)]
pub(crate) fn atan2_reduce(y: Real, x: Real) -> (Real, Real) {
    let (ax, ay) = (x.abs(), y.abs());
    let (hi, lo) = (ax.max(ay), ax.min(ay));
    let a = if hi > 0.0 { lo / hi } else { 0.0 };
    let folded = (a - 1.0) / (a + 1.0);
    if a > std::f64::consts::SQRT_2 - 1.0 {
        (folded, std::f64::consts::FRAC_PI_4)
    } else {
        (a, 0.0)
    }
}

/// `atan t` for `|t| ≤ √2 − 1`: `t · P(t²)`, the polynomial in pairs
/// (Estrin) so that its multiplications overlap instead of waiting on each
/// other as Horner's do.
#[inline(always)]
pub(crate) fn atan_polynomial<T>(t: T, k: impl Fn(Real) -> T) -> T
where
    T: Copy + std::ops::Add<Output = T> + std::ops::Mul<Output = T>,
{
    let c = |i: usize| k(ATAN_OVER_T[12 - i]);
    let z = t * t;
    let z2 = z * z;
    let z4 = z2 * z2;
    let z8 = z4 * z4;
    // Coefficient i multiplies zⁱ.
    let p01 = c(0) + c(1) * z;
    let p23 = c(2) + c(3) * z;
    let p45 = c(4) + c(5) * z;
    let p67 = c(6) + c(7) * z;
    let p89 = c(8) + c(9) * z;
    let p1011 = c(10) + c(11) * z;
    let p0_3 = p01 + p23 * z2;
    let p4_7 = p45 + p67 * z2;
    let p8_11 = p89 + p1011 * z2;
    let p8_12 = p8_11 + c(12) * z4;
    let p0_7 = p0_3 + p4_7 * z4;
    t * (p0_7 + p8_12 * z8)
}

/// The angle in `[0, π/4]`-folded form `r` put back in the quadrant of `(x, y)`.
#[cfg(test)]
#[inline(always)]
pub(crate) fn atan2_finish(y: Real, x: Real, r: Real) -> Real {
    use std::f64::consts::{FRAC_PI_2, PI};
    let r = if y.abs() > x.abs() { FRAC_PI_2 - r } else { r };
    let r = if x < 0.0 { PI - r } else { r };
    r.copysign(y)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn branchless_arctangent_is_within_two_ulp_of_the_library() {
        let mut rng = crate::random::Rng::new(3);
        let mut worst: Real = 0.0;
        for i in 0..200_000 {
            let scale = [1e-8, 1.0, 1e8][i % 3];
            let (y, x) = (rng.uniform(-1.0, 1.0) * scale, rng.uniform(-1.0, 1.0));
            let (got, want) = (atan2_branchless(y, x), y.atan2(x));
            let ulp = want.abs().max(Real::MIN_POSITIVE) * Real::EPSILON;
            worst = worst.max((got - want).abs() / ulp);
        }
        assert!(worst <= 2.0, "{worst} ulp");
        let edges: [(Real, Real); 9] = [
            (0.0, 1.0),
            (0.0, -1.0),
            (-0.0, -1.0),
            (1.0, 0.0),
            (-1.0, 0.0),
            (0.0, 0.0),
            (1.0, 1.0),
            (-1.0, -1.0),
            (3.0, -3.0),
        ];
        for (y, x) in edges {
            assert!(
                (atan2_branchless(y, x) - y.atan2(x)).abs() <= 4e-16,
                "{y} {x}"
            );
        }
    }
}
