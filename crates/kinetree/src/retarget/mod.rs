//! Retargeting: a motion captured on one body put onto another.
//!
//! Two modes share one plan. **Character** (a skeleton whose mapped bones
//! turn freely, as BVH and glTF skeletons do): each bone's world rotation is
//! the source bone's, corrected through the two rest poses; the root moves
//! by the scaled source's; legs are then bent so that feet land on the
//! scaled source's feet, or stay where a contact holds them. **Robot**
//! (hinges with limits): key bodies follow the scaled source by whole-body
//! inverse kinematics per frame, with hard joint limits, joint-speed limits
//! between frames, a pull towards the rest pose, seeded by the previous
//! frame.
//!
//! Positions of key bodies are scaled segment by segment: a key body sits
//! at its key parent's target plus the source's segment direction times
//! the target's own segment length (auto scale), so limbs of other
//! proportions keep the source's directions. The root's height and travel
//! are scaled by the ratio of leg lengths. Feet whose contacts are detected
//! on the source (height and speed below thresholds scaled to the leg) are
//! locked in place and turned flat during each phase, blended in and out.

mod character;
mod contacts;
pub mod parts;
mod plan;
mod report;
mod solve;

pub use parts::{find_parts, Part, PartMap, Side};
pub use report::{BodyError, ContactPhase, RetargetReport};

use crate::collision::Geometry;
use crate::math::{Quat, Real, Vec3};
use crate::model::{FrameId, Model};

/// Position weight of the pelvis, hips, knees, shoulders, elbows and hands.
pub const BODY_POSITION_WEIGHT: Real = 1.0;
/// Position weight of feet (they carry the contacts): 1 mm weighs as 0.03 rad
/// of the pelvis's turn, where a leg's limits make them trade (H1's hip yaw
/// of ±0.43 rad in the crouch of CMU 01_01, frames 2000–2200: at 10, the
/// feet slid 8 mm there).
pub const FOOT_POSITION_WEIGHT: Real = 30.0;
/// A held contact weighs this many times its body's weights.
pub const HOLD_WEIGHT_GAIN: Real = 3.0;
/// Orientation weight of the pelvis, torso, head and feet (m per rad: an
/// orientation error of 0.1 rad weighs as a position error of 0.1 m).
pub const TRUNK_ORIENTATION_WEIGHT: Real = 1.0;

/// One key body: where the target's body follows the source's.
#[derive(Clone, Debug, PartialEq)]
pub struct BodyPair {
    /// What reports call it (the part's name, or the map's source name).
    pub name: String,
    /// The source's body frame.
    pub source: FrameId,
    /// The target's body frame.
    pub target: FrameId,
    /// Weight of its position (m⁻¹ in the least squares).
    pub position_weight: Real,
    /// Weight of its orientation.
    pub orientation_weight: Real,
    /// Whether its contacts with the ground are detected and held.
    pub contact: bool,
    /// `target_frame = aligned_source_frame · offset`; `None`: from the two rest poses.
    pub rotation_offset: Option<Quat>,
    /// Added to the target position, in the target body's axes (m).
    pub position_offset: Vec3,
}

/// Which source body drives which target body.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mapping {
    /// The key bodies; the first is the root (pelvis), whose position is the
    /// scaled source's and from which every other position is chained.
    pub bodies: Vec<BodyPair>,
}

/// How to retarget.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// Character where every mapped target body turns freely, else robot.
    Auto,
    /// Rotations copied through the rest poses, legs bent to the feet.
    Character,
    /// Whole-body inverse kinematics within limits.
    Robot,
}

/// Lengths: measured (segment by segment, the root by leg length) or one factor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Scale {
    /// From the two rest poses.
    Auto,
    /// Every length times this.
    Uniform(Real),
}

/// One body as the retargeter sees it.
#[derive(Clone, Copy, Debug)]
pub struct Body<'a> {
    /// The model.
    pub model: &'a Model,
    /// Its rest pose (the pose the two bodies share: standing, facing forward).
    pub rest: &'a [Real],
    /// The world's up axis (unit): `Vec3::Y` for BVH and glTF, `Vec3::Z` for robots.
    pub up: Vec3,
    /// Collision shapes, whose lowest points rest on the ground (target only).
    pub geometry: Option<&'a Geometry>,
}

/// Options of [`retarget`].
#[derive(Clone, Debug, PartialEq)]
pub struct RetargetOptions {
    /// Character, robot, or decided by the target's joints.
    pub mode: Mode,
    /// How lengths are carried over.
    pub scale: Scale,
    /// Detect and hold the contacts of bodies marked `contact`.
    pub contacts: bool,
    /// A contact body is in contact when its sole is at most this high over
    /// the source's floor, as a share of the source's leg length. Default 0.1.
    pub contact_height: Real,
    /// …and moves slower than this, in leg lengths per second. Default 0.6.
    pub contact_speed: Real,
    /// Seconds over which a locked foot blends into and out of its phase. Default 0.1.
    pub blend_time: Real,
    /// Height of the target's ground along its up axis (m); `None`: 0 for a
    /// robot, the source's floor scaled for a character (so a motion
    /// retargeted onto its own skeleton comes back unchanged).
    pub ground: Option<Real>,
    /// Gauss–Newton iterations per frame after the first (robot mode).
    /// Default 8 (at 4, H1 was unsettled in 97 frames of CMU 01_01 and its
    /// feet slid 6 mm).
    pub iterations: usize,
    /// Iterations of the first frame, which starts from the rest pose. Default 60.
    pub first_iterations: usize,
    /// Pull towards the target's rest pose, per joint (m per rad). Default 0.05.
    pub rest_weight: Real,
    /// Largest joint speed (rad/s or m/s) where the model states none. Default
    /// 40 (20 held Booster T1 back in a crouch its feet then slid through).
    pub max_joint_speed: Real,
}

impl Default for RetargetOptions {
    fn default() -> Self {
        RetargetOptions {
            mode: Mode::Auto,
            scale: Scale::Auto,
            contacts: true,
            contact_height: 0.1,
            contact_speed: 0.6,
            blend_time: 0.1,
            ground: None,
            iterations: 8,
            first_iterations: 60,
            rest_weight: 0.05,
            max_joint_speed: 40.0,
        }
    }
}

/// Why a retargeting cannot run.
#[derive(Clone, Debug, PartialEq)]
pub enum RetargetError {
    /// The source has no frames.
    NoFrames,
    /// `frames` is not a whole number of source configurations.
    FrameSize {
        /// Values given.
        len: usize,
        /// The source's configuration size.
        nq: usize,
    },
    /// A value is NaN or infinite: frame `frame`, entry `index`.
    NonFinite {
        /// The frame (0-based).
        frame: usize,
        /// The entry of its configuration.
        index: usize,
    },
    /// A rest pose has the wrong size or is not finite.
    BadRest {
        /// `source` or `target`.
        which: &'static str,
    },
    /// The frame time is not a positive number.
    BadFrameTime(Real),
    /// An option is out of range.
    BadOption {
        /// The option.
        name: &'static str,
        /// What it must be.
        expected: &'static str,
    },
    /// A mapping is empty, names a frame the model lacks, or maps one body twice.
    BadMapping(String),
    /// A part the motion needs has no body: a walk onto a target without legs.
    Missing {
        /// `source` or `target`.
        which: &'static str,
        /// The part (`left_foot`).
        part: String,
    },
    /// Character mode on a target whose mapped body turns about an axis only.
    NotCharacter {
        /// The target body.
        body: String,
    },
}

impl std::fmt::Display for RetargetError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RetargetError::NoFrames => write!(f, "the source motion has no frames"),
            RetargetError::FrameSize { len, nq } => write!(
                f,
                "the source motion has {len} values, not a multiple of the source's nq {nq}"
            ),
            RetargetError::NonFinite { frame, index } => {
                write!(f, "source frame {frame}: q[{index}] is not finite")
            }
            RetargetError::BadRest { which } => write!(
                f,
                "the {which} rest pose has the wrong size or a value that is not finite"
            ),
            RetargetError::BadFrameTime(t) => {
                write!(f, "the frame time must be a positive number of seconds, not {t}")
            }
            RetargetError::BadOption { name, expected } => write!(f, "{name}: expected {expected}"),
            RetargetError::BadMapping(m) => write!(f, "mapping: {m}"),
            RetargetError::Missing { which, part } => write!(
                f,
                "no {part} found on the {which}; name it in the map (\"bodies\": [{{\"source\": …, \"target\": …}}])"
            ),
            RetargetError::NotCharacter { body } => write!(
                f,
                "character mode needs bones that turn freely; `{body}` turns about one axis (use robot mode)"
            ),
        }
    }
}

impl std::error::Error for RetargetError {}

/// The motion on the target, one configuration per source frame, and how it went.
#[derive(Clone, Debug)]
pub struct Retargeted {
    /// `frames × target.nq`, row after row.
    pub frames: Vec<Real>,
    /// Seconds between frames (the source's).
    pub frame_time: Real,
    /// What was measured.
    pub report: RetargetReport,
    /// `frames × pairs`: each key body's target (world position and
    /// rotation of its target frame) after contacts were held: what the
    /// solve was asked for.
    pub target_positions: Vec<Vec3>,
    /// See `target_positions`.
    pub target_rotations: Vec<crate::math::Mat3>,
    /// The pairs in the order of the targets (the mapping's, root first,
    /// then by depth in the source).
    pub pairs: Vec<BodyPair>,
}

/// The key bodies two models share, found by name and structure (see
/// [`find_parts`]), with the default weights: feet carry contacts and weigh
/// most; the trunk and feet follow in orientation too. In character mode
/// every other bone the two skeletons name alike is paired as well, and
/// spine and neck bones between key bodies by their place along the chain.
pub fn auto_mapping(source: &Body, target: &Body, mode: Mode) -> Result<Mapping, RetargetError> {
    plan::auto_mapping(source, target, mode)
}

/// Retargets `frames` (the source's configurations, `n × source.nq`, every
/// `frame_time` seconds) onto `target`.
pub fn retarget(
    source: &Body,
    target: &Body,
    mapping: &Mapping,
    frames: &[Real],
    frame_time: Real,
    options: &RetargetOptions,
) -> Result<Retargeted, RetargetError> {
    let start = std::time::Instant::now();
    let plan = plan::Plan::new(source, target, mapping, options)?;
    plan::check_frames(source.model, frames, frame_time)?;
    let n = frames.len() / source.model.nq().max(1);
    let mut keys = plan.key_targets(source, frames);
    let mut out = vec![0.0; n * target.model.nq()];
    if plan.mode == Mode::Character {
        character::place_feet(&plan, target, &mut keys, &mut out);
    }
    let mut phases = if options.contacts {
        contacts::detect(&plan, &keys, frame_time, options)
    } else {
        Vec::new()
    };
    if plan.mode == Mode::Character {
        contacts::settle(&plan, &mut keys, &mut phases);
    }
    contacts::hold(&plan, &mut keys, &phases, frame_time, options);
    if plan.mode == Mode::Robot {
        contacts::keep_within_reach(&plan, &mut keys);
    }
    let outcome = match plan.mode {
        Mode::Character => character::run(&plan, target, &keys, &mut out),
        _ => solve::run(&plan, target, &keys, frame_time, options, &mut out),
    };
    let solved = report::Solved {
        phases: &phases,
        out: &out,
        outcome: &outcome,
    };
    let report = report::measure(&plan, target, &keys, &solved, options, start);
    Ok(Retargeted {
        frames: out,
        frame_time,
        report,
        target_positions: keys.position,
        target_rotations: keys.rotation,
        pairs: plan.pairs.iter().map(|p| p.pair.clone()).collect(),
    })
}
