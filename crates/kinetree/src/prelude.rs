//! The names most programs need, in one `use kinetree::prelude::*;`.

pub use crate::animation::{Clip, Interpolation, Wrap};
pub use crate::collision::{Geometry, Obstacle};
pub use crate::data::Data;
pub use crate::dynamics::simulation::{
    ContactOptions, Controller, Passive, Pd, Simulation, SimulationOptions,
};
pub use crate::dynamics::{aba, crba, rnea};
pub use crate::ik::{Goal, GoalKind, IkOptions, IkReport, IkSolver};
pub use crate::kinematics::{frame_jacobian, frames_forward_kinematics, Jacobian, Reference};
pub use crate::math::{Mat3, Quat, Real, Vec3};
pub use crate::model::{builtin, configuration, Model, ModelBuilder};
pub use crate::spatial::Pose;
