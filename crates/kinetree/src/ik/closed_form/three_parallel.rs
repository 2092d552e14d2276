//! Three parallel axes (2, 3, 4) with axes 5 and 6 meeting, as on Universal
//! Robots arms: the component of the wrist point along the parallel axes
//! fixes joint 1 (subproblem 4); the same component of the tool's rotation
//! fixes joints 5 and 6 (subproblem 2); their sum and a distance give the
//! three parallel joints (subproblems 1 and 3). Up to 2 × 2 × 2 solutions.

use super::axes::MAX_JOINTS;
use super::branches::{near_singular, Branches, NEAR_SINGULAR};
use super::structure::Prepared;
use super::subproblems::{align, distance, meet, project, Turn};
use crate::math::{Real, Vec3};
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
    let (h, p) = (&a.h, &a.p);
    let k = h[1];
    let r06 = target.rotation.mul_mat(&a.tip.rotation.transpose());
    let wrist = target.translation - r06.mul_vec(a.tip.translation - p[5]);
    let x = wrist - p[0];
    let (d0, d1, d2, d3) = (p[1] - p[0], p[2] - p[1], p[3] - p[2], p[4] - p[3]);
    let across = perpendicular(k);
    let r0 = project(x, h[0], k, k.dot(d0 + d1 + d2 + d3), fallback[0]);
    out.singular.shoulder |= near_singular(&r0);
    for t0 in r0.iter() {
        let rot0 = t0.about(h[0]);
        let v = r06.tr_mul_vec(rot0.mul_vec(k));
        let (pairs, m, roots, l) = meet(h[4], k, h[5], v, (-fallback[4], fallback[5]));
        out.singular.wrist |= near_singular(&roots) || l < NEAR_SINGULAR;
        out.singular.continuum |= l == 0.0;
        let r0t06 = rot0.transpose().mul_mat(&r06);
        let x0 = rot0.tr_mul_vec(x) - d0;
        for &(a4, t5) in &pairs[..m] {
            let t4 = a4.neg();
            // R123 = R0ᵀ R06 R5ᵀ R4ᵀ, applied to the two vectors it acts on.
            let r123 = |v| r0t06.mul_vec(t5.neg().rotate(h[5], a4.rotate(h[4], v)));
            let (sum, _) = align(k, across, r123(across), 0.0);
            let y = x0 - r123(d3);
            let r2 = distance(k, d2, -d1, y.norm(), fallback[2]);
            out.singular.elbow |= near_singular(&r2);
            for t2 in r2.iter() {
                let (t1, _) = align(k, d1 + t2.rotate(k, d2), y, fallback[1]);
                let t3 = sum.minus(t1).minus(t2);
                let mut turns = [Turn::ZERO; MAX_JOINTS];
                turns[..6].copy_from_slice(&[t0, t1, t2, t3, t4, t5]);
                out.push(turns);
            }
        }
    }
}

/// A unit vector perpendicular to unit `k`.
pub(super) fn perpendicular(k: Vec3) -> Vec3 {
    let other = if k[0].abs() < 0.6 { Vec3::X } else { Vec3::Y };
    let v = k.cross(other);
    v * (1.0 / v.norm())
}
