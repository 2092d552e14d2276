//! File formats for kinetree: parse from `&str`, build a [`kinetree::Model`],
//! and the JSON conventions the `kinetree` command speaks.
//!
//! **Does**: URDF (every element that affects kinematics and dynamics), MJCF
//! (MuJoCo's models) and BVH motion capture (read and write), with errors and warnings that name
//! the line. **Does not**: open files; the
//! caller reads them, so that errors can also name the file.

#![warn(missing_docs)]

pub mod bvh;
pub mod diagnostics;
pub mod gltf;
pub mod input;
pub mod json;
pub mod keys;
pub mod mesh;
pub mod mjcf;
pub mod parallel;
pub mod retarget_map;
pub mod urdf;

pub use diagnostics::{ParseError, Position, Warning};
pub use urdf::{parse_urdf, Loaded, UrdfOptions};
