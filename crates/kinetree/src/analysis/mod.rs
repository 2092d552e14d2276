//! Configuration space and workspace analysis: where a frame can reach, how
//! dexterous it is there, and where the chain turns singular.

pub mod conditioning;
pub mod volume;
pub mod workspace;

pub use conditioning::{conditioning, find_singularities, Conditioning, Rows, Singularity};
pub use volume::{estimate_volume, VolumeEstimate, VolumeOptions};
pub use workspace::{
    sample_workspace, PlanarWorkspace, WorkspaceMap, WorkspaceOptions, SAMPLE_BLOCK,
};
