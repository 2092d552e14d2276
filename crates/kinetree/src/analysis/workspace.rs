//! Workspace sampling: where a frame can be, by Monte Carlo over the
//! configuration space within limits, in parallel, reproducible for a seed.

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

use crate::data::Data;
use crate::kinematics::forward_kinematics_support;
use crate::math::{Mat3, Quat, Real, Vec3};
use crate::model::{configuration, FrameId, Model};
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
}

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
    /// Volume of the reached voxels (m³).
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

/// Merges two sorted lists.
fn merge_sorted(a: &[u64], b: &[u64]) -> Vec<u64> {
    let mut out = Vec::with_capacity(a.len() + b.len());
    let (mut i, mut j) = (0, 0);
    while i < a.len() && j < b.len() {
        if a[i] <= b[j] {
            out.push(a[i]);
            i += 1;
        } else {
            out.push(b[j]);
            j += 1;
        }
    }
    out.extend_from_slice(&a[i..]);
    out.extend_from_slice(&b[j..]);
    out
}

/// Sorts by bytes, least significant first: one pass counts all eight
/// histograms, then one stable scatter per byte that is not the same in every
/// key (packed voxel keys vary in few bytes). Several times faster than a
/// comparison sort on millions of keys.
fn radix_sort(keys: &mut Vec<u64>) {
    if keys.len() < 4096 {
        keys.sort_unstable();
        return;
    }
    let mut counts = vec![[0usize; 256]; 8];
    for &k in keys.iter() {
        for (b, c) in counts.iter_mut().enumerate() {
            c[((k >> (8 * b)) & 0xFF) as usize] += 1;
        }
    }
    let mut scratch = vec![0u64; keys.len()];
    for (b, c) in counts.iter_mut().enumerate() {
        if c.contains(&keys.len()) {
            continue;
        }
        let mut sum = 0;
        for n in c.iter_mut() {
            let here = *n;
            *n = sum;
            sum += here;
        }
        for &k in keys.iter() {
            let d = ((k >> (8 * b)) & 0xFF) as usize;
            scratch[c[d]] = k;
            c[d] += 1;
        }
        std::mem::swap(keys, &mut scratch);
    }
}

/// Samples per chunk: each chunk has its own generator, seeded by
/// (seed, chunk), so that the result does not depend on the thread count.
const CHUNK: usize = 16_384;

/// A voxel key and an orientation bin packed into one integer (18 bits a
/// coordinate, 9 for the bin): sorting these is much faster than hashing
/// every sample. `None` when out of range.
fn pack_oriented(k: [i32; 3], bin: u32) -> Option<u64> {
    let mut x = 0u64;
    for c in k {
        let v = i64::from(c) + (1 << 17);
        if !(0..1 << 18).contains(&v) || bin >= 1 << 9 {
            return None;
        }
        x = (x << 18) | v as u64;
    }
    Some((x << 9) | u64::from(bin))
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
fn reach_bound(model: &Model, frame: FrameId) -> Real {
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
    let voxel = o.voxel.unwrap_or(0.01 * reach_bound(model, frame));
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
                let _ = forward_kinematics_support(model, &mut data, &neutral, f.parent_joint);
                data.world_from_joint[f.parent_joint]
                    .compose(&f.placement)
                    .inverse()
            }
            None => Pose::IDENTITY,
        }
    };
    let held: Vec<usize> = o.base.map_or(Vec::new(), |b| {
        model.support(model.frames[b].parent_joint).to_vec()
    });
    let bins = o.orientation_bins.clamp(1, 8) as Real;
    let sort = o.samples <= SORT_LIMIT;
    let inv_voxel = 1.0 / voxel;
    // floor(x / voxel) by truncation: `floor` is a library call on the baseline x86-64 target.
    let cell_of = |x: Real| {
        let y = x * inv_voxel;
        let t = y as i32;
        if (t as Real) > y {
            t - 1
        } else {
            t
        }
    };
    let run = |t: usize| -> Partial {
        let mut part = Partial {
            oriented: Vec::new(),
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
        let mut q = neutral.clone();
        for chunk in (t..chunks).step_by(threads) {
            let mut rng = Rng::new(o.seed ^ (chunk as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15));
            let n = CHUNK.min(o.samples - chunk * CHUNK);
            let mut pts = Vec::new();
            for _ in 0..n {
                configuration::random_into(model, &mut rng, &mut q);
                for &j in &held {
                    let joint = &model.joints[j];
                    q[joint.idx_q..joint.idx_q + joint.nq]
                        .copy_from_slice(&neutral[joint.idx_q..joint.idx_q + joint.nq]);
                }
                // The chain's product only: nothing stored per joint.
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
                let pose = base_from_world.compose(&world.compose(&f.placement));
                let p = pose.translation;
                let key = [cell_of(p.x()), cell_of(p.y()), cell_of(p.z())];
                // Orientation bin: the unit quaternion (w ≥ 0) quantised on its x, y, z.
                let r = Quat::from_rotation(&pose.rotation).0;
                let cell =
                    |x: Real| (((x + 1.0) * 0.5 * bins) as i64).clamp(0, bins as i64 - 1) as u32;
                let ob = cell(r[0]) + (bins as u32) * (cell(r[1]) + (bins as u32) * cell(r[2]));
                // One key holds voxel and orientation bin: sorted, its runs
                // give both the count per voxel and the distinct bins.
                match (sort, pack_oriented(key, ob)) {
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
                part.reach = part.reach.max(p.norm());
                part.sum += p;
                part.outer = part.outer.add(&Mat3::outer(p, p));
                if o.keep_points {
                    pts.push(p);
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
        radix_sort(&mut part.oriented);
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
    let mut oriented: Vec<u64> = Vec::new();
    let mut hashed: HashMap<[i32; 3], u32, BuildHasherDefault<FastHasher>> = HashMap::default();
    let mut hashed_orientations: HashMap<([i32; 3], u32), (), BuildHasherDefault<FastHasher>> =
        HashMap::default();
    for part in parts {
        for (k, c) in part.counts {
            *hashed.entry(k).or_insert(0) += c;
        }
        hashed_orientations.extend(part.orientations);
        oriented = if oriented.is_empty() {
            part.oriented
        } else {
            merge_sorted(&oriented, &part.oriented)
        };
        for k in 0..3 {
            map.min.0[k] = map.min.0[k].min(part.min.0[k]);
            map.max.0[k] = map.max.0[k].max(part.max.0[k]);
        }
        map.reach = map.reach.max(part.reach);
        sum += part.sum;
        outer = outer.add(&part.outer);
        chunks_points.extend(part.points);
    }
    let unpack_oriented = |ok: u64| {
        let k = ok >> 9;
        [0, 1, 2].map(|a| (((k >> (18 * (2 - a))) & ((1 << 18) - 1)) as i64 - (1 << 17)) as i32)
    };
    // Runs of one voxel (high bits) hold its samples; distinct low bits are its orientations.
    let voxel_runs = oriented.chunk_by(|a, b| a >> 9 == b >> 9);
    let distinct = |run: &[u64]| 1 + run.windows(2).filter(|w| w[0] != w[1]).count() as u32;
    if hashed.is_empty() {
        // Everything was packed: the runs are sorted already.
        for run in voxel_runs {
            let k = unpack_oriented(run[0]);
            map.counts.push((k, run.len() as u32));
            map.dexterity.push((k, distinct(run)));
        }
    } else {
        for run in voxel_runs {
            let k = unpack_oriented(run[0]);
            *hashed.entry(k).or_insert(0) += run.len() as u32;
            for ok in run {
                hashed_orientations.insert((k, (ok & 511) as u32), ());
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
    let cov = outer.scale(1.0 / n).sub(&Mat3::outer(mean, mean));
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
