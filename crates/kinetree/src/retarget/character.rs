//! Character mode: every mapped bone takes its target world rotation (the
//! source bone's, through the rest poses), unmapped bones keep their rest
//! rotation relative to their parent, the root goes where the scaled
//! source's does, and each leg is bent and swung (two bones, in world
//! rotations) so that its foot lands on its target.

use super::parts::{Part, Side};
use super::plan::{Keys, Plan};
use super::solve::Outcome;
use super::Body;
use crate::kinematics::place_joints;
use crate::math::tolerance::NORM_EPSILON;
use crate::math::{Mat3, Quat, Real, Vec3};
use crate::model::{JointId, JointKind, Model};
use crate::spatial::Pose;
use crate::Data;

/// A leg reaches its target when its foot ends within this share of the skeleton's size.
const REACHED: Real = 1e-6;
/// A leg reaches this share of its length: a foot farther away lowers the
/// root (all of it, so that a motion onto its own skeleton is unchanged).
const REACH_SLACK: Real = 1.0;

struct Leg {
    /// One past the last joint of the hip's subtree (`hip..end`: joints are numbered depth first).
    end: JointId,
    hip: JointId,
    knee: JointId,
    foot: JointId,
    foot_pair: usize,
    /// The axis the knee bends about at rest, in the hip joint's frame
    /// (for a leg held straight, where the pose itself has no bend plane).
    bend_axis: Vec3,
}

fn legs(plan: &Plan, target: &Body) -> Vec<Leg> {
    let model = target.model;
    let find = |part: Part| plan.pairs.iter().position(|p| p.part == Some(part));
    let joint = |k: usize| model.frames()[plan.pairs[k].pair.target].parent_joint;
    let mut rest = Data::new(model);
    let posed = crate::kinematics::forward_kinematics(model, &mut rest, target.rest).is_ok();
    let at = |j: JointId| rest.world_from_joint[j];
    // The body's left at rest: from the right hip to the left one.
    let hips =
        [Side::Left, Side::Right].map(|s| find(Part::Hip(s)).map(|h| at(joint(h)).translation));
    let left = match hips {
        [Some(l), Some(r)] if posed => (l - r).normalized(),
        _ => None,
    };
    let mut out = Vec::new();
    for s in [Side::Left, Side::Right] {
        let (Some(h), Some(k), Some(f)) =
            (find(Part::Hip(s)), find(Part::Knee(s)), find(Part::Foot(s)))
        else {
            continue;
        };
        let (hip, knee, foot) = (joint(h), joint(k), joint(f));
        if hip != knee
            && knee != foot
            && model.support(knee).contains(&hip)
            && model.support(foot).contains(&knee)
        {
            let end = (hip..model.njoints())
                .take_while(|&j| model.support(j).contains(&hip))
                .count()
                + hip;
            let (a, b, c) = (
                at(hip).translation,
                at(knee).translation,
                at(foot).translation,
            );
            let (u, v) = (a - b, c - b);
            // A knee bends about the body's right axis (the shin swings back):
            // the rest pose's own bend plane where it has one.
            let world_axis = u.cross(v).normalized().or_else(|| {
                let right = -left?;
                (right - u.scale(right.dot(u) / u.norm_squared().max(NORM_EPSILON))).normalized()
            });
            let bend_axis = world_axis.map_or(Vec3::Y, |n| at(hip).rotation.tr_mul_vec(n));
            out.push(Leg {
                end,
                hip,
                knee,
                foot,
                foot_pair: f,
                bend_axis,
            });
        }
    }
    out
}

/// Sets `q` so that mapped joints have world rotation `wanted[j]`, the
/// others their rest motion; the root joint's translation puts the root
/// pair's frame at `root_at`.
fn place(model: &Model, data: &mut Data, rest: &[Real], wanted: &[Option<Mat3>], q: &mut [Real]) {
    place_range(model, data, rest, wanted, q, 1..model.njoints());
}

/// [`place`] for the joints in `range` (a subtree, or all).
fn place_range(
    model: &Model,
    data: &mut Data,
    rest: &[Real],
    wanted: &[Option<Mat3>],
    q: &mut [Real],
    range: std::ops::Range<JointId>,
) {
    for i in range {
        let j = &model.joints()[i];
        let base = data.world_from_joint[j.parent].compose(&j.placement);
        let slot = j.idx_q..j.idx_q + j.nq;
        let local = match (wanted[i], j.kind) {
            (Some(w), JointKind::Spherical) => {
                let r = base.rotation.transpose().mul_mat(&w);
                q[slot.clone()].copy_from_slice(&Quat::from_rotation(&r).0);
                Pose::new(r, Vec3::ZERO)
            }
            (Some(w), JointKind::Floating) => {
                let r = base.rotation.transpose().mul_mat(&w);
                q[j.idx_q + 3..j.idx_q + 7].copy_from_slice(&Quat::from_rotation(&r).0);
                Pose::new(r, Vec3::new(q[j.idx_q], q[j.idx_q + 1], q[j.idx_q + 2]))
            }
            _ => {
                q[slot.clone()].copy_from_slice(&rest[slot]);
                let p = j
                    .motion
                    .local_pose(&j.placement, &q[j.idx_q..j.idx_q + j.nq]);
                data.world_from_joint[i] = data.world_from_joint[j.parent].compose(&p);
                continue;
            }
        };
        data.world_from_joint[i] = base.compose(&local);
    }
}

/// The rotations of one frame copied onto the target: `wanted` world
/// rotations set, the root moved onto the root pair's target, every joint placed.
struct Copy<'a> {
    model: &'a Model,
    rest: &'a [Real],
    data: Data,
    wanted: Vec<Option<Mat3>>,
    q: Vec<Real>,
    root_joint: Option<JointId>,
}

impl<'a> Copy<'a> {
    fn new(target: &'a Body) -> Copy<'a> {
        let model = target.model;
        let root_joint = model
            .joints()
            .iter()
            .enumerate()
            .skip(1)
            .find(|(_, j)| j.kind == JointKind::Floating)
            .map(|(i, _)| i);
        Copy {
            model,
            rest: target.rest,
            data: Data::new(model),
            wanted: vec![None; model.njoints()],
            q: target.rest.to_vec(),
            root_joint,
        }
    }

    /// The world rotation each mapped joint is to have at frame `f`.
    fn want(&mut self, plan: &Plan, keys: &Keys, f: usize) {
        self.wanted.iter_mut().for_each(|w| *w = None);
        for (k, p) in plan.pairs.iter().enumerate() {
            let fr = &self.model.frames()[p.pair.target];
            let r = keys.rotation[keys.at(f, k)].mul_mat(&fr.placement.rotation.transpose());
            self.wanted[fr.parent_joint] = Some(r);
        }
    }

    fn frame(&mut self, plan: &Plan, keys: &Keys, f: usize) {
        let model = self.model;
        self.want(plan, keys, f);
        place(model, &mut self.data, self.rest, &self.wanted, &mut self.q);
        // Move the root so that the root pair's frame lands on its target.
        if let Some(r) = self.root_joint {
            let root = &model.frames()[plan.pairs[0].pair.target];
            let at = self.data.world_from_joint[root.parent_joint]
                .compose(&root.placement)
                .translation;
            let shift = keys.position[keys.at(f, 0)] - at;
            self.lift_root(r, shift);
        }
        place_joints(model, &mut self.data, &self.q);
    }

    /// Moves the root joint by `shift` (world axes); placements are left stale.
    fn lift_root(&mut self, r: JointId, shift: Vec3) {
        let j = &self.model.joints()[r];
        let parent = self.data.world_from_joint[j.parent].compose(&j.placement);
        let local = parent.rotation.tr_mul_vec(shift);
        for a in 0..3 {
            self.q[j.idx_q + a] += local.0[a];
        }
    }
}

/// Before contacts are found and held: each foot's target is where the
/// copied rotations put it (the leg's own proportions), so that holds and
/// the ground bend legs only as much as they must.
/// The copied configurations go to `out`, where [`run`] starts from them.
pub(crate) fn place_feet(plan: &Plan, target: &Body, keys: &mut Keys, out: &mut [Real]) {
    let model = target.model;
    let nq = model.nq();
    let legs = legs(plan, target);
    let mut copy = Copy::new(target);
    for f in 0..keys.frames {
        copy.frame(plan, keys, f);
        out[f * nq..(f + 1) * nq].copy_from_slice(&copy.q);
        for leg in &legs {
            let fr = &model.frames()[plan.pairs[leg.foot_pair].pair.target];
            let at = copy.data.world_from_joint[leg.foot]
                .compose(&fr.placement)
                .translation;
            let i = keys.at(f, leg.foot_pair);
            keys.position[i] = at;
        }
    }
}

pub(crate) fn run(plan: &Plan, target: &Body, keys: &Keys, out: &mut [Real]) -> Outcome {
    let model = target.model;
    let nq = model.nq();
    let legs = legs(plan, target);
    let mut copy = Copy::new(target);
    let mut outcome = Outcome::default();
    for f in 0..keys.frames {
        // The copy `place_feet` made: its rotations and configuration.
        copy.want(plan, keys, f);
        copy.q.copy_from_slice(&out[f * nq..(f + 1) * nq]);
        if let Some(r) = copy.root_joint {
            copy.lift_root(r, plan.up_t * -keys.lowered);
        }
        place_joints(model, &mut copy.data, &copy.q);
        // Feet beyond their legs' reach pull the root down until they are not.
        if let Some(r) = copy.root_joint {
            let mut drop: Real = 0.0;
            for leg in &legs {
                let goal = foot_goal(plan, keys, f, leg, model);
                let a = copy.data.world_from_joint[leg.hip].translation;
                let b = copy.data.world_from_joint[leg.knee].translation;
                let c = copy.data.world_from_joint[leg.foot].translation;
                let reach = ((b - a).norm() + (c - b).norm()) * REACH_SLACK;
                let d = goal - a;
                let along = d.dot(plan.up_t);
                let across = (d - plan.up_t * along).norm();
                if d.norm() > reach && across < reach {
                    // The hip lowered by h puts the goal at `reach`.
                    let h = -along - (reach * reach - across * across).sqrt();
                    drop = drop.max(h);
                }
            }
            if drop > 0.0 {
                copy.lift_root(r, plan.up_t * -drop);
                place_joints(model, &mut copy.data, &copy.q);
            }
        }
        let mut reached = true;
        for leg in &legs {
            let goal = foot_goal(plan, keys, f, leg, model);
            reached &= bend(&mut copy.data, &mut copy.wanted, leg, goal, plan);
        }
        if !legs.is_empty() {
            // Places the changed legs (each hip's subtree) again.
            for leg in &legs {
                let range = leg.hip..leg.end;
                place_range(
                    model,
                    &mut copy.data,
                    target.rest,
                    &copy.wanted,
                    &mut copy.q,
                    range,
                );
            }
            for leg in &legs {
                let fr = &model.frames()[plan.pairs[leg.foot_pair].pair.target];
                let at = copy.data.world_from_joint[leg.foot]
                    .compose(&fr.placement)
                    .translation;
                let goal = keys.position[keys.at(f, leg.foot_pair)];
                reached &= (at - goal).norm() <= REACHED * plan.target_size;
            }
        }
        outcome.converged.push(reached);
        outcome.at_limit.push(false);
        out[f * nq..(f + 1) * nq].copy_from_slice(&copy.q);
    }
    outcome
}

/// Where the foot's joint must be for its frame to sit on its target.
fn foot_goal(plan: &Plan, keys: &Keys, f: usize, leg: &Leg, model: &Model) -> Vec3 {
    let fr = &model.frames()[plan.pairs[leg.foot_pair].pair.target];
    let i = keys.at(f, leg.foot_pair);
    let joint_from_frame = fr.placement.rotation.tr_mul_vec(fr.placement.translation);
    keys.position[i] - keys.rotation[i].mul_vec(joint_from_frame)
}

/// Two-bone IK on world rotations: bends the knee to the hip–goal
/// distance about the leg's own bend axis, then swings the hip onto the
/// goal. The foot keeps its world rotation. Returns whether it reached.
fn bend(data: &mut Data, wanted: &mut [Option<Mat3>], leg: &Leg, goal: Vec3, plan: &Plan) -> bool {
    let (Some(rh), Some(rk)) = (wanted[leg.hip], wanted[leg.knee]) else {
        return false;
    };
    let a = data.world_from_joint[leg.hip].translation;
    let b = data.world_from_joint[leg.knee].translation;
    let c = data.world_from_joint[leg.foot].translation;
    let (l1, l2) = ((b - a).norm(), (c - b).norm());
    if l1 < NORM_EPSILON || l2 < NORM_EPSILON {
        return false;
    }
    let want = (goal - a).norm();
    let d = want.clamp((l1 - l2).abs(), l1 + l2);
    let (u, v) = (a - b, c - b);
    let n = u.cross(v).normalized().unwrap_or_else(|| {
        // A straight leg bends about its rest bend axis, turned with the hip
        // and made square to the thigh.
        let axis = rh.mul_vec(leg.bend_axis);
        (axis - u.scale(axis.dot(u) / (l1 * l1)))
            .normalized()
            .unwrap_or(axis)
    });
    let phi = n.dot(u.cross(v)).atan2(u.dot(v));
    let cos_beta = ((l1 * l1 + l2 * l2 - d * d) / (2.0 * l1 * l2)).clamp(-1.0, 1.0);
    let beta = cos_beta.acos();
    let turn = Mat3::from_axis_angle(n, beta.copysign(phi) - phi);
    let c2 = b + turn.mul_vec(v);
    let swing = match ((c2 - a).normalized(), (goal - a).normalized()) {
        (Some(x), Some(y)) => super::plan::swing(x, y),
        _ => Mat3::IDENTITY,
    };
    wanted[leg.hip] = Some(swing.mul_mat(&rh));
    wanted[leg.knee] = Some(swing.mul_mat(&turn).mul_mat(&rk));
    (want - d).abs() <= REACHED * plan.target_size
}
