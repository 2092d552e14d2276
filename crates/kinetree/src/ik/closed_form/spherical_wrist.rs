//! Spherical wrist: axes 4, 5 and 6 meet in the wrist centre, so the first
//! three joints alone place it (by one of the four positionings), and the
//! wrist then orients the tool (subproblem 2 for joints 4 and 5, subproblem
//! 1 for joint 6). Up to 2 × 2 × 2 solutions.

use super::axes::MAX_JOINTS;
use super::branches::{near_singular, Branches, NEAR_SINGULAR};
use super::structure::{Positioning, Prepared};
use super::subproblems::{align, distance, meet, project, Turn};
use crate::math::Real;
use crate::spatial::Pose;

/// Writes the branches of `target` (`base_from_tip`) into `out`; `fallback`
/// gives the angles of joints that turn out free.
#[inline(always)]
pub(super) fn solve(
    arm: &Prepared,
    positioning: Positioning,
    target: &Pose,
    fallback: &[Real; MAX_JOINTS],
    out: &mut Branches,
) {
    let a = &arm.axes;
    let (h, p) = (&a.h, &a.p);
    let r06 = target.rotation.mul_mat(&a.tip.rotation.transpose());
    let wrist = target.translation - r06.mul_vec(a.tip.translation - p[5]);
    let x = wrist - p[0];
    let (d0, d1, d2) = (p[1] - p[0], p[2] - p[1], p[3] - p[2]);
    // The first three angles, up to four sets.
    let mut arms = [[Turn::ZERO; 3]; 4];
    let mut n = 0;
    let mut push = |t: [Turn; 3]| {
        arms[n] = t;
        n += 1;
    };
    let s = &mut out.singular;
    match positioning {
        Positioning::NearPairParallel => {
            let r0 = project(x, h[0], h[1], h[1].dot(d0 + d1 + d2), fallback[0]);
            s.shoulder |= near_singular(&r0);
            for t0 in r0.iter() {
                let y = t0.about(h[0]).tr_mul_vec(x) - d0;
                let r2 = distance(h[2], d2, -d1, y.norm(), fallback[2]);
                s.elbow |= near_singular(&r2);
                for t2 in r2.iter() {
                    let (t1, l) = align(h[1], d1 + t2.rotate(h[2], d2), y, fallback[1]);
                    s.shoulder |= l < NEAR_SINGULAR;
                    push([t0, t1, t2]);
                }
            }
        }
        Positioning::FarPairMeet => {
            let r2 = distance(h[2], d2, -d1, x.norm(), fallback[2]);
            s.elbow |= near_singular(&r2);
            for t2 in r2.iter() {
                let u = d1 + t2.rotate(h[2], d2);
                let (pairs, m, roots, l) = meet(h[0], x, h[1], u, (-fallback[0], fallback[1]));
                s.shoulder |= near_singular(&roots) || l < NEAR_SINGULAR;
                for &(a0, b1) in &pairs[..m] {
                    push([a0.neg(), b1, t2]);
                }
            }
        }
        Positioning::NearPairMeet => {
            let r0 = distance(h[0], d0, x, d2.norm(), fallback[0]);
            s.elbow |= near_singular(&r0);
            for t0 in r0.iter() {
                let y = t0.about(h[0]).tr_mul_vec(x) - d0;
                let (pairs, m, roots, l) = meet(h[1], y, h[2], d2, (-fallback[1], fallback[2]));
                s.shoulder |= near_singular(&roots) || l < NEAR_SINGULAR;
                for &(a1, b2) in &pairs[..m] {
                    push([t0, a1.neg(), b2]);
                }
            }
        }
        Positioning::FarPairParallel => {
            let r2 = project(h[0], h[2], d2, h[0].dot(x) - h[0].dot(d0 + d1), fallback[2]);
            s.elbow |= near_singular(&r2);
            for t2 in r2.iter() {
                let u = d1 + t2.rotate(h[2], d2);
                let r0 = distance(h[0], d0, x, u.norm(), fallback[0]);
                s.shoulder |= near_singular(&r0);
                for t0 in r0.iter() {
                    let y = t0.about(h[0]).tr_mul_vec(x) - d0;
                    let (t1, l) = align(h[1], u, y, fallback[1]);
                    s.shoulder |= l < NEAR_SINGULAR;
                    push([t0, t1, t2]);
                }
            }
        }
    }
    for t in &arms[..n] {
        let r03 = t[0]
            .about(h[0])
            .mul_mat(&t[1].about(h[1]))
            .mul_mat(&t[2].about(h[2]));
        let r36 = r03.transpose().mul_mat(&r06);
        let (pairs, m, roots, l) = meet(
            h[3],
            r36.mul_vec(h[5]),
            h[4],
            h[5],
            (-fallback[3], fallback[4]),
        );
        out.singular.wrist |= near_singular(&roots) || l < NEAR_SINGULAR;
        for &(a3, b4) in &pairs[..m] {
            let r34 = a3.neg().about(h[3]).mul_mat(&b4.about(h[4]));
            let (t5, l) = align(h[5], h[4], r34.tr_mul_vec(r36.mul_vec(h[4])), fallback[5]);
            out.singular.wrist |= l < NEAR_SINGULAR;
            out.singular.continuum |= l == 0.0 || roots.continuum;
            let mut turns = [Turn::ZERO; MAX_JOINTS];
            turns[..6].copy_from_slice(&[t[0], t[1], t[2], a3.neg(), b4, t5]);
            out.push(turns);
        }
    }
}
