//! What a problem must satisfy before a solve: sizes, finite values, frames
//! that exist, targets that are rotations.

use super::IkSolver;
use crate::ik::{check_configuration, Goal, GoalList, IkInputError, IkOptions};
use crate::math::Real;
use crate::model::Model;

/// How far from orthonormal with determinant 1 a target rotation may be.
const ROTATION_TOLERANCE: Real = 1e-6;

impl IkSolver<'_> {
    pub(super) fn check(
        &self,
        goals: &[Goal],
        seed: &[Real],
        options: &IkOptions,
    ) -> Result<(), IkInputError> {
        let m = self.model;
        check_configuration(m, "seed", seed)?;
        if goals.is_empty() {
            return Err(IkInputError::NoGoal);
        }
        if !(options.tolerance.is_finite() && options.tolerance > 0.0) {
            return Err(IkInputError::Tolerance(options.tolerance));
        }
        if let Some(b) = self.base {
            if b >= m.frames.len() {
                return Err(IkInputError::NoSuchBase(b));
            }
        }
        check_goals(m, goals, GoalList::Primary)?;
        if let Some(r) = &options.rest_pose {
            check_configuration(m, "rest pose", r)?;
        }
        Ok(())
    }
}

/// Each goal names a frame of `m`, has a finite target and positive weight,
/// and a rotation matrix where it constrains rotation.
pub(super) fn check_goals(m: &Model, goals: &[Goal], list: GoalList) -> Result<(), IkInputError> {
    for (goal, g) in goals.iter().enumerate() {
        if g.frame >= m.frames.len() {
            return Err(IkInputError::NoSuchFrame {
                list,
                goal,
                frame: g.frame,
            });
        }
        if !g.target.is_finite() || !g.weight.is_finite() || g.weight <= 0.0 {
            return Err(IkInputError::BadTarget { list, goal });
        }
        if g.constrains_rotation() && !is_rotation(&g.target.rotation) {
            return Err(IkInputError::NotARotation { list, goal });
        }
    }
    Ok(())
}

pub(super) fn is_rotation(r: &crate::math::Mat3) -> bool {
    let should_be_identity = r.transpose().mul_mat(r);
    let det = r.col(0).dot(r.col(1).cross(r.col(2)));
    should_be_identity.max_abs_diff(&crate::math::Mat3::IDENTITY) < ROTATION_TOLERANCE
        && (det - 1.0).abs() < ROTATION_TOLERANCE
}
