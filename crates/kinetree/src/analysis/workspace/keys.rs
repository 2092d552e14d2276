//! Voxel keys: a voxel and an orientation bin packed into one integer,
//! sorted by radix, walked in runs; the hasher of keys past the sort limit.

use std::hash::Hasher;

use crate::math::{Mat3, Real};

/// A small multiplicative hasher for voxel keys (the standard SipHash is
/// several times slower, and these keys come from our own sampling).
#[derive(Default, Clone, Copy)]
pub(super) struct FastHasher(u64);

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

/// A voxel key and an orientation bin packed into one integer (18 bits a
/// coordinate, 9 for the bin): sorting these is much faster than hashing
/// every sample. `None` when out of range.
pub(super) fn pack_oriented(k: [i32; 3], bin: u32, bits: u32) -> Option<u64> {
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

pub(super) fn unpack_oriented(ok: u64, bits: u32) -> [i32; 3] {
    let k = ok >> 9;
    let mask = (1u64 << bits) - 1;
    [0, 1, 2].map(|a| (((k >> (bits * (2 - a))) & mask) as i64 - (1 << (bits - 1))) as i32)
}

/// Bits a packed voxel coordinate needs when every point lies within
/// `bound` of the origin (a margin of two voxels; at most 18). Small grids
/// give short keys, which sort in fewer passes.
pub(super) fn coordinate_bits(bound: Real, voxel: Real) -> u32 {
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

/// Sorts keys by their bits `shift .. shift + width` (the rest of each key
/// rides along, unsorted), by digits of at most 12 bits, least significant
/// first: one pass counts every digit's histogram, then one stable scatter
/// per digit that is not the same in every key. Several times faster than a
/// comparison sort on millions of keys.
pub(super) fn radix_sort(keys: &mut Vec<u64>, shift: u32, width: u32) {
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
pub(super) fn orientation_bin(m: &Mat3, bins: Real) -> u32 {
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

/// `(voxel, samples, distinct orientation bins)` of every voxel in key
/// lists sorted by voxel, walked together in order (one list a sampling
/// thread); the bins of a voxel are gathered in a 512-bit set.
pub(super) fn voxel_runs(lists: &[&[u64]], bits: u32) -> Vec<([i32; 3], u32, u32)> {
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
