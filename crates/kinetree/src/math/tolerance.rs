//! The numerics' named tolerances: where a quantity is taken as zero, where
//! series expansions replace closed forms, and the slack of comparisons
//! that rounding alone can tip.

use super::Real;

/// A vector or quaternion whose norm is below this has no direction (it
/// cannot be normalised; its angle is zero).
pub const NORM_EPSILON: Real = 1e-12;

/// Rotation angles (rad) below this use the series forms of exp and log
/// (quaternions, SE(2)), where the closed forms divide by the angle.
pub const SERIES_ANGLE: Real = 1e-8;

/// The same for SE(3)'s exp and log (rad), whose closed forms lose more
/// digits near zero.
pub const POSE_SERIES_ANGLE: Real = 1e-6;

/// Slack (relative to 1) for comparisons of lengths and limits that an
/// exact answer can miss by rounding: a reach exactly at full extension, an
/// angle exactly at its limit.
pub const ROUNDING_SLACK: Real = 1e-12;

/// A positive denominator below this is treated as zero: a guard against
/// division by zero, not a tolerance of the answer.
pub const TINY: Real = 1e-300;

/// A pivot of a mass matrix or an articulated inertia below this share of
/// the matrix's scale is singular.
pub const SINGULAR_PIVOT: Real = 1e-14;
