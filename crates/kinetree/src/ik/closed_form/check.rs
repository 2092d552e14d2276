//! The angles of a family's branches and their FK check, several branches at
//! once in SIMD lanes (the batch module's `Lanes`: 4 per AVX2 register where
//! the CPU has it). Each joint's angle is taken from the sine and cosine the
//! solver found (one arctangent); the check then starts again from that
//! angle: one sine and cosine and a few multiply-adds from constants made
//! once per chain, `R = I + s K + (1 − c) K²`, `t = −(s K p + (1 − c) K² p)`
//! with `K = [h]×`, all in the base frame.

use super::axes::{Axes, MAX_JOINTS};
use super::branches::{Branches, MAX_BRANCHES};
use crate::batch::lanes::{fma, Lane, Lanes};
use crate::math::Real;
use crate::spatial::Pose;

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
        if let Some(avx2) = pulp::x86::V3::try_new() {
            avx2.vectorize(job);
        } else {
            job.run::<2, false>();
        }
        #[cfg(not(target_arch = "x86_64"))]
        job.run::<2, false>();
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
    #[inline(always)]
    fn run<const N: usize, const F: bool>(self) {
        let mut first = 0;
        while first < self.b.count {
            block::<N, F>(self.checker, self.target, self.b, first, self.out);
            first += N;
        }
    }
}

#[cfg(target_arch = "x86_64")]
impl pulp::NullaryFnOnce for Job<'_> {
    type Output = ();
    #[inline(always)]
    fn call(self) {
        self.run::<4, true>();
    }
}

/// Branches `first..first + N` (lanes past the count repeat the first).
#[inline(always)]
fn block<const N: usize, const F: bool>(
    c: &Checker,
    target: &Pose,
    b: &mut Branches,
    first: usize,
    out: &mut [(Real, Real); MAX_BRANCHES],
) {
    type L<const N: usize, const F: bool> = Lanes<N, F>;
    let count = b.count;
    let one = L::<N, F>::splat(1.0);
    let zero = L::<N, F>::splat(0.0);
    let mut r = [zero; 9];
    r[0] = one;
    r[4] = one;
    r[8] = one;
    let mut t = [zero; 3];
    // Every joint's angle first: the arctangents do not wait on each other.
    let mut angles = [zero; MAX_JOINTS];
    for i in 0..c.n {
        let (mut sin, mut cos) = (zero, zero);
        for l in 0..N {
            let k = if first + l < count { first + l } else { first };
            sin.set(l, b.turns[k][i].sin);
            cos.set(l, b.turns[k][i].cos);
        }
        angles[i] = sin.atan2(cos);
        for l in 0..N {
            if first + l < count {
                b.theta[first + l][i] = angles[i].lane(l);
            }
        }
    }
    for (i, &angle) in angles.iter().enumerate().take(c.n) {
        // The check starts again from the angle returned.
        let (s, co) = angle.sin_cos();
        let v = one - co;
        let mut ri = [zero; 9];
        for (e, x) in ri.iter_mut().enumerate() {
            *x = fma(
                s,
                L::<N, F>::splat(c.k[i][e]),
                v * L::<N, F>::splat(c.k2[i][e]),
            );
        }
        ri[0] += one;
        ri[4] += one;
        ri[8] += one;
        let mut u = [zero; 3];
        for (d, x) in u.iter_mut().enumerate() {
            *x = -fma(
                s,
                L::<N, F>::splat(c.kp[i][d]),
                v * L::<N, F>::splat(c.k2p[i][d]),
            );
        }
        for row in 0..3 {
            t[row] += fma(
                r[3 * row],
                u[0],
                fma(r[3 * row + 1], u[1], r[3 * row + 2] * u[2]),
            );
        }
        let mut next = [zero; 9];
        for row in 0..3 {
            for col in 0..3 {
                next[3 * row + col] = fma(
                    r[3 * row],
                    ri[col],
                    fma(r[3 * row + 1], ri[3 + col], r[3 * row + 2] * ri[6 + col]),
                );
            }
        }
        r = next;
    }
    let tip = &c.tip;
    let mut ep2 = zero;
    let mut chord2 = zero;
    for row in 0..3 {
        let p = fma(
            r[3 * row],
            L::<N, F>::splat(tip.translation[0]),
            fma(
                r[3 * row + 1],
                L::<N, F>::splat(tip.translation[1]),
                fma(r[3 * row + 2], L::<N, F>::splat(tip.translation[2]), t[row]),
            ),
        );
        let d = p - L::<N, F>::splat(target.translation[row]);
        ep2 = fma(d, d, ep2);
        for col in 0..3 {
            let e = fma(
                r[3 * row],
                L::<N, F>::splat(tip.rotation.0[0][col]),
                fma(
                    r[3 * row + 1],
                    L::<N, F>::splat(tip.rotation.0[1][col]),
                    fma(
                        r[3 * row + 2],
                        L::<N, F>::splat(tip.rotation.0[2][col]),
                        L::<N, F>::splat(-target.rotation.0[row][col]),
                    ),
                ),
            );
            chord2 = fma(e, e, chord2);
        }
    }
    for l in 0..N {
        if first + l < count {
            out[first + l] = (ep2.lane(l), chord2.lane(l));
        }
    }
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
        let got = checker.angles_and_errors(&target, &mut b);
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
