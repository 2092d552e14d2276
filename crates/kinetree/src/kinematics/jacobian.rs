//! Jacobians: how a frame's velocity depends on the joint velocities `v`.

use super::KinematicsError;
use crate::data::Data;
use crate::math::{DimError, Real, Vec3};
use crate::model::{FrameId, Model};

/// The axes (and point) in which a Jacobian expresses a frame's velocity.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reference {
    /// Spatial velocity in world axes, taken at the world origin (Pinocchio's WORLD).
    World,
    /// Velocity of the frame origin in the frame's own axes (LOCAL).
    Local,
    /// Velocity of the frame origin in world axes (LOCAL_WORLD_ALIGNED).
    LocalWorldAligned,
}

impl Reference {
    /// The axes named `world`, `local` or `local-world-aligned`.
    pub fn from_name(s: &str) -> Option<Reference> {
        Some(match s {
            "world" => Reference::World,
            "local" => Reference::Local,
            "local-world-aligned" | "local_world_aligned" => Reference::LocalWorldAligned,
            _ => return None,
        })
    }
}

/// A 6 × nv matrix, stored by columns; rows are `[vx, vy, vz, wx, wy, wz]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Jacobian {
    /// Columns, one per entry of `v`: `[vx, vy, vz, wx, wy, wz]`.
    pub cols: Vec<[Real; 6]>,
}

impl Jacobian {
    /// A zero Jacobian of `nv` columns.
    pub fn zeros(nv: usize) -> Jacobian {
        Jacobian {
            cols: vec![[0.0; 6]; nv],
        }
    }
    /// Its number of columns.
    pub fn nv(&self) -> usize {
        self.cols.len()
    }
    /// The entry at `row` (0–5) and `col`.
    pub fn get(&self, row: usize, col: usize) -> Real {
        self.cols[col][row]
    }
    /// Row `r` as a vector of `nv` values.
    pub fn row(&self, r: usize) -> Vec<Real> {
        self.cols.iter().map(|c| c[r]).collect()
    }
    /// Sets every entry to zero.
    pub fn set_zero(&mut self) {
        self.cols.iter_mut().for_each(|c| *c = [0.0; 6]);
    }
}

#[inline(always)]
fn put(col: &mut [Real; 6], v: Vec3, w: Vec3) {
    *col = [v.0[0], v.0[1], v.0[2], w.0[0], w.0[1], w.0[2]];
}

/// Forward kinematics, then every joint's columns in `data.joint_jacobians`
/// (Reference::World).
pub fn compute_joint_jacobians(model: &Model, data: &mut Data, q: &[Real]) -> Result<(), DimError> {
    crate::kinematics::forward_kinematics(model, data, q)?;
    for (j, pose) in model.joints.iter().zip(&data.world_from_joint).skip(1) {
        for k in 0..j.nv {
            let (v_joint, w) = j.motion.world_column(pose, k);
            let v = v_joint + pose.translation.cross(w);
            put(&mut data.joint_jacobians.cols[j.idx_v + k], v, w);
        }
    }
    Ok(())
}

/// The Jacobian of `frame` at `q`, into `jacobian` (6 × nv). Runs forward
/// kinematics on the frame's support only: other joints' placements in `data`
/// are left as they were.
pub fn frame_jacobian(
    model: &Model,
    data: &mut Data,
    q: &[Real],
    frame: FrameId,
    reference: Reference,
    jacobian: &mut Jacobian,
) -> Result<(), KinematicsError> {
    model.check_q(q)?;
    model.check_data(data)?;
    check_frame(model, frame)?;
    super::place_support(model, data, q, model.frames[frame].parent_joint);
    frame_jacobian_from_placements(model, data, frame, reference, jacobian)
}

/// The Jacobian of `frame` from the joint placements already in `data`.
pub fn frame_jacobian_from_placements(
    model: &Model,
    data: &Data,
    frame: FrameId,
    reference: Reference,
    jacobian: &mut Jacobian,
) -> Result<(), KinematicsError> {
    model.check_data(data)?;
    check_frame(model, frame)?;
    check_columns(model, jacobian)?;
    fill_frame_jacobian(model, data, frame, reference, jacobian);
    Ok(())
}

/// [`frame_jacobian_from_placements`] on inputs already checked.
pub(crate) fn fill_frame_jacobian(
    model: &Model,
    data: &Data,
    frame: FrameId,
    reference: Reference,
    jacobian: &mut Jacobian,
) {
    jacobian.set_zero();
    let f = &model.frames[frame];
    let world_from_frame = data.world_from_joint[f.parent_joint].compose(&f.placement);
    let point = match reference {
        Reference::World => Vec3::ZERO,
        _ => world_from_frame.translation,
    };
    for_each_point_column(model, data, f.parent_joint, point, |iv, v, w| {
        let (v, w) = if reference == Reference::Local {
            (
                world_from_frame.rotation.tr_mul_vec(v),
                world_from_frame.rotation.tr_mul_vec(w),
            )
        } else {
            (v, w)
        };
        put(&mut jacobian.cols[iv], v, w);
    });
}

/// For each entry `iv` of `v` that moves `joint`'s body: the velocity (world
/// axes) of the body's point at world position `p`, and the body's angular
/// velocity, per unit of `v[iv]`; from the placements in `data`.
#[inline]
pub(crate) fn for_each_point_column(
    model: &Model,
    data: &Data,
    joint: usize,
    p: Vec3,
    mut each: impl FnMut(usize, Vec3, Vec3),
) {
    for &i in model.support(joint) {
        let j = &model.joints[i];
        let pose = &data.world_from_joint[i];
        let arm = p - pose.translation;
        for k in 0..j.nv {
            let (v_joint, w) = j.motion.world_column(pose, k);
            each(j.idx_v + k, v_joint + w.cross(arm), w);
        }
    }
}

fn check_frame(model: &Model, frame: FrameId) -> Result<(), KinematicsError> {
    if frame < model.frames.len() {
        Ok(())
    } else {
        Err(KinematicsError::NoSuchFrame {
            frame,
            frames: model.frames.len(),
        })
    }
}

fn check_columns(model: &Model, jacobian: &Jacobian) -> Result<(), DimError> {
    if jacobian.nv() == model.nv {
        Ok(())
    } else {
        Err(DimError {
            what: "jacobian columns",
            expected: model.nv,
            got: jacobian.nv(),
        })
    }
}
