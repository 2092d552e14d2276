//! Where attempts restart: the restart pool's nearest entries, then random
//! configurations within limits; and the reach bound that stops restarting
//! early for targets no configuration reaches.

use std::time::Instant;

use super::restart_pool::{PoolTarget, POOL_SIZE};
use super::IkSolver;
use crate::batch::{self, BatchOptions};
use crate::ik::{Goal, IkOptions};
use crate::kinematics::forward_kinematics_support;
use crate::math::{Quat, Real};
use crate::model::{configuration, FrameId, JointKind};
use crate::random::Rng;
use crate::spatial::Pose;

/// The share of each joint's range kept clear of its limits by random restarts.
const RESTART_MARGIN: Real = 0.1;

/// Pool entries drawn and placed per batch (the time budget is checked between blocks).
const POOL_BLOCK: usize = 32;

impl IkSolver<'_> {
    /// Random values within limits for the active joints.
    pub(super) fn randomize(&mut self, rng: &mut Rng) {
        use std::f64::consts::PI;
        let m = self.model;
        for &j in &self.joints {
            let joint = &m.joints[j];
            let i = joint.idx_q;
            match joint.kind {
                JointKind::Revolute | JointKind::Continuous | JointKind::Prismatic => {
                    let d = if joint.kind == JointKind::Prismatic {
                        1.0
                    } else {
                        PI
                    };
                    let lo = if m.lower[i].is_finite() {
                        m.lower[i]
                    } else {
                        -d
                    };
                    let hi = if m.upper[i].is_finite() {
                        m.upper[i]
                    } else {
                        d
                    };
                    // Keep restarts off the limits, where failed attempts end.
                    let margin = RESTART_MARGIN * (hi - lo);
                    self.q[i] = rng.uniform(lo + margin, hi - margin);
                }
                JointKind::Spherical => {
                    let r = rng.unit_quaternion();
                    self.q[i..i + 4].copy_from_slice(&r.0);
                }
                JointKind::Planar => {
                    self.q[i + 2] = rng.uniform(-PI, PI);
                }
                JointKind::Floating => {
                    let r: Quat = rng.unit_quaternion();
                    self.q[i + 3..i + 7].copy_from_slice(&r.0);
                }
                JointKind::Fixed => {}
            }
        }
        configuration::apply_mimic(m, &mut self.q);
    }

    /// Ranks the restart pool's entries by nearness to the goals, drawing the
    /// pool first where it was drawn for another chain (left undrawn, and the
    /// restarts random, if the time budget runs out while drawing).
    pub(super) fn rank_restarts(
        &mut self,
        goals: &[Goal],
        secondary: &[Goal],
        seed: &[Real],
        o: &IkOptions,
        start: Instant,
    ) {
        let (m, rng_seed) = (self.model, o.seed);
        // With a floating or planar joint moving, poses below the base depend
        // on the seed's translation too: no pool.
        if self
            .joints
            .iter()
            .any(|&j| matches!(m.joints[j].kind, JointKind::Floating | JointKind::Planar))
        {
            self.pool.clear_nearest();
            return;
        }
        // The active joints depend on the secondary goals' frames too.
        let frames = || goals.iter().chain(secondary).map(|g| g.frame);
        if !self.pool.is_for(self.base, frames(), rng_seed) {
            let width = self.joints.iter().map(|&j| m.joints[j].nq).sum();
            self.pool.reset(self.base, frames(), rng_seed, width);
            // Its own stream, so the restarts after the pool do not repeat its draws.
            let mut rng = Rng::new(rng_seed ^ 0x9e37_79b9_7f4a_7c15);
            // The base (where there is one) and the goal frames, placed by the
            // batch path one block of configurations at a time.
            let base_frame = self.base.filter(|&b| b < m.frames.len());
            let placed: Vec<FrameId> = base_frame.into_iter().chain(frames()).collect();
            let (nq, per) = (m.nq, placed.len());
            let mut rows = vec![0.0; POOL_BLOCK * nq];
            let mut poses = vec![Pose::IDENTITY; POOL_BLOCK * per];
            let mut q = std::mem::take(&mut self.q);
            let mut active = std::mem::take(&mut self.scratch_n);
            let mut complete = true;
            for _ in 0..POOL_SIZE / POOL_BLOCK {
                if start.elapsed() >= o.max_time {
                    complete = false;
                    break;
                }
                for row in rows.chunks_exact_mut(nq.max(1)) {
                    q.copy_from_slice(seed);
                    self.q = q;
                    self.randomize(&mut rng);
                    q = std::mem::take(&mut self.q);
                    row.copy_from_slice(&q);
                }
                let one = BatchOptions::single_thread();
                if batch::frame_placements(m, &rows, &placed, &mut poses, &one).is_err() {
                    // Sizes are the model's: not expected; restarts stay random.
                    complete = false;
                    break;
                }
                for (row, entry) in rows.chunks_exact(nq.max(1)).zip(poses.chunks_exact(per)) {
                    let (base, goal_poses) = match base_frame {
                        Some(_) => (entry[0], &entry[1..]),
                        None => (Pose::IDENTITY, entry),
                    };
                    for pose in goal_poses {
                        self.pool.push_pose(base.inverse_compose(pose));
                    }
                    active.clear();
                    for &j in &self.joints {
                        let joint = &m.joints[j];
                        active.extend_from_slice(&row[joint.idx_q..joint.idx_q + joint.nq]);
                    }
                    self.pool.push_q(&active);
                }
            }
            if complete {
                self.pool.finish();
            }
            self.q = q;
            active.resize(self.dofs.len(), 0.0);
            self.scratch_n = active;
        }
        let base = self.world_from_base(seed);
        self.pool.targets.clear();
        // Restarts are for the primary goals: secondary ones do not rank.
        let primary = goals.len();
        self.pool
            .targets
            .extend(
                goals
                    .iter()
                    .chain(secondary)
                    .enumerate()
                    .map(|(k, g)| PoolTarget {
                        pose: base.inverse_compose(&g.target),
                        weight2: g.weight * g.weight,
                        position: k < primary && g.constrains_position(),
                        rotation: k < primary && g.constrains_rotation(),
                    }),
            );
        self.pool.rank();
    }

    /// Sets the active joints of `self.q` to the `k`-th nearest pool entry; false if there is none.
    pub(super) fn restart_from_pool(&mut self, k: usize) -> bool {
        let Some(values) = self.pool.nearest(k) else {
            return false;
        };
        let mut c = 0;
        for &j in &self.joints {
            let joint = &self.model.joints[j];
            self.q[joint.idx_q..joint.idx_q + joint.nq].copy_from_slice(&values[c..c + joint.nq]);
            c += joint.nq;
        }
        configuration::apply_mimic(self.model, &mut self.q);
        true
    }

    /// Whether some position goal lies farther from the first moving joint
    /// than the chain can stretch (a bound that holds for any q).
    pub(super) fn beyond_reach(&mut self, goals: &[Goal], seed: &[Real], tol: Real) -> bool {
        let m = self.model;
        goals.iter().any(|g| {
            let f = &m.frames[g.frame];
            forward_kinematics_support(m, &mut self.data, seed, f.parent_joint).is_ok()
                && crate::ik::beyond_reach(m, &self.data, g, tol, |j| {
                    self.active.get(m.joints[j].idx_v).copied().unwrap_or(false)
                })
        })
    }
}
