//! Cyclic coordinate descent: joint by joint from the tip to the base, turn
//! each so that the effector swings towards its target. Position goals only;
//! several effectors (a tree) are served in turn. Hinges keep their limits,
//! ball joints a cone limit on their swing (swing–twist decomposition).

use std::time::Instant;

pub use super::CharacterOptions;
use super::{aim_joint, bend_hinge_to_distance, chain, check, effector, finish};
use crate::data::Data;
use crate::ik::{Goal, IkReport};
use crate::kinematics::{place_joints, update_frame_placements};
use crate::math::{Real, Vec3};
use crate::model::{JointId, JointKind, Model};

/// CCD towards the goals' positions from `seed`.
pub fn ccd(
    model: &Model,
    data: &mut Data,
    seed: &[Real],
    goals: &[Goal],
    options: &CharacterOptions,
) -> IkReport {
    let start = Instant::now();
    if let Some(r) = check(model, data, seed, goals, start) {
        return r;
    }
    let mut q = seed.to_vec();
    let chains: Vec<Vec<JointId>> = goals
        .iter()
        .map(|g| chain(model, g.frame, options.base))
        .collect();
    // Joints on several chains (a sub-base and below it) serve all their
    // effectors at once: they turn the effectors' centroid towards the
    // targets' centroid, after each chain has done its own part.
    let mut shared: Vec<JointId> = Vec::new();
    for (k, c) in chains.iter().enumerate() {
        for &j in c {
            if chains
                .iter()
                .enumerate()
                .any(|(l, d)| l != k && d.contains(&j))
                && !shared.contains(&j)
            {
                shared.push(j);
            }
        }
    }
    shared.sort_unstable_by(|a, b| b.cmp(a));
    let mut iterations = 0;
    for _ in 0..options.max_iterations {
        place_joints(model, data, &q);
        update_frame_placements(model, data);
        if goals.iter().all(|g| {
            (effector(model, data, g.frame) - g.target.translation).norm() <= options.tolerance
        }) {
            break;
        }
        iterations += 1;
        for (g, joints) in goals.iter().zip(&chains) {
            for (k, &j) in joints.iter().enumerate() {
                if shared.contains(&j) {
                    continue;
                }
                place_joints(model, data, &q);
                let current = effector(model, data, g.frame);
                // A hinge below a ball joint is a two-bone limb: bend it to
                // the target's distance, which turning alone cannot do.
                let above = joints.get(k + 1).copied();
                let joint = &model.joints[j];
                if let (Some(a), JointKind::Revolute | JointKind::Continuous) = (above, joint.kind)
                {
                    if model.joints[a].kind == JointKind::Spherical {
                        let pivot = data.world_from_joint[a].translation;
                        let distance = (g.target.translation - pivot).norm();
                        bend_hinge_to_distance(model, data, &mut q, j, pivot, current, distance);
                        continue;
                    }
                }
                aim_joint(
                    model,
                    data,
                    &mut q,
                    j,
                    current,
                    g.target.translation,
                    options.cone_limit,
                );
            }
        }
        for &j in &shared {
            place_joints(model, data, &q);
            let (mut current, mut wanted, mut n) = (Vec3::ZERO, Vec3::ZERO, 0.0);
            for (g, c) in goals.iter().zip(&chains) {
                if c.contains(&j) {
                    current += effector(model, data, g.frame);
                    wanted += g.target.translation;
                    n += 1.0;
                }
            }
            aim_joint(
                model,
                data,
                &mut q,
                j,
                current.scale(1.0 / n),
                wanted.scale(1.0 / n),
                options.cone_limit,
            );
        }
    }
    finish(model, data, q, goals, iterations, options, start)
}
