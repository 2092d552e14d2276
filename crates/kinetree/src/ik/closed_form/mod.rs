//! Closed-form IK where the geometry allows.
//!
//! - Limbs ([`two_link_planar`], [`two_bone`]): the planar two-link arm and
//!   the 3D two-bone limb with a pole vector.
//! - Arms ([`ArmChain`]): every solution of a 6-axis arm whose axes make it
//!   solvable in closed form — a spherical wrist or shoulder (three axes
//!   meeting), three parallel axes with the last two meeting (UR type), a
//!   planar 2R/3R arm — and of a 7-axis arm with one joint held, found from
//!   the model's own axes ([`analyse_chain`] says which family, or why
//!   none). Each family reduces to the canonical subproblems (`subproblems`).

// Joint-indexed parallel arrays (axes, points, turns, limits) read clearer
// with one index than with zipped iterators.
#![allow(clippy::needless_range_loop)]

mod arm;
mod axes;
mod branches;
mod check;
mod free_joint;
mod limbs;
mod limits;
mod planar;
mod report;
mod spherical_wrist;
mod structure;
mod subproblems;
mod three_parallel;

pub use arm::{ArmChain, ArmOptions, ArmSolution, ArmSolutions, NotClosedForm};
pub use branches::Singularities;
pub(crate) use limbs::hinge_for_distance;
pub use limbs::{
    rotation_between, two_bone, two_link_planar, TwoBone, TwoBoneError, TwoBoneOptions,
    TwoBoneReport, TwoLinkSolution,
};
pub use report::{analyse_chain, ChainReport};
pub use structure::{Family, Positioning, Relation, RelationKind, StructureTolerance};
