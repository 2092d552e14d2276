//! Character solvers: CCD and FABRIK, position goals on chains and trees,
//! and what they share (options, the chain of a goal, turning one joint
//! towards a target, reports).

pub mod ccd;
pub mod fabrik;

use crate::math::tolerance::NORM_EPSILON;
use std::time::Instant;

use crate::data::Data;
use crate::ik::closed_form::rotation_between;
use crate::ik::{check_configuration, Goal, GoalList, IkInputError, IkReport, IkStatus};
use crate::kinematics::{place_joints, update_frame_placements};
use crate::math::{Quat, Real, Vec3};
use crate::model::{FrameId, JointId, JointKind, Model};

/// Options of [`ccd`] and [`super::fabrik::fabrik`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CharacterOptions {
    /// Success: every effector within this distance of its target (m). Default 1e-4.
    pub tolerance: Real,
    /// Sweeps over the chain at most. Default 100.
    pub max_iterations: usize,
    /// The largest swing of a ball joint away from its rest direction (rad).
    /// Default π (none).
    pub cone_limit: Real,
    /// The frame whose link and everything above stays put (a sub-base).
    /// Default none.
    pub base: Option<FrameId>,
}

impl Default for CharacterOptions {
    fn default() -> Self {
        CharacterOptions {
            tolerance: 1e-4,
            max_iterations: 100,
            cone_limit: std::f64::consts::PI,
            base: None,
        }
    }
}

/// The joints that move a goal's frame, tip first, skipping those held by the base and mimics.
pub(crate) fn chain(model: &Model, frame: FrameId, base: Option<FrameId>) -> Vec<JointId> {
    let held: &[usize] = base.map_or(&[], |b| model.support(model.frames[b].parent_joint));
    model
        .support(model.frames[frame].parent_joint)
        .iter()
        .rev()
        .copied()
        .filter(|j| {
            !held.contains(j) && model.joints[*j].mimic.is_none() && model.joints[*j].nv > 0
        })
        .collect()
}

/// Turns (or slides) `joint` so that the world point `current` moves
/// towards `desired`, within the joint's limits. `data` must hold the
/// placements of `q`.
pub(crate) fn aim_joint(
    model: &Model,
    data: &Data,
    q: &mut [Real],
    joint: JointId,
    current: Vec3,
    desired: Vec3,
    cone_limit: Real,
) {
    let j = &model.joints[joint];
    let pose = data.world_from_joint[joint];
    let origin = pose.translation;
    let (u, v) = (current - origin, desired - origin);
    match j.kind {
        JointKind::Revolute | JointKind::Continuous => {
            let w = pose.rotation.mul_vec(j.axis);
            let (up, vp) = (u - w.scale(u.dot(w)), v - w.scale(v.dot(w)));
            if up.norm() < NORM_EPSILON || vp.norm() < NORM_EPSILON {
                return;
            }
            let angle = w.dot(up.cross(vp)).atan2(up.dot(vp));
            let i = j.idx_q;
            q[i] = (q[i] + angle).clamp(model.lower[i], model.upper[i]);
        }
        JointKind::Prismatic => {
            let a = pose.rotation.mul_vec(j.axis);
            let i = j.idx_q;
            q[i] = (q[i] + a.dot(desired - current)).clamp(model.lower[i], model.upper[i]);
        }
        JointKind::Spherical => {
            let delta = rotation_between(u, v);
            let parent = data.world_from_joint[j.parent].compose(&j.placement);
            let local = parent
                .rotation
                .transpose()
                .mul_mat(&delta.mul_mat(&pose.rotation));
            let mut r = Quat::from_rotation(&local);
            // Cone limit on the swing of the bone (the direction to the moved point, at rest).
            if cone_limit < std::f64::consts::PI {
                if let Some(bone) = pose.rotation.tr_mul_vec(u).normalized() {
                    r = limit_swing(r, bone, cone_limit);
                }
            }
            q[j.idx_q..j.idx_q + 4].copy_from_slice(&r.0);
        }
        _ => {}
    }
}

/// Sets the hinge `joint` so that the world point `current` (moved by it)
/// lies at `distance` from `pivot`, within limits: the two-bone rule that
/// CCD and FABRIK use for a hinge below a ball joint. `data` must hold the
/// placements of `q`.
pub(crate) fn bend_hinge_to_distance(
    model: &Model,
    data: &Data,
    q: &mut [Real],
    joint: JointId,
    pivot: Vec3,
    current: Vec3,
    distance: Real,
) {
    let j = &model.joints[joint];
    let pose = data.world_from_joint[joint];
    let i = j.idx_q;
    let (value, _) = super::closed_form::hinge_for_distance(
        pose.rotation.mul_vec(j.axis),
        pose.translation,
        pivot,
        current,
        distance,
        q[i],
        model.lower[i],
        model.upper[i],
    );
    q[i] = value;
}

/// Splits `r` into swing × twist about `bone` and clamps the swing angle.
fn limit_swing(r: Quat, bone: Vec3, limit: Real) -> Quat {
    let [x, y, z, w] = r.0;
    let v = Vec3::new(x, y, z);
    let p = bone.scale(v.dot(bone));
    let twist = Quat([p.x(), p.y(), p.z(), w])
        .normalized()
        .unwrap_or(Quat::IDENTITY);
    let swing = r * twist.conjugate();
    let sv = swing.log();
    let angle = sv.norm();
    if angle <= limit {
        return r;
    }
    Quat::exp(sv.scale(limit / angle)) * twist
}

/// World position of every goal's frame at `q` (placements into `data`).
pub(crate) fn effector(model: &Model, data: &Data, frame: FrameId) -> Vec3 {
    let f = &model.frames[frame];
    data.world_from_joint[f.parent_joint].transform_point(f.placement.translation)
}

/// The report of a character solve ending at `q`: errors by FK, and
/// `Unreachable` where a goal lies beyond its chain's reach.
pub(crate) fn finish(
    model: &Model,
    data: &mut Data,
    q: Vec<Real>,
    goals: &[Goal],
    iterations: usize,
    options: &CharacterOptions,
    start: Instant,
) -> IkReport {
    let tolerance = options.tolerance;
    place_joints(model, data, &q);
    update_frame_placements(model, data);
    let worst = goals
        .iter()
        .map(|g| (effector(model, data, g.frame) - g.target.translation).norm())
        .fold(0.0, Real::max);
    let converged = worst <= tolerance;
    let unreachable = || {
        goals.iter().any(|g| {
            let moving = chain(model, g.frame, options.base);
            super::beyond_reach(model, data, g, tolerance, |j| moving.contains(&j))
        })
    };
    IkReport {
        status: if converged {
            IkStatus::Converged
        } else if unreachable() {
            IkStatus::Unreachable
        } else {
            IkStatus::IterationCap
        },
        converged,
        q,
        position_error: worst,
        rotation_error: 0.0,
        iterations,
        restarts: 0,
        time: start.elapsed(),
        secondary_errors: None,
    }
}

pub(crate) fn check(
    model: &Model,
    data: &Data,
    seed: &[Real],
    goals: &[Goal],
    start: Instant,
) -> Option<IkReport> {
    let bad = |e: IkInputError| Some(IkReport::invalid(model, seed, e, start));
    if let Err(e) = check_configuration(model, "seed", seed) {
        return bad(e);
    }
    if let Err(e) = model.check_data(data) {
        return bad(e.into());
    }
    if goals.is_empty() {
        return bad(IkInputError::NoGoal);
    }
    for (goal, g) in goals.iter().enumerate() {
        let list = GoalList::Primary;
        if g.frame >= model.frames.len() {
            return bad(IkInputError::NoSuchFrame {
                list,
                goal,
                frame: g.frame,
            });
        }
        if !g.target.translation.is_finite() {
            return bad(IkInputError::BadTarget { list, goal });
        }
    }
    None
}
