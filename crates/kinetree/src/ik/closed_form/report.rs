//! What `info --chain` reports: a chain's joints, axes, the relations
//! between them and its family (or why it has none).

use super::axes::{chain_axes, chain_joints};
use super::free_joint::family_of;
use super::structure::{relations, Family, Relation, StructureTolerance};
use crate::math::Vec3;
use crate::model::{FrameId, JointId, Model};

/// What `info --chain` reports: the chain's joints, axes, relations and family.
#[derive(Clone, Debug, PartialEq)]
pub struct ChainReport {
    /// The moving joints, base to tip.
    pub joints: Vec<JointId>,
    /// Each joint's axis direction and a point on it, in the base frame at
    /// zero angles.
    pub axes: Vec<(Vec3, Vec3)>,
    /// Consecutive axes that meet or are parallel.
    pub relations: Vec<Relation>,
    /// The family, or why none applies.
    pub family: Result<Family, String>,
    /// The tolerance the decision used.
    pub tolerance: StructureTolerance,
}

/// The structure of the chain `base → tip` (`base` none: the world). A
/// chain that closed form cannot take (a prismatic joint, ten joints) is
/// reported with the reason as its family; the axes are then left empty.
///
/// # Errors
/// The frames do not form a chain (the tip is not below the base, or a
/// frame is not in the model).
pub fn analyse_chain(
    model: &Model,
    base: Option<FrameId>,
    tip: FrameId,
    tolerance: &StructureTolerance,
) -> Result<ChainReport, String> {
    let joints = chain_joints(model, base, tip)?;
    let axes = match chain_axes(model, base, tip, &joints) {
        Ok(axes) => axes,
        Err(why) => {
            return Ok(ChainReport {
                joints,
                axes: Vec::new(),
                relations: Vec::new(),
                family: Err(why),
                tolerance: *tolerance,
            })
        }
    };
    Ok(ChainReport {
        axes: (0..axes.n).map(|i| (axes.h[i], axes.p[i])).collect(),
        relations: relations(&axes, tolerance),
        family: family_of(&axes, tolerance).map(|(f, _)| f),
        joints,
        tolerance: *tolerance,
    })
}
