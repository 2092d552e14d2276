//! Forward kinematics, Jacobians and the center of mass.

mod com;
mod fk;
mod jacobian;

pub use com::center_of_mass;
pub use fk::{
    forward_kinematics, forward_kinematics_support, frames_forward_kinematics,
    update_frame_placements,
};
pub(crate) use jacobian::for_each_point_column;
pub use jacobian::{
    compute_joint_jacobians, frame_jacobian, frame_jacobian_from_placements, Jacobian, Reference,
};
