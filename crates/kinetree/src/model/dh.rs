//! Arms from a table of Denavit–Hartenberg parameters, the form arm makers
//! publish: the standard convention, where joint `i` turns about the `z`
//! axis of frame `i − 1` and `Rz(θᵢ + offsetᵢ) Tz(dᵢ) Tx(aᵢ) Rx(αᵢ)` leads
//! to frame `i`. Links are named `base`, `link1` … `linkN`, then `tool`
//! (fixed to the last link); joints `joint1` … `jointN`.

use super::{BuildError, JointKind, JointSpec, Model, ModelBuilder};
use crate::math::{Mat3, Real, Vec3};
use crate::spatial::Pose;

/// One row of a standard Denavit–Hartenberg table (m, rad).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DhRow {
    /// Offset along the previous `z`.
    pub d: Real,
    /// Length along the new `x`.
    pub a: Real,
    /// Twist about the new `x`.
    pub alpha: Real,
    /// Joint angle at which the table's zero lies (added to `θ`).
    pub offset: Real,
    /// The joint's limits.
    pub lower: Real,
    /// See `lower`.
    pub upper: Real,
}

impl DhRow {
    /// A row without offset, limited to ±`limit`.
    pub fn new(d: Real, a: Real, alpha: Real, limit: Real) -> DhRow {
        DhRow {
            d,
            a,
            alpha,
            offset: 0.0,
            lower: -limit,
            upper: limit,
        }
    }
}

/// A revolute arm from its Denavit–Hartenberg table.
///
/// # Errors
/// A row that is not finite or whose limits are reversed (the builder's checks).
pub fn dh_arm(name: &str, rows: &[DhRow]) -> Result<Model, BuildError> {
    let mut b = ModelBuilder::new(name).link("base");
    let mut parent = "base".to_string();
    let mut origin = Pose::IDENTITY;
    for (i, row) in rows.iter().enumerate() {
        let link = format!("link{}", i + 1);
        // The offset turns the joint's frame about its own axis.
        let placed = origin.compose(&Pose::new(
            Mat3::from_axis_angle(Vec3::Z, row.offset),
            Vec3::ZERO,
        ));
        b = b.link(&link).joint_spec(
            JointSpec::new(
                &format!("joint{}", i + 1),
                JointKind::Revolute,
                &parent,
                &link,
                placed,
                Vec3::Z,
            )
            .with_limits(row.lower, row.upper),
        );
        origin = Pose::new(
            Mat3::from_axis_angle(Vec3::X, row.alpha),
            Vec3::new(row.a, 0.0, row.d),
        );
        parent = link;
    }
    b = b.link("tool").joint(
        "tool_joint",
        JointKind::Fixed,
        &parent,
        "tool",
        origin,
        Vec3::Z,
    );
    b.build()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::frames_forward_kinematics;
    use crate::Data;

    #[test]
    fn a_planar_table_places_the_tool_at_the_sum_of_its_links() {
        let rows = [
            DhRow::new(0.0, 0.5, 0.0, 3.0),
            DhRow::new(0.0, 0.3, 0.0, 3.0),
        ];
        let arm = dh_arm("planar", &rows).unwrap();
        let mut data = Data::new(&arm);
        frames_forward_kinematics(&arm, &mut data, &[std::f64::consts::FRAC_PI_2, 0.0]).unwrap();
        let tool = data.world_from_frame[arm.frame_id("tool").unwrap()].translation;
        assert!((tool - Vec3::new(0.0, 0.8, 0.0)).norm() < 1e-15, "{tool:?}");
    }
}
