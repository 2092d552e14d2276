//! Rigid placements (SE(3)), spatial vectors, and rigid-body and articulated inertia.

mod articulated;
mod inertia;
mod pose;
mod vectors;

pub use articulated::SpatialMatrix;
pub use inertia::{Inertia, SpatialInertia};
pub use pose::Pose;
pub use vectors::{Force, Motion};
