//! Contact phases found on the source and held on the target: during a
//! phase the foot stays where it stands, flat when the source's foot is,
//! and blends into and out of the hold; outside phases no foot goes below
//! the ground.

use super::parts::{Part, Side};
use super::plan::{lowest, swing, Keys, Plan};
use super::RetargetOptions;
use crate::math::{Mat3, Quat, Real, Vec3};

/// A phase shorter than this many frames is noise, not a contact.
const MIN_PHASE_FRAMES: usize = 3;
/// …or shorter than this (s).
const MIN_PHASE_TIME: Real = 0.05;
/// A source foot tilted less than this from its rest (rad) stands flat.
const FLAT_TILT: Real = 0.35;

/// One contact of one body.
#[derive(Clone, Debug)]
pub(crate) struct Phase {
    /// Index of the pair in the plan.
    pub pair: usize,
    /// First and last frame (inclusive).
    pub start: usize,
    pub end: usize,
    /// Whether the foot is held flat.
    pub flat: bool,
    /// Where the target body is held (target world).
    pub position: Vec3,
    pub rotation: Mat3,
    /// How far the copied body stood above its place on the ground (the
    /// mean of its frames' heights less the held height).
    pub hover: Real,
}

/// The angle between a frame's rest-up axis and the world's up.
fn tilt(rotation: &Mat3, up_local: Vec3, up: Vec3) -> Real {
    rotation.mul_vec(up_local).dot(up).clamp(-1.0, 1.0).acos()
}

/// `rotation` turned the least that makes its rest-up axis the world's up.
fn flattened(rotation: &Mat3, up_local: Vec3, up: Vec3) -> Mat3 {
    swing(rotation.mul_vec(up_local), up).mul_mat(rotation)
}

pub(crate) fn detect(plan: &Plan, keys: &Keys, dt: Real, options: &RetargetOptions) -> Vec<Phase> {
    let height = options.contact_height * plan.source_leg;
    let speed = options.contact_speed * plan.source_leg;
    let min_len = MIN_PHASE_FRAMES.max((MIN_PHASE_TIME / dt).ceil() as usize);
    let n = keys.frames;
    let mut phases = Vec::new();
    for (k, p) in plan.pairs.iter().enumerate() {
        if !p.pair.contact {
            continue;
        }
        let sp = |f: usize| keys.source_position[keys.at(f, k)];
        let touching: Vec<bool> = (0..n)
            .map(|f| {
                let rotation = &keys.source_rotation[keys.at(f, k)];
                let sole = lowest(&p.source_sole_points, rotation, plan.up_s);
                let h = sp(f).dot(plan.up_s) + sole - keys.floor;
                let (a, b) = (f.saturating_sub(1), (f + 1).min(n - 1));
                let v = if b > a {
                    (sp(b) - sp(a)).norm() / ((b - a) as Real * dt)
                } else {
                    0.0
                };
                h <= height && v <= speed
            })
            .collect();
        let mut f = 0;
        while f < n {
            if !touching[f] {
                f += 1;
                continue;
            }
            let start = f;
            while f < n && touching[f] {
                f += 1;
            }
            let end = f - 1;
            if end + 1 - start < min_len {
                continue;
            }
            let frames = start..=end;
            let flat_count = frames
                .clone()
                .filter(|&g| {
                    tilt(
                        &keys.source_rotation[keys.at(g, k)],
                        p.source_up_local,
                        plan.up_s,
                    ) < FLAT_TILT
                })
                .count();
            let flat = 2 * flat_count >= end + 1 - start;
            let mut mean = Vec3::ZERO;
            for g in frames.clone() {
                mean += keys.position[keys.at(g, k)];
            }
            mean = mean * (1.0 / (end + 1 - start) as Real);
            let middle = keys.rotation[keys.at((start + end) / 2, k)];
            let rotation = if flat {
                flattened(&middle, p.target_up_local, plan.up_t)
            } else {
                middle
            };
            // Standing on the ground: the sole's lowest point at ground height.
            let on_ground = keys.ground - lowest(&p.sole_points, &rotation, plan.up_t);
            let h = mean.dot(plan.up_t);
            let h = if flat { on_ground } else { h.max(on_ground) };
            let position = mean + plan.up_t * (h - mean.dot(plan.up_t));
            phases.push(Phase {
                pair: k,
                start,
                end,
                flat,
                position,
                rotation,
                hover: mean.dot(plan.up_t) - on_ground,
            });
        }
    }
    phases
}

/// Character mode: lowers the whole motion by the median height at which
/// the copied flat feet stand above the ground, so that a skeleton with
/// another ankle height reaches the ground with its legs as the source's,
/// not bent or stretched to it. Non-flat holds are lowered with it (never
/// below the ground).
pub(crate) fn settle(plan: &Plan, keys: &mut Keys, phases: &mut [Phase]) {
    let mut hovers: Vec<Real> = phases.iter().filter(|p| p.flat).map(|p| p.hover).collect();
    if hovers.is_empty() {
        return;
    }
    hovers.sort_by(Real::total_cmp);
    let m = hovers.len() / 2;
    let lowered = if hovers.len() % 2 == 1 {
        hovers[m]
    } else {
        0.5 * (hovers[m - 1] + hovers[m])
    };
    if !lowered.is_finite() {
        return;
    }
    let down = plan.up_t * lowered;
    keys.position.iter_mut().for_each(|x| *x -= down);
    for ph in phases.iter_mut().filter(|p| !p.flat) {
        let p = &plan.pairs[ph.pair];
        let on_ground = keys.ground - lowest(&p.sole_points, &ph.rotation, plan.up_t);
        let h = ph.position.dot(plan.up_t);
        let h2 = (h - lowered).max(on_ground);
        ph.position += plan.up_t * (h2 - h);
    }
    keys.lowered = lowered;
}

/// Holds each phase's body, blends the frames around it, and keeps every
/// contact body above the ground.
pub(crate) fn hold(
    plan: &Plan,
    keys: &mut Keys,
    phases: &[Phase],
    dt: Real,
    options: &RetargetOptions,
) {
    let n = keys.frames;
    let blend = (options.blend_time / dt).round() as usize;
    for (k, p) in plan.pairs.iter().enumerate() {
        if !p.pair.contact {
            continue;
        }
        // Per frame: the weight of the hold and the phase it comes from.
        let mut weight = vec![0.0; n];
        let mut from: Vec<Option<usize>> = vec![None; n];
        for (i, ph) in phases.iter().enumerate().filter(|(_, ph)| ph.pair == k) {
            for f in ph.start..=ph.end {
                weight[f] = 1.0;
                from[f] = Some(i);
            }
            for d in 1..=blend {
                let w = 1.0 - d as Real / (blend + 1) as Real;
                for f in [ph.start.checked_sub(d), Some(ph.end + d).filter(|&f| f < n)]
                    .into_iter()
                    .flatten()
                {
                    if w > weight[f] {
                        weight[f] = w;
                        from[f] = Some(i);
                    }
                }
            }
        }
        for f in 0..n {
            let i = keys.at(f, k);
            if let Some(ph) = from[f].map(|x| &phases[x]) {
                let w = weight[f];
                keys.position[i] = keys.position[i] * (1.0 - w) + ph.position * w;
                let a = Quat::from_rotation(&keys.rotation[i]);
                let b = Quat::from_rotation(&ph.rotation);
                keys.rotation[i] = crate::math::slerp(a, b, w).to_rotation();
            }
            let floor = keys.ground - lowest(&p.sole_points, &keys.rotation[i], plan.up_t);
            let h = keys.position[i].dot(plan.up_t);
            if h < floor {
                keys.position[i] += plan.up_t * (floor - h);
            }
        }
    }
}

/// The share of a leg's length that a foot may stand from its hip: a
/// straight knee is a singular pose, which the IK reaches slowly and holds
/// badly (H1's feet slid 8 mm where the turn in CMU 01_01 stretches them).
const LEG_REACH: Real = 0.97;

/// Robots: lowers the body (every key but the contact bodies) in frames
/// where a foot would stand farther from its hip than [`LEG_REACH`] of its
/// leg; the lowering is the least that brings every foot within reach.
pub(crate) fn keep_within_reach(plan: &Plan, keys: &mut Keys) {
    let find = |part: Part| plan.pairs.iter().position(|p| p.part == Some(part));
    let legs: Vec<(usize, usize, Real)> = [Side::Left, Side::Right]
        .into_iter()
        .filter_map(|s| {
            let (h, k, f) = (
                find(Part::Hip(s))?,
                find(Part::Knee(s))?,
                find(Part::Foot(s))?,
            );
            let (knee, foot) = (&plan.pairs[k], &plan.pairs[f]);
            let chained = knee.key_parent == Some(h) && foot.key_parent == Some(k);
            let length = knee.rest_segment.norm() + foot.rest_segment.norm();
            (chained && foot.pair.contact).then_some((h, f, LEG_REACH * length))
        })
        .collect();
    if legs.is_empty() {
        return;
    }
    let up = plan.up_t;
    for frame in 0..keys.frames {
        let mut lower: Real = 0.0;
        for &(h, f, reach) in &legs {
            let v = keys.position[keys.at(frame, h)] - keys.position[keys.at(frame, f)];
            let along = v.dot(up);
            let across2 = (v.norm_squared() - along * along).max(0.0);
            if v.norm_squared() > reach * reach {
                // The hip comes down until |v - δ·up| = reach (or level with
                // the foot, where even that is too far across).
                let drop = along - (reach * reach - across2).max(0.0).sqrt();
                lower = lower.max(drop.max(0.0));
            }
        }
        if lower > 0.0 {
            for (k, p) in plan.pairs.iter().enumerate() {
                if !p.pair.contact {
                    let i = keys.at(frame, k);
                    keys.position[i] -= up * lower;
                }
            }
        }
    }
}
