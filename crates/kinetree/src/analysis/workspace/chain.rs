//! The sampled chain's end pose for two configurations at once, in lanes.

use crate::math::{sin_cos_lanes, Lanes, Real};
use crate::model::Model;
use crate::spatial::Pose;

/// World poses of the chain's end for two configurations, every joint an
/// axis rotation: `world_pose` of [`crate::model::joint`] on two lanes.
#[inline(always)]
pub(super) fn chain_pair(
    model: &Model,
    support: &[usize],
    qa: &[Real],
    qb: &[Real],
) -> (Pose, Pose) {
    let splat = Lanes::splat;
    let zero = splat(0.0);
    let mut r = [[zero; 3]; 3];
    for (k, row) in r.iter_mut().enumerate() {
        row[k] = splat(1.0);
    }
    let mut t = [zero; 3];
    for &i in support {
        let j = &model.joints[i];
        let (pr, pt) = (&j.placement.rotation.0, &j.placement.translation.0);
        // t += R · placement.t
        let mut nt = t;
        for (row, out) in nt.iter_mut().enumerate() {
            *out = t[row]
                + (r[row][0] * splat(pt[0]) + r[row][1] * splat(pt[1]) + r[row][2] * splat(pt[2]));
        }
        // A = R · placement.R (columns picked when the placement permutes axes)
        let mut a = [[zero; 3]; 3];
        match j.placement_columns {
            Some(cols) => {
                for (c, (m, sign)) in cols.iter().enumerate() {
                    for row in 0..3 {
                        a[row][c] = r[row][*m] * splat(*sign);
                    }
                }
            }
            None => {
                for row in 0..3 {
                    for c in 0..3 {
                        a[row][c] = r[row][0] * splat(pr[0][c])
                            + r[row][1] * splat(pr[1][c])
                            + r[row][2] * splat(pr[2][c]);
                    }
                }
            }
        }
        let (s, c) = sin_cos_lanes(Lanes([qa[j.idx_q], qb[j.idx_q]]));
        // Right-multiplying by the axis rotation mixes two columns of A.
        let (u, v) = match j.motion.axis_index() {
            0 => (1, 2),
            1 => (2, 0),
            _ => (0, 1),
        };
        for row in a.iter_mut() {
            let (x, y) = (row[u], row[v]);
            row[u] = x * c + y * s;
            row[v] = y * c - x * s;
        }
        r = a;
        t = nt;
    }
    let pose = |lane: usize| {
        let mut p = Pose::IDENTITY;
        for (row, (out, lanes)) in p.rotation.0.iter_mut().zip(&r).enumerate() {
            for (x, l) in out.iter_mut().zip(lanes) {
                *x = l.0[lane];
            }
            p.translation.0[row] = t[row].0[lane];
        }
        p
    };
    (pose(0), pose(1))
}
