//! One module per subcommand.

pub mod analysis;
pub mod animation;
pub mod bench;
pub mod contact;
pub mod dynamics;
pub mod gltf;
pub mod ik;
pub mod info;
pub mod kinematics;
pub mod render;
pub mod view;
