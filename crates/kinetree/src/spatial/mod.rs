//! Rigid placements (SE(3)) and rigid-body inertia.

mod inertia;
mod pose;

pub use inertia::Inertia;
pub use pose::Pose;
