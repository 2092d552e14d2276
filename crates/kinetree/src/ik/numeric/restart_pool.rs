//! Restart seeds near the target: a sample of random configurations of one
//! chain with the goal frames' poses they give, relative to the base frame.
//! Those poses do not depend on the target, so the sample is drawn once per
//! chain and searched for each solve that needs a restart: the entries whose
//! poses lie nearest the targets start the restarts, nearest first.
//!
//! Measured on the corpus arms (panda, ur5_robot, talos_reduced): a restart
//! from the nearest of 256 entries converges about twice as often as one from
//! a uniform random draw, and in fewer iterations.

use crate::math::Real;
use crate::model::FrameId;
use crate::spatial::Pose;

/// Entries drawn per chain.
pub(crate) const POOL_SIZE: usize = 256;

/// How many of the nearest entries a solve may restart from (then random draws).
pub(crate) const RANKED: usize = 16;

/// The length (m) that weighs rotation against position when comparing poses:
/// a score is |Δp|² + L²·(3 − tr(R_targetᵀ R)), and 3 − tr ≈ angle² when small.
const ROTATION_LENGTH: Real = 0.2;

/// What one goal asks, as the pool compares it: a pose in the base frame,
/// its weight squared and which parts it constrains.
#[derive(Clone, Copy, Debug)]
pub(crate) struct PoolTarget {
    pub pose: Pose,
    pub weight2: Real,
    pub position: bool,
    pub rotation: bool,
}

#[derive(Default)]
pub(crate) struct RestartPool {
    /// What the entries were drawn for: the base, the goal frames and the random seed.
    base: Option<FrameId>,
    frames: Vec<FrameId>,
    seed: u64,
    filled: bool,
    /// q values of the active joints, `width` per entry.
    width: usize,
    qs: Vec<Real>,
    /// Goal frames' poses while the pool is drawn, `frames.len()` per entry.
    poses: Vec<Pose>,
    /// The same by component, for a scoring loop that vectorizes: goal k's
    /// component c (x, y, z, then the rotation row by row) of entry e at
    /// `(k·12 + c)·entries + e`.
    components: Vec<Real>,
    entries: usize,
    /// This solve's scores, and its nearest entries, nearest first: (score, entry).
    scores: Vec<Real>,
    nearest: Vec<(Real, usize)>,
    pub targets: Vec<PoolTarget>,
}

impl RestartPool {
    /// Whether the entries were drawn for this base, these goal frames and this seed.
    pub fn is_for(
        &self,
        base: Option<FrameId>,
        frames: impl Iterator<Item = FrameId>,
        seed: u64,
    ) -> bool {
        self.filled
            && self.base == base
            && self.seed == seed
            && self.frames.iter().copied().eq(frames)
    }

    /// Empties the pool for a new chain.
    pub fn reset(
        &mut self,
        base: Option<FrameId>,
        frames: impl Iterator<Item = FrameId>,
        seed: u64,
        width: usize,
    ) {
        self.base = base;
        self.frames.clear();
        self.frames.extend(frames);
        self.seed = seed;
        self.width = width;
        self.qs.clear();
        self.poses.clear();
        self.components.clear();
        self.entries = 0;
        self.nearest.clear();
        self.filled = false;
    }

    /// Adds an entry's active joint values (after its goal poses).
    pub fn push_q(&mut self, q_active: &[Real]) {
        self.qs.extend_from_slice(q_active);
    }

    /// Adds one goal frame's pose (base frame) of the entry being added.
    pub fn push_pose(&mut self, pose: Pose) {
        self.poses.push(pose);
    }

    /// Marks the pool complete, laying its poses out by component.
    pub fn finish(&mut self) {
        let goals = self.frames.len();
        self.entries = self.poses.len().checked_div(goals).unwrap_or(0);
        let entries = self.entries;
        self.components.clear();
        self.components.resize(goals * 12 * entries, 0.0);
        for (i, pose) in self.poses.iter().enumerate() {
            let (e, k) = (i / goals, i % goals);
            let t = pose.translation.0;
            let r = &pose.rotation.0;
            let values = [
                t[0], t[1], t[2], r[0][0], r[0][1], r[0][2], r[1][0], r[1][1], r[1][2], r[2][0],
                r[2][1], r[2][2],
            ];
            for (c, v) in values.into_iter().enumerate() {
                self.components[(k * 12 + c) * entries + e] = v;
            }
        }
        self.poses.clear();
        self.filled = true;
    }

    /// Forgets the last ranking: restarts are random until the next.
    pub fn clear_nearest(&mut self) {
        self.nearest.clear();
    }

    /// Ranks the entries against `self.targets`, keeping the [`RANKED`] nearest.
    pub fn rank(&mut self) {
        self.nearest.clear();
        let goals = self.frames.len();
        let entries = self.entries;
        if !self.filled || goals == 0 || self.targets.len() != goals {
            return;
        }
        let l2 = ROTATION_LENGTH * ROTATION_LENGTH;
        self.scores.clear();
        self.scores.resize(entries, 0.0);
        let component = |k: usize, c: usize| &self.components[(k * 12 + c) * entries..][..entries];
        for (k, t) in self.targets.iter().enumerate() {
            if t.position {
                let p = t.pose.translation.0;
                let (x, y, z) = (component(k, 0), component(k, 1), component(k, 2));
                for (e, s) in self.scores.iter_mut().enumerate() {
                    let (dx, dy, dz) = (p[0] - x[e], p[1] - y[e], p[2] - z[e]);
                    *s += t.weight2 * (dx * dx + dy * dy + dz * dz);
                }
            }
            if t.rotation {
                // 3 - tr(R_tᵀ R) = 3 - Σ R_t[i][j] R[i][j].
                let w = t.weight2 * l2;
                for s in self.scores.iter_mut() {
                    *s += 3.0 * w;
                }
                for (c, &tc) in t.pose.rotation.0.iter().flatten().enumerate() {
                    for (s, r) in self.scores.iter_mut().zip(component(k, 3 + c)) {
                        *s -= w * tc * r;
                    }
                }
            }
        }
        for (e, &score) in self.scores.iter().enumerate() {
            let full = self.nearest.len() == RANKED;
            if !full || score < self.nearest[RANKED - 1].0 {
                if full {
                    self.nearest.pop();
                }
                let at = self.nearest.partition_point(|x| x.0 <= score);
                self.nearest.insert(at, (score, e));
            }
        }
    }

    /// The active joints' values of the `k`-th nearest entry of the last ranking.
    pub fn nearest(&self, k: usize) -> Option<&[Real]> {
        let &(_, e) = self.nearest.get(k)?;
        Some(&self.qs[e * self.width..(e + 1) * self.width])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{Mat3, Vec3};

    fn at(x: Real) -> Pose {
        Pose::new(Mat3::IDENTITY, Vec3([x, 0.0, 0.0]))
    }

    #[test]
    fn ranks_entries_by_distance_to_the_target() {
        let mut pool = RestartPool::default();
        pool.reset(None, [3].into_iter(), 7, 1);
        for x in [0.0, 1.0, 2.0, 3.0] {
            pool.push_pose(at(x));
            pool.push_q(&[x]);
        }
        pool.finish();
        assert!(pool.is_for(None, [3].into_iter(), 7));
        assert!(!pool.is_for(None, [4].into_iter(), 7));
        assert!(!pool.is_for(Some(0), [3].into_iter(), 7));
        pool.targets = vec![PoolTarget {
            pose: at(2.2),
            weight2: 1.0,
            position: true,
            rotation: true,
        }];
        pool.rank();
        assert_eq!(pool.nearest(0), Some(&[2.0][..]));
        assert_eq!(pool.nearest(1), Some(&[3.0][..]));
        assert_eq!(pool.nearest(2), Some(&[1.0][..]));
        assert_eq!(pool.nearest(3), Some(&[0.0][..]));
        assert_eq!(pool.nearest(4), None);
    }

    #[test]
    fn rotation_counts_where_constrained() {
        let mut pool = RestartPool::default();
        pool.reset(None, [0].into_iter(), 1, 1);
        let turned = Pose::new(
            Mat3::from_axis_angle(Vec3([0.0, 0.0, 1.0]), 3.0),
            Vec3([0.0; 3]),
        );
        pool.push_pose(turned);
        pool.push_q(&[0.0]);
        pool.push_pose(at(0.1));
        pool.push_q(&[1.0]);
        pool.finish();
        let target = |rotation| PoolTarget {
            pose: at(0.0),
            weight2: 1.0,
            position: true,
            rotation,
        };
        pool.targets = vec![target(true)];
        pool.rank();
        assert_eq!(pool.nearest(0), Some(&[1.0][..]));
        pool.targets = vec![target(false)];
        pool.rank();
        assert_eq!(pool.nearest(0), Some(&[0.0][..]));
    }
}
