//! One configuration evaluated: each goal's error and Jacobian rows over the
//! active DOFs (mimic columns folded in), weighted.

use super::{Eval, IkSolver};
use crate::ik::{finite_norm, Goal};
use crate::kinematics::{fill_frame_jacobian, place_support, Reference};
use crate::math::Real;
use crate::spatial::Pose;

impl IkSolver<'_> {
    /// Errors (and, into `jm_try`/`e_try`, Jacobian rows and residuals) at `q`.
    pub(super) fn evaluate(&mut self, goals: &[Goal], q: &[Real], with_jacobian: bool) -> Eval {
        let m = self.model;
        let mut row = 0;
        let (mut cost, mut worst_p, mut worst_r): (Real, Real, Real) = (0.0, 0.0, 0.0);
        for (gi, g) in goals.iter().enumerate() {
            let f = &m.frames[g.frame];
            let row0 = row;
            if with_jacobian {
                self.place_with_jacobian(q, g);
            } else {
                place_support(m, &mut self.data, q, f.parent_joint);
            }
            let pose = self.data.world_from_joint[f.parent_joint].compose(&f.placement);
            let (err, np, nr) = goal_error(g, &pose);
            for (&x, _) in err.iter().zip(&g.mask).filter(|(_, m)| **m) {
                let w = g.weight;
                self.e_try[row] = w * x;
                cost += 0.5 * (w * x) * (w * x);
                row += 1;
            }
            if with_jacobian {
                self.fill_goal_rows(row0, g);
            }
            let np = finite_norm(np, &err[..3]);
            let nr = nr.sqrt();
            self.goal_errors[gi] = (np, nr);
            worst_p = worst_p.max(np);
            worst_r = worst_r.max(nr);
        }
        Eval {
            cost,
            position: worst_p,
            rotation: worst_r,
        }
    }

    /// Places `g`'s frame's support at `q` and fills `self.jac` with its
    /// frame's local-world-aligned Jacobian.
    pub(super) fn place_with_jacobian(&mut self, q: &[Real], g: &Goal) {
        let m = self.model;
        place_support(m, &mut self.data, q, m.frames[g.frame].parent_joint);
        fill_frame_jacobian(
            m,
            &self.data,
            g.frame,
            Reference::LocalWorldAligned,
            &mut self.jac,
        );
    }

    /// Rows `row0..` of `jm_try` from the rows of `self.jac` that `g` constrains, scaled by its weight.
    pub(super) fn fill_goal_rows(&mut self, row0: usize, g: &Goal) {
        // By columns: entry (row, c) at c·rows + row.
        let (rows, w) = (self.rows, g.weight);
        let full = g.mask == [true; 6];
        for (c, &dof) in self.dofs.iter().enumerate() {
            let src = &self.jac.cols[dof];
            let dst = &mut self.jm_try[c * rows + row0..];
            if full {
                // The common full-pose goal: six rows straight across.
                for (d, x) in dst[..6].iter_mut().zip(src) {
                    *d = w * x;
                }
                continue;
            }
            let constrained = src.iter().zip(&g.mask).filter(|(_, m)| **m);
            for (d, (x, _)) in dst.iter_mut().zip(constrained) {
                *d = w * x;
            }
        }
        // A mimic joint moves with its source: fold its column in.
        for &(mimic, c, mult) in &self.mimic_cols {
            let src = &self.jac.cols[mimic];
            let constrained = src.iter().zip(&g.mask).filter(|(_, m)| **m);
            for (r, (x, _)) in (row0..).zip(constrained) {
                self.jm_try[c * rows + r] += w * mult * x;
            }
        }
    }

    /// `jm_try` from the placements the last [`Self::evaluate`] left in
    /// `data`: the Jacobian of an accepted trial, computed only once it is accepted.
    pub(super) fn jacobian_rows(&mut self, goals: &[Goal]) {
        let mut row = 0;
        for g in goals {
            fill_frame_jacobian(
                self.model,
                &self.data,
                g.frame,
                Reference::LocalWorldAligned,
                &mut self.jac,
            );
            self.fill_goal_rows(row, g);
            row += g.mask.iter().filter(|x| **x).count();
        }
    }
}

/// Goal `g`'s error with its frame at `pose` (target minus pose: position,
/// then rotation vector, in world axes), and the squared norms of the parts
/// its mask constrains.
pub(super) fn goal_error(g: &Goal, pose: &Pose) -> ([Real; 6], Real, Real) {
    let ep = g.target.translation - pose.translation;
    let er = g.target.rotation.mul_mat(&pose.rotation.transpose()).log();
    let err = [ep.0[0], ep.0[1], ep.0[2], er.0[0], er.0[1], er.0[2]];
    let (mut np, mut nr) = (0.0, 0.0);
    for (k, &x) in err.iter().enumerate() {
        if g.mask[k] {
            if k < 3 {
                np += x * x;
            } else {
                nr += x * x;
            }
        }
    }
    (err, np, nr)
}
