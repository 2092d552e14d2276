//! `<asset><mesh>`: mesh files (or inline `vertex`/`face`) read once each,
//! placed by `refpos`, `refquat` and `scale`, their mass properties as
//! MuJoCo's compiler computes them; and fitting primitives to a mesh
//! (`<geom type="capsule" mesh=…>`), by its inertia box or its bounds.

use std::cell::OnceCell;
use std::collections::HashMap;
use std::rc::Rc;
use std::sync::Arc;

use kinetree::math::{Mat3, Quat, Real, Vec3};
use kinetree::mesh::{hull_triangles, mass_properties, InertiaRule, MeshMass, TriangleMesh};
use kinetree::spatial::Pose;

use super::compiler::{numbers, vec3};
use super::defaults::Defaults;
use super::xml::{El, FileReader};
use crate::diagnostics::{ParseError, Warning};
use crate::mesh::{read_mesh, single};

/// A mesh asset as the model states it.
struct MeshAsset {
    el: El,
    file: Option<String>,
}

/// A mesh ready for geoms: its mass properties and principal frame, and
/// its vertices for the convex hull it collides as (computed with the
/// other colliding meshes' once the bodies are read).
pub(super) struct ProcessedMesh {
    pub(super) mass: MeshMass,
    /// Vertices in the mesh's (asset) frame.
    vertices: Vec<Vec3>,
    triangles: Vec<[u32; 3]>,
    /// All its triangles in the principal frame, for drawing.
    drawn: OnceCell<Arc<TriangleMesh>>,
}

impl ProcessedMesh {
    /// The principal frame in the mesh's (asset) frame.
    pub(super) fn frame(&self) -> Pose {
        Pose::new(self.mass.axes, self.mass.center)
    }

    /// The vertices in the geom's frame (the principal frame): what the
    /// mesh is drawn with and what its collision hull is the hull of.
    pub(super) fn local_vertices(&self) -> Vec<Vec3> {
        let (axes, center) = self.mass.frame();
        self.vertices
            .iter()
            .map(|v| axes.tr_mul_vec(*v - center))
            .collect()
    }

    /// How many vertices the mesh has (what its hull costs grows with).
    pub(super) fn vertex_count(&self) -> usize {
        self.vertices.len()
    }

    /// The mesh as drawn, in the geom's frame (the principal frame).
    pub(super) fn visual_mesh(&self) -> Arc<TriangleMesh> {
        self.drawn
            .get_or_init(|| {
                Arc::new(TriangleMesh {
                    vertices: self.local_vertices(),
                    triangles: self.triangles.clone(),
                })
            })
            .clone()
    }
}

/// The model's mesh assets, each processed the first time a geom needs it.
#[derive(Default)]
pub(super) struct Meshes {
    assets: HashMap<String, MeshAsset>,
    done: HashMap<String, Result<Rc<ProcessedMesh>, String>>,
    /// Folder of mesh files (`meshdir`, else `assetdir`), relative to the model.
    pub(super) dir: String,
    pub(super) strip_path: bool,
    /// `<material>` colours by name.
    pub(super) materials: HashMap<String, [f32; 4]>,
}

impl Meshes {
    /// Every `<mesh>` of the `<asset>` elements of `root`.
    pub(super) fn read(&mut self, root: &El, defaults: &Defaults, warnings: &mut Vec<Warning>) {
        for asset in root.children.iter().filter(|c| c.tag == "asset") {
            for m in asset.children.iter().filter(|c| c.tag == "material") {
                let el = defaults.apply(m, m.get("class").unwrap_or("main"));
                let rgba = el.get("rgba").and_then(|v| {
                    let x: Vec<f32> = v
                        .split_whitespace()
                        .filter_map(|s| s.parse().ok())
                        .collect();
                    (x.len() == 4 && x.iter().all(|c| c.is_finite()))
                        .then(|| [x[0], x[1], x[2], x[3]].map(|c| c.clamp(0.0, 1.0)))
                });
                if let (Some(name), Some(rgba)) = (el.get("name"), rgba) {
                    self.materials.insert(name.to_string(), rgba);
                }
            }
            for m in asset.children.iter().filter(|c| c.tag == "mesh") {
                let el = defaults.apply(m, m.get("class").unwrap_or("main"));
                let file = el.get("file").map(str::to_string);
                let name = match (el.get("name"), &file) {
                    (Some(n), _) => n.to_string(),
                    // Unnamed: the file's name without folder and extension.
                    (None, Some(f)) => {
                        let base = f.rsplit(['/', '\\']).next().unwrap_or(f);
                        base.rsplit_once('.')
                            .map_or(base, |(stem, _)| stem)
                            .to_string()
                    }
                    (None, None) => {
                        warnings.push(Warning {
                            position: m.pos(),
                            message: "<mesh> with neither a name nor a file was not read".into(),
                        });
                        continue;
                    }
                };
                self.assets.insert(name, MeshAsset { el, file });
            }
        }
    }

    /// The processed mesh named `name`, or why there is none.
    pub(super) fn get(
        &mut self,
        name: &str,
        read: FileReader,
        warnings: &mut Vec<Warning>,
    ) -> Result<Rc<ProcessedMesh>, String> {
        if let Some(done) = self.done.get(name) {
            return done.clone();
        }
        let result = match self.assets.get(name) {
            None => Err(format!("no mesh asset named `{name}`")),
            Some(asset) => self.process(asset, read, warnings).map(Rc::new),
        };
        self.done.insert(name.to_string(), result.clone());
        result
    }

    fn process(
        &self,
        asset: &MeshAsset,
        read: FileReader,
        warnings: &mut Vec<Warning>,
    ) -> Result<ProcessedMesh, String> {
        let el = &asset.el;
        let text_err = |e: ParseError| e.to_string();
        let mut mesh = match &asset.file {
            Some(file) => {
                let file = if self.strip_path {
                    file.rsplit(['/', '\\']).next().unwrap_or(file).to_string()
                } else {
                    file.clone()
                };
                let path = if file.starts_with('/') || self.dir.is_empty() {
                    file.clone()
                } else {
                    format!("{}/{}", self.dir.trim_end_matches('/'), file)
                };
                let bytes =
                    read(&path).map_err(|e| format!("cannot read mesh file `{path}`: {e}"))?;
                let read =
                    read_mesh(&bytes, &path).map_err(|e| format!("mesh file `{path}`: {e}"))?;
                let mut mesh = read.mesh;
                if let Some(n) = read.first_object_triangles {
                    warnings.push(Warning {
                        position: el.pos(),
                        message: format!(
                            "mesh file `{path}` holds several objects: only the first ({n} triangles) is read, as MuJoCo does"
                        ),
                    });
                    mesh.triangles.truncate(n);
                }
                mesh
            }
            None => inline(el).map_err(text_err)?,
        };
        if mesh.vertices.len() < 4 {
            return Err(format!(
                "a mesh needs at least 4 vertices, found {}",
                mesh.vertices.len()
            ));
        }
        // Without faces MuJoCo takes those of the convex hull.
        if mesh.triangles.is_empty() {
            mesh.triangles = hull_triangles(&mesh.vertices)
                .ok_or("the mesh has no faces and its vertices lie on a plane")?;
        }
        // refpos, then refquat (its conjugate rotates), then scale.
        let refpos = numbers(el, "refpos", 3)
            .map_err(text_err)?
            .map_or(Vec3::ZERO, |p| vec3(&p));
        let rotation = match numbers(el, "refquat", 4).map_err(text_err)? {
            Some(q) => Quat([q[1], q[2], q[3], q[0]])
                .normalized()
                .ok_or("refquat is zero")?
                .to_rotation(),
            None => Mat3::IDENTITY,
        };
        let scale = numbers(el, "scale", 3)
            .map_err(text_err)?
            .map_or(Vec3::new(1.0, 1.0, 1.0), |s| vec3(&s));
        // Most meshes have none of the three: their vertices are left as read.
        if refpos != Vec3::ZERO {
            mesh = mesh.transformed(&Mat3::IDENTITY, -refpos);
        }
        if rotation != Mat3::IDENTITY {
            mesh = mesh.transformed(&rotation.transpose(), Vec3::ZERO);
        }
        if scale != Vec3::new(1.0, 1.0, 1.0) {
            mesh = mesh.scaled(scale);
        }
        let rule = match el.get("inertia") {
            None => InertiaRule::Legacy,
            Some(r) => InertiaRule::from_name(r).ok_or_else(|| {
                format!("inertia=\"{r}\": expected legacy, convex, exact or shell")
            })?,
        };
        let mass = mass_properties(&mesh, rule).map_err(|e| e.to_string())?;
        Ok(ProcessedMesh {
            mass,
            vertices: mesh.vertices,
            triangles: mesh.triangles,
            drawn: OnceCell::new(),
        })
    }
}

/// A mesh given in the file: `vertex="x y z …"` and `face="i j k …"`.
fn inline(el: &El) -> Result<TriangleMesh, ParseError> {
    let v = numbers(el, "vertex", 0)?.unwrap_or_default();
    if v.len() % 3 != 0 {
        return Err(el.err(format!(
            "vertex has {} numbers, not a multiple of 3",
            v.len()
        )));
    }
    // Single precision, as MuJoCo keeps mesh vertices.
    let vertices: Vec<Vec3> = v
        .chunks(3)
        .map(|c| vec3(c).0.map(single))
        .map(Vec3)
        .collect();
    let f = numbers(el, "face", 0)?.unwrap_or_default();
    if f.len() % 3 != 0 {
        return Err(el.err(format!("face has {} numbers, not a multiple of 3", f.len())));
    }
    let mut triangles = Vec::with_capacity(f.len() / 3);
    for t in f.chunks(3) {
        let mut tri = [0u32; 3];
        for (k, &i) in t.iter().enumerate() {
            if i < 0.0 || i.fract() != 0.0 || i as usize >= vertices.len() {
                return Err(el.err(format!(
                    "face names vertex {i}; there are {}",
                    vertices.len()
                )));
            }
            tri[k] = i as u32;
        }
        triangles.push(tri);
    }
    if vertices.is_empty() {
        return Err(el.err("<mesh> without a file or vertices"));
    }
    Ok(TriangleMesh {
        vertices,
        triangles,
    })
}

/// Sizes of a primitive fitted to `mesh` and where its frame sits in the
/// mesh's, as MuJoCo fits them: to the equivalent-inertia box, or with
/// `fitaabb` to the bounds in the principal frame; times `fitscale`.
pub(super) fn fit(
    kind: &str,
    mesh: &ProcessedMesh,
    aabb: bool,
    fitscale: Real,
) -> Option<(Vec<Real>, Pose)> {
    let mut at = Vec3::ZERO;
    let mut size = [0.0; 3];
    if !aabb {
        let b = mesh.mass.box_half;
        match kind {
            "sphere" => size[0] = (b[0] + b[1] + b[2]) / 3.0,
            "capsule" => {
                size[0] = (b[0] + b[1]) / 2.0;
                size[1] = (b[2] - size[0] / 2.0).max(0.0);
            }
            "cylinder" => {
                size[0] = (b[0] + b[1]) / 2.0;
                size[1] = b[2];
            }
            "box" | "ellipsoid" => size = b.0,
            _ => return None,
        }
    } else {
        // MuJoCo 3.2+ sizes every primitive from the bounding box itself
        // (not from the vertices' distances to its centre).
        let (lo, hi) = mesh.mass.principal_bounds;
        at = (lo + hi).scale(0.5);
        let h = (hi - lo).scale(0.5);
        let radial = h[0].max(h[1]);
        match kind {
            "sphere" => size[0] = radial.max(h[2]),
            "capsule" => {
                size[0] = radial;
                size[1] = (h[2] - radial).max(0.0);
            }
            "cylinder" => {
                size[0] = radial;
                size[1] = h[2];
            }
            "box" | "ellipsoid" => size = h.0,
            _ => return None,
        }
    }
    let size = size.iter().map(|s| s * fitscale).collect();
    // The bounds' centre is in principal coordinates: into the mesh's frame.
    let center = mesh.mass.center + mesh.mass.axes * at;
    Some((size, Pose::new(mesh.mass.axes, center)))
}
