//! Planar arms: two or three parallel axes. The tip's rotation about the
//! common axis fixes the sum of the angles (3R), a distance the elbow
//! (subproblem 3), and the shoulder follows (subproblem 1). Up to 2 solutions.

use super::axes::MAX_JOINTS;
use super::branches::{near_singular, Branches};
use super::structure::Prepared;
use super::subproblems::{align, distance, Turn};
use super::three_parallel::perpendicular;
use crate::math::Real;
use crate::spatial::Pose;

/// Writes the branches of `target` (`base_from_tip`) into `out`.
#[inline(always)]
pub(super) fn solve(
    arm: &Prepared,
    target: &Pose,
    fallback: &[Real; MAX_JOINTS],
    out: &mut Branches,
) {
    let a = &arm.axes;
    let (k, p) = (a.h[0], &a.p);
    let d0 = p[1] - p[0];
    let (reach, sum) = if a.n == 3 {
        let r = target.rotation.mul_mat(&a.tip.rotation.transpose());
        let across = perpendicular(k);
        let (sum, _) = align(k, across, r.mul_vec(across), 0.0);
        let wrist = target.translation - r.mul_vec(a.tip.translation - p[2]);
        (wrist - p[0], Some((sum, p[2] - p[1])))
    } else {
        (target.translation - p[0], None)
    };
    let d1 = match sum {
        Some((_, d1)) => d1,
        None => a.tip.translation - p[1],
    };
    let r1 = distance(k, d1, -d0, reach.norm(), fallback[1]);
    out.singular.elbow |= near_singular(&r1);
    for t1 in r1.iter() {
        let (t0, _) = align(k, d0 + t1.rotate(k, d1), reach, fallback[0]);
        let mut turns = [Turn::ZERO; MAX_JOINTS];
        turns[0] = t0;
        turns[1] = t1;
        if let Some((s, _)) = sum {
            turns[2] = s.minus(t0).minus(t1);
        }
        out.push(turns);
    }
}
