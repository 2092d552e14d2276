//! Numbers in lanes: `W` configurations side by side, so that one
//! instruction does the same arithmetic on all of them.
//!
//! The kernels are written once, generic over [`Lane`]. `Lanes<4, true>`
//! runs inside `pulp`'s AVX2+FMA context, where LLVM turns each lane loop
//! into one 256-bit instruction and `mul_add` into a fused multiply-add;
//! `Lanes<2, false>` is the SSE2 baseline every x86-64 has (and the 128-bit
//! registers of other targets); `Lanes<1, _>` is the scalar tail of a batch,
//! with the same fusing as its path so that every configuration of one path
//! is rounded alike wherever it falls in the batch.

// Index loops, not iterator closures: everything here must inline into the
// AVX2 context (see driver.rs), and closures are where inlining stops.
#![allow(clippy::needless_range_loop)]

use std::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

use crate::math::Real;

/// A number in `WIDTH` lanes: the arithmetic the kernels need.
pub(crate) trait Lane:
    Copy
    + 'static
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
{
    /// Configurations side by side.
    const WIDTH: usize;
    /// The same number in every lane.
    fn splat(x: Real) -> Self;
    /// Sets lane `i`.
    fn set(&mut self, i: usize, x: Real);
    /// Lane `i`.
    fn lane(self, i: usize) -> Real;
    /// `self · a + b`, fused (one rounding) on the paths with FMA.
    fn mul_add(self, a: Self, b: Self) -> Self;
    /// Square root in each lane.
    fn sqrt(self) -> Self;
    /// Sine and cosine of each lane, equal to [`crate::math::sin_cos`] bit for bit.
    fn sin_cos(self) -> (Self, Self);
    /// Four numbers' lanes as rows: `rows[l][k] = xs[k].lane(l)` for each
    /// lane `l` (the rows past `WIDTH` are zero). Writing lanes back to rows
    /// is most of the work of the kernels whose answer is large (FK of every
    /// frame): on AVX2 this is loads of lane pairs and a few shuffles feeding
    /// whole-register stores, instead of sixteen single-number stores. The
    /// numbers are given by reference: read from the workspace, the compiler
    /// loads them in pairs; given as values just computed, it split the
    /// arithmetic that made them into scalar pieces to feed the shuffles.
    fn transpose4(shuffles: Shuffles, xs: [&Self; 4]) -> [[Real; 4]; 4];
}

/// `N` numbers; `FUSED` says whether `mul_add` rounds once.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Lanes<const N: usize, const FUSED: bool>(pub [Real; N]);

macro_rules! lanewise {
    ($op:ident, $f:ident, $assign:ident, $fa:ident, $sym:tt) => {
        impl<const N: usize, const F: bool> $op for Lanes<N, F> {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: Self) -> Self {
                let mut out = self.0;
                for i in 0..N {
                    out[i] = self.0[i] $sym o.0[i];
                }
                Lanes(out)
            }
        }
        impl<const N: usize, const F: bool> $assign for Lanes<N, F> {
            #[inline(always)]
            fn $fa(&mut self, o: Self) {
                *self = *self $sym o;
            }
        }
    };
}
lanewise!(Add, add, AddAssign, add_assign, +);
lanewise!(Sub, sub, SubAssign, sub_assign, -);
lanewise!(Mul, mul, MulAssign, mul_assign, *);
lanewise!(Div, div, DivAssign, div_assign, /);
impl<const N: usize, const F: bool> Neg for Lanes<N, F> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        let mut out = self.0;
        for x in out.iter_mut() {
            *x = -*x;
        }
        Lanes(out)
    }
}

impl<const N: usize, const F: bool> Lane for Lanes<N, F> {
    const WIDTH: usize = N;
    #[inline(always)]
    fn splat(x: Real) -> Self {
        Lanes([x; N])
    }
    #[inline(always)]
    fn set(&mut self, i: usize, x: Real) {
        self.0[i] = x;
    }
    #[inline(always)]
    fn lane(self, i: usize) -> Real {
        self.0[i]
    }
    #[inline(always)]
    fn mul_add(self, a: Self, b: Self) -> Self {
        let mut out = self.0;
        for i in 0..N {
            // Without FMA hardware `mul_add` is a slow library call: never taken there.
            out[i] = if F {
                self.0[i].mul_add(a.0[i], b.0[i])
            } else {
                self.0[i] * a.0[i] + b.0[i]
            };
        }
        Lanes(out)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        let mut out = self.0;
        for x in out.iter_mut() {
            *x = x.sqrt();
        }
        Lanes(out)
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        use crate::math::trig::{quadrant, reduce, reduces_fast, sin_cos_polynomials};
        let mut fast = true;
        for x in self.0 {
            fast &= reduces_fast(x);
        }
        if !fast {
            return sin_cos_slow(self);
        }
        // k in floats: AVX2 has no packed float-to-integer conversion, but
        // with SSE4.1 (on the fused path) `trunc` is one packed instruction.
        // Both give the same whole number (+ 0.0 turns trunc's -0 into 0).
        let mut k = self.0;
        let mut r = self;
        for i in 0..N {
            k[i] = if F {
                let t = self.0[i] * std::f64::consts::FRAC_2_PI;
                (t + 0.5_f64.copysign(t)).trunc() + 0.0
            } else {
                quadrant(self.0[i])
            };
            r.0[i] = reduce(self.0[i], k[i]);
        }
        let (s, c) = sin_cos_polynomials(r, Lanes::splat);
        // Each quadrant swaps and negates without rounding; k mod 4 is
        // exact in floats, so the choice compiles to compares and blends.
        let (mut sin, mut cos) = (s.0, c.0);
        for i in 0..N {
            let m = if F {
                k[i] - 4.0 * (k[i] * 0.25).floor()
            } else {
                ((k[i] as i64) & 3) as Real
            };
            let swap = m == 1.0 || m == 3.0;
            let (si, ci) = if swap {
                (c.0[i], s.0[i])
            } else {
                (s.0[i], c.0[i])
            };
            sin[i] = if m >= 2.0 { -si } else { si };
            cos[i] = if m == 1.0 || m == 2.0 { -ci } else { ci };
        }
        (Lanes(sin), Lanes(cos))
    }
    #[inline(always)]
    fn transpose4(shuffles: Shuffles, xs: [&Self; 4]) -> [[Real; 4]; 4] {
        #[cfg(target_arch = "x86_64")]
        if N == 4 {
            if let Some(avx) = shuffles {
                let [a, b, c, d] = [&xs[0].0, &xs[1].0, &xs[2].0, &xs[3].0];
                return transpose4_avx(
                    avx,
                    [
                        [a[0], a[1], c[0], c[1]],
                        [b[0], b[1], d[0], d[1]],
                        [a[2], a[3], c[2], c[3]],
                        [b[2], b[3], d[2], d[3]],
                    ],
                );
            }
        }
        let _ = shuffles;
        let mut rows = [[0.0; 4]; 4];
        for l in 0..N {
            for k in 0..4 {
                rows[l][k] = xs[k].0[l];
            }
        }
        rows
    }
}

/// The CPU's shuffle instructions, where [`Lane::transpose4`] uses them.
#[cfg(target_arch = "x86_64")]
pub(crate) type Shuffles = Option<pulp::core_arch::x86::Avx>;
/// The CPU's shuffle instructions, where [`Lane::transpose4`] uses them.
#[cfg(not(target_arch = "x86_64"))]
pub(crate) type Shuffles = ();

/// Looks the shuffles up, once per block: a check inside the lanes' loops
/// keeps a call on its cold path, and the registers spill around it.
#[inline(always)]
pub(crate) fn shuffles() -> Shuffles {
    #[cfg(target_arch = "x86_64")]
    return pulp::core_arch::x86::Avx::try_new();
    #[cfg(not(target_arch = "x86_64"))]
    ()
}

/// A 4 × 4 transpose, given the halves side by side (`t[0]` holds lanes 0
/// and 1 of numbers 0 and 2, `t[1]` of 1 and 3, `t[2]`, `t[3]` lanes 2 and 3):
/// read from memory, each is a load and an insert; one unpack per row out.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn transpose4_avx(avx: pulp::core_arch::x86::Avx, t: [[Real; 4]; 4]) -> [[Real; 4]; 4] {
    use pulp::cast;
    use std::arch::x86_64::__m256d;
    let [t0, t1, t2, t3]: [__m256d; 4] = [cast(t[0]), cast(t[1]), cast(t[2]), cast(t[3])];
    [
        cast(avx._mm256_unpacklo_pd(t0, t1)),
        cast(avx._mm256_unpackhi_pd(t0, t1)),
        cast(avx._mm256_unpacklo_pd(t2, t3)),
        cast(avx._mm256_unpackhi_pd(t2, t3)),
    ]
}

impl<const N: usize, const F: bool> Lanes<N, F> {
    /// `atan2(self, x)` in each lane (finite arguments, within 2 ulp).
    #[inline(always)]
    pub(crate) fn atan2(self, x: Self) -> Self {
        use crate::math::trig::atan_polynomial;
        use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI, SQRT_2};
        // The steps of `trig::atan2_branchless`, each across the lanes and
        // written as selects of values computed in every lane, so that each
        // compiles to packed instructions.
        let y = self.0;
        let x = x.0;
        let (mut a, mut t, mut offset) = ([0.0; N], Lanes([0.0; N]), Lanes([0.0; N]));
        for i in 0..N {
            let (ax, ay) = (x[i].abs(), y[i].abs());
            let (hi, lo) = (ax.max(ay), ax.min(ay));
            let q = lo / hi;
            a[i] = if hi > 0.0 { q } else { 0.0 };
        }
        for i in 0..N {
            let folded = (a[i] - 1.0) / (a[i] + 1.0);
            let big = a[i] > SQRT_2 - 1.0;
            t.0[i] = if big { folded } else { a[i] };
            offset.0[i] = if big { FRAC_PI_4 } else { 0.0 };
        }
        let r = atan_polynomial(t, Lanes::splat) + offset;
        let mut out = r;
        for i in 0..N {
            let steep = y[i].abs() > x[i].abs();
            let r1 = if steep { FRAC_PI_2 - r.0[i] } else { r.0[i] };
            let r2 = if x[i] < 0.0 { PI - r1 } else { r1 };
            out.0[i] = r2.copysign(y[i]);
        }
        out
    }
}

/// The lanes one at a time, where some argument is beyond the fast reduction.
#[inline(never)]
fn sin_cos_slow<const N: usize, const F: bool>(x: Lanes<N, F>) -> (Lanes<N, F>, Lanes<N, F>) {
    let (mut s, mut c) = (x, x);
    for i in 0..N {
        (s.0[i], c.0[i]) = crate::math::sin_cos(x.0[i]);
    }
    (s, c)
}

/// `a · b + c` through the lane's fusing.
#[inline(always)]
pub(crate) fn fma<L: Lane>(a: L, b: L, c: L) -> L {
    a.mul_add(b, c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lane_sine_and_cosine_equal_the_scalar_ones_bit_for_bit() {
        let angles = [
            0.0,
            -0.0,
            0.3,
            -2.9,
            3.2,
            7.5,
            -12.25,
            1e7,
            f64::NAN,
            1e-300,
            100.0,
        ];
        for pair in angles.windows(4) {
            let x = Lanes::<4, true>([pair[0], pair[1], pair[2], pair[3]]);
            let (s, c) = x.sin_cos();
            for (i, &a) in pair.iter().enumerate() {
                let (es, ec) = crate::math::sin_cos(a);
                assert_eq!(s.0[i].to_bits(), es.to_bits(), "sin {a}");
                assert_eq!(c.0[i].to_bits(), ec.to_bits(), "cos {a}");
            }
        }
    }

    #[test]
    fn lane_sweeps_equal_the_scalar_version() {
        let mut x: f64 = -50.0;
        while x < 50.0 {
            let (s, c) = Lanes::<2, false>([x, -0.7 * x]).sin_cos();
            assert_eq!((s.0[0], c.0[0]), crate::math::sin_cos(x));
            assert_eq!((s.0[1], c.0[1]), crate::math::sin_cos(-0.7 * x));
            let four = [x, -0.7 * x, 3.1 * x, -x];
            let (s, c) = Lanes::<4, true>(four).sin_cos();
            for (i, &a) in four.iter().enumerate() {
                assert_eq!((s.0[i], c.0[i]), crate::math::sin_cos(a), "{a}");
            }
            x += 0.0173;
        }
    }

    #[test]
    fn fusing_follows_the_path() {
        // 1 + 2⁻³⁰ squared: the fused product keeps the 2⁻⁶⁰ the unfused one loses.
        let x = 1.0 + 2f64.powi(-30);
        let fused = Lanes::<1, true>([x]).mul_add(Lanes([x]), Lanes([-1.0 - 2f64.powi(-29)]));
        let plain = Lanes::<1, false>([x]).mul_add(Lanes([x]), Lanes([-1.0 - 2f64.powi(-29)]));
        assert_eq!(fused.0[0], 2f64.powi(-60));
        assert_eq!(plain.0[0], 0.0);
    }
}
