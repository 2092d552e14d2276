//! The convex hull of a point set, by incremental Quickhull: each step
//! adds the point farthest outside one face, replacing the faces it sees
//! with a fan from it to their horizon.

use std::collections::{HashMap, HashSet};
use std::hash::{BuildHasherDefault, Hasher};

use crate::math::{Real, Vec3};

use super::TriangleMesh;

/// Distances below this fraction of the points' extent count as on a plane.
const HULL_RELATIVE_EPSILON: Real = 1e-10;

/// Hashes vertex-index pairs by multiply and rotate: edges are looked up
/// several times per added point, where SipHash's strength is not needed.
#[derive(Default)]
struct EdgeHasher(u64);

impl Hasher for EdgeHasher {
    fn write(&mut self, bytes: &[u8]) {
        // Eight bytes a round: a point's coordinates come as one 24-byte write.
        for chunk in bytes.chunks(8) {
            let mut word = [0u8; 8];
            word[..chunk.len()].copy_from_slice(chunk);
            self.write_u64(u64::from_le_bytes(word));
        }
    }
    fn write_u32(&mut self, x: u32) {
        self.write_u64(u64::from(x));
    }
    fn write_u64(&mut self, x: u64) {
        self.0 = (self.0.rotate_left(26) ^ x).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    }
    fn finish(&self) -> u64 {
        // MurmurHash3's finaliser: every input bit reaches the low bits,
        // which the table indexes by (coordinates rounded to f32 leave the
        // low bits of their f64 patterns zero).
        let h = (self.0 ^ (self.0 >> 33)).wrapping_mul(0xFF51_AFD7_ED55_8CCD);
        h ^ (h >> 33)
    }
}

type EdgeMap = HashMap<(u32, u32), usize, BuildHasherDefault<EdgeHasher>>;

struct Face {
    v: [u32; 3],
    /// The last step that found this face visible.
    seen_at: usize,
    normal: Vec3,
    offset: Real,
    alive: bool,
    /// Points above this face not yet on the hull.
    outside: Vec<u32>,
}

fn face(points: &[Vec3], v: [u32; 3]) -> Face {
    let [a, b, c] = v.map(|i| points[i as usize]);
    let n = (b - a).cross(c - a).normalized().unwrap_or(Vec3::Z);
    Face {
        v,
        normal: n,
        offset: n.dot(a),
        seen_at: usize::MAX,
        alive: true,
        outside: Vec::new(),
    }
}

/// The convex hull of `points` as an outward-facing triangle mesh of the
/// points on it, or `None` when all points lie on one plane (or are not finite).
pub fn convex_hull(points: &[Vec3]) -> Option<TriangleMesh> {
    let triangles = hull_triangles(points)?;
    // Only the points on the hull, renumbered.
    let mut index: HashMap<u32, u32> = HashMap::new();
    let mut hull = TriangleMesh::default();
    for f in triangles {
        let mut t = [0u32; 3];
        for (k, &v) in f.iter().enumerate() {
            t[k] = *index.entry(v).or_insert_with(|| {
                hull.vertices.push(points[v as usize]);
                (hull.vertices.len() - 1) as u32
            });
        }
        hull.triangles.push(t);
    }
    Some(hull)
}

/// The hull's outward-facing triangles as indices into `points`.
pub fn hull_triangles(points: &[Vec3]) -> Option<Vec<[u32; 3]>> {
    if points.len() < 4 || points.iter().any(|p| !p.is_finite()) {
        return None;
    }
    let (lo, hi) = super::bounds_of(points.iter().copied())?;
    let eps = HULL_RELATIVE_EPSILON * (hi - lo).norm().max(Real::MIN_POSITIVE);
    // A first tetrahedron of extreme points.
    let by = |f: &dyn Fn(Vec3) -> Real| -> u32 {
        let (mut best, mut at) = (Real::NEG_INFINITY, 0);
        for (i, &p) in points.iter().enumerate() {
            let x = f(p);
            if x > best {
                (best, at) = (x, i);
            }
        }
        at as u32
    };
    let axis = (0..3)
        .max_by(|&i, &j| (hi[i] - lo[i]).total_cmp(&(hi[j] - lo[j])))
        .unwrap_or(0);
    let i0 = by(&|p| -p[axis]);
    let i1 = by(&|p| p[axis]);
    let (p0, p1) = (points[i0 as usize], points[i1 as usize]);
    let line = (p1 - p0).normalized()?;
    let i2 = by(&|p| (p - p0).cross(line).norm_squared());
    let p2 = points[i2 as usize];
    let plane = line.cross(p2 - p0).normalized()?;
    if (p2 - p0).cross(line).norm() <= eps {
        return None;
    }
    let i3 = by(&|p| (p - p0).dot(plane).abs());
    if (points[i3 as usize] - p0).dot(plane).abs() <= eps {
        return None;
    }
    let inside = (p0 + p1 + p2 + points[i3 as usize]).scale(0.25);
    let mut faces: Vec<Face> = Vec::new();
    // Each directed edge (a → b, in its face's counter-clockwise order) and its face.
    let mut edges = EdgeMap::default();
    let add = |faces: &mut Vec<Face>, edges: &mut EdgeMap, f: Face| {
        let [a, b, c] = f.v;
        for e in [(a, b), (b, c), (c, a)] {
            edges.insert(e, faces.len());
        }
        faces.push(f);
    };
    for v in [[i0, i1, i2], [i0, i1, i3], [i0, i2, i3], [i1, i2, i3]] {
        let mut f = face(points, v);
        if f.normal.dot(inside) > f.offset {
            f = face(points, [v[0], v[2], v[1]]);
        }
        add(&mut faces, &mut edges, f);
    }
    // Each other point goes to the first face it is above (exact duplicates once).
    let seed = [i0, i1, i2, i3];
    let mut distinct: HashSet<[u64; 3], BuildHasherDefault<EdgeHasher>> =
        HashSet::with_capacity_and_hasher(points.len(), Default::default());
    let order: Vec<u32> = (0..points.len() as u32)
        .filter(|&i| distinct.insert(points[i as usize].0.map(Real::to_bits)))
        .collect();
    for &i in &order {
        let p = points[i as usize];
        if seed.iter().any(|&s| points[s as usize] == p) {
            continue;
        }
        if let Some(f) = faces.iter_mut().find(|f| f.normal.dot(p) - f.offset > eps) {
            f.outside.push(i);
        }
    }
    let mut pending: Vec<usize> = (0..faces.len()).collect();
    // Work lists kept across steps, and the point lists of dead faces given
    // to new ones: allocating them afresh was a fifth of the hull's time.
    let (mut visible, mut horizon, mut orphans) = (Vec::new(), Vec::new(), Vec::new());
    let mut spare: Vec<Vec<u32>> = Vec::new();
    // Each step puts one point on the hull for good; the cap only guards
    // against rounding that would make a point reappear.
    let mut steps_left = 2 * order.len() + 16;
    while let Some(k) = pending.pop() {
        if !faces[k].alive || faces[k].outside.is_empty() {
            continue;
        }
        if steps_left == 0 {
            break;
        }
        steps_left -= 1;
        let fk = &faces[k];
        let apex = *fk
            .outside
            .iter()
            .max_by(|&&a, &&b| {
                let d = |i: u32| fk.normal.dot(points[i as usize]);
                d(a).total_cmp(&d(b))
            })
            .unwrap_or(&fk.outside[0]);
        let p = points[apex as usize];
        // The faces the apex sees, grown from face k across edges, so that
        // they form one patch whose border is the horizon.
        let step = steps_left;
        visible.clear();
        visible.push(k);
        faces[k].seen_at = step;
        let mut at = 0;
        while at < visible.len() {
            let [a, b, c] = faces[visible[at]].v;
            at += 1;
            for (x, y) in [(a, b), (b, c), (c, a)] {
                let Some(&g) = edges.get(&(y, x)) else {
                    continue;
                };
                if faces[g].seen_at != step && faces[g].normal.dot(p) - faces[g].offset > eps {
                    faces[g].seen_at = step;
                    visible.push(g);
                }
            }
        }
        horizon.clear();
        orphans.clear();
        for &f in &visible {
            let [a, b, c] = faces[f].v;
            for (x, y) in [(a, b), (b, c), (c, a)] {
                if edges.get(&(y, x)).is_none_or(|&g| faces[g].seen_at != step) {
                    horizon.push((x, y));
                }
            }
        }
        for &f in &visible {
            faces[f].alive = false;
            orphans.append(&mut faces[f].outside);
            spare.push(std::mem::take(&mut faces[f].outside));
            let [a, b, c] = faces[f].v;
            for e in [(a, b), (b, c), (c, a)] {
                if edges.get(&e) == Some(&f) {
                    edges.remove(&e);
                }
            }
        }
        let start = faces.len();
        for &(x, y) in &horizon {
            let mut f = face(points, [x, y, apex]);
            f.outside = spare.pop().unwrap_or_default();
            add(&mut faces, &mut edges, f);
        }
        for &i in &orphans {
            if i == apex {
                continue;
            }
            let q = points[i as usize];
            if let Some(f) = faces[start..]
                .iter_mut()
                .find(|f| f.normal.dot(q) - f.offset > eps)
            {
                f.outside.push(i);
            }
        }
        pending.extend(start..faces.len());
    }
    Some(faces.iter().filter(|f| f.alive).map(|f| f.v).collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::random::Rng;

    /// Closed and convex: every directed edge has its reverse, every point
    /// is under every face, and V − E + F = 2.
    fn check_hull(points: &[Vec3], hull: &TriangleMesh) {
        let mut edges = HashSet::new();
        for t in &hull.triangles {
            for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
                assert!(edges.insert((a, b)), "edge {a}→{b} twice");
            }
        }
        for &(a, b) in &edges {
            assert!(edges.contains(&(b, a)), "edge {a}→{b} has no twin");
        }
        let (v, e, f) = (hull.vertices.len(), edges.len() / 2, hull.triangles.len());
        assert_eq!(v as i64 - e as i64 + f as i64, 2);
        let extent = 1.0;
        for t in 0..hull.triangles.len() {
            let [a, b, c] = hull.corners(t);
            let Some(n) = (b - a).cross(c - a).normalized() else {
                continue;
            };
            for p in points {
                assert!(n.dot(*p - a) <= 1e-9 * extent, "a point is above a face");
            }
        }
    }

    #[test]
    fn random_clouds_are_inside_their_hulls() {
        let mut rng = Rng::new(7);
        for n in [4, 5, 20, 300] {
            let points: Vec<Vec3> = (0..n)
                .map(|_| {
                    Vec3::new(
                        rng.uniform(-0.5, 0.5),
                        rng.uniform(-0.5, 0.5),
                        rng.uniform(-0.5, 0.5),
                    )
                })
                .collect();
            let hull = convex_hull(&points).unwrap();
            check_hull(&points, &hull);
        }
    }

    fn cube_corners() -> Vec<Vec3> {
        (0..8)
            .map(|k| {
                let s = |bit: usize| if k & bit != 0 { 0.5 } else { -0.5 };
                Vec3::new(s(1), s(2), s(4))
            })
            .collect()
    }

    #[test]
    fn a_cube_surface_grid_with_repeats_has_the_cube_as_hull() {
        // Points on a grid over each face of a cube, each three times (as in
        // an STL triangle soup): many coplanar and repeated points.
        let mut points = Vec::new();
        let steps = 6;
        for i in 0..=steps {
            for j in 0..=steps {
                let (u, v) = (
                    i as Real / steps as Real - 0.5,
                    j as Real / steps as Real - 0.5,
                );
                for s in [-0.5, 0.5] {
                    for p in [Vec3::new(s, u, v), Vec3::new(u, s, v), Vec3::new(u, v, s)] {
                        points.extend([p, p, p]);
                    }
                }
            }
        }
        let hull = convex_hull(&points).unwrap();
        check_hull(&points, &hull);
        // The corners, and at most a few points of the edges (a point on an
        // edge stays a vertex when it was added before the edge's ends).
        let on_edge = |v: &Vec3| v.0.iter().filter(|x| (x.abs() - 0.5).abs() < 1e-12).count() >= 2;
        assert!(hull.vertices.iter().all(on_edge), "{:?}", hull.vertices);
        assert!(hull.vertices.len() <= 12, "{:?}", hull.vertices);
        for corner in cube_corners() {
            assert!(hull.vertices.contains(&corner), "{corner:?} missing");
        }
        let volume = super::super::mass_properties(&hull, super::super::InertiaRule::Exact)
            .unwrap()
            .measure;
        assert!((volume - 1.0).abs() < 1e-12, "{volume}");
    }
}
