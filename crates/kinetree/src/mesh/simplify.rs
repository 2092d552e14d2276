//! Fewer triangles for drawing: vertex clustering (Rossignac and Borrel,
//! 1993) with each cluster placed by its error quadric (Lindstrom, 2000).
//! The mesh's box is cut into cubes of one size; the vertices in a cube
//! merge into one, at the point of the cube nearest (in squares) to the
//! planes of the triangles around them, so that flat faces stay flat and
//! edges stay sharp; a triangle whose corners fall in fewer than three cubes
//! disappears, and of triangles with the same three cubes one is kept. Every
//! vertex stays in its cube, so it moves by less than a cube's diagonal. It
//! is what a viewer needs when the graphics run in software, not a remesher:
//! thin parts under a cube's size can collapse.

use std::collections::{HashMap, HashSet};

use super::TriangleMesh;
use crate::linalg::cholesky_solve;
use crate::math::{Real, Vec3};

/// How strongly a cluster's point is pulled to its vertices' mean, against
/// the planes' pull, relative to the planes' mean weight: enough to make a
/// flat or a straight-edged cluster solvable, too little to round edges.
const MEAN_PULL: Real = 1e-6;

/// Halvings of the cube size tried when looking for a triangle budget: the
/// smallest cube is the box's size over 2^16.
const BUDGET_STEPS: usize = 16;

/// The mesh merged in cubes of side `cell` (metres). A cell that is not a
/// positive finite number gives the mesh back as it is. Vertices that no
/// triangle uses are left out.
pub fn clustered(mesh: &TriangleMesh, cell: Real) -> TriangleMesh {
    if !(cell.is_finite() && cell > 0.0) {
        return mesh.clone();
    }
    let Some((lo, _)) = used_bounds(mesh) else {
        return TriangleMesh::default();
    };
    let key = |p: Vec3| -> [i64; 3] {
        // Saturating casts: a non-finite or far vertex lands in an edge cube.
        [0, 1, 2].map(|k| ((p[k] - lo[k]) / cell).floor() as i64)
    };
    let valid = |t: &[u32; 3]| t.iter().all(|&i| (i as usize) < mesh.vertices.len());
    // Each used vertex's cluster, and each cluster's cube and vertices.
    let mut cluster_of = vec![u32::MAX; mesh.vertices.len()];
    let mut index_of_cube: HashMap<[i64; 3], u32> = HashMap::new();
    let mut clusters: Vec<Cluster> = Vec::new();
    for t in mesh.triangles.iter().filter(|t| valid(t)) {
        for &i in t {
            let i = i as usize;
            if cluster_of[i] != u32::MAX {
                continue;
            }
            let cube = key(mesh.vertices[i]);
            let next = clusters.len() as u32;
            let c = *index_of_cube.entry(cube).or_insert(next);
            if c == next {
                clusters.push(Cluster::new(cube));
            }
            clusters[c as usize].add_vertex(mesh.vertices[i]);
            cluster_of[i] = c;
        }
    }
    // The planes of the triangles around each cluster; the triangles kept.
    let mut triangles = Vec::new();
    let mut seen: HashSet<[u32; 3]> = HashSet::new();
    for t in mesh.triangles.iter().filter(|t| valid(t)) {
        let [a, b, c] = t.map(|i| mesh.vertices[i as usize]);
        let normal = (b - a).cross(c - a);
        let area = 0.5 * normal.norm();
        if let Some(n) = normal.normalized().filter(|_| area.is_finite()) {
            for &i in t {
                clusters[cluster_of[i as usize] as usize].add_plane(n, n.dot(a), area);
            }
        }
        let corners = t.map(|i| cluster_of[i as usize]);
        let [x, y, z] = corners;
        if x == y || y == z || x == z {
            continue;
        }
        let mut sorted = corners;
        sorted.sort_unstable();
        if seen.insert(sorted) {
            triangles.push(corners);
        }
    }
    let vertices = clusters.iter().map(|c| c.point(lo, cell)).collect();
    TriangleMesh {
        vertices,
        triangles,
    }
}

/// The vertices merged in one cube and the planes around them: the
/// quadric `Σ w (n·x − d)²` as its matrix `Σ w n nᵀ`, vector `Σ w d n`.
struct Cluster {
    cube: [i64; 3],
    sum: Vec3,
    count: Real,
    a: [Real; 9],
    b: Vec3,
    weight: Real,
}

impl Cluster {
    fn new(cube: [i64; 3]) -> Cluster {
        Cluster {
            cube,
            sum: Vec3::ZERO,
            count: 0.0,
            a: [0.0; 9],
            b: Vec3::ZERO,
            weight: 0.0,
        }
    }

    fn add_vertex(&mut self, p: Vec3) {
        self.sum += p;
        self.count += 1.0;
    }

    fn add_plane(&mut self, n: Vec3, d: Real, w: Real) {
        for r in 0..3 {
            for c in 0..3 {
                self.a[3 * r + c] += w * n[r] * n[c];
            }
        }
        self.b += n.scale(w * d);
        self.weight += w;
    }

    /// The quadric's least point, pulled a little to the mean, kept in the cube.
    fn point(&self, lo: Vec3, cell: Real) -> Vec3 {
        let mean = self.sum.scale(1.0 / self.count.max(1.0));
        if !(self.weight > 0.0 && self.weight.is_finite()) {
            return mean;
        }
        // Divided by the weight, so that tiny meshes solve as well as large ones.
        let unit = 1.0 / self.weight;
        let mut a = self.a.map(|x| x * unit);
        let mut b = [0, 1, 2].map(|k| self.b[k] * unit + MEAN_PULL * mean[k]);
        for k in 0..3 {
            a[4 * k] += MEAN_PULL;
        }
        if !cholesky_solve(&mut a, 3, &mut b) || b.iter().any(|x| !x.is_finite()) {
            return mean;
        }
        // The cube's own box (the mean is in it, so it is never empty).
        Vec3(std::array::from_fn(|k| {
            let low = lo[k] + self.cube[k] as Real * cell;
            b[k].clamp(low.min(mean[k]), (low + cell).max(mean[k]))
        }))
    }
}

/// The mesh with at most `max_triangles` triangles: clustered in the
/// smallest cubes (within a factor of 2^(1/4)) that bring it under the
/// budget. A mesh already under it comes back as it is; a budget that even
/// one cube the size of the mesh cannot meet gives that coarsest mesh.
pub fn simplified(mesh: &TriangleMesh, max_triangles: usize) -> TriangleMesh {
    if mesh.triangles.len() <= max_triangles {
        return mesh.clone();
    }
    let Some((lo, hi)) = used_bounds(mesh) else {
        return TriangleMesh::default();
    };
    let size = (0..3).map(|k| hi[k] - lo[k]).fold(0.0, Real::max);
    if !(size.is_finite() && size > 0.0) {
        return clustered(mesh, 1.0);
    }
    // Bisection on the cube size's logarithm: `fine` is over the budget,
    // `coarse` within it (or the coarsest there is).
    let (mut fine, mut coarse) = (size / (1u64 << BUDGET_STEPS) as Real, size);
    let mut best = clustered(mesh, coarse);
    for _ in 0..BUDGET_STEPS * 4 {
        if coarse / fine < (2.0 as Real).powf(0.25) {
            break;
        }
        let mid = (fine * coarse).sqrt();
        let m = clustered(mesh, mid);
        if m.triangles.len() <= max_triangles {
            coarse = mid;
            best = m;
        } else {
            fine = mid;
        }
    }
    best
}

/// The box of the vertices that triangles use.
fn used_bounds(mesh: &TriangleMesh) -> Option<(Vec3, Vec3)> {
    let mut used = mesh
        .triangles
        .iter()
        .flatten()
        .filter_map(|&i| mesh.vertices.get(i as usize))
        .filter(|p| p.0.iter().all(|x| x.is_finite()));
    let first = *used.next()?;
    Some(used.fold((first, first), |(lo, hi), p| {
        (
            Vec3::new(lo[0].min(p[0]), lo[1].min(p[1]), lo[2].min(p[2])),
            Vec3::new(hi[0].max(p[0]), hi[1].max(p[1]), hi[2].max(p[2])),
        )
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collision::Shape;

    /// A sphere of radius 1 as a UV grid of `n` rings and `2n` segments.
    fn sphere(n: usize) -> TriangleMesh {
        let mut vertices = Vec::new();
        for i in 0..=n {
            let theta = std::f64::consts::PI * i as f64 / n as f64;
            for j in 0..2 * n {
                let phi = std::f64::consts::PI * j as f64 / n as f64;
                vertices.push(Vec3::new(
                    theta.sin() * phi.cos(),
                    theta.sin() * phi.sin(),
                    theta.cos(),
                ));
            }
        }
        let at = |i: usize, j: usize| (i * 2 * n + j % (2 * n)) as u32;
        let mut triangles = Vec::new();
        for i in 0..n {
            for j in 0..2 * n {
                triangles.push([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
                triangles.push([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
            }
        }
        TriangleMesh {
            vertices,
            triangles,
        }
    }

    fn area(m: &TriangleMesh) -> f64 {
        (0..m.triangles.len())
            .map(|t| {
                let [a, b, c] = m.corners(t);
                0.5 * (b - a).cross(c - a).norm()
            })
            .sum()
    }

    #[test]
    fn a_fine_sphere_keeps_its_shape_under_a_budget() {
        let fine = sphere(120);
        assert_eq!(fine.triangles.len(), 57_600);
        for budget in [20_000, 5_000, 1_000] {
            let m = simplified(&fine, budget);
            assert!(
                m.triangles.len() <= budget,
                "{budget}: {}",
                m.triangles.len()
            );
            // Not far under it either: the cube size is bisected to 2^(1/4).
            assert!(
                m.triangles.len() > budget / 3,
                "{budget}: {}",
                m.triangles.len()
            );
            // Every vertex near the unit sphere, the area near 4π.
            for v in &m.vertices {
                assert!((v.norm() - 1.0).abs() < 0.1, "{budget}: |v| = {}", v.norm());
            }
            let a = area(&m);
            assert!(
                (a / (4.0 * std::f64::consts::PI) - 1.0).abs() < 0.06,
                "{budget}: {a}"
            );
            // Outward still: the signed volume near that of the ball.
            let volume: f64 = (0..m.triangles.len())
                .map(|t| {
                    let [a, b, c] = m.corners(t);
                    a.dot(b.cross(c)) / 6.0
                })
                .sum();
            let ball = Shape::Sphere { radius: 1.0 }.volume();
            assert!((volume / ball - 1.0).abs() < 0.1, "{budget}: {volume}");
        }
    }

    /// A unit cube about the origin, each face an `n × n` grid of quads.
    fn tessellated_cube(n: usize) -> TriangleMesh {
        let mut m = TriangleMesh::default();
        for axis in 0..3 {
            for side in [-0.5, 0.5] {
                let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
                let base = m.vertices.len() as u32;
                for i in 0..=n {
                    for j in 0..=n {
                        let mut p = [0.0; 3];
                        p[axis] = side;
                        p[u] = i as f64 / n as f64 - 0.5;
                        p[v] = j as f64 / n as f64 - 0.5;
                        m.vertices.push(Vec3(p));
                    }
                }
                let at = |i: usize, j: usize| base + (i * (n + 1) + j) as u32;
                for i in 0..n {
                    for j in 0..n {
                        let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
                        if side > 0.0 {
                            m.triangles.extend([[a, b, c], [a, c, d]]);
                        } else {
                            m.triangles.extend([[a, c, b], [a, d, c]]);
                        }
                    }
                }
            }
        }
        m
    }

    #[test]
    fn flat_faces_stay_flat_and_corners_sharp() {
        let fine = tessellated_cube(30);
        let m = simplified(&fine, 600);
        assert!(m.triangles.len() <= 600 && m.triangles.len() > 100);
        // Every vertex on the cube's surface (the planes' pull), not inside it.
        for v in &m.vertices {
            let surface = v.0.iter().fold(0.0f64, |a, x| a.max(x.abs()));
            assert!((surface - 0.5).abs() < 1e-6, "{v:?}");
        }
        // The eight corners are still there.
        for corner in 0..8 {
            let c = Vec3(std::array::from_fn(|k| {
                if corner >> k & 1 == 1 {
                    0.5
                } else {
                    -0.5
                }
            }));
            let nearest = m
                .vertices
                .iter()
                .map(|p| (*p - c).norm())
                .fold(f64::INFINITY, f64::min);
            assert!(nearest < 1e-6, "corner {c:?}: {nearest}");
        }
    }

    #[test]
    fn vertices_move_less_than_a_cube_diagonal() {
        let fine = sphere(40);
        let cell = 0.05;
        let m = clustered(&fine, cell);
        assert!(m.triangles.len() < fine.triangles.len());
        for v in &m.vertices {
            let nearest = fine
                .vertices
                .iter()
                .map(|p| (*p - *v).norm())
                .fold(f64::INFINITY, f64::min);
            assert!(nearest <= cell * 3f64.sqrt(), "{nearest}");
        }
        for t in &m.triangles {
            assert!(t[0] != t[1] && t[1] != t[2] && t[0] != t[2]);
            assert!(t.iter().all(|&i| (i as usize) < m.vertices.len()));
        }
    }

    #[test]
    fn meshes_under_the_budget_and_odd_inputs_come_back_unharmed() {
        let fine = sphere(10);
        assert_eq!(simplified(&fine, fine.triangles.len()), fine);
        assert_eq!(clustered(&fine, f64::NAN), fine);
        assert_eq!(clustered(&fine, -1.0), fine);
        assert_eq!(
            simplified(&TriangleMesh::default(), 0),
            TriangleMesh::default()
        );
        // Bad indices are skipped, non-finite vertices do not panic.
        let odd = TriangleMesh {
            vertices: vec![Vec3::ZERO, Vec3::X, Vec3::new(f64::NAN, 0.0, 1.0)],
            triangles: vec![[0, 1, 2], [0, 1, 7]],
        };
        let m = simplified(&odd, 0);
        assert!(m.triangles.len() <= 1);
        // A budget of one for a sphere: the coarsest mesh there is.
        assert!(simplified(&fine, 1).triangles.len() < 10);
    }
}
