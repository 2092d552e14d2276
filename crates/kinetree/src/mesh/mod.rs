//! Triangle meshes: the shape a mesh file describes, its mass properties as
//! MuJoCo's compiler computes them, its convex hull, and fewer triangles of
//! it for drawing.
//!
//! A [`TriangleMesh`] holds vertices in metres and triangles as vertex
//! indices, counter-clockwise seen from outside (the outward normal is
//! `(b - a) × (c - a)`). Reading files is the job of `kinetree-formats`.

mod hull;
mod mass;
mod simplify;

pub use hull::{convex_hull, hull_triangles};
pub use mass::{mass_properties, InertiaRule, MeshMass, MeshMassError};
pub use simplify::{clustered, simplified};

use crate::math::{Mat3, Vec3};

/// Vertices and the triangles between them.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TriangleMesh {
    /// Vertex positions (m).
    pub vertices: Vec<Vec3>,
    /// Vertex indices of each triangle, counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
}

impl TriangleMesh {
    /// The corners of triangle `t`.
    pub fn corners(&self, t: usize) -> [Vec3; 3] {
        let [a, b, c] = self.triangles[t];
        [
            self.vertices[a as usize],
            self.vertices[b as usize],
            self.vertices[c as usize],
        ]
    }

    /// Whether the mesh is closed: every edge, between vertices at the same
    /// place (indices apart or not), is met once in each direction by the
    /// triangles, as on a consistently oriented watertight surface. From
    /// outside such a mesh only its front faces show; an open one's inside
    /// can be seen.
    pub fn is_closed(&self) -> bool {
        use std::collections::HashMap;
        if self.triangles.is_empty() {
            return false;
        }
        // Vertices welded by their exact position.
        let mut at: HashMap<[u64; 3], u32> = HashMap::with_capacity(self.vertices.len());
        let mut weld = Vec::with_capacity(self.vertices.len());
        for v in &self.vertices {
            let next = at.len() as u32;
            weld.push(*at.entry(v.0.map(f64::to_bits)).or_insert(next));
        }
        // Per undirected edge: the count one way minus the other way.
        let mut balance: HashMap<(u32, u32), i32> =
            HashMap::with_capacity(3 * self.triangles.len() / 2);
        for t in &self.triangles {
            let mut w = [0u32; 3];
            for (welded, &i) in w.iter_mut().zip(t) {
                match weld.get(i as usize) {
                    Some(&x) => *welded = x,
                    None => return false,
                }
            }
            for k in 0..3 {
                let (a, b) = (w[k], w[(k + 1) % 3]);
                if a == b {
                    continue;
                }
                let (key, sign) = if a < b { ((a, b), 1) } else { ((b, a), -1) };
                *balance.entry(key).or_insert(0) += sign;
            }
        }
        balance.values().all(|&n| n == 0)
    }

    /// Smallest and largest coordinates of the vertices (all of them, used by
    /// a triangle or not), or `None` without vertices.
    pub fn bounds(&self) -> Option<(Vec3, Vec3)> {
        bounds_of(self.vertices.iter().copied())
    }

    /// Each vertex scaled per axis; a mirroring scale (negative product)
    /// reverses each triangle so that it still faces outward.
    pub fn scaled(mut self, s: Vec3) -> TriangleMesh {
        for v in &mut self.vertices {
            *v = Vec3::new(v[0] * s[0], v[1] * s[1], v[2] * s[2]);
        }
        if s[0] * s[1] * s[2] < 0.0 {
            for t in &mut self.triangles {
                t.swap(1, 2);
            }
        }
        self
    }

    /// Each vertex `p` replaced by `rotation · p + translation`.
    pub fn transformed(mut self, rotation: &Mat3, translation: Vec3) -> TriangleMesh {
        for v in &mut self.vertices {
            *v = rotation.mul_vec(*v) + translation;
        }
        self
    }
}

/// The smallest and largest coordinates of `points`, or `None` when there are none.
pub fn bounds_of(points: impl IntoIterator<Item = Vec3>) -> Option<(Vec3, Vec3)> {
    let mut points = points.into_iter();
    let first = points.next()?;
    Some(points.fold((first, first), |(lo, hi), p| {
        (
            Vec3::new(lo[0].min(p[0]), lo[1].min(p[1]), lo[2].min(p[2])),
            Vec3::new(hi[0].max(p[0]), hi[1].max(p[1]), hi[2].max(p[2])),
        )
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::visual::{shape_triangles, VisualShape};

    #[test]
    fn closed_surfaces_are_told_from_open_ones() {
        for shape in [
            VisualShape::Box {
                half_extents: Vec3::new(0.1, 0.2, 0.3),
            },
            VisualShape::Sphere { radius: 0.2 },
            VisualShape::Cylinder {
                radius: 0.1,
                half_length: 0.2,
            },
            VisualShape::Capsule {
                radius: 0.1,
                half_length: 0.15,
            },
        ] {
            let m = shape_triangles(&shape);
            assert!(m.is_closed(), "{shape:?}");
            // As an STL stores it: every triangle its own three vertices.
            let unwelded = TriangleMesh {
                vertices: (0..m.triangles.len()).flat_map(|t| m.corners(t)).collect(),
                triangles: (0..m.triangles.len() as u32)
                    .map(|t| [3 * t, 3 * t + 1, 3 * t + 2])
                    .collect(),
            };
            assert!(unwelded.is_closed(), "{shape:?} unwelded");
            // A hole, or one face turned inside out: open.
            let mut holed = m.clone();
            holed.triangles.pop();
            assert!(!holed.is_closed(), "{shape:?} with a hole");
            let mut flipped = m.clone();
            flipped.triangles[0].swap(1, 2);
            assert!(!flipped.is_closed(), "{shape:?} with a flipped face");
        }
        assert!(!TriangleMesh::default().is_closed());
        let bad = TriangleMesh {
            vertices: vec![Vec3::ZERO],
            triangles: vec![[0, 1, 2]],
        };
        assert!(!bad.is_closed());
    }
}
