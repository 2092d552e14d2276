//! `Data`: the reusable workspace of the algorithms, one per thread. Sized once
//! from a [`Model`]; algorithms write into it and allocate nothing.

use crate::kinematics::Jacobian;
use crate::math::Vec3;
use crate::model::Model;
use crate::spatial::Pose;

#[derive(Clone, Debug)]
pub struct Data {
    /// `parent_from_joint` at the last `q` given to forward kinematics.
    pub parent_from_joint: Vec<Pose>,
    /// `world_from_joint`, per joint.
    pub world_from_joint: Vec<Pose>,
    /// `world_from_frame`, per frame (after [`crate::kinematics::update_frame_placements`]).
    pub world_from_frame: Vec<Pose>,
    /// Every joint's columns in world axes at the world origin (after
    /// [`crate::kinematics::compute_joint_jacobians`]).
    pub joint_jacobians: Jacobian,
    /// Center of mass of the whole model in world axes (after [`crate::kinematics::center_of_mass`]).
    pub com: Vec3,
}

impl Data {
    pub fn new(model: &Model) -> Data {
        Data {
            parent_from_joint: vec![Pose::IDENTITY; model.njoints()],
            world_from_joint: vec![Pose::IDENTITY; model.njoints()],
            world_from_frame: vec![Pose::IDENTITY; model.frames.len()],
            joint_jacobians: Jacobian::zeros(model.nv),
            com: Vec3::ZERO,
        }
    }

    /// Grows the frame buffer after frames were added to the model.
    pub fn sync_frames(&mut self, model: &Model) {
        self.world_from_frame
            .resize(model.frames.len(), Pose::IDENTITY);
    }
}
