//! Forward kinematics, Jacobians and the center of mass.

mod com;
mod fk;
mod jacobian;

use std::fmt;

use crate::math::DimError;
use crate::model::{FrameId, JointId};

pub use com::center_of_mass;
pub use fk::{
    forward_kinematics, forward_kinematics_support, frames_forward_kinematics,
    update_frame_placements,
};
pub(crate) use fk::{place_joints, place_support};
pub use jacobian::{
    compute_joint_jacobians, frame_jacobian, frame_jacobian_from_placements, Jacobian, Reference,
};
pub(crate) use jacobian::{fill_frame_jacobian, for_each_point_column};

/// Why a kinematics call could not answer.
#[derive(Clone, Debug, PartialEq)]
pub enum KinematicsError {
    /// An input (`q`, `data`, a Jacobian) has the wrong size.
    Dim(DimError),
    /// No joint has this index.
    NoSuchJoint {
        /// The index given.
        joint: JointId,
        /// How many joints the model has (the universe included).
        joints: usize,
    },
    /// No frame has this index.
    NoSuchFrame {
        /// The index given.
        frame: FrameId,
        /// How many frames the model has.
        frames: usize,
    },
}

impl fmt::Display for KinematicsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            KinematicsError::Dim(e) => e.fmt(f),
            KinematicsError::NoSuchJoint { joint, joints } => {
                write!(
                    f,
                    "no joint {joint}: the model has {joints} (0 is the universe)"
                )
            }
            KinematicsError::NoSuchFrame { frame, frames } => {
                write!(f, "no frame {frame}: the model has {frames}")
            }
        }
    }
}

impl std::error::Error for KinematicsError {}

impl From<DimError> for KinematicsError {
    fn from(e: DimError) -> Self {
        KinematicsError::Dim(e)
    }
}
