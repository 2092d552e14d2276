//! `ModelBuilder`: links and joints as a file or a user states them, checked
//! and compiled into a [`Model`](super::Model) (topological order, fixed joints merged).

use std::fmt;

use super::joint::JointKind;
use crate::math::{Real, Vec3};
use crate::spatial::{Inertia, Pose};

/// A link as stated: a name and its inertia in the link frame.
#[derive(Clone, Debug)]
pub struct LinkSpec {
    /// The link's name, unique in the model.
    pub name: String,
    /// Its mass, centre of mass and inertia, in the link frame (kg, m, kg·m²).
    pub inertia: Inertia,
}

/// Position, velocity and effort limits of a 1-DOF joint (`±∞`: none).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointLimits {
    /// Lower position limit (rad or m; `-∞`: none).
    pub lower: Real,
    /// Upper position limit (rad or m; `∞`: none).
    pub upper: Real,
    /// Velocity limit (rad/s or m/s; `∞`: none).
    pub velocity: Real,
    /// Effort limit (N·m or N; `∞`: none).
    pub effort: Real,
}

impl Default for JointLimits {
    fn default() -> Self {
        JointLimits {
            lower: Real::NEG_INFINITY,
            upper: Real::INFINITY,
            velocity: Real::INFINITY,
            effort: Real::INFINITY,
        }
    }
}

/// `q = multiplier · q[joint] + offset`.
#[derive(Clone, Debug, PartialEq)]
pub struct MimicSpec {
    /// The joint followed, by name.
    pub joint: String,
    /// `q = multiplier · q[source] + offset`.
    pub multiplier: Real,
    /// See `multiplier` (rad or m).
    pub offset: Real,
}

/// A joint as stated, between two links.
#[derive(Clone, Debug)]
pub struct JointSpec {
    /// The joint's name, unique in the model.
    pub name: String,
    /// What kind of motion it allows.
    pub kind: JointKind,
    /// The parent link, by name.
    pub parent: String,
    /// The child link, by name.
    pub child: String,
    /// `parent_link_from_joint`.
    pub origin: Pose,
    /// Axis in the joint frame; normalised at build time.
    pub axis: Vec3,
    /// Position, velocity and effort limits (revolute and prismatic joints).
    pub limits: JointLimits,
    /// Whether the joint follows another one.
    pub mimic: Option<MimicSpec>,
    /// Viscous damping (N·m·s/rad or N·s/m).
    pub damping: Real,
    /// Dry friction (N·m or N).
    pub friction: Real,
    /// Rotor inertia reflected to each degree of freedom (MJCF `armature`):
    /// added to the mass matrix's diagonal.
    pub armature: Real,
}

impl JointSpec {
    /// A joint with no limits, damping or mimic.
    pub fn new(
        name: &str,
        kind: JointKind,
        parent: &str,
        child: &str,
        origin: Pose,
        axis: Vec3,
    ) -> Self {
        JointSpec {
            name: name.to_string(),
            kind,
            parent: parent.to_string(),
            child: child.to_string(),
            origin,
            axis,
            limits: JointLimits::default(),
            mimic: None,
            damping: 0.0,
            friction: 0.0,
            armature: 0.0,
        }
    }
    /// The same joint with position limits `[lower, upper]` (rad or m).
    pub fn with_limits(mut self, lower: Real, upper: Real) -> Self {
        self.limits.lower = lower;
        self.limits.upper = upper;
        self
    }
}

/// Why a model could not be built. `joint` and `link` index the builder's
/// lists, so that a file parser can point at the line that stated them.
#[derive(Clone, Debug, PartialEq)]
pub struct BuildError {
    /// What is wrong.
    pub problem: BuildProblem,
    /// The builder's index of the joint that states it, when one does.
    pub joint: Option<usize>,
    /// The builder's index of the link that states it, when one does.
    pub link: Option<usize>,
}

/// What makes a builder's links and joints not a tree the model can hold.
#[derive(Clone, Debug, PartialEq)]
pub enum BuildProblem {
    /// The builder has no links.
    NoLinks,
    /// Two links share this name.
    DuplicateLink(String),
    /// Two joints share this name.
    DuplicateJoint(String),
    /// A joint names a parent link the builder lacks.
    UnknownParentLink {
        /// The joint.
        joint: String,
        /// The link it names.
        link: String,
    },
    /// A joint names a child link the builder lacks.
    UnknownChildLink {
        /// The joint.
        joint: String,
        /// The link it names.
        link: String,
    },
    /// A link is the child of two joints.
    LinkWithTwoParents {
        /// The link.
        link: String,
        /// The first joint naming it as child.
        first: String,
        /// The second.
        second: String,
    },
    /// A joint connects a link to itself.
    JointToItself {
        /// The joint.
        joint: String,
    },
    /// More than one link has no parent joint (their names).
    SeveralRoots(Vec<String>),
    /// Every link has a parent: the joints form a cycle.
    NoRoot,
    /// These links hang in a loop that does not reach the root.
    Cycle(Vec<String>),
    /// A revolute, prismatic or planar joint has a zero axis.
    ZeroAxis {
        /// The joint.
        joint: String,
    },
    /// A number is NaN or infinite.
    NonFinite {
        /// What it is (`the origin or axis of joint …`).
        what: String,
    },
    /// A link's mass is negative.
    NegativeMass {
        /// The link.
        link: String,
        /// Its mass (kg).
        mass: Real,
    },
    /// A joint's lower limit is above its upper one.
    InvertedLimits {
        /// The joint.
        joint: String,
        /// Its lower limit.
        lower: Real,
        /// Its upper limit.
        upper: Real,
    },
    /// A mimic names a joint the model lacks (or a fixed one).
    UnknownMimicJoint {
        /// The mimic joint.
        joint: String,
        /// The joint it names.
        source: String,
    },
    /// A mimic or the joint it follows is not a one-coordinate joint.
    MimicNotScalar {
        /// The mimic joint.
        joint: String,
    },
    /// Mimics follow each other in a loop.
    MimicCycle {
        /// A joint on the loop.
        joint: String,
    },
}

impl fmt::Display for BuildProblem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use BuildProblem::*;
        match self {
            NoLinks => write!(f, "the model has no links"),
            DuplicateLink(n) => write!(f, "link name `{n}` is used twice"),
            DuplicateJoint(n) => write!(f, "joint name `{n}` is used twice"),
            UnknownParentLink { joint, link } => {
                write!(f, "joint `{joint}` names parent link `{link}`, which does not exist")
            }
            UnknownChildLink { joint, link } => {
                write!(f, "joint `{joint}` names child link `{link}`, which does not exist")
            }
            LinkWithTwoParents { link, first, second } => write!(
                f,
                "link `{link}` has two parents: it is the child of joints `{first}` and `{second}`"
            ),
            JointToItself { joint } => write!(f, "joint `{joint}` connects a link to itself"),
            SeveralRoots(names) => write!(
                f,
                "the model has several roots (links with no parent joint): {}; expected one",
                names.join(", ")
            ),
            NoRoot => write!(f, "every link has a parent joint: the joints form a cycle"),
            Cycle(names) => write!(f, "links {} form a cycle", names.join(" → ")),
            ZeroAxis { joint } => write!(f, "joint `{joint}` has a zero axis"),
            NonFinite { what } => write!(f, "{what} is not a finite number"),
            NegativeMass { link, mass } => write!(f, "link `{link}` has negative mass {mass}"),
            InvertedLimits { joint, lower, upper } => write!(
                f,
                "joint `{joint}` has lower limit {lower} above upper limit {upper}"
            ),
            UnknownMimicJoint { joint, source } => write!(
                f,
                "joint `{joint}` mimics joint `{source}`, which does not exist or does not move"
            ),
            MimicNotScalar { joint } => write!(
                f,
                "joint `{joint}`: mimic needs a revolute, continuous or prismatic joint on both sides"
            ),
            MimicCycle { joint } => write!(f, "joint `{joint}`: mimic relations form a cycle"),
        }
    }
}

impl fmt::Display for BuildError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.problem.fmt(f)
    }
}

impl std::error::Error for BuildError {}

/// Collects links and joints, then [`ModelBuilder::build`] checks and compiles them.
///
/// ```
/// use kinetree::model::{ModelBuilder, JointKind};
/// use kinetree::math::Vec3;
/// use kinetree::spatial::Pose;
/// // The textbook planar two-link arm, links of 1 m and 0.5 m, turning about z.
/// let model = ModelBuilder::new("planar2")
///     .link("base").link("upper").link("fore").link("tip")
///     .joint("shoulder", JointKind::Revolute, "base", "upper", Pose::IDENTITY, Vec3::Z)
///     .joint("elbow", JointKind::Revolute, "upper", "fore", Pose::from_translation(Vec3::X), Vec3::Z)
///     .joint("tip", JointKind::Fixed, "fore", "tip", Pose::from_translation(Vec3::X * 0.5), Vec3::Z)
///     .build()
///     .unwrap();
/// assert_eq!((model.nq(), model.nv()), (2, 2));
/// ```
#[derive(Clone, Debug, Default)]
pub struct ModelBuilder {
    /// The model's name.
    pub name: String,
    /// The links, in the order stated.
    pub links: Vec<LinkSpec>,
    /// The joints, in the order stated.
    pub joints: Vec<JointSpec>,
    /// A joint to put between the world and the root link (e.g. a floating base).
    pub root_joint: Option<(String, JointKind)>,
    /// Gravity in world axes (m/s²); default `[0, 0, -9.81]`.
    pub gravity: Option<Vec3>,
    /// Visit a link's child joints by name (byte order), as urdfdom and
    /// Pinocchio do, instead of in the order stated. URDF readers set it so
    /// that joint and velocity order match those tools.
    pub children_by_name: bool,
}

impl ModelBuilder {
    /// An empty builder for a model named `name`.
    pub fn new(name: &str) -> Self {
        ModelBuilder {
            name: name.to_string(),
            ..Default::default()
        }
    }

    /// Adds a massless link.
    pub fn link(self, name: &str) -> Self {
        self.link_with_inertia(name, Inertia::ZERO)
    }

    /// Adds a link with its inertia (in the link frame).
    pub fn link_with_inertia(mut self, name: &str, inertia: Inertia) -> Self {
        self.links.push(LinkSpec {
            name: name.to_string(),
            inertia,
        });
        self
    }

    /// Adds a joint without limits.
    pub fn joint(
        mut self,
        name: &str,
        kind: JointKind,
        parent: &str,
        child: &str,
        origin: Pose,
        axis: Vec3,
    ) -> Self {
        self.joints
            .push(JointSpec::new(name, kind, parent, child, origin, axis));
        self
    }

    /// Adds a joint stated in full (limits, mimic, damping, friction, armature).
    pub fn joint_spec(mut self, spec: JointSpec) -> Self {
        self.joints.push(spec);
        self
    }

    /// Puts a 6-DOF joint named `root_joint` between the world and the root link.
    pub fn floating_base(mut self) -> Self {
        self.root_joint = Some(("root_joint".to_string(), JointKind::Floating));
        self
    }
}
