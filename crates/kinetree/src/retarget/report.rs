//! What a retargeting measured: per key body errors, contact phases with
//! their slip, limits, convergence, joint jumps, ground penetration, speed.

use super::contacts::Phase;
use super::plan::{lowest, Keys, Plan};
use super::solve::{Outcome, AT_LIMIT};
use super::{Body, Mode};
use crate::kinematics::place_joints;
use crate::math::{Real, Vec3};
use crate::Data;

/// Errors of one key body over the motion.
#[derive(Clone, Debug, PartialEq)]
pub struct BodyError {
    /// The pair's name.
    pub name: String,
    /// The source and target frames' names.
    pub source: String,
    /// See `source`.
    pub target: String,
    /// Distance from the target body to its target (m), mean and max.
    pub mean_position_error: Real,
    /// See `mean_position_error`.
    pub max_position_error: Real,
    /// Angle between the target body's rotation and its target (rad).
    pub mean_orientation_error: Real,
    /// See `mean_orientation_error`.
    pub max_orientation_error: Real,
    /// Mean angle between its segment from the key parent on the target
    /// and on the source (deg; 0 for the root).
    pub mean_segment_direction_error: Real,
}

/// One contact phase and how well the target held it.
#[derive(Clone, Debug, PartialEq)]
pub struct ContactPhase {
    /// The contact body's pair name.
    pub body: String,
    /// First and last frame (inclusive).
    pub start: usize,
    /// See `start`.
    pub end: usize,
    /// Whether the foot was held flat.
    pub flat: bool,
    /// Largest horizontal distance of the target body from where it stood
    /// at the phase's first frame (m).
    pub slip: Real,
    /// Highest minus lowest height of the target body during the phase (m).
    pub height_variation: Real,
}

/// What [`super::retarget`] measured.
#[derive(Clone, Debug, PartialEq)]
pub struct RetargetReport {
    /// `character` or `robot`.
    pub mode: &'static str,
    /// Frames retargeted.
    pub frames: usize,
    /// Target length per source length of the root's motion.
    pub root_scale: Real,
    /// Contact thresholds used on the source: height over its floor (its
    /// units) and speed (its units per second).
    pub contact_height: Real,
    /// See `contact_height`.
    pub contact_speed: Real,
    /// The source's floor height and the target's ground height.
    pub source_floor: Real,
    /// See `source_floor`.
    pub target_ground: Real,
    /// Per key body.
    pub bodies: Vec<BodyError>,
    /// Mean and largest angle between a limb segment of the target (key
    /// parent to key body: thigh, shin, upper arm, forearm) and the
    /// source's (deg).
    pub mean_segment_direction_error: Real,
    /// See `mean_segment_direction_error`.
    pub max_segment_direction_error: Real,
    /// Contact phases found on the source, with the target's slip.
    pub phases: Vec<ContactPhase>,
    /// Largest slip of any phase (m).
    pub max_slip: Real,
    /// Frames where some joint sits at a limit.
    pub frames_at_limits: Vec<usize>,
    /// Joint values beyond their limits (always 0: limits are hard).
    pub limit_violations: usize,
    /// Frames whose solve had not settled when its iterations ran out.
    pub unconverged_frames: Vec<usize>,
    /// Largest change of one joint between frames (rad or m), its joint and frame.
    pub max_joint_jump: Real,
    /// See `max_joint_jump`.
    pub max_jump_joint: String,
    /// See `max_joint_jump`.
    pub max_jump_frame: usize,
    /// Deepest a contact body's sole went below the ground (m, ≥ 0).
    pub max_penetration: Real,
    /// Seconds the whole retargeting took, and frames per second.
    pub seconds: Real,
    /// See `seconds`.
    pub frames_per_second: Real,
}

/// The angle of `a bᵀ` (rad), from its trace.
fn angle_between(a: &crate::math::Mat3, b: &crate::math::Mat3) -> Real {
    let mut trace = 0.0;
    for r in 0..3 {
        for c in 0..3 {
            trace += a.0[r][c] * b.0[r][c];
        }
    }
    (0.5 * (trace - 1.0)).clamp(-1.0, 1.0).acos()
}

/// What the solve made of the targets, for [`measure`].
pub(crate) struct Solved<'a> {
    /// The contact phases held.
    pub phases: &'a [Phase],
    /// The target's configurations, frame after frame.
    pub out: &'a [Real],
    /// Per frame: settled, at a limit.
    pub outcome: &'a Outcome,
}

pub(crate) fn measure(
    plan: &Plan,
    target: &Body,
    keys: &Keys,
    solved: &Solved,
    options: &super::RetargetOptions,
    start: std::time::Instant,
) -> RetargetReport {
    let Solved {
        phases,
        out,
        outcome,
    } = *solved;
    let model = target.model;
    let nq = model.nq();
    let n = keys.frames;
    let np = plan.pairs.len();
    let mut data = Data::new(model);
    let mut pos = vec![Vec3::ZERO; n * np];
    let mut sums = vec![(0.0, 0.0, 0.0, 0.0); np];
    let mut seg_body = vec![0.0; np];
    let mut seg_sum = 0.0;
    let mut seg_max: Real = 0.0;
    let mut seg_count = 0usize;
    let mut penetration: Real = 0.0;
    for f in 0..n {
        place_joints(model, &mut data, &out[f * nq..(f + 1) * nq]);
        for (k, p) in plan.pairs.iter().enumerate() {
            let fr = &model.frames()[p.pair.target];
            let pose = data.world_from_joint[fr.parent_joint].compose(&fr.placement);
            let i = keys.at(f, k);
            pos[i] = pose.translation;
            let e = (pose.translation - keys.position[i]).norm();
            let r = angle_between(&keys.rotation[i], &pose.rotation);
            let s = &mut sums[k];
            s.0 += e;
            s.1 = Real::max(s.1, e);
            s.2 += r;
            s.3 = Real::max(s.3, r);
            if p.pair.contact {
                let low = pose.translation.dot(plan.up_t)
                    + lowest(&p.sole_points, &pose.rotation, plan.up_t);
                penetration = penetration.max(keys.ground - low);
            }
        }
        for (k, p) in plan.pairs.iter().enumerate() {
            let Some(kp) = p.key_parent else { continue };
            let (i, j) = (keys.at(f, k), keys.at(f, kp));
            let t = pos[i] - pos[j];
            // A trunk segment is the target's own, turned as the source's
            // key parent turned; a limb's points as the source's does.
            let s = if p.rigid {
                keys.position[i] - keys.position[j]
            } else {
                plan.align
                    .mul_vec(keys.source_position[i] - keys.source_position[j])
            };
            if let (Some(t), Some(s)) = (t.normalized(), s.normalized()) {
                let angle = t.dot(s).clamp(-1.0, 1.0).acos().to_degrees();
                seg_body[k] += angle;
                if !p.rigid {
                    seg_sum += angle;
                    seg_max = seg_max.max(angle);
                    seg_count += 1;
                }
            }
        }
    }
    let nf = n.max(1) as Real;
    let names = |m: &crate::Model, f: usize| m.frames()[f].name.clone();
    let bodies = plan
        .pairs
        .iter()
        .zip(&sums)
        .zip(&seg_body)
        .map(|((p, s), seg)| BodyError {
            name: p.pair.name.clone(),
            source: p.source_name.clone(),
            target: names(model, p.pair.target),
            mean_position_error: s.0 / nf,
            max_position_error: s.1,
            mean_orientation_error: s.2 / nf,
            max_orientation_error: s.3,
            mean_segment_direction_error: seg / nf,
        })
        .collect();
    let horizontal = |v: Vec3| v - plan.up_t * v.dot(plan.up_t);
    let phases: Vec<ContactPhase> = phases
        .iter()
        .map(|ph| {
            let at = |f: usize| pos[keys.at(f, ph.pair)];
            let first = at(ph.start);
            let (mut slip, mut lo, mut hi): (Real, Real, Real) =
                (0.0, Real::INFINITY, Real::NEG_INFINITY);
            for f in ph.start..=ph.end {
                slip = slip.max(horizontal(at(f) - first).norm());
                let h = at(f).dot(plan.up_t);
                lo = lo.min(h);
                hi = hi.max(h);
            }
            ContactPhase {
                body: plan.pairs[ph.pair].pair.name.clone(),
                start: ph.start,
                end: ph.end,
                flat: ph.flat,
                slip,
                height_variation: hi - lo,
            }
        })
        .collect();
    let max_slip = phases.iter().map(|p| p.slip).fold(0.0, Real::max);
    let (lower, upper) = (model.lower(), model.upper());
    let mut violations = 0;
    let mut frames_at_limits = Vec::new();
    let (mut jump, mut jump_joint, mut jump_frame) = (0.0, String::new(), 0);
    for f in 0..n {
        let q = &out[f * nq..(f + 1) * nq];
        for (k, x) in q.iter().enumerate() {
            if *x < lower[k] - AT_LIMIT || *x > upper[k] + AT_LIMIT {
                violations += 1;
            }
        }
        if outcome.at_limit.get(f).copied().unwrap_or(false) {
            frames_at_limits.push(f);
        }
        if f > 0 {
            let p = &out[(f - 1) * nq..f * nq];
            for j in &model.joints()[1..] {
                if j.nq == 1 {
                    let d = (q[j.idx_q] - p[j.idx_q]).abs();
                    if d > jump {
                        jump = d;
                        jump_joint = j.name.clone();
                        jump_frame = f;
                    }
                }
            }
        }
    }
    let unconverged_frames = (0..n)
        .filter(|&f| !outcome.converged.get(f).copied().unwrap_or(true))
        .collect();
    let seconds = start.elapsed().as_secs_f64();
    RetargetReport {
        mode: if plan.mode == Mode::Character {
            "character"
        } else {
            "robot"
        },
        frames: n,
        root_scale: plan.root_scale,
        contact_height: options.contact_height * plan.source_leg,
        contact_speed: options.contact_speed * plan.source_leg,
        source_floor: keys.floor,
        target_ground: keys.ground,
        bodies,
        mean_segment_direction_error: if seg_count > 0 {
            seg_sum / seg_count as Real
        } else {
            0.0
        },
        max_segment_direction_error: seg_max,
        phases,
        max_slip,
        frames_at_limits,
        limit_violations: violations,
        unconverged_frames,
        max_joint_jump: jump,
        max_jump_joint: jump_joint,
        max_jump_frame: jump_frame,
        max_penetration: penetration.max(0.0),
        seconds,
        frames_per_second: if seconds > 0.0 {
            n as Real / seconds
        } else {
            Real::INFINITY
        },
    }
}
