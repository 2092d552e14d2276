//! FABRIK (Aristidou and Lasenby): forward and backward reaching on the
//! joint positions, then each joint turned to follow the new positions, so
//! that joint limits hold exactly. On trees, each effector's chain is pulled
//! to its target and a shared sub-base takes the centroid of what its
//! branches ask for. Best on ball-jointed characters; on hinge chains it
//! converges more slowly than CCD (see BENCHMARKS.md).

use std::time::Instant;

use super::{aim_joint, bend_hinge_to_distance, chain, check, effector, finish, CharacterOptions};
use crate::data::Data;
use crate::ik::{Goal, IkReport};
use crate::kinematics::{place_joints, update_frame_placements};
use crate::math::{Real, Vec3};
use crate::model::{JointId, JointKind, Model};

/// A point of the reaching skeleton: a joint origin or an effector.
#[derive(Clone, Debug)]
struct Node {
    /// The joint at this point (`None` for an effector).
    joint: Option<JointId>,
    /// The next node towards the root (`None` for the root); always a lower index.
    parent: Option<usize>,
    /// The goal, for effectors.
    goal: Option<usize>,
}

/// FABRIK towards the goals' positions from `seed`.
pub fn fabrik(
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
    place_joints(model, data, &q);
    update_frame_placements(model, data);
    // The reaching tree, root first: joints shared by several chains appear once.
    let mut nodes: Vec<Node> = Vec::new();
    let mut node_of_joint = std::collections::HashMap::new();
    let chains: Vec<Vec<JointId>> = goals
        .iter()
        .map(|g| chain(model, g.frame, options.base))
        .collect();
    let mut effectors = Vec::with_capacity(goals.len());
    for (gi, joints) in chains.iter().enumerate() {
        let mut parent = None;
        for &j in joints.iter().rev() {
            let id = *node_of_joint.entry(j).or_insert_with(|| {
                nodes.push(Node {
                    joint: Some(j),
                    parent,
                    goal: None,
                });
                nodes.len() - 1
            });
            parent = Some(id);
        }
        nodes.push(Node {
            joint: None,
            parent,
            goal: Some(gi),
        });
        effectors.push(nodes.len() - 1);
    }
    let positions = |data: &Data, p: &mut Vec<Vec3>| {
        p.clear();
        p.extend(nodes.iter().map(|n| match (n.joint, n.goal) {
            (Some(j), _) => data.world_from_joint[j].translation,
            (None, Some(g)) => effector(model, data, goals[g].frame),
            _ => Vec3::ZERO,
        }));
    };
    let mut p = Vec::with_capacity(nodes.len());
    positions(data, &mut p);
    // Distance of each node to its parent, fixed by the skeleton.
    let lengths: Vec<Real> = (0..nodes.len())
        .map(|k| nodes[k].parent.map_or(0.0, |par| (p[k] - p[par]).norm()))
        .collect();
    let mut sums = vec![Vec3::ZERO; nodes.len()];
    let mut counts = vec![0usize; nodes.len()];
    let mut iterations = 0;
    for _ in 0..options.max_iterations {
        let worst = effectors
            .iter()
            .zip(goals)
            .map(|(&e, g)| (p[e] - g.target.translation).norm())
            .fold(0.0, Real::max);
        if worst <= options.tolerance {
            break;
        }
        iterations += 1;
        let roots: Vec<(usize, Vec3)> = (0..nodes.len())
            .filter(|&k| nodes[k].parent.is_none())
            .map(|k| (k, p[k]))
            .collect();
        // Backward: from the effectors to the root; a node shared by branches takes the centroid.
        sums.iter_mut().for_each(|s| *s = Vec3::ZERO);
        counts.iter_mut().for_each(|c| *c = 0);
        for k in (0..nodes.len()).rev() {
            let here = if let Some(g) = nodes[k].goal {
                goals[g].target.translation
            } else if counts[k] > 0 {
                sums[k].scale(1.0 / counts[k] as Real)
            } else {
                p[k]
            };
            if let Some(par) = nodes[k].parent {
                let dir = (p[par] - here).normalized().unwrap_or(Vec3::ZERO);
                sums[par] += here + dir.scale(lengths[k]);
                counts[par] += 1;
            }
            p[k] = here;
        }
        // Forward: the roots back in place, then each node at its length from its parent.
        for (k, at) in roots {
            p[k] = at;
        }
        for k in 0..nodes.len() {
            if let Some(par) = nodes[k].parent {
                let dir = (p[k] - p[par]).normalized().unwrap_or(Vec3::ZERO);
                p[k] = p[par] + dir.scale(lengths[k]);
            }
        }
        // Follow with the joints, root first: each turned so that its next
        // distinct point (or the effector) heads for FABRIK's position of it.
        // A ball joint above a hinge is a two-bone limb: the hinge bends to
        // the distance first, then the ball joint aims.
        for (gi, joints) in chains.iter().enumerate() {
            let mut skip = None;
            for (k, &j) in joints.iter().enumerate().rev() {
                if skip == Some(j) {
                    continue;
                }
                place_joints(model, data, &q);
                let below = |data: &Data, k: usize, from: Vec3| {
                    joints[..k]
                        .iter()
                        .rev()
                        .map(|&d| (data.world_from_joint[d].translation, p[node_of_joint[&d]]))
                        .find(|(pos, _)| (*pos - from).norm() > 1e-9)
                        .unwrap_or_else(|| {
                            (effector(model, data, goals[gi].frame), p[effectors[gi]])
                        })
                };
                let joint = &model.joints[j];
                let hinge = k.checked_sub(1).map(|h| joints[h]).filter(|&h| {
                    joint.kind == JointKind::Spherical
                        && matches!(
                            model.joints[h].kind,
                            JointKind::Revolute | JointKind::Continuous
                        )
                });
                if let Some(h) = hinge {
                    let pivot = data.world_from_joint[j].translation;
                    let hinge_pose = data.world_from_joint[h];
                    let (current, desired) = below(data, k - 1, hinge_pose.translation);
                    bend_hinge_to_distance(
                        model,
                        data,
                        &mut q,
                        h,
                        pivot,
                        current,
                        (desired - pivot).norm(),
                    );
                    place_joints(model, data, &q);
                    let (current, desired) =
                        below(data, k - 1, data.world_from_joint[h].translation);
                    aim_joint(model, data, &mut q, j, current, desired, options.cone_limit);
                    skip = Some(h);
                    continue;
                }
                let here = data.world_from_joint[j].translation;
                let (current, desired) = below(data, k, here);
                aim_joint(model, data, &mut q, j, current, desired, options.cone_limit);
            }
        }
        // Positions as the joints now place them: constraints hold exactly.
        place_joints(model, data, &q);
        update_frame_placements(model, data);
        positions(data, &mut p);
    }
    finish(model, data, q, goals, iterations, options, start)
}
