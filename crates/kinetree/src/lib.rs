//! kinetree: articulated kinematic trees.
//!
//! **Does**: models trees of joints (revolute, continuous, prismatic,
//! spherical, planar, floating, fixed; mimic joints) built in code or by a file
//! parser; configuration-space operations; forward kinematics; Jacobians in
//! world, local and local-world-aligned axes; center of mass; dynamics;
//! inverse kinematics; workspace analysis; animation (clips, blending,
//! keyframes, IK along a motion).
//!
//! **Does not**: read files or print (see `kinetree-formats` and the `kinetree`
//! binary); allocate inside the algorithms, which write into a reusable [`Data`].
//!
//! Every algorithm has the form `algo(&model, &mut data, inputs…)`.
//!
//! ```
//! use kinetree::{model::builtin, kinematics, Data};
//! let model = builtin::planar2();
//! let mut data = Data::new(&model);
//! kinematics::frames_forward_kinematics(&model, &mut data, &[0.0, std::f64::consts::FRAC_PI_2]).unwrap();
//! let tip = model.frame_id("tip").unwrap();
//! let p = data.world_from_frame[tip].translation;
//! assert!((p.x() - 1.0).abs() < 1e-12 && (p.y() - 1.0).abs() < 1e-12);
//! ```

#![warn(missing_docs)]

pub mod analysis;
pub mod animation;
pub mod batch;
pub mod collision;
pub mod data;
pub mod dynamics;
pub mod ik;
pub mod kinematics;
mod linalg;
pub mod math;
pub mod mesh;
pub mod model;
pub mod prelude;
pub mod random;
pub mod retarget;
pub mod spatial;
pub mod visual;

pub use data::Data;
pub use model::Model;
