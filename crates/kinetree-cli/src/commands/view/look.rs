//! What the page draws of a model: its shapes (each mesh once, sent as
//! binary), where each sits on its joint, and a glTF's skinned meshes with
//! the joint matrices that deform them, as `kinetree skin` computes them.

use std::sync::Arc;

use kinetree::math::{affine, mul4, Mat4, Real, Vec3};
use kinetree::mesh::{simplified, TriangleMesh};
use kinetree::visual::{shape_triangles, Visual, VisualShape};
use kinetree::{Data, Model};
use kinetree_formats::gltf::Gltf;
use serde_json::{json, Value};

use crate::source::{Layer, Source};

/// One layer's shapes: each visual names a geometry, shared where the
/// file shares a mesh.
pub struct Shapes {
    pub visuals: Vec<Visual>,
    /// Per visual, its geometry's index.
    pub geometry_of: Vec<usize>,
    pub geometries: Vec<Arc<TriangleMesh>>,
    /// Per geometry, whether it is closed (the page culls its back faces)
    /// or open (drawn from both sides, its inside lit as if it faced us).
    pub closed: Vec<bool>,
    /// Meshes that could not be read, said once.
    pub warnings: Vec<String>,
}

impl Shapes {
    pub fn new(src: &Source, layer: Layer) -> Shapes {
        let (visuals, warnings) = src.visuals(layer);
        let mut geometries: Vec<Arc<TriangleMesh>> = Vec::new();
        let mut geometry_of = Vec::with_capacity(visuals.len());
        for v in &visuals {
            let mesh = match &v.shape {
                VisualShape::Mesh(m) => Arc::clone(m),
                other => Arc::new(shape_triangles(other)),
            };
            let id = match geometries.iter().position(|g| Arc::ptr_eq(g, &mesh)) {
                Some(k) => k,
                None => {
                    geometries.push(mesh);
                    geometries.len() - 1
                }
            };
            geometry_of.push(id);
        }
        let closed = geometries.iter().map(|g| g.is_closed()).collect();
        Shapes {
            visuals,
            geometry_of,
            geometries,
            closed,
            warnings,
        }
    }

    /// The list the page asks for first: each visual's joint, placement,
    /// colour and geometry, and each geometry's size.
    pub fn describe(&self, model: &Model) -> Value {
        let visuals: Vec<Value> = self
            .visuals
            .iter()
            .zip(&self.geometry_of)
            .map(|(v, g)| {
                let link = v
                    .link
                    .and_then(|f| model.frames().get(f))
                    .map(|f| f.name.as_str());
                json!({
                    "name": v.name, "joint": v.joint, "geometry": g, "link": link,
                    "placement": row_major(&affine(&v.placement.rotation, v.placement.translation)),
                    "color": v.color,
                })
            })
            .collect();
        let geometries: Vec<Value> = self
            .geometries
            .iter()
            .zip(&self.closed)
            .map(|(m, closed)| {
                json!({"vertices": m.vertices.len(), "triangles": m.triangles.len(), "closed": closed})
            })
            .collect();
        json!({"visuals": visuals, "geometries": geometries, "warnings": self.warnings})
    }

    /// Geometry `id` as little-endian bytes: vertex count and triangle
    /// count (u32), positions (f32 × 3), vertex indices (u32 × 3); with
    /// `max_triangles`, simplified to at most that many (for graphics that
    /// run in software).
    pub fn geometry_bytes(&self, id: usize, max_triangles: Option<usize>) -> Option<Vec<u8>> {
        let m = self.geometries.get(id)?;
        Some(match max_triangles {
            Some(n) if n < m.triangles.len() => mesh_bytes(&simplified(m, n)),
            _ => mesh_bytes(m),
        })
    }
}

fn mesh_bytes(m: &TriangleMesh) -> Vec<u8> {
    let mut out = Vec::with_capacity(8 + 12 * m.vertices.len() + 12 * m.triangles.len());
    out.extend_from_slice(&(m.vertices.len() as u32).to_le_bytes());
    out.extend_from_slice(&(m.triangles.len() as u32).to_le_bytes());
    for v in &m.vertices {
        for x in v.0 {
            out.extend_from_slice(&(x as f32).to_le_bytes());
        }
    }
    for t in &m.triangles {
        for i in t {
            out.extend_from_slice(&i.to_le_bytes());
        }
    }
    out
}

/// A 4×4 matrix as 16 numbers, row after row.
pub fn row_major(m: &Mat4) -> Vec<Real> {
    m.iter().flatten().copied().collect()
}

/// A glTF's skinned meshes and how its nodes map onto the model's frames.
pub struct Skins {
    gltf: Gltf,
    animation: Option<usize>,
    /// Per node: the model frame of its name, if the skeleton has one.
    frame_of_node: Vec<Option<usize>>,
    /// Per node: its scale in the rest pose, which the model's rigid frames drop.
    rest_scale: Vec<Vec3>,
}

impl Skins {
    /// The skins of the glTF `src` was read from; `None` for other models
    /// and glTF files without a skinned mesh.
    pub fn new(src: &Source) -> Option<Skins> {
        // The copy the source read, not the file again.
        let gltf = src.skinned_gltf()?.clone();
        let g = &gltf;
        let rest = g.world(&g.locals_at(None, 0.0));
        let frame_of_node = g
            .link_names()
            .iter()
            .map(|n| src.model.frame_id(n))
            .collect();
        let rest_scale = rest
            .iter()
            .map(|m| {
                let col = |c: usize| Vec3::new(m[0][c], m[1][c], m[2][c]).norm();
                Vec3::new(col(0), col(1), col(2))
            })
            .collect();
        let animation = (!g.animations.is_empty()).then_some(0);
        Some(Skins {
            gltf,
            animation,
            frame_of_node,
            rest_scale,
        })
    }

    /// How many skinned primitives there are.
    pub fn len(&self) -> usize {
        self.gltf.all_skinned.len()
    }

    /// Each skinned primitive's size, for the page to fetch.
    pub fn describe(&self) -> Value {
        let prims: Vec<Value> = self
            .gltf
            .all_skinned
            .iter()
            .map(|p| {
                json!({
                    "vertices": p.positions.len(), "triangles": p.triangles.len(),
                    "joints": self.gltf.skins[p.skin].joints.len(),
                    "base_color": p.base_color,
                    "textured": p.texture.is_some() && !p.uvs.is_empty(),
                })
            })
            .collect();
        json!(prims)
    }

    /// Primitive `id` as little-endian bytes: vertex and triangle counts
    /// and whether texture coordinates follow (u32 each), positions (f32 ×
    /// 3), joint indices (f32 × 4), weights (f32 × 4), texture coordinates
    /// (f32 × 2, where it has them), vertex indices (u32 × 3).
    pub fn primitive_bytes(&self, id: usize) -> Option<Vec<u8>> {
        let p = self.gltf.all_skinned.get(id)?;
        let mut out = Vec::new();
        out.extend_from_slice(&(p.positions.len() as u32).to_le_bytes());
        out.extend_from_slice(&(p.triangles.len() as u32).to_le_bytes());
        out.extend_from_slice(&u32::from(!p.uvs.is_empty()).to_le_bytes());
        let mut floats = |xs: &mut dyn Iterator<Item = f64>| {
            for x in xs {
                out.extend_from_slice(&(x as f32).to_le_bytes());
            }
        };
        floats(&mut p.positions.iter().flatten().copied());
        floats(&mut p.joints.iter().flatten().map(|&j| j as f64));
        floats(&mut p.weights.iter().flatten().copied());
        floats(&mut p.uvs.iter().flatten().copied());
        for t in &p.triangles {
            for &i in t {
                out.extend_from_slice(&(i as u32).to_le_bytes());
            }
        }
        Some(out)
    }

    /// The image of primitive `id`'s base colour texture, if it has one.
    pub fn texture(&self, id: usize) -> Option<&[u8]> {
        let p = self.gltf.all_skinned.get(id)?;
        p.texture.as_ref().map(|t| t.0.as_slice())
    }

    /// The joint matrices of every skinned primitive (16 numbers each, row
    /// after row) at clip time `t`: exactly those of `kinetree skin`.
    pub fn at_time(&self, t: Real) -> Value {
        let g = &self.gltf;
        let world = g.world(&g.locals_at(self.animation, t));
        self.matrices(&world)
    }

    /// The joint matrices at the pose FK left in `data`: each node with a
    /// frame takes its frame's pose and its rest scale; others their rest world.
    pub fn at_pose(&self, model: &Model, data: &Data) -> Value {
        let g = &self.gltf;
        let mut world = g.world(&g.locals_at(None, 0.0));
        for (i, w) in world.iter_mut().enumerate() {
            if let Some(f) = self.frame_of_node[i].filter(|&f| f < model.frames().len()) {
                let pose = data.world_from_frame[f];
                let s = self.rest_scale[i];
                let scale =
                    kinetree::math::Mat3([[s[0], 0.0, 0.0], [0.0, s[1], 0.0], [0.0, 0.0, s[2]]]);
                *w = mul4(
                    &affine(&pose.rotation, pose.translation),
                    &affine(&scale, Vec3::ZERO),
                );
            }
        }
        self.matrices(&world)
    }

    fn matrices(&self, world: &[Mat4]) -> Value {
        let g = &self.gltf;
        let per_prim: Vec<Vec<Real>> = g
            .all_skinned
            .iter()
            .map(|p| {
                g.joint_matrices(p.skin, world)
                    .iter()
                    .flat_map(row_major)
                    .collect()
            })
            .collect();
        json!(per_prim)
    }
}
