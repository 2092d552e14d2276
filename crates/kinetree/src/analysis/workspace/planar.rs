//! Planar chains: the plane of the sampled points and the area they cover.

use crate::math::tolerance::{NORM_EPSILON, TINY};
use std::collections::HashMap;
use std::hash::BuildHasherDefault;

use super::keys::FastHasher;
use super::{PlanarWorkspace, WorkspaceMap};
use crate::math::{Mat3, Real, Vec3};

/// If the sampled points lie in a plane, the area they cover, by pixels in
/// that plane. Needs the points' first and second moments.
pub(super) fn planar_area(
    map: &WorkspaceMap,
    sum: Vec3,
    outer: Mat3,
    n: Real,
) -> Option<PlanarWorkspace> {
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
    let area = effective * map.voxel * map.voxel / normal.0[axis].abs().max(NORM_EPSILON);
    Some(PlanarWorkspace {
        normal,
        area,
        pixels: pixels.len(),
    })
}

/// The eigenvector of the smallest eigenvalue of a symmetric 3×3 matrix, and that eigenvalue.
pub(super) fn least_spread_direction(c: &Mat3) -> Option<(Vec3, Real)> {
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
        if big < TINY {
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
