//! The constraint rows of a step: a normal and two friction rows per
//! contact, one row per joint near a limit, one per joint with dry friction.

use super::{ContactOptions, ContactStage, Row, Source};
use crate::collision::Other;
use crate::data::Data;
use crate::dynamics::simulation::smooth::scalar_joints;
use crate::dynamics::simulation::Core;
use crate::kinematics::for_each_point_column;
use crate::math::{Real, Vec3};
use crate::model::{JointId, Model};

use super::solver::sparse_dot;

/// A gap (m) more than this beyond what twice the free closing speed can
/// close in a step is left out of the solve.
const SPECULATIVE_GAP: Real = 1e-4;

impl ContactStage {
    /// How close to a limit a joint gets a row: the margin, or twice what it
    /// can travel in a step.
    fn limit_reach(&self, core: &Core, iv: usize) -> Real {
        let o = &self.options;
        o.margin.max(core.v[iv].abs() * 2.0 * core.options.dt)
    }

    /// Whether a joint limit row may be needed this step.
    pub(super) fn near_limit(&self, core: &Core) -> bool {
        let model = core.model;
        core.options.joint_limits
            && model.joints[1..].iter().any(|j| {
                if j.nv != 1 || j.nq != 1 {
                    return false;
                }
                let (iq, iv) = (j.idx_q, j.idx_v);
                let reach = self.limit_reach(core, iv);
                core.q[iq] - model.lower[iq] <= reach || model.upper[iq] - core.q[iq] <= reach
            })
    }

    /// One normal row (and two friction rows) per contact, one row per
    /// joint at a limit, one per joint with dry friction.
    pub(super) fn build_rows(&mut self, core: &Core) {
        let model = core.model;
        let o = self.options;
        let dt = core.options.dt;
        let nv = model.nv;
        self.rows.clear();
        self.jac.clear();
        self.paths.clear();
        for (c_index, c) in self.contacts.iter().enumerate() {
            let (t1, t2) = tangents(c.normal);
            let ja = self.geometry.colliders[c.collider].joint;
            let jb = match c.other {
                Other::Collider(k) => Some(self.geometry.colliders[k].joint),
                Other::Obstacle(_) => None,
            };
            let start = self.paths.len();
            push_support(model, ja, &mut self.paths);
            // One body's support is already ascending; two are merged.
            if let Some(jb) = jb {
                push_support(model, jb, &mut self.paths);
                self.paths[start..].sort_unstable();
                self.paths.dedup_from(start);
            }
            let end = self.paths.len();
            let path = (start, end);
            let frictionless = match c.other {
                Other::Collider(k) => {
                    self.geometry.colliders[k].frictionless
                        && self.geometry.colliders[c.collider].frictionless
                }
                Other::Obstacle(_) => false,
            };
            let dirs: &[Vec3] = if o.friction > 0.0 && !frictionless {
                &[c.normal, t1, t2]
            } else {
                &[c.normal]
            };
            let normal_row = self.rows.len();
            let jac_start = self.jac.len();
            self.jac.resize(jac_start + dirs.len() * nv, 0.0);
            let block = &mut self.jac[jac_start..];
            point_rows(model, &core.data, ja, c.point, dirs, 1.0, block);
            if let Some(jb) = jb {
                point_rows(model, &core.data, jb, c.point, dirs, -1.0, block);
            }
            let on_path = &self.paths[path.0..path.1];
            let normal = &block[..nv];
            // A gap that twice the free closing speed cannot close this step
            // is left out of the solve.
            let closing = -sparse_dot(normal, &self.v_free, on_path);
            if c.depth < 0.0 && -c.depth > 2.0 * dt * closing.max(0.0) + SPECULATIVE_GAP {
                self.jac.truncate(jac_start);
                self.paths.truncate(path.0);
                continue;
            }
            let target = normal_target(&o, dt, c.depth, -sparse_dot(normal, &core.v, on_path));
            for k in 0..dirs.len() {
                self.rows.push(Row {
                    target: if k == 0 { target } else { 0.0 },
                    friction_of: (k > 0).then_some(normal_row),
                    source: Source::Contact(c_index),
                    path,
                });
            }
        }
        if core.options.joint_limits {
            for j in scalar_joints(model) {
                let (iq, iv) = (j.idx_q, j.idx_v);
                let (lo, hi) = (model.lower[iq], model.upper[iq]);
                for (gap, sign) in [(core.q[iq] - lo, 1i8), (hi - core.q[iq], -1)] {
                    let reach = self.limit_reach(core, iv);
                    if !gap.is_finite() || gap > reach {
                        continue;
                    }
                    let path = self.joint_row(model, iv, Real::from(sign));
                    let no_bounce = ContactOptions {
                        restitution: 0.0,
                        ..o
                    };
                    self.rows.push(Row {
                        target: normal_target(&no_bounce, dt, -gap, -Real::from(sign) * core.v[iv]),
                        friction_of: None,
                        source: Source::Limit(iv, sign),
                        path,
                    });
                }
            }
        }
        if core.options.joint_friction {
            for j in scalar_joints(model).filter(|j| j.friction > 0.0) {
                let iv = j.idx_v;
                let path = self.joint_row(model, iv, 1.0);
                self.rows.push(Row {
                    target: 0.0,
                    friction_of: None,
                    source: Source::JointFriction(iv, dt * j.friction),
                    path,
                });
            }
        }
    }

    /// Appends the Jacobian row `sign · e_iv` of one entry of `v`, and its
    /// path (the entry and its ancestors); returns the path's range.
    fn joint_row(&mut self, model: &Model, iv: usize, sign: Real) -> (usize, usize) {
        let start = self.jac.len();
        self.jac.resize(start + model.nv, 0.0);
        self.jac[start + iv] = sign;
        let path_start = self.paths.len();
        let mut k = iv;
        while k != usize::MAX {
            self.paths.push(k);
            k = model.dof_parent[k];
        }
        self.paths[path_start..].reverse();
        (path_start, self.paths.len())
    }
}

/// The lowest normal speed allowed after the step: close a gap no faster
/// than it can be closed in one step, bounce fast impacts, push out slowly.
pub(super) fn normal_target(o: &ContactOptions, dt: Real, depth: Real, approach: Real) -> Real {
    let mut target = if depth < 0.0 {
        depth / dt
    } else if depth > o.slop {
        o.correction * (depth - o.slop) / dt
    } else {
        0.0
    };
    if o.restitution > 0.0 && approach > o.bounce_velocity && approach * dt >= -depth {
        target = target.max(o.restitution * approach);
    }
    target
}

/// Adds `sign · dᵀ J_p` (the row of `d · ṗ` for a point `p` on `joint`'s
/// body) to `row`.
pub(super) fn point_row(
    model: &Model,
    data: &Data,
    joint: JointId,
    p: Vec3,
    d: Vec3,
    sign: Real,
    row: &mut [Real],
) {
    point_rows(model, data, joint, p, &[d], sign, row);
}

/// [`point_row`] for several directions at once, into consecutive rows of `nv`.
pub(super) fn point_rows(
    model: &Model,
    data: &Data,
    joint: JointId,
    p: Vec3,
    dirs: &[Vec3],
    sign: Real,
    rows: &mut [Real],
) {
    let nv = model.nv;
    for_each_point_column(model, data, joint, p, |iv, column, _| {
        for (r, d) in dirs.iter().enumerate() {
            rows[r * nv + iv] += sign * d.dot(column);
        }
    });
}

/// Removing the repeats of a sorted tail of a vector.
trait DedupFrom {
    fn dedup_from(&mut self, start: usize);
}

impl DedupFrom for Vec<usize> {
    fn dedup_from(&mut self, start: usize) {
        let mut end = start;
        for k in start..self.len() {
            if k == start || self[k] != self[end - 1] {
                self[end] = self[k];
                end += 1;
            }
        }
        self.truncate(end);
    }
}

/// Appends the entries of `v` that move `joint`'s body.
pub(super) fn push_support(model: &Model, joint: JointId, out: &mut Vec<usize>) {
    for &i in model.support(joint) {
        let j = &model.joints[i];
        out.extend(j.idx_v..j.idx_v + j.nv);
    }
}

/// Two unit vectors completing `n` to a right-handed frame.
pub(super) fn tangents(n: Vec3) -> (Vec3, Vec3) {
    let helper = if n.0[0].abs() < 0.6 { Vec3::X } else { Vec3::Y };
    let t1 = helper.cross(n).normalized().unwrap_or(Vec3::Y);
    (t1, n.cross(t1))
}
