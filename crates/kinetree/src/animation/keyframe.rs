//! Authoring motion: keys on joint values become spline clips; keys on
//! effector goals become goals interpolated over time and solved by IK frame
//! by frame (each frame seeded by the previous one), with contacts held
//! still (foot locking). Interpolating goals and solving at every step keeps
//! effectors on their paths where interpolating far-apart IK solutions would not.

use super::clip::{AnimationError, Clip, Interpolation, Times, Track, Wrap};
use crate::data::Data;
use crate::ik::{Goal, GoalKind, IkOptions, IkReport, IkSolver};
use crate::kinematics;
use crate::math::{Quat, Real, Vec3};
use crate::model::{FrameId, JointId, JointKind, Model};
use crate::spatial::Pose;

/// Keys on one joint: `times` strictly increasing, `values` the joint's `nq`
/// values per key.
#[derive(Clone, Debug, PartialEq)]
pub struct JointKeys {
    /// The joint keyed.
    pub joint: JointId,
    /// Key times (s), strictly increasing.
    pub times: Vec<Real>,
    /// The joint's `nq` values per key, key after key.
    pub values: Vec<Real>,
}

/// How smooth keyed joint curves are between keys.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Smoothness {
    /// Continuous velocity (Bessel tangents; rotations as spherical Bézier curves).
    C1,
    /// Continuous acceleration for numbers (natural cubic spline); rotations C1.
    C2,
}

/// A clip whose joint curves pass through the keys (play it with
/// [`Interpolation::Cubic`]). Joints without keys stay at `rest`.
pub fn clip_from_joint_keys(
    model: &Model,
    name: &str,
    rest: Vec<Real>,
    keys: Vec<JointKeys>,
    smoothness: Smoothness,
) -> Result<Clip, AnimationError> {
    let tracks = keys
        .into_iter()
        .map(|k| {
            let t = Track::new(k.joint, Times::Keys(k.times), k.values);
            match smoothness {
                Smoothness::C1 => t,
                Smoothness::C2 => t.with_natural_spline(model),
            }
        })
        .collect();
    Clip::new(model, name, rest, tracks)
}

/// Timing of a goal between its keys.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Timing {
    /// Constant speed along straight segments (slerp for rotations).
    Linear,
    /// A C1 curve through the keys.
    Spline,
    /// Point to point, starting and stopping at rest at every key:
    /// `x(τ) = 10τ³ − 15τ⁴ + 6τ⁵` along each segment.
    MinimumJerk,
}

impl Timing {
    /// The timing named `linear`, `spline` or `minimum-jerk`.
    pub fn from_name(s: &str) -> Option<Timing> {
        match s {
            "linear" => Some(Timing::Linear),
            "spline" => Some(Timing::Spline),
            "minimum-jerk" => Some(Timing::MinimumJerk),
            _ => None,
        }
    }
}

/// The minimum-jerk profile: 0 at 0, 1 at 1, zero velocity and acceleration at both ends.
pub fn minimum_jerk(u: Real) -> Real {
    let u = u.clamp(0.0, 1.0);
    u * u * u * (10.0 - 15.0 * u + 6.0 * u * u)
}

/// Keys on where a frame should be (world poses at times).
#[derive(Clone, Debug, PartialEq)]
pub struct GoalKeys {
    /// The frame to place.
    pub frame: FrameId,
    /// Which parts of its pose count.
    pub kind: GoalKind,
    /// How the target moves between keys.
    pub timing: Timing,
    /// Relative importance among goals (default 1).
    pub weight: Real,
    track: Track,
}

/// The track layout of a pose: `[x, y, z, qx, qy, qz, qw]`, as a floating joint's `q`.
const POSE_NQ: usize = 7;

impl GoalKeys {
    /// `times` strictly increasing and finite, one target per time.
    pub fn new(
        frame: FrameId,
        kind: GoalKind,
        timing: Timing,
        times: Vec<Real>,
        targets: &[Pose],
    ) -> Result<GoalKeys, AnimationError> {
        let bad = |reason: &str| AnimationError::BadTimes {
            joint: format!("goal on frame {frame}"),
            reason: reason.to_string(),
        };
        if times.is_empty() || times.len() != targets.len() {
            return Err(bad("must be one per target, at least one"));
        }
        if times.iter().any(|t| !t.is_finite()) || times.windows(2).any(|w| w[1] <= w[0]) {
            return Err(bad("must be finite and strictly increasing"));
        }
        let mut values = Vec::with_capacity(times.len() * POSE_NQ);
        let mut previous = Quat::IDENTITY;
        for (k, p) in targets.iter().enumerate() {
            if !p.is_finite() {
                return Err(AnimationError::BadValues {
                    joint: format!("goal on frame {frame}"),
                    reason: "are not finite".into(),
                });
            }
            let mut r = Quat::from_rotation(&p.rotation);
            if k > 0 && r.dot(&previous) < 0.0 {
                r = Quat(r.0.map(|x| -x));
            }
            previous = r;
            values.extend_from_slice(&p.translation.0);
            values.extend_from_slice(&r.0);
        }
        Ok(GoalKeys {
            frame,
            kind,
            timing,
            weight: 1.0,
            track: Track::new(0, Times::Keys(times), values),
        })
    }

    /// The first key time (s).
    pub fn start(&self) -> Real {
        self.track.times.first()
    }
    /// The last key time (s).
    pub fn end(&self) -> Real {
        self.track.times.last()
    }

    /// The interpolated target at time `t` (held before the first key and after the last).
    pub fn target_at(&self, t: Real) -> Pose {
        let mut v = [0.0; POSE_NQ];
        let times = &self.track.times;
        let (t, interp) = match self.timing {
            Timing::Linear => (t, Interpolation::Linear),
            Timing::Spline => (t, Interpolation::Cubic),
            Timing::MinimumJerk => {
                let (k, u) = times.segment(t);
                if k + 1 < times.len() {
                    let (a, b) = (times.at(k), times.at(k + 1));
                    (a + minimum_jerk(u) * (b - a), Interpolation::Linear)
                } else {
                    (t, Interpolation::Linear)
                }
            }
        };
        self.track
            .sample_into(JointKind::Floating, POSE_NQ, t, interp, &mut v);
        let r = Quat([v[3], v[4], v[5], v[6]])
            .normalized()
            .unwrap_or(Quat::IDENTITY);
        Pose::new(r.to_rotation(), Vec3([v[0], v[1], v[2]]))
    }
}

/// A contact held still from `start` to `end`: the frame keeps the place
/// (and, for a pose contact, the orientation) it had at the first frame of
/// the interval. A contact's goal replaces any goal keys on the same frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactKey {
    /// The frame held.
    pub frame: FrameId,
    /// Whether its position only or its whole pose is held.
    pub kind: GoalKind,
    /// When the hold starts (s).
    pub start: Real,
    /// When it ends (s).
    pub end: Real,
}

/// How a goal motion is sampled and solved.
#[derive(Clone, Debug, PartialEq)]
pub struct MotionOptions {
    /// Frames per second of the result.
    pub fps: Real,
    /// The first time solved (s).
    pub start: Real,
    /// The last time solved (s).
    pub end: Real,
    /// The IK options of every frame.
    pub ik: IkOptions,
}

/// A solved goal motion: the clip and the IK report of every frame.
#[derive(Clone, Debug)]
pub struct SolvedMotion {
    /// The motion, one frame per time.
    pub clip: Clip,
    /// The times solved (s).
    pub times: Vec<Real>,
    /// The IK report of each frame.
    pub reports: Vec<IkReport>,
}

/// Solves `goals` and `contacts` frame by frame from `options.start` to
/// `options.end`. The first frame starts from `seed`, each later one from the
/// previous solution. With a `base` clip (joint keys), each frame's
/// preferred pose is the base clip's pose at that time, so IK only adds what
/// the goals need (IK along a motion).
pub fn solve_goal_motion(
    model: &Model,
    goals: &[GoalKeys],
    contacts: &[ContactKey],
    base: Option<&Clip>,
    seed: &[Real],
    options: &MotionOptions,
) -> Result<SolvedMotion, AnimationError> {
    model.check_q(seed)?;
    let bad = |reason: &str| AnimationError::BadTimes {
        joint: "motion".into(),
        reason: reason.to_string(),
    };
    if !(options.fps.is_finite() && options.fps > 0.0) {
        return Err(bad("need a positive, finite frame rate"));
    }
    if !(options.start.is_finite() && options.end.is_finite() && options.end >= options.start) {
        return Err(bad("need a finite start and an end not before it"));
    }
    let count = ((options.end - options.start) * options.fps).round() as usize + 1;
    if count > 10_000_000 {
        return Err(bad("give more than ten million frames"));
    }
    for f in goals
        .iter()
        .map(|g| g.frame)
        .chain(contacts.iter().map(|c| c.frame))
    {
        if f >= model.frames.len() {
            return Err(AnimationError::BadValues {
                joint: format!("goal on frame {f}"),
                reason: "name a frame the model lacks".into(),
            });
        }
    }
    let step = 1.0 / options.fps;
    let mut solver = IkSolver::new(model);
    let mut data = Data::new(model);
    let mut q = seed.to_vec();
    let mut preferred = seed.to_vec();
    let mut frames = Vec::with_capacity(count * model.nq);
    let (mut times, mut reports) = (Vec::with_capacity(count), Vec::with_capacity(count));
    let mut locks: Vec<Option<Pose>> = vec![None; contacts.len()];
    let mut active = Vec::new();
    let mut ik = options.ik.clone();
    for i in 0..count {
        let t = options.start + i as Real * step;
        if let Some(clip) = base {
            clip.sample(model, t, Interpolation::Cubic, Wrap::Clamp, &mut preferred)?;
            ik.rest_pose = Some(preferred.clone());
            if i == 0 {
                q.copy_from_slice(&preferred);
            }
        } else if options.ik.rest_pose.is_none() {
            ik.rest_pose = Some(q.clone());
        }
        active.clear();
        for (c, lock) in contacts.iter().zip(&locks) {
            if let (true, Some(p)) = (c.start <= t && t <= c.end, lock) {
                active.push(Goal::new(c.frame, *p, c.kind));
            }
        }
        for g in goals {
            if active.iter().any(|a| a.frame == g.frame) {
                continue;
            }
            let mut goal = Goal::new(g.frame, g.target_at(t), g.kind);
            goal.weight = g.weight;
            active.push(goal);
        }
        let report = if active.is_empty() {
            IkReport {
                status: crate::ik::IkStatus::Converged,
                converged: true,
                q: q.clone(),
                position_error: 0.0,
                rotation_error: 0.0,
                iterations: 0,
                restarts: 0,
                time: std::time::Duration::ZERO,
                secondary_errors: None,
            }
        } else {
            solver.solve(&active, &q, &ik)
        };
        q.copy_from_slice(&report.q);
        // Lock contacts that begin at this frame where this frame's solution put them.
        kinematics::frames_forward_kinematics(model, &mut data, &q)?;
        for (c, lock) in contacts.iter().zip(locks.iter_mut()) {
            if c.start <= t && t <= c.end {
                if lock.is_none() {
                    *lock = Some(data.world_from_frame[c.frame]);
                }
            } else {
                *lock = None;
            }
        }
        frames.extend_from_slice(&q);
        times.push(t);
        reports.push(report);
    }
    let clip = Clip::from_frames(model, "goal motion", options.start, step, &frames)?;
    Ok(SolvedMotion {
        clip,
        times,
        reports,
    })
}
