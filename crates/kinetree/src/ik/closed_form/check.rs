//! The angles of a family's branches and their FK check, several branches at
//! once in SIMD lanes (the batch module's `Lanes` for the arctangents and
//! sines; the chain's product in pulp's 256-bit vectors where the CPU has
//! AVX2, 4 or 8 lanes at once; 2 lanes of SSE2 otherwise). Each joint's angle is taken from the sine and cosine the
//! solver found (one arctangent); the check then starts again from that
//! angle: one sine and cosine and a few multiply-adds from constants made
//! once per chain, `R = I + s K + (1 − c) K²`, `t = −(s K p + (1 − c) K² p)`
//! with `K = [h]×`, all in the base frame.

use super::axes::{Axes, MAX_JOINTS};
use super::branches::{Branches, MAX_BRANCHES};
use crate::batch::lanes::{fma, Lane, Lanes};
use crate::math::Real;
use crate::spatial::Pose;
use std::ops::{Add, AddAssign, Mul, Sub};

/// Below this half-chord the rotation angle is its series `2x (1 + x²/6)`
/// (exact to rounding), saving the arcsine.
const SERIES_CHORD: Real = 1e-4;

/// A chain's constants for checking branches.
#[derive(Clone, Copy, Debug)]
pub(super) struct Checker {
    n: usize,
    k: [[Real; 9]; MAX_JOINTS],
    k2: [[Real; 9]; MAX_JOINTS],
    kp: [[Real; 3]; MAX_JOINTS],
    k2p: [[Real; 3]; MAX_JOINTS],
    tip: Pose,
}

impl Checker {
    pub fn new(a: &Axes) -> Checker {
        let mut c = Checker {
            n: a.n,
            k: [[0.0; 9]; MAX_JOINTS],
            k2: [[0.0; 9]; MAX_JOINTS],
            kp: [[0.0; 3]; MAX_JOINTS],
            k2p: [[0.0; 3]; MAX_JOINTS],
            tip: a.tip,
        };
        for i in 0..a.n {
            let [x, y, z] = a.h[i].0;
            c.k[i] = [0.0, -z, y, z, 0.0, -x, -y, x, 0.0];
            c.k2[i] = [
                x * x - 1.0,
                x * y,
                x * z,
                y * x,
                y * y - 1.0,
                y * z,
                z * x,
                z * y,
                z * z - 1.0,
            ];
            c.kp[i] = a.h[i].cross(a.p[i]).0;
            c.k2p[i] = (a.h[i] * a.h[i].dot(a.p[i]) - a.p[i]).0;
        }
        c
    }

    /// Sets the angles of the branches of `b` from their turns, then returns
    /// each branch's position error (m) and rotation error (rad) for
    /// `target`. The rotation error comes from the chordal distance,
    /// `|R − R*|_F = √8 sin(θ/2)`, accurate down to rounding (unlike the
    /// trace's arccosine).
    pub fn angles_and_errors(
        &self,
        target: &Pose,
        b: &mut Branches,
    ) -> [(Real, Real); MAX_BRANCHES] {
        let mut squares = [(0.0, 0.0); MAX_BRANCHES];
        let job = Job {
            checker: self,
            target,
            b,
            out: &mut squares,
        };
        #[cfg(target_arch = "x86_64")]
        if let Some(simd) = pulp::x86::V3::try_new() {
            simd.vectorize(AvxJob(job, simd));
        } else {
            job.run::<2, false, _>(Lanes::<2, false>::splat(0.0));
        }
        #[cfg(not(target_arch = "x86_64"))]
        job.run::<2, false, _>(Lanes::<2, false>::splat(0.0));
        let mut out = [(0.0, 0.0); MAX_BRANCHES];
        for (o, &(p2, c2)) in out.iter_mut().zip(&squares).take(b.count) {
            let half = (c2.sqrt() / 8f64.sqrt()).min(1.0);
            let angle = if half < SERIES_CHORD {
                2.0 * half * (1.0 + half * half / 6.0)
            } else {
                2.0 * half.asin()
            };
            *o = (p2.sqrt(), angle);
        }
        out
    }
}

/// One call's branches, `N` at a time.
struct Job<'a> {
    checker: &'a Checker,
    target: &'a Pose,
    b: &'a mut Branches,
    /// Squared position error and squared chord per branch.
    out: &'a mut [(Real, Real); MAX_BRANCHES],
}

impl Job<'_> {
    /// Every block, the chain's arithmetic done in `V` (`proto` carries its
    /// path).
    #[inline(always)]
    fn run<const N: usize, const F: bool, V: Vector<N>>(self, proto: V) {
        let mut first = 0;
        while first < self.b.count {
            block::<N, F, V>(proto, self.checker, self.target, self.b, first, self.out);
            first += N;
        }
    }
}

/// The job on AVX2 with FMA.
#[cfg(target_arch = "x86_64")]
struct AvxJob<'a>(Job<'a>, pulp::x86::V3);

#[cfg(target_arch = "x86_64")]
impl pulp::NullaryFnOnce for AvxJob<'_> {
    type Output = ();
    #[inline(always)]
    fn call(self) {
        let simd = self.1;
        // Eight lanes in one pass where there are more than four branches:
        // two independent chains keep both FMA units busy (ur5: 2.27 →
        // 2.05–2.18 µs a solve against two passes of four).
        if self.0.b.count <= 4 {
            self.0.run::<4, true, _>(Avx::<1>::zero(simd));
        } else {
            self.0.run::<8, true, _>(Avx::<2>::zero(simd));
        }
    }
}

/// The arithmetic of the chain's product: written with the lanes' loops,
/// LLVM split the 3 × 3 products into scalar pieces (a third of the
/// instructions were lane extracts), so AVX2 uses pulp's 256-bit vectors
/// themselves.
trait Vector<const N: usize>:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + AddAssign
{
    /// `x` in every lane, on `self`'s path.
    fn like(self, x: Real) -> Self;
    /// `self · a + b`, fused where the path fuses.
    fn fused(self, a: Self, b: Self) -> Self;
    /// The numbers `x`, on `self`'s path.
    fn with_lanes(self, x: [Real; N]) -> Self;
    /// The lanes as numbers.
    fn to_lanes(self) -> [Real; N];
}

impl<const N: usize, const F: bool> Vector<N> for Lanes<N, F> {
    #[inline(always)]
    fn like(self, x: Real) -> Self {
        Lanes::splat(x)
    }
    #[inline(always)]
    fn fused(self, a: Self, b: Self) -> Self {
        fma(self, a, b)
    }
    #[inline(always)]
    fn with_lanes(self, x: [Real; N]) -> Self {
        Lanes(x)
    }
    #[inline(always)]
    fn to_lanes(self) -> [Real; N] {
        self.0
    }
}

/// `4 M` numbers in `M` AVX registers, with the token that proves the CPU
/// has them.
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy)]
struct Avx<const M: usize> {
    simd: pulp::x86::V3,
    v: [pulp::f64x4; M],
}

#[cfg(target_arch = "x86_64")]
impl<const M: usize> Avx<M> {
    #[inline(always)]
    fn zero(simd: pulp::x86::V3) -> Self {
        Avx {
            simd,
            v: [simd.splat_f64x4(0.0); M],
        }
    }
    #[inline(always)]
    fn splat(self, x: Real) -> Self {
        Avx {
            simd: self.simd,
            v: [self.simd.splat_f64x4(x); M],
        }
    }
    #[inline(always)]
    fn mul_add(self, a: Self, b: Self) -> Self {
        let mut v = self.v;
        for m in 0..M {
            v[m] = self.simd.mul_add_f64x4(self.v[m], a.v[m], b.v[m]);
        }
        Avx { simd: self.simd, v }
    }
}

#[cfg(target_arch = "x86_64")]
macro_rules! avx_op {
    ($op:ident, $f:ident, $simd:ident) => {
        impl<const M: usize> $op for Avx<M> {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: Self) -> Self {
                let mut v = self.v;
                for m in 0..M {
                    v[m] = self.simd.$simd(self.v[m], o.v[m]);
                }
                Avx { simd: self.simd, v }
            }
        }
    };
}
#[cfg(target_arch = "x86_64")]
avx_op!(Add, add, add_f64x4);
#[cfg(target_arch = "x86_64")]
avx_op!(Sub, sub, sub_f64x4);
#[cfg(target_arch = "x86_64")]
avx_op!(Mul, mul, mul_f64x4);

#[cfg(target_arch = "x86_64")]
impl<const M: usize> AddAssign for Avx<M> {
    #[inline(always)]
    fn add_assign(&mut self, o: Self) {
        *self = *self + o;
    }
}

/// `Avx<M>` as a `Vector` of `4 M` lanes (one impl per width: stable Rust
/// cannot write `Vector<{ 4 * M }>`).
#[cfg(target_arch = "x86_64")]
macro_rules! avx_vector {
    ($m:literal, $n:literal) => {
        impl Vector<$n> for Avx<$m> {
            #[inline(always)]
            fn like(self, x: Real) -> Self {
                self.splat(x)
            }
            #[inline(always)]
            fn fused(self, a: Self, b: Self) -> Self {
                self.mul_add(a, b)
            }
            #[inline(always)]
            fn with_lanes(self, x: [Real; $n]) -> Self {
                let mut v = self.v;
                for m in 0..$m {
                    v[m] = pulp::f64x4(x[4 * m], x[4 * m + 1], x[4 * m + 2], x[4 * m + 3]);
                }
                Avx { simd: self.simd, v }
            }
            #[inline(always)]
            fn to_lanes(self) -> [Real; $n] {
                let mut x = [0.0; $n];
                for m in 0..$m {
                    let r = self.v[m];
                    x[4 * m..4 * m + 4].copy_from_slice(&[r.0, r.1, r.2, r.3]);
                }
                x
            }
        }
    };
}
#[cfg(target_arch = "x86_64")]
avx_vector!(1, 4);
#[cfg(target_arch = "x86_64")]
avx_vector!(2, 8);

/// Branches `first..first + N` (lanes past the count repeat the first).
#[inline(always)]
fn block<const N: usize, const F: bool, V: Vector<N>>(
    proto: V,
    c: &Checker,
    target: &Pose,
    b: &mut Branches,
    first: usize,
    out: &mut [(Real, Real); MAX_BRANCHES],
) {
    let count = b.count;
    let zero = Lanes::<N, F>::splat(0.0);
    // Every joint's angle first: the arctangents do not wait on each other.
    // The check starts again from the angle returned.
    let mut turns = [(proto, proto); MAX_JOINTS];
    for i in 0..c.n {
        let (mut sin, mut cos) = (zero, zero);
        for l in 0..N {
            let k = if first + l < count { first + l } else { first };
            sin.set(l, b.turns[k][i].sin);
            cos.set(l, b.turns[k][i].cos);
        }
        let angle = sin.atan2(cos);
        for l in 0..N {
            if first + l < count {
                b.theta[first + l][i] = angle.lane(l);
            }
        }
        let (s, co) = angle.sin_cos();
        turns[i] = (proto.with_lanes(s.0), proto.with_lanes(co.0));
    }
    let (ep2, chord2) = chain_errors(proto, c, target, &turns);
    let (ep2, chord2) = (ep2.to_lanes(), chord2.to_lanes());
    for l in 0..N {
        if first + l < count {
            out[first + l] = (ep2[l], chord2[l]);
        }
    }
}

/// The squared position error and squared chord of the chain at the joint
/// turns `(sin, cos)`, in `V`'s lanes.
#[inline(always)]
fn chain_errors<const N: usize, V: Vector<N>>(
    proto: V,
    c: &Checker,
    target: &Pose,
    turns: &[(V, V); MAX_JOINTS],
) -> (V, V) {
    // The product starts as the first joint's motion (no product with the
    // identity).
    let (mut r, mut t) = joint_motion(proto, c, 0, turns[0]);
    for (i, &turn) in turns.iter().enumerate().take(c.n).skip(1) {
        let (ri, u) = joint_motion(proto, c, i, turn);
        for row in 0..3 {
            t[row] += r[3 * row].fused(u[0], r[3 * row + 1].fused(u[1], r[3 * row + 2] * u[2]));
        }
        let mut next = r;
        for row in 0..3 {
            for col in 0..3 {
                next[3 * row + col] = r[3 * row].fused(
                    ri[col],
                    r[3 * row + 1].fused(ri[3 + col], r[3 * row + 2] * ri[6 + col]),
                );
            }
        }
        r = next;
    }
    // `|R·Rtip − R*|_F = |R − R*·Rtipᵀ|_F` (Rtip is a rotation): the tip's
    // rotation is moved onto the target once per call, not once per lane.
    let aim = target.rotation.mul_mat(&c.tip.rotation.transpose());
    let tip = &c.tip.translation;
    let mut ep2 = proto.like(0.0);
    let mut chord2 = ep2;
    for row in 0..3 {
        let p = r[3 * row].fused(
            proto.like(tip[0]),
            r[3 * row + 1].fused(
                proto.like(tip[1]),
                r[3 * row + 2].fused(proto.like(tip[2]), t[row]),
            ),
        );
        let d = p - proto.like(target.translation[row]);
        ep2 = d.fused(d, ep2);
        for col in 0..3 {
            let e = r[3 * row + col] - proto.like(aim.0[row][col]);
            chord2 = e.fused(e, chord2);
        }
    }
    (ep2, chord2)
}

/// Joint `i`'s motion at `(sin, cos)` in the base frame: its rotation
/// `I + s K + (1 − c) K²` (rows) and translation `−(s K p + (1 − c) K² p)`.
#[inline(always)]
fn joint_motion<const N: usize, V: Vector<N>>(
    proto: V,
    c: &Checker,
    i: usize,
    (s, co): (V, V),
) -> ([V; 9], [V; 3]) {
    let one = proto.like(1.0);
    let v = one - co;
    let mut ri = [proto; 9];
    for (e, x) in ri.iter_mut().enumerate() {
        *x = s.fused(proto.like(c.k[i][e]), v * proto.like(c.k2[i][e]));
    }
    ri[0] += one;
    ri[4] += one;
    ri[8] += one;
    let mut u = [proto; 3];
    for (d, x) in u.iter_mut().enumerate() {
        *x = s.fused(proto.like(-c.kp[i][d]), v * proto.like(-c.k2p[i][d]));
    }
    (ri, u)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ik::closed_form::subproblems::Turn;
    use crate::math::{Mat3, Vec3};
    use crate::random::Rng;

    #[test]
    fn lane_checks_equal_the_chain_pose_errors() {
        let mut rng = Rng::new(9);
        let mut a = Axes {
            n: 6,
            h: [Vec3::ZERO; MAX_JOINTS],
            p: [Vec3::ZERO; MAX_JOINTS],
            tip: Pose::new(
                Mat3::from_axis_angle(Vec3::Y, 0.4),
                Vec3::new(0.1, 0.0, 0.2),
            ),
        };
        for i in 0..6 {
            let v = Vec3::new(rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0), 0.5);
            a.h[i] = v.normalized().unwrap();
            a.p[i] = Vec3::new(rng.uniform(-1.0, 1.0), 0.2, rng.uniform(-1.0, 1.0));
        }
        let checker = Checker::new(&a);
        let target = a.pose(&[0.1, 0.2, 0.3, 0.4, 0.5, 0.6]);
        let mut b = Branches::new();
        let mut thetas = Vec::new();
        for k in 0..7 {
            let mut turns = [Turn::ZERO; MAX_JOINTS];
            let mut theta = [0.0; MAX_JOINTS];
            for i in 0..6 {
                theta[i] =
                    0.1 * (i + 1) as Real + if k == 0 { 0.0 } else { rng.uniform(-0.5, 0.5) };
                turns[i] = Turn::of(theta[i]);
            }
            thetas.push(theta);
            b.push(turns);
        }
        let mut baseline = b;
        let mut few = b;
        few.count = 3;
        let got = checker.angles_and_errors(&target, &mut b);
        // Four lanes (three branches) and eight (seven) agree.
        let got_few = checker.angles_and_errors(&target, &mut few);
        for k in 0..3 {
            assert!((got_few[k].0 - got[k].0).abs() < 1e-12, "{k}");
            assert!((got_few[k].1 - got[k].1).abs() < 1e-12, "{k}");
        }
        // The SSE2 path (the AVX2 one above on CPUs that have it) agrees.
        let mut squares = [(0.0, 0.0); MAX_BRANCHES];
        let job = Job {
            checker: &checker,
            target: &target,
            b: &mut baseline,
            out: &mut squares,
        };
        job.run::<2, false, _>(Lanes::<2, false>::splat(0.0));
        for k in 0..7 {
            assert_eq!(baseline.theta[k], b.theta[k]);
            let (p2, c2) = squares[k];
            assert!(
                (p2.sqrt() - got[k].0).abs() < 1e-12,
                "{k}: {p2} {:?}",
                got[k]
            );
            let half = (c2.sqrt() / 8f64.sqrt()).min(1.0);
            assert!((2.0 * half.asin() - got[k].1).abs() < 1e-9, "{k}: {c2}");
        }
        assert!(got[0].0 < 1e-14 && got[0].1 < 1e-14, "{:?}", got[0]);
        for k in 1..7 {
            for i in 0..6 {
                assert!((b.theta[k][i] - thetas[k][i]).abs() < 1e-15);
            }
            let (ep, er) = a.errors(&target, &b.theta[k][..6]);
            assert!((got[k].0 - ep).abs() < 1e-12, "{k}: {:?} {ep}", got[k]);
            assert!((got[k].1 - er).abs() < 1e-9, "{k}: {:?} {er}", got[k]);
        }
    }
}
