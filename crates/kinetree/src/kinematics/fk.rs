//! Forward kinematics: world placements composed from the root down.

use super::KinematicsError;
use crate::data::Data;
use crate::math::{DimError, Real};
use crate::model::{JointId, Model};

/// Places every joint: `data.world_from_joint[i] = world_from_parent · placement · M(q)`.
///
/// # Errors
/// `q` or `data` of another size than the model's.
pub fn forward_kinematics(model: &Model, data: &mut Data, q: &[Real]) -> Result<(), DimError> {
    model.check_q(q)?;
    model.check_data(data)?;
    place_joints(model, data, q);
    Ok(())
}

/// [`forward_kinematics`] on inputs already checked.
#[inline(always)]
pub(crate) fn place_joints(model: &Model, data: &mut Data, q: &[Real]) {
    for (i, j) in model.joints.iter().enumerate().skip(1) {
        let local = j
            .motion
            .local_pose(&j.placement, &q[j.idx_q..j.idx_q + j.nq]);
        data.parent_from_joint[i] = local;
        data.world_from_joint[i] = data.world_from_joint[j.parent].compose(&local);
    }
}

/// Places every frame from the joint placements of the last forward kinematics.
pub fn update_frame_placements(model: &Model, data: &mut Data) {
    for (f, out) in model.frames.iter().zip(data.world_from_frame.iter_mut()) {
        *out = data.world_from_joint[f.parent_joint].compose(&f.placement);
    }
}

/// [`forward_kinematics`] then [`update_frame_placements`].
///
/// # Errors
/// `q` or `data` of another size than the model's.
pub fn frames_forward_kinematics(
    model: &Model,
    data: &mut Data,
    q: &[Real],
) -> Result<(), DimError> {
    forward_kinematics(model, data, q)?;
    update_frame_placements(model, data);
    Ok(())
}

/// Places only `joint` and its ancestors (the others keep their placements):
/// what a single frame's pose needs. Writes `world_from_joint` only
/// (`parent_from_joint` is left to [`forward_kinematics`] and the dynamics).
///
/// # Errors
/// `q` or `data` of another size than the model's, or a joint it lacks.
pub fn forward_kinematics_support(
    model: &Model,
    data: &mut Data,
    q: &[Real],
    joint: JointId,
) -> Result<(), KinematicsError> {
    model.check_q(q)?;
    model.check_data(data)?;
    if joint >= model.njoints() {
        return Err(KinematicsError::NoSuchJoint {
            joint,
            joints: model.njoints(),
        });
    }
    place_support(model, data, q, joint);
    Ok(())
}

/// [`forward_kinematics_support`] on inputs already checked (inlined: it is
/// the loop of every single-frame call).
#[inline(always)]
pub(crate) fn place_support(model: &Model, data: &mut Data, q: &[Real], joint: JointId) {
    for &i in model.support(joint) {
        let j = &model.joints[i];
        data.world_from_joint[i] = j.motion.world_pose(
            &data.world_from_joint[j.parent],
            &j.placement,
            j.placement_columns,
            &q[j.idx_q..j.idx_q + j.nq],
        );
    }
}
