//! Primitives as triangles, counter-clockwise seen from outside.

use crate::math::{Real, Vec3};
use crate::mesh::TriangleMesh;

use super::VisualShape;

/// Segments around a sphere's, cylinder's or capsule's axis.
pub const CIRCLE_SEGMENTS: usize = 24;
/// Rings from pole to pole of a sphere (a capsule's caps take half each).
const SPHERE_RINGS: usize = 12;

/// The triangles of `shape` in its own frame (a mesh as it is).
pub fn shape_triangles(shape: &VisualShape) -> TriangleMesh {
    match shape {
        VisualShape::Box { half_extents: h } => cuboid(*h),
        VisualShape::Sphere { radius } => capsule(*radius, 0.0),
        VisualShape::Capsule {
            radius,
            half_length,
        } => capsule(*radius, *half_length),
        VisualShape::Cylinder {
            radius,
            half_length,
        } => cylinder(*radius, *half_length),
        VisualShape::Mesh(m) => (**m).clone(),
    }
}

fn cuboid(h: Vec3) -> TriangleMesh {
    let mut vertices = Vec::with_capacity(8);
    for k in 0..8 {
        let s = |bit: usize| if k & bit != 0 { 1.0 } else { -1.0 };
        vertices.push(Vec3::new(s(1) * h[0], s(2) * h[1], s(4) * h[2]));
    }
    // Each face's corners counter-clockwise seen from outside.
    let faces = [
        [0, 4, 6, 2], // -x
        [1, 3, 7, 5], // +x
        [0, 1, 5, 4], // -y
        [2, 6, 7, 3], // +y
        [0, 2, 3, 1], // -z
        [4, 5, 7, 6], // +z
    ];
    let mut triangles = Vec::with_capacity(12);
    for [a, b, c, d] in faces {
        triangles.push([a, b, c]);
        triangles.push([a, c, d]);
    }
    TriangleMesh {
        vertices,
        triangles,
    }
}

/// Rings of a sphere of `radius`, its upper half raised by `half_length`
/// and its lower half lowered by it (a sphere when zero).
fn capsule(radius: Real, half_length: Real) -> TriangleMesh {
    let n = CIRCLE_SEGMENTS;
    let rings = SPHERE_RINGS;
    let mut vertices = vec![Vec3::new(0.0, 0.0, radius + half_length)];
    for r in 1..rings {
        let polar = std::f64::consts::PI * r as Real / rings as Real;
        let z = radius * polar.cos()
            + if r <= rings / 2 {
                half_length
            } else {
                -half_length
            };
        let rho = radius * polar.sin();
        for k in 0..n {
            let a = std::f64::consts::TAU * k as Real / n as Real;
            vertices.push(Vec3::new(rho * a.cos(), rho * a.sin(), z));
        }
        // The equator once more, lowered: the cylindrical band of a capsule.
        if r == rings / 2 && half_length > 0.0 {
            for k in 0..n {
                let a = std::f64::consts::TAU * k as Real / n as Real;
                vertices.push(Vec3::new(radius * a.cos(), radius * a.sin(), -half_length));
            }
        }
    }
    vertices.push(Vec3::new(0.0, 0.0, -radius - half_length));
    let bands = if half_length > 0.0 { rings } else { rings - 1 };
    let ring = |i: usize, k: usize| (1 + i * n + k % n) as u32;
    let bottom = (vertices.len() - 1) as u32;
    let mut triangles = Vec::new();
    for k in 0..n {
        triangles.push([0, ring(0, k), ring(0, k + 1)]);
        triangles.push([bottom, ring(bands - 1, k + 1), ring(bands - 1, k)]);
    }
    for i in 0..bands - 1 {
        for k in 0..n {
            let (a, b, c, d) = (
                ring(i, k),
                ring(i, k + 1),
                ring(i + 1, k + 1),
                ring(i + 1, k),
            );
            triangles.push([a, d, c]);
            triangles.push([a, c, b]);
        }
    }
    TriangleMesh {
        vertices,
        triangles,
    }
}

fn cylinder(radius: Real, half_length: Real) -> TriangleMesh {
    let n = CIRCLE_SEGMENTS;
    let mut vertices = vec![
        Vec3::new(0.0, 0.0, half_length),
        Vec3::new(0.0, 0.0, -half_length),
    ];
    for z in [half_length, -half_length] {
        for k in 0..n {
            let a = std::f64::consts::TAU * k as Real / n as Real;
            vertices.push(Vec3::new(radius * a.cos(), radius * a.sin(), z));
        }
    }
    let top = |k: usize| (2 + k % n) as u32;
    let low = |k: usize| (2 + n + k % n) as u32;
    let mut triangles = Vec::new();
    for k in 0..n {
        triangles.push([0, top(k), top(k + 1)]);
        triangles.push([1, low(k + 1), low(k)]);
        triangles.push([top(k), low(k), low(k + 1)]);
        triangles.push([top(k), low(k + 1), top(k + 1)]);
    }
    TriangleMesh {
        vertices,
        triangles,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::{mass_properties, InertiaRule};

    /// Closed and outward: the enclosed volume is positive and near the shape's.
    fn volume(m: &TriangleMesh) -> Real {
        m.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| m.vertices[i as usize]);
                a.dot(b.cross(c)) / 6.0
            })
            .sum()
    }

    #[test]
    fn primitives_are_closed_outward_and_near_their_volume() {
        use std::f64::consts::PI;
        let cases = [
            (
                VisualShape::Box {
                    half_extents: Vec3::new(0.1, 0.2, 0.3),
                },
                0.2 * 0.4 * 0.6,
            ),
            (VisualShape::Sphere { radius: 0.5 }, 4.0 / 3.0 * PI * 0.125),
            (
                VisualShape::Cylinder {
                    radius: 0.2,
                    half_length: 0.5,
                },
                PI * 0.04,
            ),
            (
                VisualShape::Capsule {
                    radius: 0.2,
                    half_length: 0.5,
                },
                PI * 0.04 + 4.0 / 3.0 * PI * 0.008,
            ),
        ];
        for (shape, exact) in cases {
            let m = shape_triangles(&shape);
            let v = volume(&m);
            assert!(v > 0.0, "{shape:?} faces inward");
            // A 24-gon's area is 98.9 % of its circle's; rings cut a little more.
            assert!((v / exact - 1.0).abs() < 0.03, "{shape:?}: {v} vs {exact}");
            // Every edge is shared by exactly two triangles, in opposite directions.
            let mut edges = std::collections::HashMap::new();
            for t in &m.triangles {
                for k in 0..3 {
                    *edges.entry((t[k], t[(k + 1) % 3])).or_insert(0) += 1;
                }
            }
            for (&(a, b), &n) in &edges {
                assert_eq!(n, 1, "{shape:?}: edge {a}-{b} used {n} times");
                assert_eq!(
                    edges.get(&(b, a)),
                    Some(&1),
                    "{shape:?}: edge {a}-{b} is open"
                );
            }
            assert!(mass_properties(&m, InertiaRule::Exact).is_ok());
        }
    }
}
