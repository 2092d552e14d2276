//! Workspace sampling: where a frame can be, by Monte Carlo over the
//! configuration space within limits, in parallel, reproducible for a seed.

mod keys;
mod planar;
mod record;

use std::collections::HashMap;
use std::hash::BuildHasherDefault;

use crate::batch::{self, BatchOptions};
use keys::{coordinate_bits, radix_sort, unpack_oriented, voxel_runs, FastHasher};
use planar::planar_area;
use record::{record_sample, Partial, RecordContext, SORT_LIMIT};

use crate::data::Data;
use crate::math::{Mat3, Real, Vec3};
use crate::model::{configuration, FrameId, JointKind, Model};
use crate::random::Rng;
use crate::spatial::Pose;

/// How to sample.
#[derive(Clone, Debug)]
pub struct WorkspaceOptions {
    /// Samples to draw. Default 100 000.
    pub samples: usize,
    /// Edge of a voxel (m); `None`: 1 % of the chain's reach bound.
    pub voxel: Option<Real>,
    /// Seed of the samples: a run is reproducible. Default 1.
    pub seed: u64,
    /// Threads to sample on (the result does not depend on it).
    pub threads: usize,
    /// Express points in this frame (its own joints are held at neutral).
    pub base: Option<FrameId>,
    /// Keep every sampled point (for export).
    pub keep_points: bool,
    /// Orientation bins per axis for the dexterity map (1 to 8).
    pub orientation_bins: usize,
    /// Samples done so far, updated after every chunk (for a progress bar).
    pub progress: Option<std::sync::Arc<std::sync::atomic::AtomicUsize>>,
    /// The first sample's index in the seeded sequence (a multiple of
    /// [`SAMPLE_BLOCK`]): runs with offsets 0 and `n` together draw exactly
    /// the samples of one run of `2n` (default 0).
    pub first_sample: usize,
}

/// Samples are drawn in blocks of this many, each block seeded on its own:
/// a run's samples do not depend on the thread count, and a run can start at
/// any block.
pub const SAMPLE_BLOCK: usize = CHUNK;

impl Default for WorkspaceOptions {
    fn default() -> Self {
        WorkspaceOptions {
            samples: 100_000,
            voxel: None,
            seed: 1,
            threads: std::thread::available_parallelism().map_or(1, |n| n.get()),
            base: None,
            keep_points: false,
            orientation_bins: 8,
            progress: None,
            first_sample: 0,
        }
    }
}

/// A chain whose reachable set lies in a plane.
#[derive(Clone, Debug, PartialEq)]
pub struct PlanarWorkspace {
    /// Unit normal of the plane (base frame).
    pub normal: Vec3,
    /// Area of the reachable set (m²), from pixels of `voxel` × `voxel`.
    pub area: Real,
    /// Pixels of `voxel` × `voxel` reached.
    pub pixels: usize,
}

/// The sampled workspace, in the base frame.
#[derive(Clone, Debug)]
pub struct WorkspaceMap {
    /// Samples drawn.
    pub samples: usize,
    /// Voxel edge (m).
    pub voxel: Real,
    /// Samples per reached voxel (integer voxel coordinates `floor(p / voxel)`), sorted by voxel.
    pub counts: Vec<([i32; 3], u32)>,
    /// Distinct orientation bins reached in each voxel, sorted by voxel.
    pub dexterity: Vec<([i32; 3], u32)>,
    /// Lower corner of the points' bounding box (m, base frame).
    pub min: Vec3,
    /// Upper corner (m, base frame).
    pub max: Vec3,
    /// Largest distance from the base origin (m).
    pub reach: Real,
    /// Volume of the reached voxels (m³): a lower bound until the samples
    /// fill every voxel; [`crate::analysis::estimate_volume`] corrects it and
    /// says how converged it is.
    pub volume: Real,
    /// The plane and area, for a planar chain.
    pub planar: Option<PlanarWorkspace>,
    /// Every sampled point, when asked for (m, base frame).
    pub points: Vec<Vec3>,
}

/// Why sampling could not run.
#[derive(Clone, Debug, PartialEq)]
pub enum WorkspaceError {
    /// The frame or the base is not in the model.
    NoSuchFrame,
    /// No samples were asked for.
    NoSamples,
    /// The voxel edge is not finite and positive.
    BadVoxel,
}

impl std::fmt::Display for WorkspaceError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            WorkspaceError::NoSuchFrame => "the frame or base does not exist",
            WorkspaceError::NoSamples => "at least one sample is needed",
            WorkspaceError::BadVoxel => "the voxel size must be a positive finite length",
        })
    }
}

impl std::error::Error for WorkspaceError {}

/// Samples per chunk: each chunk has its own generator, seeded by
/// (seed, chunk), so that the result does not depend on the thread count.
const CHUNK: usize = 16_384;

/// Samples drawn and placed together within a chunk: rows and poses of
/// this many stay in the core's cache between the batch and the maps.
const PLACE_BLOCK: usize = 256;

/// An upper bound of the distance from the base origin to the frame, for the default voxel.
pub(crate) fn reach_bound(model: &Model, frame: FrameId) -> Real {
    let f = &model.frames[frame];
    let mut r = f.placement.translation.norm();
    for &j in model.support(f.parent_joint) {
        let joint = &model.joints[j];
        r += joint.placement.translation.norm();
        if joint.kind == crate::model::JointKind::Prismatic {
            let i = joint.idx_q;
            r += model.lower[i].abs().max(model.upper[i].abs()).min(10.0);
        }
    }
    r.max(1e-3)
}

/// Samples the workspace of `frame`.
pub fn sample_workspace(
    model: &Model,
    frame: FrameId,
    o: &WorkspaceOptions,
) -> Result<WorkspaceMap, WorkspaceError> {
    if frame >= model.frames.len() || o.base.is_some_and(|b| b >= model.frames.len()) {
        return Err(WorkspaceError::NoSuchFrame);
    }
    if o.samples == 0 {
        return Err(WorkspaceError::NoSamples);
    }
    let bound = reach_bound(model, frame);
    let voxel = o.voxel.unwrap_or(0.01 * bound);
    if !(voxel.is_finite() && voxel > 0.0) {
        return Err(WorkspaceError::BadVoxel);
    }
    let chunks = o.samples.div_ceil(CHUNK);
    let threads = o.threads.clamp(1, chunks);
    let neutral = configuration::neutral(model);
    // The base is held at neutral; points are expressed from it.
    let base_from_world = {
        let mut data = Data::new(model);
        match o.base {
            Some(b) => {
                let f = &model.frames[b];
                crate::kinematics::place_support(model, &mut data, &neutral, f.parent_joint);
                data.world_from_joint[f.parent_joint]
                    .compose(&f.placement)
                    .inverse()
            }
            None => Pose::IDENTITY,
        }
    };
    // Keys out of this range (a bound that is not one) are hashed instead: still counted.
    let bits = coordinate_bits(bound + base_from_world.translation.norm(), voxel);
    let held: Vec<usize> = o.base.map_or(Vec::new(), |b| {
        model.support(model.frames[b].parent_joint).to_vec()
    });
    let bins = o.orientation_bins.clamp(1, 8) as Real;
    let sort = o.samples <= SORT_LIMIT;
    let inv_voxel = 1.0 / voxel;
    let run = |t: usize| -> Partial {
        let mut part = Partial {
            // This thread's share of the samples, reserved once.
            oriented: Vec::with_capacity(if sort { o.samples / threads + CHUNK } else { 0 }),
            counts: HashMap::default(),
            orientations: HashMap::default(),
            min: Vec3::new(Real::INFINITY, Real::INFINITY, Real::INFINITY),
            max: Vec3::new(Real::NEG_INFINITY, Real::NEG_INFINITY, Real::NEG_INFINITY),
            reach: 0.0,
            points: Vec::new(),
            sum: Vec3::ZERO,
            outer: Mat3::ZERO,
        };
        let f = &model.frames[frame];
        let support = model.support(f.parent_joint);
        // A block's configurations as rows, and its frame poses: the batch path's lanes.
        let nq = model.nq;
        let mut qs: Vec<Real> = neutral
            .iter()
            .copied()
            .cycle()
            .take(PLACE_BLOCK * nq)
            .collect();
        let mut ends = vec![Pose::IDENTITY; PLACE_BLOCK];
        let one_thread = BatchOptions::single_thread();
        // A chain of 1-DOF joints without mimics draws only its own joints,
        // each uniform within its limits (as `random_into` draws them).
        let simple: Option<Vec<(usize, Real, Real)>> = support
            .iter()
            .map(|&i| {
                let j = &model.joints[i];
                let default = match j.kind {
                    JointKind::Revolute | JointKind::Continuous => std::f64::consts::PI,
                    JointKind::Prismatic => 1.0,
                    _ => return None,
                };
                if j.mimic.is_some() || held.contains(&i) {
                    return None;
                }
                let (lo, hi) = (model.lower[j.idx_q], model.upper[j.idx_q]);
                let lo = if lo.is_finite() { lo } else { -default };
                let hi = if hi.is_finite() { hi } else { default };
                Some((j.idx_q, lo, hi - lo))
            })
            .collect();
        let simple = simple.filter(|_| model.joints.iter().all(|j| j.mimic.is_none()));
        let draw = |rng: &mut Rng, q: &mut [Real]| {
            if let Some(joints) = &simple {
                for &(at, lo, span) in joints {
                    q[at] = lo + span * rng.next_f64();
                }
                return;
            }
            configuration::random_into(model, rng, q);
            for &j in &held {
                let joint = &model.joints[j];
                q[joint.idx_q..joint.idx_q + joint.nq]
                    .copy_from_slice(&neutral[joint.idx_q..joint.idx_q + joint.nq]);
            }
        };
        let ctx = RecordContext {
            // The batch places the frame itself.
            end: Pose::IDENTITY,
            base: o.base.map(|_| base_from_world),
            inv_voxel,
            bins,
            sort,
            bits,
            keep_points: o.keep_points,
        };
        let record = |world: &Pose, part: &mut Partial, pts: &mut Vec<Vec3>| {
            record_sample(&ctx, world, part, pts)
        };
        let first_block = (o.first_sample / CHUNK) as u64;
        for chunk in (t..chunks).step_by(threads) {
            let block = first_block + chunk as u64;
            let mut rng = Rng::new(o.seed ^ block.wrapping_mul(0x9E37_79B9_7F4A_7C15));
            let n = CHUNK.min(o.samples - chunk * CHUNK);
            let mut pts = Vec::new();
            // Sub-blocks small enough that their rows and poses stay in cache.
            let mut done = 0;
            while done < n {
                let m = PLACE_BLOCK.min(n - done);
                for row in qs[..m * nq].chunks_exact_mut(nq.max(1)) {
                    draw(&mut rng, row);
                }
                // Sizes are the model's and the frame exists: nothing to fail.
                let _ = batch::frame_placements(
                    model,
                    &qs[..m * nq],
                    &[frame],
                    &mut ends[..m],
                    &one_thread,
                );
                for end in &ends[..m] {
                    record(end, &mut part, &mut pts);
                }
                done += m;
            }
            if o.keep_points {
                part.points.push((chunk, pts));
            }
            if let Some(p) = &o.progress {
                p.fetch_add(n, std::sync::atomic::Ordering::Relaxed);
            }
        }
        // Sorted here, on every thread, so that merging is a linear pass.
        // By voxel only: bins within a voxel are told apart by a bit set.
        radix_sort(&mut part.oriented, 9, 3 * bits);
        part
    };
    let parts: Vec<Partial> = if threads == 1 {
        vec![run(0)]
    } else {
        std::thread::scope(|s| {
            let handles: Vec<_> = (0..threads).map(|t| s.spawn(move || run(t))).collect();
            handles.into_iter().filter_map(|h| h.join().ok()).collect()
        })
    };
    let mut map = WorkspaceMap {
        samples: o.samples,
        voxel,
        counts: Vec::new(),
        dexterity: Vec::new(),
        min: Vec3::new(Real::INFINITY, Real::INFINITY, Real::INFINITY),
        max: Vec3::new(Real::NEG_INFINITY, Real::NEG_INFINITY, Real::NEG_INFINITY),
        reach: 0.0,
        volume: 0.0,
        planar: None,
        points: Vec::new(),
    };
    let (mut sum, mut outer) = (Vec3::ZERO, Mat3::ZERO);
    let mut chunks_points = Vec::new();
    // Each thread's sorted keys, walked together below (no merged copy).
    let mut lists: Vec<Vec<u64>> = Vec::new();
    let mut hashed: HashMap<[i32; 3], u32, BuildHasherDefault<FastHasher>> = HashMap::default();
    let mut hashed_orientations: HashMap<([i32; 3], u32), (), BuildHasherDefault<FastHasher>> =
        HashMap::default();
    for part in parts {
        for (k, c) in part.counts {
            *hashed.entry(k).or_insert(0) += c;
        }
        hashed_orientations.extend(part.orientations);
        lists.push(part.oriented);
        for k in 0..3 {
            map.min.0[k] = map.min.0[k].min(part.min.0[k]);
            map.max.0[k] = map.max.0[k].max(part.max.0[k]);
        }
        map.reach = map.reach.max(part.reach.sqrt());
        sum += part.sum;
        let mut full = part.outer;
        for a in 0..3 {
            for b in 0..a {
                full.0[a][b] = full.0[b][a];
            }
        }
        outer = outer + full;
        chunks_points.extend(part.points);
    }
    let unpack_oriented = |ok: u64| unpack_oriented(ok, bits);
    // Runs of one voxel (high bits) hold its samples; distinct low bits are its orientations.
    // Split the key space at voxel boundaries, one range a thread, and find
    // each range's runs over every thread's list in parallel.
    let ranges = threads.min(lists.first().map_or(1, |l| l.len() / 65_536).max(1));
    let mut cuts = vec![0u64];
    if let Some(first) = lists.first() {
        for r in 1..ranges {
            cuts.push((first[first.len() * r / ranges] >> 9) << 9);
        }
    }
    cuts.push(u64::MAX);
    let slices_for = |r: usize| -> Vec<&[u64]> {
        lists
            .iter()
            .map(|l| {
                let a = l.partition_point(|&k| k < cuts[r]);
                let b = if r + 1 == ranges {
                    l.len()
                } else {
                    l.partition_point(|&k| k < cuts[r + 1])
                };
                &l[a..b.max(a)]
            })
            .collect()
    };
    let runs: Vec<([i32; 3], u32, u32)> = if ranges == 1 {
        voxel_runs(&slices_for(0), bits)
    } else {
        std::thread::scope(|sc| {
            let handles: Vec<_> = (0..ranges)
                .map(|r| {
                    let slices = slices_for(r);
                    sc.spawn(move || voxel_runs(&slices, bits))
                })
                .collect();
            handles
                .into_iter()
                .flat_map(|h| h.join().unwrap_or_default())
                .collect()
        })
    };
    if hashed.is_empty() {
        // Everything was packed: the runs are sorted already.
        map.counts = runs.iter().map(|&(k, count, _)| (k, count)).collect();
        map.dexterity = runs.iter().map(|&(k, _, distinct)| (k, distinct)).collect();
    } else {
        for &(k, count, _) in &runs {
            *hashed.entry(k).or_insert(0) += count;
        }
        for l in &lists {
            for ok in l {
                hashed_orientations.insert((unpack_oriented(*ok), (ok & 511) as u32), ());
            }
        }
        map.counts = hashed.into_iter().collect();
        map.counts.sort_unstable_by_key(|(k, _)| *k);
        let mut per_voxel: Vec<[i32; 3]> =
            hashed_orientations.into_keys().map(|(k, _)| k).collect();
        per_voxel.sort_unstable();
        map.dexterity = per_voxel
            .chunk_by(|a, b| a == b)
            .map(|run| (run[0], run.len() as u32))
            .collect();
    }
    chunks_points.sort_by_key(|(c, _)| *c);
    map.points = chunks_points.into_iter().flat_map(|(_, p)| p).collect();
    map.volume = map.counts.len() as Real * voxel * voxel * voxel;
    map.planar = planar_area(&map, sum, outer, o.samples as Real);
    Ok(map)
}
