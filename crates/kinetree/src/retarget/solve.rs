//! Robot mode: whole-body inverse kinematics, frame by frame. Each
//! iteration is a damped Gauss–Newton step on the weighted position and
//! orientation errors of every key body plus a pull towards the rest pose,
//! solved within box bounds (joint limits, and the joint speed times the
//! frame time about the previous frame) by fixing the joints that would
//! leave their box and solving again for the others.

use super::plan::{lowest, Keys, Plan};
use super::{Body, RetargetOptions};
use crate::kinematics::{for_each_point_column, place_joints};
use crate::linalg::cholesky_solve;
use crate::math::{Mat3, Real, Vec3};
use crate::model::configuration::{apply_mimic, integrate};
use crate::model::{JointId, JointKind, Model};
use crate::spatial::Pose;
use crate::Data;

/// Levenberg damping added to the normal equations' diagonal.
const DAMPING: Real = 1e-6;
/// A frame has converged when its last step moved no joint more than this (rad or m).
pub(crate) const CONVERGED_STEP: Real = 1e-3;
/// Steps smaller than this end a frame's iterations early.
const SETTLED_STEP: Real = 1e-6;
/// Largest change of one joint in one iteration (rad or m).
const MAX_STEP: Real = 0.5;
/// Passes of fixing joints at their bounds and solving again.
const BOUND_PASSES: usize = 4;
/// A joint within this of a limit is at it (rad or m).
pub(crate) const AT_LIMIT: Real = 1e-6;

/// Per frame: whether the solve settled, and whether a joint sits at a limit.
#[derive(Clone, Debug, Default)]
pub(crate) struct Outcome {
    pub converged: Vec<bool>,
    pub at_limit: Vec<bool>,
}

/// The solver's buffers, sized once.
struct WholeBody<'m> {
    model: &'m Model,
    data: Data,
    nv: usize,
    h: Vec<Real>,
    m: Vec<Real>,
    g: Vec<Real>,
    b: Vec<Real>,
    dq: Vec<Real>,
    lo: Vec<Real>,
    hi: Vec<Real>,
    fixed: Vec<bool>,
    /// Per velocity entry: its `q` index when it is a one-DOF joint with a
    /// value to bound and pull.
    scalar_q: Vec<Option<usize>>,
    /// Whether the entry is a mimic joint's (it follows its source).
    mimic: Vec<bool>,
    speed: Vec<Real>,
    rest: Vec<Real>,
    rest_weight: Real,
    cols: Vec<(usize, [Real; 6])>,
    next: Vec<Real>,
    /// The key bodies' target frames and their (position, orientation) weights.
    frames: Vec<usize>,
    weights: Vec<(Real, Real)>,
}

impl<'m> WholeBody<'m> {
    fn new(
        model: &'m Model,
        plan: &Plan,
        rest: &[Real],
        options: &RetargetOptions,
    ) -> WholeBody<'m> {
        let nv = model.nv();
        let mut scalar_q = vec![None; nv];
        let mut mimic = vec![false; nv];
        let mut speed = vec![options.max_joint_speed; nv];
        for j in &model.joints()[1..] {
            if j.nq == 1 && j.nv == 1 {
                scalar_q[j.idx_v] = Some(j.idx_q);
            }
            for k in j.idx_v..j.idx_v + j.nv {
                mimic[k] = j.mimic.is_some();
                let limit = model.velocity_limit()[k];
                if limit.is_finite() && limit > 0.0 && j.kind != JointKind::Floating {
                    speed[k] = limit;
                }
            }
        }
        WholeBody {
            model,
            data: Data::new(model),
            nv,
            h: vec![0.0; nv * nv],
            m: vec![0.0; nv * nv],
            g: vec![0.0; nv],
            b: vec![0.0; nv],
            dq: vec![0.0; nv],
            lo: vec![0.0; nv],
            hi: vec![0.0; nv],
            fixed: vec![false; nv],
            scalar_q,
            mimic,
            speed,
            rest: rest.to_vec(),
            rest_weight: options.rest_weight,
            cols: Vec::with_capacity(nv),
            next: vec![0.0; model.nq()],
            frames: plan.pairs.iter().map(|p| p.pair.target).collect(),
            weights: plan
                .pairs
                .iter()
                .map(|p| (p.pair.position_weight, p.pair.orientation_weight))
                .collect(),
        }
    }

    /// Bounds of each step entry about `q`: limits, and speeds about `prev`.
    fn bounds(&mut self, q: &[Real], prev: Option<&[Real]>, dt: Real) {
        let (lower, upper) = (self.model.lower(), self.model.upper());
        for i in 0..self.nv {
            let (mut lo, mut hi) = (Real::NEG_INFINITY, Real::INFINITY);
            if let Some(k) = self.scalar_q[i] {
                lo = lower[k];
                hi = upper[k];
                if let Some(p) = prev {
                    let reach = self.speed[i] * dt;
                    lo = lo.max(p[k] - reach);
                    hi = hi.min(p[k] + reach);
                }
                // A previous frame outside the limits (never, but a rest pose may be).
                if lo > hi {
                    let c = 0.5 * (lo + hi);
                    lo = c;
                    hi = c;
                }
                lo -= q[k];
                hi -= q[k];
            }
            if self.mimic[i] {
                lo = 0.0;
                hi = 0.0;
            }
            self.lo[i] = lo.min(0.0);
            self.hi[i] = hi.max(0.0);
        }
    }

    /// One frame: returns whether it settled.
    fn solve(
        &mut self,
        q: &mut [Real],
        targets: &[(Vec3, Mat3)],
        prev: Option<&[Real]>,
        dt: Real,
        iterations: usize,
    ) -> bool {
        let model = self.model;
        let nv = self.nv;
        let mut last = Real::INFINITY;
        for _ in 0..iterations {
            place_joints(model, &mut self.data, q);
            self.h.fill(0.0);
            self.g.fill(0.0);
            for (k, &frame) in self.frames.iter().enumerate() {
                let (wp, wo) = self.weights[k];
                if wp == 0.0 && wo == 0.0 {
                    continue;
                }
                let fr = &model.frames()[frame];
                let pose = self.data.world_from_joint[fr.parent_joint].compose(&fr.placement);
                let (p_goal, r_goal) = &targets[k];
                let ep = (*p_goal - pose.translation) * wp;
                let er = r_goal.mul_mat(&pose.rotation.transpose()).log() * wo;
                let e = [ep.0[0], ep.0[1], ep.0[2], er.0[0], er.0[1], er.0[2]];
                self.cols.clear();
                let cols = &mut self.cols;
                for_each_point_column(
                    model,
                    &self.data,
                    fr.parent_joint,
                    pose.translation,
                    |iv, v, w| {
                        let v = v * wp;
                        let w = w * wo;
                        cols.push((iv, [v.0[0], v.0[1], v.0[2], w.0[0], w.0[1], w.0[2]]));
                    },
                );
                for (a, ca) in cols.iter() {
                    let mut ge = 0.0;
                    for r in 0..6 {
                        ge += ca[r] * e[r];
                    }
                    self.g[*a] += ge;
                    for (b, cb) in cols.iter() {
                        let mut s = 0.0;
                        for r in 0..6 {
                            s += ca[r] * cb[r];
                        }
                        self.h[a * nv + b] += s;
                    }
                }
            }
            let w2 = self.rest_weight * self.rest_weight;
            for i in 0..nv {
                self.h[i * nv + i] += DAMPING;
                if let Some(k) = self.scalar_q[i] {
                    self.h[i * nv + i] += w2;
                    self.g[i] += w2 * (self.rest[k] - q[k]);
                }
            }
            self.bounds(q, prev, dt);
            if !self.bounded_solve() {
                return false;
            }
            let biggest = self.dq.iter().fold(0.0, |m: Real, x| m.max(x.abs()));

            if biggest > MAX_STEP {
                let s = MAX_STEP / biggest;
                self.dq.iter_mut().for_each(|x| *x *= s);
            }
            if integrate(model, q, &self.dq, &mut self.next).is_err() {
                return false;
            }
            q.copy_from_slice(&self.next);
            self.clamp(q);
            apply_mimic(model, q);
            last = biggest.min(MAX_STEP);
            if last < SETTLED_STEP {
                break;
            }
        }
        last < CONVERGED_STEP
    }

    /// Keeps one-DOF joints within their limits (rounding of the step).
    fn clamp(&self, q: &mut [Real]) {
        for k in self.scalar_q.iter().flatten() {
            q[*k] = q[*k].clamp(self.model.lower()[*k], self.model.upper()[*k]);
        }
    }

    /// `h dq = g` within `lo ≤ dq ≤ hi`: entries that leave their box are
    /// fixed at its side and the rest solved again.
    fn bounded_solve(&mut self) -> bool {
        let nv = self.nv;
        self.fixed.fill(false);
        for _ in 0..BOUND_PASSES {
            self.m.copy_from_slice(&self.h);
            self.b.copy_from_slice(&self.g);
            for i in 0..nv {
                if !self.fixed[i] {
                    continue;
                }
                let d = self.dq[i];
                for r in 0..nv {
                    self.b[r] -= self.h[r * nv + i] * d;
                    self.m[r * nv + i] = 0.0;
                    self.m[i * nv + r] = 0.0;
                }
                self.m[i * nv + i] = 1.0;
                self.b[i] = d;
            }
            if !cholesky_solve(&mut self.m, nv, &mut self.b) {
                return false;
            }
            let mut again = false;
            for i in 0..nv {
                if self.fixed[i] {
                    continue;
                }
                let x = self.b[i];
                if x < self.lo[i] || x > self.hi[i] {
                    self.dq[i] = x.clamp(self.lo[i], self.hi[i]);
                    self.fixed[i] = true;
                    again = true;
                } else {
                    self.dq[i] = x;
                }
            }
            if !again {
                return true;
            }
        }
        // The last pass's free entries may leave their box: clamp them.
        for i in 0..nv {
            self.dq[i] = self.dq[i].clamp(self.lo[i], self.hi[i]);
        }
        true
    }
}

/// The floating joint on the world, where the model has one.
fn floating_root(model: &Model) -> Option<JointId> {
    (1..model.njoints()).find(|&i| {
        let j = &model.joints()[i];
        j.parent == 0 && j.kind == JointKind::Floating
    })
}

/// The floating root placed so that the root pair's frame sits on its
/// first target, the rest as at rest.
fn seed_root(model: &Model, plan: &Plan, keys: &Keys, root: JointId, q: &mut [Real]) {
    let j = &model.joints()[root];
    let mut data = Data::new(model);
    place_joints(model, &mut data, q);
    let frame = plan.pairs[0].pair.target;
    let fr = &model.frames()[frame];
    let world_from_frame = data.world_from_joint[fr.parent_joint].compose(&fr.placement);
    let root_from_frame = data.world_from_joint[root].inverse_compose(&world_from_frame);
    let wanted = Pose::new(keys.rotation[keys.at(0, 0)], keys.position[keys.at(0, 0)]);
    let world_from_root = wanted.compose(&root_from_frame.inverse());
    let motion = j.placement.inverse_compose(&world_from_root);
    let quat = crate::math::Quat::from_rotation(&motion.rotation);
    q[j.idx_q..j.idx_q + 3].copy_from_slice(&motion.translation.0);
    q[j.idx_q + 3..j.idx_q + 7].copy_from_slice(&quat.0);
}

/// Raises the floating root so that no contact body's sole is below the
/// ground: where the limbs cannot reach as deep as the source (a crouch
/// beyond the knees' range), the body stands higher rather than in the floor.
fn lift_above_ground(
    model: &Model,
    plan: &Plan,
    ground: Real,
    root: JointId,
    data: &mut Data,
    q: &mut [Real],
) {
    let j = &model.joints()[root];
    place_joints(model, data, q);
    let mut below: Real = 0.0;
    for p in plan.pairs.iter().filter(|p| p.pair.contact) {
        let fr = &model.frames()[p.pair.target];
        let pose = data.world_from_joint[fr.parent_joint].compose(&fr.placement);
        let low =
            pose.translation.dot(plan.up_t) + lowest(&p.sole_points, &pose.rotation, plan.up_t);
        below = below.max(ground - low);
    }
    if below > 0.0 && below.is_finite() {
        // The root's translation is in its placement's axes.
        let up = j.placement.rotation.tr_mul_vec(plan.up_t);
        for a in 0..3 {
            q[j.idx_q + a] += up.0[a] * below;
        }
    }
}

pub(crate) fn run(
    plan: &Plan,
    target: &Body,
    keys: &Keys,
    dt: Real,
    options: &RetargetOptions,
    out: &mut [Real],
) -> Outcome {
    let model = target.model;
    let nq = model.nq();
    let mut ws = WholeBody::new(model, plan, target.rest, options);
    let mut q = target.rest.to_vec();
    ws.clamp(&mut q);
    let root = floating_root(model);
    if let Some(r) = root {
        seed_root(model, plan, keys, r, &mut q);
    }
    let mut targets = vec![(Vec3::ZERO, Mat3::IDENTITY); plan.pairs.len()];
    let mut outcome = Outcome::default();
    let mut prev = vec![0.0; nq];
    for f in 0..keys.frames {
        for (k, t) in targets.iter_mut().enumerate() {
            let i = keys.at(f, k);
            *t = (keys.position[i], keys.rotation[i]);
        }
        let (iterations, bound) = if f == 0 {
            (options.first_iterations, None)
        } else {
            (options.iterations, Some(prev.as_slice()))
        };
        let converged = ws.solve(&mut q, &targets, bound, dt, iterations);
        if let Some(r) = root {
            lift_above_ground(model, plan, keys.ground, r, &mut ws.data, &mut q);
        }
        let at_limit = ws.scalar_q.iter().flatten().any(|&k| {
            (q[k] - model.lower()[k]).abs() < AT_LIMIT || (model.upper()[k] - q[k]).abs() < AT_LIMIT
        });
        outcome.converged.push(converged);
        outcome.at_limit.push(at_limit);
        out[f * nq..(f + 1) * nq].copy_from_slice(&q);
        prev.copy_from_slice(&q);
    }
    outcome
}
