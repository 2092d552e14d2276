//! Workspace sampling: where a frame can be, by Monte Carlo over the
//! configuration space within limits, in parallel, reproducible for a seed.

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

use crate::data::Data;
use crate::math::{sin_cos_lanes, Lanes, Mat3, Real, Vec3};
use crate::model::{configuration, FrameId, JointKind, Model};
use crate::random::Rng;
use crate::spatial::Pose;

/// How to sample.
#[derive(Clone, Debug)]
pub struct WorkspaceOptions {
    pub samples: usize,
    /// Edge of a voxel (m); `None`: 1 % of the chain's reach bound.
    pub voxel: Option<Real>,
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
    pub pixels: usize,
}

/// The sampled workspace, in the base frame.
#[derive(Clone, Debug)]
pub struct WorkspaceMap {
    pub samples: usize,
    pub voxel: Real,
    /// Samples per reached voxel (integer voxel coordinates `floor(p / voxel)`), sorted by voxel.
    pub counts: Vec<([i32; 3], u32)>,
    /// Distinct orientation bins reached in each voxel, sorted by voxel.
    pub dexterity: Vec<([i32; 3], u32)>,
    pub min: Vec3,
    pub max: Vec3,
    /// Largest distance from the base origin (m).
    pub reach: Real,
    /// Volume of the reached voxels (m³): a lower bound until the samples
    /// fill every voxel; [`crate::analysis::estimate_volume`] corrects it and
    /// says how converged it is.
    pub volume: Real,
    pub planar: Option<PlanarWorkspace>,
    pub points: Vec<Vec3>,
}

/// A small multiplicative hasher for voxel keys (the standard SipHash is
/// several times slower, and these keys come from our own sampling).
#[derive(Default, Clone, Copy)]
pub struct FastHasher(u64);

impl Hasher for FastHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for b in bytes {
            self.0 = (self.0.rotate_left(5) ^ u64::from(*b)).wrapping_mul(0x517c_c1b7_2722_0a95);
        }
    }
    fn write_i32(&mut self, i: i32) {
        self.0 = (self.0.rotate_left(5) ^ (i as u32 as u64)).wrapping_mul(0x517c_c1b7_2722_0a95);
    }
}

/// Why sampling could not run.
#[derive(Clone, Debug, PartialEq)]
pub enum WorkspaceError {
    NoSuchFrame,
    NoSamples,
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

/// Sorts keys by their bits `shift .. shift + width` (the rest of each key
/// rides along, unsorted), by digits of at most 12 bits, least significant
/// first: one pass counts every digit's histogram, then one stable scatter
/// per digit that is not the same in every key. Several times faster than a
/// comparison sort on millions of keys.
fn radix_sort(keys: &mut Vec<u64>, shift: u32, width: u32) {
    if keys.len() < 4096 {
        keys.sort_unstable_by_key(|k| k >> shift);
        return;
    }
    let digits = width.div_ceil(12).max(1);
    let digit = width.div_ceil(digits).max(1);
    let mask = (1u64 << digit) - 1;
    let mut counts = vec![vec![0usize; 1 << digit]; digits as usize];
    for &k in keys.iter() {
        for (d, c) in counts.iter_mut().enumerate() {
            c[((k >> (shift + digit * d as u32)) & mask) as usize] += 1;
        }
    }
    let mut scratch = vec![0u64; keys.len()];
    for (d, c) in counts.iter_mut().enumerate() {
        if c.contains(&keys.len()) {
            continue;
        }
        let mut sum = 0;
        for n in c.iter_mut() {
            let here = *n;
            *n = sum;
            sum += here;
        }
        let at = shift + digit * d as u32;
        for &k in keys.iter() {
            let b = ((k >> at) & mask) as usize;
            scratch[c[b]] = k;
            c[b] += 1;
        }
        std::mem::swap(keys, &mut scratch);
    }
}

/// The orientation bin of a rotation: its unit quaternion (w ≥ 0)
/// quantised on x, y, z. Shepperd's branches without the final
/// normalisation (a rotation matrix gives a unit quaternion already).
#[inline]
fn orientation_bin(m: &Mat3, bins: Real) -> u32 {
    let r = &m.0;
    let tr = r[0][0] + r[1][1] + r[2][2];
    let [x, y, z, w] = if tr > 0.0 {
        let s = 0.5 / (tr + 1.0).sqrt();
        [
            (r[2][1] - r[1][2]) * s,
            (r[0][2] - r[2][0]) * s,
            (r[1][0] - r[0][1]) * s,
            0.25 / s,
        ]
    } else if r[0][0] > r[1][1] && r[0][0] > r[2][2] {
        let s = 2.0 * (1.0 + r[0][0] - r[1][1] - r[2][2]).sqrt();
        [
            0.25 * s,
            (r[0][1] + r[1][0]) / s,
            (r[0][2] + r[2][0]) / s,
            (r[2][1] - r[1][2]) / s,
        ]
    } else if r[1][1] > r[2][2] {
        let s = 2.0 * (1.0 + r[1][1] - r[0][0] - r[2][2]).sqrt();
        [
            (r[0][1] + r[1][0]) / s,
            0.25 * s,
            (r[1][2] + r[2][1]) / s,
            (r[0][2] - r[2][0]) / s,
        ]
    } else {
        let s = 2.0 * (1.0 + r[2][2] - r[0][0] - r[1][1]).sqrt();
        [
            (r[0][2] + r[2][0]) / s,
            (r[1][2] + r[2][1]) / s,
            0.25 * s,
            (r[1][0] - r[0][1]) / s,
        ]
    };
    let sign = if w < 0.0 { -1.0 } else { 1.0 };
    let cell = |v: Real| (((sign * v + 1.0) * 0.5 * bins) as i64).clamp(0, bins as i64 - 1) as u32;
    let b = bins as u32;
    cell(x) + b * (cell(y) + b * cell(z))
}

/// World poses of the chain's end for two configurations, every joint an
/// axis rotation: `world_pose` of [`crate::model::joint`] on two lanes.
#[inline(always)]
fn chain_pair(model: &Model, support: &[usize], qa: &[Real], qb: &[Real]) -> (Pose, Pose) {
    let splat = Lanes::splat;
    let zero = splat(0.0);
    let mut r = [[zero; 3]; 3];
    for (k, row) in r.iter_mut().enumerate() {
        row[k] = splat(1.0);
    }
    let mut t = [zero; 3];
    for &i in support {
        let j = &model.joints[i];
        let (pr, pt) = (&j.placement.rotation.0, &j.placement.translation.0);
        // t += R · placement.t
        let mut nt = t;
        for (row, out) in nt.iter_mut().enumerate() {
            *out = t[row]
                + (r[row][0] * splat(pt[0]) + r[row][1] * splat(pt[1]) + r[row][2] * splat(pt[2]));
        }
        // A = R · placement.R (columns picked when the placement permutes axes)
        let mut a = [[zero; 3]; 3];
        match j.placement_columns {
            Some(cols) => {
                for (c, (m, sign)) in cols.iter().enumerate() {
                    for row in 0..3 {
                        a[row][c] = r[row][*m] * splat(*sign);
                    }
                }
            }
            None => {
                for row in 0..3 {
                    for c in 0..3 {
                        a[row][c] = r[row][0] * splat(pr[0][c])
                            + r[row][1] * splat(pr[1][c])
                            + r[row][2] * splat(pr[2][c]);
                    }
                }
            }
        }
        let (s, c) = sin_cos_lanes(Lanes([qa[j.idx_q], qb[j.idx_q]]));
        // Right-multiplying by the axis rotation mixes two columns of A.
        let (u, v) = match j.motion.axis_index() {
            0 => (1, 2),
            1 => (2, 0),
            _ => (0, 1),
        };
        for row in a.iter_mut() {
            let (x, y) = (row[u], row[v]);
            row[u] = x * c + y * s;
            row[v] = y * c - x * s;
        }
        r = a;
        t = nt;
    }
    let pose = |lane: usize| {
        let mut p = Pose::IDENTITY;
        for (row, (out, lanes)) in p.rotation.0.iter_mut().zip(&r).enumerate() {
            for (x, l) in out.iter_mut().zip(lanes) {
                *x = l.0[lane];
            }
            p.translation.0[row] = t[row].0[lane];
        }
        p
    };
    (pose(0), pose(1))
}

/// `(voxel, samples, distinct orientation bins)` of every voxel in key
/// lists sorted by voxel, walked together in order (one list a sampling
/// thread); the bins of a voxel are gathered in a 512-bit set.
fn voxel_runs(lists: &[&[u64]], bits: u32) -> Vec<([i32; 3], u32, u32)> {
    let mut runs: Vec<([i32; 3], u32, u32)> = Vec::new();
    let (mut voxel, mut count, mut seen) = (u64::MAX, 0u32, [0u64; 8]);
    let mut flush = |voxel: u64, count: u32, seen: &[u64; 8]| {
        if count > 0 {
            let distinct = seen.iter().map(|w| w.count_ones()).sum();
            runs.push((unpack_oriented(voxel << 9, bits), count, distinct));
        }
    };
    let mut at = vec![0usize; lists.len()];
    loop {
        // The list whose next key has the smallest voxel (a handful of lists).
        let mut pick: Option<(usize, u64)> = None;
        for (i, l) in lists.iter().enumerate() {
            if let Some(&k) = l.get(at[i]) {
                if pick.is_none_or(|(_, best)| k >> 9 < best) {
                    pick = Some((i, k >> 9));
                }
            }
        }
        let Some((i, _)) = pick else { break };
        // Take the stretch of this list up to the others' next voxels.
        let limit = lists
            .iter()
            .enumerate()
            .filter(|&(o, _)| o != i)
            .filter_map(|(o, l)| l.get(at[o]).map(|k| k >> 9))
            .min()
            .unwrap_or(u64::MAX);
        let l = lists[i];
        let mut p = at[i];
        while p < l.len() && (p == at[i] || l[p] >> 9 <= limit) {
            let k = l[p];
            if k >> 9 != voxel {
                flush(voxel, count, &seen);
                (voxel, count, seen) = (k >> 9, 0, [0; 8]);
            }
            count += 1;
            let bin = (k & 511) as usize;
            seen[bin / 64] |= 1 << (bin % 64);
            p += 1;
        }
        at[i] = p;
    }
    flush(voxel, count, &seen);
    runs
}

/// What [`record_sample`] needs to place a sample in the maps.
struct RecordContext {
    /// `joint_from_frame` of the sampled frame.
    end: Pose,
    base: Option<Pose>,
    inv_voxel: Real,
    bins: Real,
    sort: bool,
    bits: u32,
    keep_points: bool,
}

/// Adds one sample (the world pose of the frame's joint) to a thread's maps.
#[inline(always)]
fn record_sample(c: &RecordContext, world: &Pose, part: &mut Partial, pts: &mut Vec<Vec3>) {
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

/// Samples per chunk: each chunk has its own generator, seeded by
/// (seed, chunk), so that the result does not depend on the thread count.
const CHUNK: usize = 16_384;

/// A voxel key and an orientation bin packed into one integer (18 bits a
/// coordinate, 9 for the bin): sorting these is much faster than hashing
/// every sample. `None` when out of range.
fn pack_oriented(k: [i32; 3], bin: u32, bits: u32) -> Option<u64> {
    let mut x = 0u64;
    for c in k {
        let v = i64::from(c) + (1 << (bits - 1));
        if !(0..1 << bits).contains(&v) || bin >= 1 << 9 {
            return None;
        }
        x = (x << bits) | v as u64;
    }
    Some((x << 9) | u64::from(bin))
}

fn unpack_oriented(ok: u64, bits: u32) -> [i32; 3] {
    let k = ok >> 9;
    let mask = (1u64 << bits) - 1;
    [0, 1, 2].map(|a| (((k >> (bits * (2 - a))) & mask) as i64 - (1 << (bits - 1))) as i32)
}

/// Bits a packed voxel coordinate needs when every point lies within
/// `bound` of the origin (a margin of two voxels; at most 18). Small grids
/// give short keys, which sort in fewer passes.
fn coordinate_bits(bound: Real, voxel: Real) -> u32 {
    let cells = (bound / voxel).ceil() + 2.0;
    if !cells.is_finite() || cells >= (1 << 17) as Real {
        return 18;
    }
    let mut bits = 2;
    while ((1u64 << (bits - 1)) as Real) < cells + 1.0 {
        bits += 1;
    }
    bits.min(18)
}

/// Samples above which keys are hashed as they come instead of sorted at the
/// end (the sorted list takes 8 bytes a sample).
const SORT_LIMIT: usize = 20_000_000;

struct Partial {
    oriented: Vec<u64>,
    counts: HashMap<[i32; 3], u32, BuildHasherDefault<FastHasher>>,
    orientations: HashMap<([i32; 3], u32), (), BuildHasherDefault<FastHasher>>,
    min: Vec3,
    max: Vec3,
    reach: Real,
    points: Vec<(usize, Vec<Vec3>)>,
    sum: Vec3,
    outer: Mat3,
}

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
        let lanes = support
            .iter()
            .all(|&i| model.joints[i].motion.is_axis_rotation());
        let mut q = neutral.clone();
        let mut q2 = neutral.clone();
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
        // The chain's product only: nothing stored per joint.
        let chain = |q: &[Real]| {
            let mut world = Pose::IDENTITY;
            for &i in support {
                let j = &model.joints[i];
                world = j.motion.world_pose(
                    &world,
                    &j.placement,
                    j.placement_columns,
                    &q[j.idx_q..j.idx_q + j.nq],
                );
            }
            world
        };
        let ctx = RecordContext {
            end: f.placement,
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
            let mut done = 0;
            while done < n {
                draw(&mut rng, &mut q);
                // Two samples at once where the chain allows it (same draws, same order).
                if lanes && done + 1 < n {
                    draw(&mut rng, &mut q2);
                    let (a, b) = chain_pair(model, support, &q, &q2);
                    record(&a, &mut part, &mut pts);
                    record(&b, &mut part, &mut pts);
                    done += 2;
                } else {
                    record(&chain(&q), &mut part, &mut pts);
                    done += 1;
                }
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

/// If the sampled points lie in a plane, the area they cover, by pixels in
/// that plane. Needs the points' first and second moments.
fn planar_area(map: &WorkspaceMap, sum: Vec3, outer: Mat3, n: Real) -> Option<PlanarWorkspace> {
    let mean = sum.scale(1.0 / n);
    let cov = outer.scale(1.0 / n) - Mat3::outer(mean, mean);
    // The plane's normal: the direction of least spread (inverse iteration on cov).
    let extent = (map.max - map.min).norm();
    if extent <= 0.0 {
        return None;
    }
    let (normal, spread) = least_spread_direction(&cov)?;
    if spread.sqrt() > 1e-9 * extent {
        return None;
    }
    // Pixels in the plane: reuse the voxels, projected along the normal's dominant axis.
    let axis = (0..3)
        .max_by(|&a, &b| normal.0[a].abs().total_cmp(&normal.0[b].abs()))
        .unwrap_or(2);
    let mut pixels: HashMap<[i32; 2], (), BuildHasherDefault<FastHasher>> = HashMap::default();
    for (k, _) in &map.counts {
        let (a, b) = match axis {
            0 => (k[1], k[2]),
            1 => (k[0], k[2]),
            _ => (k[0], k[1]),
        };
        pixels.insert([a, b], ());
    }
    // Pixels on the rim are on average half inside: count them half. A pixel
    // projected along a tilted normal covers voxel² / |n_axis| of the plane.
    let rim = pixels
        .keys()
        .filter(|[a, b]| {
            [[a + 1, *b], [a - 1, *b], [*a, b + 1], [*a, b - 1]]
                .iter()
                .any(|k| !pixels.contains_key(k))
        })
        .count();
    let effective = pixels.len() as Real - 0.5 * rim as Real;
    let area = effective * map.voxel * map.voxel / normal.0[axis].abs().max(1e-12);
    Some(PlanarWorkspace {
        normal,
        area,
        pixels: pixels.len(),
    })
}

/// The eigenvector of the smallest eigenvalue of a symmetric 3×3 matrix, and that eigenvalue.
fn least_spread_direction(c: &Mat3) -> Option<(Vec3, Real)> {
    // Jacobi eigenvalue iterations on the 3×3 matrix.
    let mut a = c.0;
    let mut v = Mat3::IDENTITY.0;
    for _ in 0..50 {
        let (mut p, mut q, mut big) = (0, 1, 0.0);
        for (i, j) in [(0, 1), (0, 2), (1, 2)] {
            if a[i][j].abs() > big {
                big = a[i][j].abs();
                p = i;
                q = j;
            }
        }
        if big < 1e-300 {
            break;
        }
        let theta = 0.5 * (2.0 * a[p][q]).atan2(a[q][q] - a[p][p]);
        let (s, cth) = theta.sin_cos();
        let mut r = Mat3::IDENTITY.0;
        r[p][p] = cth;
        r[q][q] = cth;
        r[p][q] = s;
        r[q][p] = -s;
        let rm = Mat3(r);
        a = rm.transpose().mul_mat(&Mat3(a)).mul_mat(&rm).0;
        v = Mat3(v).mul_mat(&rm).0;
    }
    let k = (0..3).min_by(|&x, &y| a[x][x].total_cmp(&a[y][y]))?;
    let n = Vec3::new(v[0][k], v[1][k], v[2][k]).normalized()?;
    Some((n, a[k][k].max(0.0)))
}
