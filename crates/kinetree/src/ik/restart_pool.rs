//! Restart seeds near the target: a sample of random configurations of one
//! chain with the goal frames' poses they give, relative to the base frame.
//! Those poses do not depend on the target, so the sample is drawn once per
//! chain and searched for each solve that needs a restart: the entries whose
//! poses lie nearest the targets start the restarts, nearest first.
//!
//! Measured on the corpus arms (panda, ur5_robot, talos_reduced): a restart
//! from the nearest of 256 entries converges about twice as often as one from
//! a uniform random draw, and in fewer iterations.

use crate::math::{Mat3, Real, Vec3};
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
    /// Goal frames' positions and rotations, `frames.len()` per entry.
    positions: Vec<Vec3>,
    rotations: Vec<Mat3>,
    /// This solve's nearest entries, nearest first: (score, entry).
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
        self.positions.clear();
        self.rotations.clear();
        self.nearest.clear();
        self.filled = false;
    }

    /// Adds an entry's active joint values (after its goal poses).
    pub fn push_q(&mut self, q_active: &[Real]) {
        self.qs.extend_from_slice(q_active);
    }

    /// Adds one goal frame's pose (base frame) of the entry being added.
    pub fn push_pose(&mut self, pose: Pose) {
        self.positions.push(pose.translation);
        self.rotations.push(pose.rotation);
    }

    /// Marks the pool complete.
    pub fn finish(&mut self) {
        self.filled = true;
    }

    /// Ranks the entries against `self.targets`, keeping the [`RANKED`] nearest.
    pub fn rank(&mut self) {
        self.nearest.clear();
        let goals = self.frames.len();
        if !self.filled || goals == 0 || self.targets.len() != goals {
            return;
        }
        let l2 = ROTATION_LENGTH * ROTATION_LENGTH;
        let entries = self.positions.len() / goals;
        for e in 0..entries {
            let mut score = 0.0;
            for (k, t) in self.targets.iter().enumerate() {
                let mut s = 0.0;
                if t.position {
                    let d = t.pose.translation - self.positions[e * goals + k];
                    s += d.dot(d);
                }
                if t.rotation {
                    let (a, b) = (&t.pose.rotation.0, &self.rotations[e * goals + k].0);
                    let mut trace = 0.0;
                    for r in 0..3 {
                        for c in 0..3 {
                            trace += a[r][c] * b[r][c];
                        }
                    }
                    s += l2 * (3.0 - trace);
                }
                score += t.weight2 * s;
            }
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
