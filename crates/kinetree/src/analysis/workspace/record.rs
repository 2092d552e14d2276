//! One sample recorded in a sampling thread's partial maps.

use std::collections::HashMap;
use std::hash::BuildHasherDefault;

use super::keys::{orientation_bin, pack_oriented, FastHasher};
use crate::math::{Mat3, Real, Vec3};
use crate::spatial::Pose;

/// What [`record_sample`] needs to place a sample in the maps.
pub(super) struct RecordContext {
    /// `joint_from_frame` of the sampled frame.
    pub(super) end: Pose,
    pub(super) base: Option<Pose>,
    pub(super) inv_voxel: Real,
    pub(super) bins: Real,
    pub(super) sort: bool,
    pub(super) bits: u32,
    pub(super) keep_points: bool,
}

/// Adds one sample (the world pose of the frame's joint) to a thread's maps.
#[inline(always)]
pub(super) fn record_sample(
    c: &RecordContext,
    world: &Pose,
    part: &mut Partial,
    pts: &mut Vec<Vec3>,
) {
    let end = world.compose(&c.end);
    let pose = match &c.base {
        Some(b) => b.compose(&end),
        None => end,
    };
    let p = pose.translation;
    // floor(x / voxel) by truncation: `floor` is a library call on the baseline x86-64 target.
    let cell_of = |x: Real| {
        let y = x * c.inv_voxel;
        let t = y as i32;
        if (t as Real) > y {
            t - 1
        } else {
            t
        }
    };
    let key = [cell_of(p.x()), cell_of(p.y()), cell_of(p.z())];
    let ob = orientation_bin(&pose.rotation, c.bins);
    // One key holds voxel and orientation bin: sorted, its runs give both
    // the count per voxel and the distinct bins.
    match (c.sort, pack_oriented(key, ob, c.bits)) {
        (true, Some(ok)) => part.oriented.push(ok),
        _ => {
            *part.counts.entry(key).or_insert(0) += 1;
            part.orientations.insert((key, ob), ());
        }
    }
    for k in 0..3 {
        part.min.0[k] = part.min.0[k].min(p.0[k]);
        part.max.0[k] = part.max.0[k].max(p.0[k]);
    }
    // Squared here, rooted once per thread.
    part.reach = part.reach.max(p.norm_squared());
    part.sum += p;
    // The upper triangle only: the lower is mirrored once per thread.
    for a in 0..3 {
        for b in a..3 {
            part.outer.0[a][b] += p.0[a] * p.0[b];
        }
    }
    if c.keep_points {
        pts.push(p);
    }
}

/// Samples above which keys are hashed as they come instead of sorted at the
/// end (the sorted list takes 8 bytes a sample).
pub(super) const SORT_LIMIT: usize = 20_000_000;

pub(super) struct Partial {
    pub(super) oriented: Vec<u64>,
    pub(super) counts: HashMap<[i32; 3], u32, BuildHasherDefault<FastHasher>>,
    pub(super) orientations: HashMap<([i32; 3], u32), (), BuildHasherDefault<FastHasher>>,
    pub(super) min: Vec3,
    pub(super) max: Vec3,
    pub(super) reach: Real,
    pub(super) points: Vec<(usize, Vec<Vec3>)>,
    pub(super) sum: Vec3,
    pub(super) outer: Mat3,
}
