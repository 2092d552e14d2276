//! Example-based IK: solutions that look like a set of example poses (the
//! frames of a motion-capture clip, say) rather than like the arbitrary
//! poses plain IK finds. A solve starts from the example whose effectors lie
//! nearest the targets and keeps that example as its preferred pose, so the
//! joints the goals leave free stay as the example has them.

use super::clip::AnimationError;
use crate::data::Data;
use crate::ik::{Goal, IkOptions, IkReport, IkSolver};
use crate::kinematics;
use crate::math::{Real, Vec3};
use crate::model::{configuration, FrameId, Model};

/// Example configurations with the world positions of chosen frames in each.
#[derive(Clone, Debug)]
pub struct ExamplePoses {
    nq: usize,
    nv: usize,
    poses: Vec<Real>,
    frames: Vec<FrameId>,
    /// `frames.len()` positions per example.
    features: Vec<Vec3>,
}

impl ExamplePoses {
    /// `poses` holds `count × nq` values; `frames` are the effectors whose
    /// positions pick the nearest example (the frames goals will name).
    pub fn new(
        model: &Model,
        frames: Vec<FrameId>,
        poses: Vec<Real>,
    ) -> Result<ExamplePoses, AnimationError> {
        let nq = model.nq.max(1);
        if poses.is_empty() || !poses.len().is_multiple_of(nq) {
            return Err(AnimationError::BadValues {
                joint: "examples".into(),
                reason: format!("number {}, expected a multiple of nq = {}", poses.len(), nq),
            });
        }
        if let Some(f) = frames.iter().find(|&&f| f >= model.frames.len()) {
            return Err(AnimationError::BadValues {
                joint: "examples".into(),
                reason: format!("name frame {f}, which the model lacks"),
            });
        }
        let mut data = Data::new(model);
        let mut features = Vec::with_capacity(poses.len() / nq * frames.len());
        for q in poses.chunks_exact(nq) {
            kinematics::frames_forward_kinematics(model, &mut data, q)?;
            features.extend(frames.iter().map(|&f| data.world_from_frame[f].translation));
        }
        Ok(ExamplePoses {
            nq: model.nq,
            nv: model.nv,
            poses,
            frames,
            features,
        })
    }

    /// How many example poses.
    pub fn len(&self) -> usize {
        self.poses.len() / self.nq.max(1)
    }
    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Example pose `k`'s `q`.
    pub fn pose(&self, k: usize) -> &[Real] {
        &self.poses[k * self.nq..(k + 1) * self.nq]
    }

    /// The example whose effectors (those the goals name and the set knows)
    /// lie nearest the goals' target positions.
    pub fn nearest(&self, goals: &[Goal]) -> usize {
        let nf = self.frames.len();
        let mut best = (Real::INFINITY, 0);
        for k in 0..self.len() {
            let mut d = 0.0;
            for g in goals.iter().filter(|g| g.constrains_position()) {
                if let Some(i) = self.frames.iter().position(|&f| f == g.frame) {
                    d += g.weight
                        * (self.features[k * nf + i] - g.target.translation).norm_squared();
                }
            }
            if d < best.0 {
                best = (d, k);
            }
        }
        best.1
    }

    /// IK from the nearest example, keeping it as the preferred pose.
    pub fn solve(&self, solver: &mut IkSolver, goals: &[Goal], options: &IkOptions) -> IkReport {
        let k = self.nearest(goals);
        let mut o = options.clone();
        o.rest_pose = Some(self.pose(k).to_vec());
        solver.solve(goals, self.pose(k), &o)
    }

    /// The joint-space distance (norm of `q ⊖ example`) from `q` to the nearest example.
    pub fn distance(&self, model: &Model, q: &[Real]) -> Real {
        let mut v = vec![0.0; self.nv];
        (0..self.len())
            .filter_map(|k| {
                configuration::difference(model, self.pose(k), q, &mut v).ok()?;
                Some(v.iter().map(|x| x * x).sum::<Real>().sqrt())
            })
            .fold(Real::INFINITY, Real::min)
    }
}
