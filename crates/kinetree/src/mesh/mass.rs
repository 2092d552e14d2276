//! A mesh's volume, centre of mass and principal inertia, computed as
//! MuJoCo's compiler computes them, so that models read from MJCF weigh
//! what they weigh in MuJoCo.
//!
//! Each triangle and a reference point span a tetrahedron (a triangle of
//! the surface for `Shell`); volumes and second moments are summed over
//! them. The reference point is the area-weighted centroid of the faces
//! for the volume and centre, then the centre itself for the inertia,
//! whose tetrahedra also give the volume reported.

use std::fmt;

use crate::math::{symmetric_eigen, Mat3, Real, Vec3};

use super::TriangleMesh;

/// Areas, volumes and lengths below this count as zero (MuJoCo's `mjMINVAL`).
const MIN_VALUE: Real = 1e-15;
/// How far principal moments may break `A + B ≥ C` (relative, absolute):
/// MuJoCo's own allowance for rounding.
const TRIANGLE_INEQUALITY_RTOL: Real = 1e-6;
const TRIANGLE_INEQUALITY_ATOL: Real = 1e-9;

/// How a mesh's mass is spread (MJCF's `<mesh inertia=…>`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InertiaRule {
    /// Every tetrahedron counts positive, whatever the triangle's
    /// orientation: right for convex meshes, more volume than there is
    /// for others (MuJoCo's default).
    Legacy,
    /// Signed tetrahedra over the mesh's convex hull.
    Convex,
    /// Signed tetrahedra over the mesh itself: exact for a closed,
    /// consistently oriented surface, which is checked.
    Exact,
    /// The mass on the surface, uniformly per area.
    Shell,
}

impl InertiaRule {
    /// The rule named as in MJCF (`legacy`, `convex`, `exact`, `shell`).
    pub fn from_name(name: &str) -> Option<InertiaRule> {
        Some(match name {
            "legacy" => InertiaRule::Legacy,
            "convex" => InertiaRule::Convex,
            "exact" => InertiaRule::Exact,
            "shell" => InertiaRule::Shell,
            _ => return None,
        })
    }
}

/// A mesh's mass properties per unit density, and its principal frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeshMass {
    /// Volume (m³), or area (m²) for [`InertiaRule::Shell`].
    pub measure: Real,
    /// Centre of mass in the mesh's frame (m).
    pub center: Vec3,
    /// Principal axes (columns) in the mesh's frame, right-handed.
    pub axes: Mat3,
    /// Principal moments per unit density, decreasing.
    pub moments: Vec3,
    /// Half sizes of the box of uniform density with the same measure and
    /// moments (MuJoCo's "equivalent inertia box"), along the axes.
    pub box_half: Vec3,
    /// Bounds of the vertices in the principal frame (centre at the origin).
    pub principal_bounds: (Vec3, Vec3),
}

impl MeshMass {
    /// The principal frame in the mesh's frame: rotation and origin.
    pub fn frame(&self) -> (Mat3, Vec3) {
        (self.axes, self.center)
    }

    /// Principal moments of inertia (kg·m²) of `mass` spread over the mesh,
    /// through the equivalent box as MuJoCo computes them.
    pub fn principal_inertia(&self, mass: Real) -> Vec3 {
        let b = self.box_half;
        Vec3::new(
            mass * (b[1] * b[1] + b[2] * b[2]) / 3.0,
            mass * (b[0] * b[0] + b[2] * b[2]) / 3.0,
            mass * (b[0] * b[0] + b[1] * b[1]) / 3.0,
        )
    }
}

/// Why a mesh has no mass properties.
#[derive(Clone, Debug, PartialEq)]
pub enum MeshMassError {
    /// No triangle, or all of them degenerate.
    SurfaceTooSmall,
    /// The signed volume is negative: triangles face inward.
    NegativeVolume,
    /// The volume is (near) zero, e.g. a flat mesh: use the shell rule.
    VolumeTooSmall,
    /// Two triangles run along the same edge in the same direction
    /// (1-based vertex numbers, as MuJoCo reports them).
    InconsistentOrientation(u32, u32),
    /// The principal moments break `A + B ≥ C` or are not positive.
    InvalidMoments(Vec3),
    /// The convex hull could not be built (all points on a plane).
    NoHull,
}

impl fmt::Display for MeshMassError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MeshMassError::SurfaceTooSmall => f.write_str("mesh surface area is too small"),
            MeshMassError::NegativeVolume => {
                f.write_str("mesh volume is negative (triangles face inward)")
            }
            MeshMassError::VolumeTooSmall => {
                f.write_str("mesh volume is too small (a flat mesh? use inertia=\"shell\")")
            }
            MeshMassError::InconsistentOrientation(a, b) => write!(
                f,
                "faces have inconsistent orientation (see the faces with vertices {a} and {b}); inertia=\"exact\" needs a closed, consistently oriented mesh"
            ),
            MeshMassError::InvalidMoments(m) => write!(
                f,
                "principal moments {:?} are not those of a solid (need positive A + B ≥ C)",
                m.0
            ),
            MeshMassError::NoHull => f.write_str("the mesh has no convex hull (all its vertices lie on a plane)"),
        }
    }
}

impl std::error::Error for MeshMassError {}

/// Area, unit normal and centre of a triangle (area 0 and no normal when degenerate).
fn triangle(a: Vec3, b: Vec3, c: Vec3) -> (Real, Vec3, Vec3) {
    let center = (a + b + c).scale(1.0 / 3.0);
    let n = (b - a).cross(c - a);
    let len = n.norm();
    if len < MIN_VALUE {
        return (0.0, Vec3::ZERO, center);
    }
    (0.5 * len, n.scale(1.0 / len), center)
}

/// The mass properties of `mesh` under `rule`.
pub fn mass_properties(mesh: &TriangleMesh, rule: InertiaRule) -> Result<MeshMass, MeshMassError> {
    let hull;
    let faces: &TriangleMesh = if rule == InertiaRule::Convex {
        hull = super::convex_hull(&mesh.vertices).ok_or(MeshMassError::NoHull)?;
        &hull
    } else {
        mesh
    };
    if rule == InertiaRule::Exact {
        check_orientation(mesh)?;
    }
    // Area-weighted centroid of the faces (of the mesh itself, as MuJoCo does).
    let (mut area, mut face_center) = (0.0, Vec3::ZERO);
    for t in 0..mesh.triangles.len() {
        let [a, b, c] = mesh.corners(t);
        let (s, _, center) = triangle(a, b, c);
        face_center += center.scale(s);
        area += s;
    }
    if area.is_nan() || area < MIN_VALUE {
        return Err(MeshMassError::SurfaceTooSmall);
    }
    face_center = face_center.scale(1.0 / area);
    // Centre of mass: of pyramids from the face centroid (of the surface for shells).
    let (mut measure, mut weighted) = (0.0, Vec3::ZERO);
    for t in 0..faces.triangles.len() {
        let [a, b, c] = faces.corners(t);
        let (s, normal, center) = triangle(a, b, c);
        let w = match rule {
            InertiaRule::Shell => s,
            InertiaRule::Legacy => ((center - face_center).dot(normal) * s / 3.0).abs(),
            _ => (center - face_center).dot(normal) * s / 3.0,
        };
        measure += w;
        weighted += (center.scale(0.75) + face_center.scale(0.25)).scale(w);
    }
    if rule != InertiaRule::Shell && measure < MIN_VALUE {
        return Err(if measure < 0.0 {
            MeshMassError::NegativeVolume
        } else {
            MeshMassError::VolumeTooSmall
        });
    }
    if rule == InertiaRule::Shell && measure < MIN_VALUE {
        return Err(MeshMassError::SurfaceTooSmall);
    }
    let center = weighted.scale(1.0 / measure);
    // Second moments about the centre; the tetrahedra from it give the measure.
    let mut p = [0.0; 6];
    let pairs = [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)];
    let divisor = if rule == InertiaRule::Shell {
        12.0
    } else {
        20.0
    };
    let mut measure = 0.0;
    for t in 0..faces.triangles.len() {
        let [d, e, f] = faces.corners(t).map(|v| v - center);
        let (s, normal, c) = triangle(d, e, f);
        let w = match rule {
            InertiaRule::Shell => s,
            InertiaRule::Legacy => (c.dot(normal) * s / 3.0).abs(),
            _ => c.dot(normal) * s / 3.0,
        };
        measure += w;
        for (k, &(i, j)) in pairs.iter().enumerate() {
            p[k] += w / divisor
                * (2.0 * (d[i] * d[j] + e[i] * e[j] + f[i] * f[j])
                    + d[i] * e[j]
                    + d[j] * e[i]
                    + d[i] * f[j]
                    + d[j] * f[i]
                    + e[i] * f[j]
                    + e[j] * f[i]);
        }
    }
    let full = Mat3([
        [p[1] + p[2], -p[3], -p[4]],
        [-p[3], p[0] + p[2], -p[5]],
        [-p[4], -p[5], p[0] + p[1]],
    ]);
    let (moments, axes) = symmetric_eigen(&full);
    let (a, b, c) = (moments[0], moments[1], moments[2]);
    let slack = |x: Real| x * (1.0 - TRIANGLE_INEQUALITY_RTOL) - TRIANGLE_INEQUALITY_ATOL;
    if c.is_nan() || c <= 0.0 || a + b < slack(c) || a + c < slack(b) || b + c < slack(a) {
        return Err(MeshMassError::InvalidMoments(moments));
    }
    // A moment sum that rounds below zero gives a flat box, not NaN.
    let half = |x: Real| 0.5 * (6.0 * x.max(0.0) / measure).sqrt();
    let box_half = Vec3::new(half(b + c - a), half(a + c - b), half(a + b - c));
    let principal_bounds =
        super::bounds_of(mesh.vertices.iter().map(|v| axes.tr_mul_vec(*v - center)))
            .unwrap_or((Vec3::ZERO, Vec3::ZERO));
    Ok(MeshMass {
        measure,
        center,
        axes,
        moments,
        box_half,
        principal_bounds,
    })
}

/// For the exact rule: no directed edge may appear twice.
fn check_orientation(mesh: &TriangleMesh) -> Result<(), MeshMassError> {
    let mut edges: Vec<(u32, u32)> = Vec::with_capacity(3 * mesh.triangles.len());
    for (t, tri) in mesh.triangles.iter().enumerate() {
        let [a, b, c] = mesh.corners(t);
        if triangle(a, b, c).0 > MIN_VALUE.sqrt() {
            let [i, j, k] = *tri;
            edges.extend([(i, j), (j, k), (k, i)]);
        }
    }
    edges.sort_unstable();
    match edges.windows(2).find(|w| w[0] == w[1]) {
        Some(w) => Err(MeshMassError::InconsistentOrientation(
            w[0].0 + 1,
            w[0].1 + 1,
        )),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Triangles of the box `lo`–`hi`, facing out.
    fn cuboid(lo: Vec3, hi: Vec3) -> TriangleMesh {
        let vertices = (0..8)
            .map(|k| {
                let pick = |bit: usize, axis: usize| if k & bit != 0 { hi[axis] } else { lo[axis] };
                Vec3::new(pick(1, 0), pick(2, 1), pick(4, 2))
            })
            .collect();
        let quads = [
            [0, 2, 3, 1],
            [4, 5, 7, 6],
            [0, 1, 5, 4],
            [2, 6, 7, 3],
            [0, 4, 6, 2],
            [1, 3, 7, 5],
        ];
        let triangles = quads
            .iter()
            .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
            .collect();
        TriangleMesh {
            vertices,
            triangles,
        }
    }

    fn close(a: Vec3, b: Vec3) -> bool {
        (a - b).norm() < 1e-12
    }

    #[test]
    fn a_unit_cube_weighs_one_with_moments_of_one_sixth() {
        let cube = cuboid(Vec3::new(1.0, 2.0, 3.0), Vec3::new(2.0, 3.0, 4.0));
        for rule in [InertiaRule::Legacy, InertiaRule::Exact, InertiaRule::Convex] {
            let m = mass_properties(&cube, rule).unwrap();
            assert!((m.measure - 1.0).abs() < 1e-12, "{rule:?}: {}", m.measure);
            assert!(close(m.center, Vec3::new(1.5, 2.5, 3.5)), "{rule:?}");
            assert!(close(m.moments, Vec3::new(1.0, 1.0, 1.0).scale(1.0 / 6.0)));
            assert!(close(m.box_half, Vec3::new(0.5, 0.5, 0.5)));
            assert!(close(m.principal_inertia(6.0), Vec3::new(1.0, 1.0, 1.0)));
        }
        // As a shell: the area, and the moments of six plates.
        let shell = mass_properties(&cube, InertiaRule::Shell).unwrap();
        assert!((shell.measure - 6.0).abs() < 1e-12);
        // Two plates across the axis (1/12 + 1/4 each... per unit area:
        // 2·(1/6) for the faces normal to it, 4·(1/12 + 1/4) for the others).
        let expected = 2.0 / 6.0 + 4.0 * (1.0 / 12.0 + 0.25);
        assert!(close(
            shell.moments,
            Vec3::new(1.0, 1.0, 1.0).scale(expected)
        ));
    }

    #[test]
    fn a_corner_tetrahedron_has_volume_one_sixth_and_centre_one_quarter() {
        let tetra = TriangleMesh {
            vertices: vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z],
            triangles: vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
        };
        let m = mass_properties(&tetra, InertiaRule::Exact).unwrap();
        assert!((m.measure - 1.0 / 6.0).abs() < 1e-12);
        assert!(close(m.center, Vec3::new(0.25, 0.25, 0.25)));
        // About the centre: 1/80 on the diagonal, 1/480 off it; eigenvalues
        // 1/80 + 2/480 along the body diagonal and 1/80 - 1/480 twice.
        assert!(
            close(m.moments, Vec3::new(1.0 / 60.0, 1.0 / 96.0, 1.0 / 96.0)),
            "{:?}",
            m.moments
        );
        // The axis of the largest moment is the body diagonal.
        let d = m.axes.col(0);
        assert!((d.dot(Vec3::new(1.0, 1.0, 1.0)).abs() - 3f64.sqrt()).abs() < 1e-9);
    }

    /// A prism 1 thick over unit grid cells, its outline `polygon`
    /// (counter-clockwise, through every cell corner on it).
    fn prism(polygon: &[(Real, Real)], cells: &[(Real, Real)]) -> TriangleMesh {
        let mut m = TriangleMesh::default();
        for z in [0.0, 1.0] {
            for &(x, y) in polygon {
                m.vertices.push(Vec3::new(x, y, z));
            }
        }
        let n = polygon.len() as u32;
        let at = |x: Real, y: Real| polygon.iter().position(|&p| p == (x, y)).unwrap() as u32;
        for k in 0..n {
            let next = (k + 1) % n;
            m.triangles.push([k, next, n + next]);
            m.triangles.push([k, n + next, n + k]);
        }
        for &(x, y) in cells {
            let [a, b, c, d] = [
                at(x, y),
                at(x + 1.0, y),
                at(x + 1.0, y + 1.0),
                at(x, y + 1.0),
            ];
            m.triangles.extend([[a, c, b], [a, d, c]]);
            m.triangles
                .extend([[n + a, n + b, n + c], [n + a, n + c, n + d]]);
        }
        m
    }

    #[test]
    fn legacy_overcounts_a_u_shaped_prism_exact_does_not() {
        // An L is star-shaped about its faces' centroid: all rules agree.
        let l = prism(
            &[
                (0.0, 0.0),
                (1.0, 0.0),
                (2.0, 0.0),
                (2.0, 1.0),
                (1.0, 1.0),
                (1.0, 2.0),
                (0.0, 2.0),
                (0.0, 1.0),
            ],
            &[(0.0, 0.0), (1.0, 0.0), (0.0, 1.0)],
        );
        let exact = mass_properties(&l, InertiaRule::Exact).unwrap();
        assert!((exact.measure - 3.0).abs() < 1e-12);
        assert!(close(exact.center, Vec3::new(5.0 / 6.0, 5.0 / 6.0, 0.5)));
        let legacy = mass_properties(&l, InertiaRule::Legacy).unwrap();
        assert!((legacy.measure - 3.0).abs() < 1e-12);
        // Its hull fills the notch by half a cell.
        let convex = mass_properties(&l, InertiaRule::Convex).unwrap();
        assert!((convex.measure - 3.5).abs() < 1e-12);
        // A U's faces' centroid lies in its notch: legacy counts more.
        let u = prism(
            &[
                (0.0, 0.0),
                (1.0, 0.0),
                (2.0, 0.0),
                (3.0, 0.0),
                (3.0, 1.0),
                (3.0, 2.0),
                (2.0, 2.0),
                (2.0, 1.0),
                (1.0, 1.0),
                (1.0, 2.0),
                (0.0, 2.0),
                (0.0, 1.0),
            ],
            &[(0.0, 0.0), (1.0, 0.0), (2.0, 0.0), (0.0, 1.0), (2.0, 1.0)],
        );
        let exact = mass_properties(&u, InertiaRule::Exact).unwrap();
        assert!((exact.measure - 5.0).abs() < 1e-12);
        assert!(close(exact.center, Vec3::new(1.5, 0.9, 0.5)));
        let legacy = mass_properties(&u, InertiaRule::Legacy).unwrap();
        assert!(legacy.measure > 5.0 + 1e-3, "{}", legacy.measure);
        let convex = mass_properties(&u, InertiaRule::Convex).unwrap();
        assert!((convex.measure - 6.0).abs() < 1e-12);
    }

    #[test]
    fn broken_meshes_give_errors_not_numbers() {
        let cube = cuboid(Vec3::ZERO, Vec3::new(1.0, 1.0, 1.0));
        // Inside out.
        let mut inverted = cube.clone();
        for t in &mut inverted.triangles {
            t.swap(1, 2);
        }
        assert_eq!(
            mass_properties(&inverted, InertiaRule::Exact),
            Err(MeshMassError::NegativeVolume)
        );
        // One face flipped: an edge runs twice the same way.
        let mut flipped = cube.clone();
        flipped.triangles[0].swap(1, 2);
        assert!(matches!(
            mass_properties(&flipped, InertiaRule::Exact),
            Err(MeshMassError::InconsistentOrientation(..))
        ));
        // Flat: no volume (a shell has an area).
        let flat = cuboid(Vec3::ZERO, Vec3::new(1.0, 1.0, 0.0));
        assert!(mass_properties(&flat, InertiaRule::Exact).is_err());
        assert!(mass_properties(&flat, InertiaRule::Convex).is_err());
        // No triangles.
        let empty = TriangleMesh {
            vertices: cube.vertices.clone(),
            triangles: vec![],
        };
        assert_eq!(
            mass_properties(&empty, InertiaRule::Legacy),
            Err(MeshMassError::SurfaceTooSmall)
        );
        // A hole (the top face missing): finite numbers, as MuJoCo gives.
        let mut open = cube.clone();
        open.triangles.truncate(10);
        if let Ok(m) = mass_properties(&open, InertiaRule::Legacy) {
            assert!(m.measure.is_finite() && m.moments.is_finite());
        }
        let nan = TriangleMesh {
            vertices: vec![Vec3::new(Real::NAN, 0.0, 0.0); 4],
            triangles: vec![[0, 1, 2], [0, 2, 3]],
        };
        assert!(mass_properties(&nan, InertiaRule::Legacy).is_err());
    }
}
