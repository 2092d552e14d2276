//! The model: joint kinds, the builder, the compiled tree, configuration space
//! and the built-in models.

mod builder;
pub mod builtin;
mod compile;
mod compiled;
pub mod configuration;
pub mod dh;
mod edit;
pub(crate) mod joint;

pub use builder::{
    BuildError, BuildProblem, JointLimits, JointSpec, LinkSpec, MimicSpec, ModelBuilder,
};
pub use compiled::{Frame, FrameId, FrameKind, Joint, JointId, Mimic, Model};
pub use edit::ModelError;
pub use joint::{wrap_angle, JointKind};
