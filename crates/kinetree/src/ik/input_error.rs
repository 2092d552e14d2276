//! Why an IK problem could not be posed.

use std::fmt;

use crate::math::{DimError, Real};
use crate::model::FrameId;

/// Which list a goal is in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GoalList {
    /// The goals solved first.
    Primary,
    /// The goals reached in the null space of the primary ones.
    Secondary,
}

/// Why an IK problem could not be posed; the report's `q` is then the seed
/// (or neutral when the seed is unusable).
#[derive(Clone, Debug, PartialEq)]
pub enum IkInputError {
    /// The seed, the rest pose or `data` has the wrong size.
    Dim(DimError),
    /// The seed or the rest pose has a value that is not finite.
    NotFinite {
        /// `seed` or `rest pose`.
        what: &'static str,
        /// The entry.
        index: usize,
    },
    /// No goal was given.
    NoGoal,
    /// The tolerance is not finite and positive.
    Tolerance(Real),
    /// The base frame is not in the model.
    NoSuchBase(FrameId),
    /// A goal names a frame the model lacks.
    NoSuchFrame {
        /// Its list and index there.
        list: GoalList,
        /// See `list`.
        goal: usize,
        /// The frame it names.
        frame: FrameId,
    },
    /// A goal's target or weight is not finite, or its weight not positive.
    BadTarget {
        /// Its list and index there.
        list: GoalList,
        /// See `list`.
        goal: usize,
    },
    /// A goal that constrains rotation has a target rotation that is not
    /// one (orthonormal, determinant 1).
    NotARotation {
        /// Its list and index there.
        list: GoalList,
        /// See `list`.
        goal: usize,
    },
    /// No joint between the base and the goal frames moves them.
    NothingMoves,
    /// The closed-form solver was asked for, and the chain has none (why).
    NotClosedForm(String),
    /// The closed-form solver was asked for with goals it does not solve:
    /// it takes one full pose goal and no secondary goals.
    ClosedFormGoals,
}

impl fmt::Display for GoalList {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            GoalList::Primary => "goal",
            GoalList::Secondary => "secondary goal",
        })
    }
}

impl fmt::Display for IkInputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            IkInputError::Dim(e) => e.fmt(f),
            IkInputError::NotFinite { what, index } => {
                write!(f, "the {what} has a non-finite value at {index}")
            }
            IkInputError::NoGoal => f.write_str("no goal"),
            IkInputError::Tolerance(t) => {
                write!(f, "the tolerance must be finite and positive, got {t}")
            }
            IkInputError::NoSuchBase(b) => write!(f, "base frame index {b} does not exist"),
            IkInputError::NoSuchFrame { list, goal, frame } => {
                write!(f, "{list} {goal}: frame index {frame} does not exist")
            }
            IkInputError::BadTarget { list, goal } => write!(
                f,
                "{list} {goal}: the target or weight is not finite (or the weight not positive)"
            ),
            IkInputError::NotARotation { list, goal } => write!(
                f,
                "{list} {goal}: the target rotation is not a rotation matrix (orthonormal, determinant 1)"
            ),
            IkInputError::NothingMoves => {
                f.write_str("no joint between the base and the goal frames moves them")
            }
            IkInputError::NotClosedForm(why) => {
                write!(f, "the chain is not closed-form: {why}")
            }
            IkInputError::ClosedFormGoals => f.write_str(
                "the closed-form solver takes one pose goal (position and rotation) and no secondary goals",
            ),
        }
    }
}

impl std::error::Error for IkInputError {}

impl From<DimError> for IkInputError {
    fn from(e: DimError) -> Self {
        IkInputError::Dim(e)
    }
}
