//! Convex hulls as collision shapes: a mesh collides as the hull of its
//! vertices, as in MuJoCo. The hull keeps its vertices (for contacts of
//! its corners against other shapes) and its faces (for the signed
//! distance of a point to it).

use crate::math::{Mat3, Real, Vec3};
use crate::mesh::{convex_hull, mass_properties, InertiaRule, TriangleMesh};
use crate::spatial::Inertia;

/// Faces whose normal is shorter than this (degenerate slivers) carry no plane.
const DEGENERATE_FACE_AREA: Real = 1e-18;

/// A convex polytope in its shape frame (m).
#[derive(Clone, Debug, PartialEq)]
pub struct ConvexHull {
    /// The hull's corners.
    pub vertices: Vec<Vec3>,
    /// Its outward-facing triangles, as indices into `vertices`.
    pub triangles: Vec<[u32; 3]>,
    /// Each triangle's plane: outward unit normal and `normal · x` on it.
    planes: Vec<(Vec3, Real)>,
    /// The farthest vertex from the origin.
    radius: Real,
    /// The bounds of the vertices.
    lo: Vec3,
    hi: Vec3,
    /// Each vertex's neighbours along the hull's edges, for support points
    /// found by climbing instead of by a scan of every vertex.
    neighbours: Vec<Vec<u32>>,
}

/// Below this many vertices a scan finds support points faster than a climb.
const CLIMB_FROM_VERTICES: usize = 32;

impl ConvexHull {
    /// The hull of `points`, or `None` when they span no volume (fewer than
    /// four, all on one plane, or not finite).
    pub fn new(points: &[Vec3]) -> Option<ConvexHull> {
        let TriangleMesh {
            vertices,
            triangles,
        } = convex_hull(points)?;
        let planes = triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| vertices[i as usize]);
                let n = (b - a).cross(c - a);
                if n.norm_squared() <= DEGENERATE_FACE_AREA * DEGENERATE_FACE_AREA {
                    // Kept, but never the nearest plane.
                    (Vec3::ZERO, Real::INFINITY)
                } else {
                    let n = n.scale(1.0 / n.norm());
                    (n, n.dot(a))
                }
            })
            .collect();
        let radius = vertices.iter().map(|v| v.norm()).fold(0.0, Real::max);
        let (lo, hi) = crate::mesh::bounds_of(vertices.iter().copied())?;
        let mut neighbours = vec![Vec::new(); vertices.len()];
        for t in &triangles {
            for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
                // Each edge appears in both directions: record it once per end.
                neighbours[a as usize].push(b);
            }
        }
        Some(ConvexHull {
            vertices,
            triangles,
            planes,
            radius,
            lo,
            hi,
            neighbours,
        })
    }

    /// The radius of a sphere about the shape frame's origin that contains the hull.
    pub fn bounding_radius(&self) -> Real {
        self.radius
    }

    /// The hull as a triangle mesh.
    pub fn mesh(&self) -> TriangleMesh {
        TriangleMesh {
            vertices: self.vertices.clone(),
            triangles: self.triangles.clone(),
        }
    }

    /// Volume (m³).
    pub fn volume(&self) -> Real {
        mass_properties(&self.mesh(), InertiaRule::Exact).map_or(0.0, |m| m.measure)
    }

    /// The inertia of the solid hull of uniform `density` (kg/m³), in the shape frame.
    pub fn inertia(&self, density: Real) -> Inertia {
        let Ok(m) = mass_properties(&self.mesh(), InertiaRule::Exact) else {
            return Inertia::ZERO;
        };
        let d = m.moments.scale(density);
        let principal = Mat3([[d[0], 0.0, 0.0], [0.0, d[1], 0.0], [0.0, 0.0, d[2]]]);
        Inertia::new(
            density * m.measure,
            m.center,
            principal.rotate_symmetric(&m.axes),
        )
    }

    /// The signed distance from the hull to `p` (shape frame; negative
    /// inside), the outward unit direction from the hull's nearest point
    /// to `p` (the nearest face's normal inside), and that nearest point.
    pub fn distance(&self, p: Vec3) -> (Real, Vec3, Vec3) {
        self.distance_within(p, Real::INFINITY)
            .unwrap_or((Real::INFINITY, Vec3::Z, p))
    }

    /// As [`ConvexHull::distance`], or `None` as soon as `p` is seen to be
    /// farther than `reach` from the hull (most points, cheaply: a face
    /// plane's distance never exceeds the true distance).
    pub fn distance_within(&self, p: Vec3, reach: Real) -> Option<(Real, Vec3, Vec3)> {
        let outside = (0..3).any(|k| p[k] < self.lo[k] - reach || p[k] > self.hi[k] + reach);
        if outside {
            return None;
        }
        let (mut deepest, mut face) = (Real::NEG_INFINITY, 0);
        for (k, &(n, offset)) in self.planes.iter().enumerate() {
            let s = n.dot(p) - offset;
            if s > reach {
                return None;
            }
            if s > deepest && offset.is_finite() {
                deepest = s;
                face = k;
            }
        }
        if deepest <= 0.0 {
            let n = self.planes[face].0;
            return Some((deepest, n, p - n.scale(deepest)));
        }
        // Outside: the nearest point lies on a face whose plane `p` is
        // above, and no nearer than that plane: start from the farthest
        // plane's face and skip faces whose plane is already too far.
        let triangle_distance = |k: usize| {
            let [a, b, c] = self.triangles[k].map(|i| self.vertices[i as usize]);
            let q = closest_on_triangle(p, a, b, c);
            let d = (p - q).norm();
            let dir = if d > 0.0 {
                (p - q).scale(1.0 / d)
            } else {
                self.planes[k].0
            };
            (d, dir, q)
        };
        let mut best = triangle_distance(face);
        for (k, &(n, offset)) in self.planes.iter().enumerate() {
            let s = n.dot(p) - offset;
            if k == face || !offset.is_finite() || s <= 0.0 || s >= best.0 {
                continue;
            }
            let candidate = triangle_distance(k);
            if candidate.0 < best.0 {
                best = candidate;
            }
        }
        (best.0 <= reach).then_some(best)
    }
}

impl ConvexHull {
    /// The vertex farthest along `d`.
    pub fn support(&self, d: Vec3) -> Vec3 {
        self.vertices[self.support_from(d, 0) as usize]
    }

    /// The index of the vertex farthest along `d`, climbing the hull's
    /// edges from vertex `start` (a linear function has no other local
    /// maximum on a convex polytope).
    fn support_from(&self, d: Vec3, start: u32) -> u32 {
        if self.vertices.len() < CLIMB_FROM_VERTICES {
            let mut best = (Real::NEG_INFINITY, 0);
            for (k, v) in self.vertices.iter().enumerate() {
                let s = v.dot(d);
                if s > best.0 {
                    best = (s, k as u32);
                }
            }
            return best.1;
        }
        let mut at = start.min(self.vertices.len() as u32 - 1);
        let mut value = self.vertices[at as usize].dot(d);
        loop {
            let mut moved = false;
            for &n in &self.neighbours[at as usize] {
                let s = self.vertices[n as usize].dot(d);
                if s > value {
                    (at, value, moved) = (n, s, true);
                }
            }
            if !moved {
                return at;
            }
        }
    }

    /// The distance from the hull to segment `p q` (shape frame; a point
    /// when `p == q`), with the nearest points (on the hull, on the
    /// segment), by GJK on the support points of hull minus segment; `None`
    /// when it is farther than `reach`, a distance of 0 when the segment
    /// touches or crosses the hull (then the signed distance is the tool).
    pub fn segment_distance(&self, p: Vec3, q: Vec3, reach: Real) -> Option<(Real, Vec3, Vec3)> {
        let far_end = |d: Vec3| if p.dot(d) >= q.dot(d) { p } else { q };
        self.gap(&far_end, p, self.radius + (p - q).norm() + p.norm(), reach)
    }

    /// As [`ConvexHull::segment_distance`] for any convex shape given by its
    /// support function (`other(d)`: its point farthest along `d`, in this
    /// hull's frame), one of its points, and a length of the scene's size.
    pub fn gap(
        &self,
        other: &dyn Fn(Vec3) -> Vec3,
        inside_other: Vec3,
        size: Real,
        reach: Real,
    ) -> Option<(Real, Vec3, Vec3)> {
        // Simplex points: hull point minus other point, and both witnesses.
        let mut simplex: [(Vec3, Vec3, Vec3); 4] = [(Vec3::ZERO, Vec3::ZERO, Vec3::ZERO); 4];
        let last = std::cell::Cell::new(0u32);
        let support = |d: Vec3| {
            let k = self.support_from(-d, last.get());
            last.set(k);
            let a = self.vertices[k as usize];
            let b = other(d);
            (a - b, a, b)
        };
        let p = inside_other;
        simplex[0] = support(self.vertices[0] - p);
        let mut n = 1;
        let mut closest = simplex[0].0;
        let scale = size;
        for _ in 0..GJK_ITERATIONS {
            let d2 = closest.norm_squared();
            if d2 <= (GJK_TOLERANCE * scale).powi(2) {
                return Some((0.0, p, p));
            }
            // The next support point toward the origin.
            let w = support(closest);
            // Lower bound on the distance: no contact within reach.
            let lower = w.0.dot(closest) / d2.sqrt();
            if lower > reach {
                return None;
            }
            if d2 - w.0.dot(closest) <= GJK_TOLERANCE * d2 {
                break;
            }
            simplex[n] = w;
            n += 1;
            let (point, kept) = nearest_on_simplex(&simplex[..n]);
            closest = point;
            let mut m = 0;
            for k in 0..n {
                if kept[k] {
                    simplex[m] = simplex[k];
                    m += 1;
                }
            }
            n = m;
            if n == 4 {
                // The origin is inside: the shapes overlap.
                return Some((0.0, p, p));
            }
        }
        let distance = closest.norm();
        if distance > reach {
            return None;
        }
        // Witnesses: the same barycentric weights on each side.
        let weights = barycentric(&simplex[..n], closest);
        let (mut on_hull, mut on_segment) = (Vec3::ZERO, Vec3::ZERO);
        for k in 0..n {
            on_hull += simplex[k].1.scale(weights[k]);
            on_segment += simplex[k].2.scale(weights[k]);
        }
        Some((distance, on_hull, on_segment))
    }
}

/// GJK stops after this many support points (it converges in a handful).
const GJK_ITERATIONS: usize = 32;
/// Relative progress (and distance, for a touching pair) at which GJK stops.
const GJK_TOLERANCE: Real = 1e-10;

/// The point of the hull of `simplex` (1 to 4 points) nearest the origin,
/// and which points span the feature it lies on (all four: inside).
fn nearest_on_simplex(simplex: &[(Vec3, Vec3, Vec3)]) -> (Vec3, [bool; 4]) {
    let n = simplex.len();
    let pt = |k: usize| simplex[k].0;
    let mut best = (pt(0).norm_squared(), pt(0), [true, false, false, false]);
    let mut consider = |x: Vec3, kept: [bool; 4]| {
        let d = x.norm_squared();
        if d < best.0 {
            best = (d, x, kept);
        }
    };
    let flag = |ks: &[usize]| {
        let mut f = [false; 4];
        for &k in ks {
            f[k] = true;
        }
        f
    };
    for i in 0..n {
        consider(pt(i), flag(&[i]));
        for j in i + 1..n {
            let (a, b) = (pt(i), pt(j));
            let ab = b - a;
            let t = if ab.norm_squared() > 0.0 {
                (-a.dot(ab) / ab.norm_squared()).clamp(0.0, 1.0)
            } else {
                0.0
            };
            if t > 0.0 && t < 1.0 {
                consider(a + ab.scale(t), flag(&[i, j]));
            }
            for k in j + 1..n {
                let x = closest_on_triangle(Vec3::ZERO, a, b, pt(k));
                let w = barycentric(&[simplex[i], simplex[j], simplex[k]], x);
                if w.iter().take(3).all(|&c| c > 0.0) {
                    consider(x, flag(&[i, j, k]));
                }
            }
        }
    }
    if n == 4 {
        // Inside the tetrahedron: the origin is on the same side of each face as the opposite corner.
        let faces = [[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]];
        let inside = (0..4).all(|skip| {
            let f = faces[skip];
            let normal = (pt(f[1]) - pt(f[0])).cross(pt(f[2]) - pt(f[0]));
            let side = |x: Vec3| normal.dot(x - pt(f[0]));
            side(pt(skip)) * side(Vec3::ZERO) >= 0.0
        });
        if inside {
            return (Vec3::ZERO, [true; 4]);
        }
    }
    (best.1, best.2)
}

/// Barycentric weights of `x` (on the feature) in the points of `simplex`
/// (1 to 3 of them); unused entries are 0.
fn barycentric(simplex: &[(Vec3, Vec3, Vec3)], x: Vec3) -> [Real; 4] {
    let mut w = [0.0; 4];
    match simplex.len() {
        1 => w[0] = 1.0,
        2 => {
            let (a, b) = (simplex[0].0, simplex[1].0);
            let ab = b - a;
            let t = if ab.norm_squared() > 0.0 {
                ((x - a).dot(ab) / ab.norm_squared()).clamp(0.0, 1.0)
            } else {
                0.0
            };
            w[0] = 1.0 - t;
            w[1] = t;
        }
        _ => {
            let (a, b, c) = (simplex[0].0, simplex[1].0, simplex[2].0);
            let (v0, v1, v2) = (b - a, c - a, x - a);
            let (d00, d01, d11) = (v0.dot(v0), v0.dot(v1), v1.dot(v1));
            let (d20, d21) = (v2.dot(v0), v2.dot(v1));
            let denom = d00 * d11 - d01 * d01;
            if denom.abs() > Real::MIN_POSITIVE {
                let v = (d11 * d20 - d01 * d21) / denom;
                let u = (d00 * d21 - d01 * d20) / denom;
                w[0] = 1.0 - v - u;
                w[1] = v;
                w[2] = u;
            } else {
                w[0] = 1.0;
            }
        }
    }
    w
}

/// The point of triangle `abc` nearest `p` (Ericson, Real-Time Collision
/// Detection, 5.1.5), by the Voronoi region of `p`.
fn closest_on_triangle(p: Vec3, a: Vec3, b: Vec3, c: Vec3) -> Vec3 {
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(ap), ac.dot(ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(bp), ac.dot(bp));
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return a + ab.scale(d1 / (d1 - d3));
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(cp), ac.dot(cp));
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return a + ac.scale(d2 / (d2 - d6));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        return b + (c - b).scale((d4 - d3) / ((d4 - d3) + (d5 - d6)));
    }
    let denom = va + vb + vc;
    if denom.abs() <= Real::MIN_POSITIVE {
        return a;
    }
    a + ab.scale(vb / denom) + ac.scale(vc / denom)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cube(h: Real) -> ConvexHull {
        let mut pts = Vec::new();
        for k in 0..8 {
            let s = |bit: usize| if k & bit != 0 { h } else { -h };
            pts.push(Vec3::new(s(1), s(2), s(4)));
        }
        // An inner point that must not become a corner.
        pts.push(Vec3::new(0.1 * h, 0.0, 0.0));
        ConvexHull::new(&pts).unwrap()
    }

    #[test]
    fn a_cube_hull_has_eight_corners_and_its_volume() {
        let c = cube(0.5);
        assert_eq!(c.vertices.len(), 8);
        assert_eq!(c.triangles.len(), 12);
        assert!((c.volume() - 1.0).abs() < 1e-12);
        assert!((c.bounding_radius() - 0.75f64.sqrt()).abs() < 1e-12);
        let i = c.inertia(2.0);
        assert!((i.mass - 2.0).abs() < 1e-12);
        let box_moment = 2.0 * (0.25 + 0.25) / 3.0;
        for k in 0..3 {
            assert!((i.inertia_com.0[k][k] - box_moment).abs() < 1e-12);
        }
    }

    #[test]
    fn distances_inside_outside_and_at_an_edge() {
        let c = cube(0.5);
        let (s, n, q) = c.distance(Vec3::new(0.0, 0.0, 0.3));
        assert!((s + 0.2).abs() < 1e-12 && (n - Vec3::Z).norm() < 1e-12);
        assert!((q - Vec3::new(0.0, 0.0, 0.5)).norm() < 1e-12);
        let (s, n, _) = c.distance(Vec3::new(0.0, 0.0, 0.8));
        assert!((s - 0.3).abs() < 1e-12 && (n - Vec3::Z).norm() < 1e-12);
        // Beyond an edge the distance is to the edge, not to either face's plane.
        let (s, n, q) = c.distance(Vec3::new(0.8, 0.0, 0.8));
        assert!((s - 0.3 * 2f64.sqrt()).abs() < 1e-12, "{s}");
        assert!((n - Vec3::new(1.0, 0.0, 1.0).scale(0.5f64.sqrt())).norm() < 1e-12);
        assert!((q - Vec3::new(0.5, 0.0, 0.5)).norm() < 1e-12);
        // Beyond a corner, to the corner.
        let (s, _, q) = c.distance(Vec3::new(1.5, 1.5, 1.5));
        assert!((s - 3f64.sqrt()).abs() < 1e-12);
        assert!((q - Vec3::new(0.5, 0.5, 0.5)).norm() < 1e-12);
    }

    #[test]
    fn flat_or_too_few_points_have_no_hull() {
        let flat: Vec<Vec3> = (0..10)
            .map(|k| Vec3::new(k as Real, (k * k) as Real, 0.0))
            .collect();
        assert!(ConvexHull::new(&flat).is_none());
        assert!(ConvexHull::new(&flat[..3]).is_none());
        assert!(ConvexHull::new(&[Vec3::new(Real::NAN, 0.0, 0.0); 5]).is_none());
    }
}
