//! Animation: joint values over time.
//!
//! - [`clip`]: tracks of a joint's `q` over time and clips of tracks, sampled
//!   with step, linear or cubic interpolation, clamped or looping.
//! - [`blend`]: blends with per-joint masks, crossfades, additive layers, time warps.
//! - [`keyframe`]: keys on joint values → spline clips; keys on effector
//!   goals → IK frame by frame, with foot locking.
//! - [`examples`]: example-based IK that stays near a set of example poses.
//! - [`euler`]: axis-angle sequences as motion-capture channels write them.
//! - [`skinning`]: meshes moved by their joints, linear or dual-quaternion.

pub mod blend;
pub mod clip;
pub mod euler;
pub mod examples;
pub mod keyframe;
pub mod skinning;
mod track;

pub use clip::{AnimationError, Clip, Interpolation, Times, Track, Wrap};
