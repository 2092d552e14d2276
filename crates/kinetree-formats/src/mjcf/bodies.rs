//! The body walk: bodies, joints (several in one body, each about its own
//! anchor), geoms, sites and contact exclusions into the builder, then the
//! model and its geometry.

use std::rc::Rc;
use std::sync::Arc;

use kinetree::collision::{Collider, ConvexHull, Geometry, Obstacle, Shape};
use kinetree::math::{Mat3, Quat, Real, Vec3};
use kinetree::model::{JointKind, JointSpec, Model};
use kinetree::spatial::{Inertia, Pose};

use super::compiler::{numbers, vec3};
use super::geoms::{geom_collider, inertial};
use super::meshes::ProcessedMesh;
use super::xml::El;
use super::Reader;
use crate::diagnostics::{ParseError, Warning};
use crate::urdf::Loaded;

impl Reader<'_> {
    /// A child of a body (or of the world): body, geom, site, …
    pub(super) fn element(
        &mut self,
        el: &El,
        parent: &str,
        childclass: &str,
    ) -> Result<(), ParseError> {
        match el.tag.as_str() {
            "body" => self.body(el, parent, childclass),
            "site" => {
                let s = self
                    .defaults
                    .apply(el, el.get("class").unwrap_or(childclass));
                if let Some(name) = s.get("name") {
                    let pose = self.compiler.frame(&s)?;
                    self.sites
                        .push((name.to_string(), parent.to_string(), pose));
                }
                Ok(())
            }
            "geom" => self.geom(el, parent, childclass),
            // Cameras and lights carry nothing; joints and inertials are
            // their body's (a body reads them itself).
            "camera" | "light" | "joint" | "freejoint" | "inertial" => Ok(()),
            "replicate" | "attach" => Err(el.err(format!(
                "<{}> (MuJoCo 3 model composition) is not supported: expand it into bodies first (MuJoCo's `mjSpec` or its saved XML does)",
                el.tag
            ))),
            "plugin" | "composite" | "flexcomp" => {
                self.warnings.push(Warning {
                    position: el.pos(),
                    message: format!("<{}> in `{parent}` is not supported and was not read", el.tag),
                });
                Ok(())
            }
            t => {
                self.warnings.push(Warning {
                    position: el.pos(),
                    message: format!("unknown element <{t}> in `{parent}` was not read"),
                });
                Ok(())
            }
        }
    }

    /// A geom MuJoCo's viewer shows (groups 0 to 2), as a shape to draw in
    /// its colour; planes and height fields are left out (the page has its
    /// own floor), ellipsoids drawn as spheres of their largest radius.
    fn visual_geom(
        &mut self,
        g: &El,
        name: &str,
        kind: &str,
        parent: &str,
    ) -> Result<(), ParseError> {
        use kinetree::visual::{Visual, VisualShape};
        let group = numbers(g, "group", 1)?.map_or(0.0, |v| v[0]);
        if !(0.0..=2.0).contains(&group) || matches!(kind, "plane" | "hfield") {
            return Ok(());
        }
        let (kind, size, frame) = self.geom_shape(g)?;
        let at = |k: usize| size.get(k).copied().unwrap_or(0.0);
        let shape = match kind {
            "mesh" => {
                let mesh = self.mesh_of(g, g.get("mesh").unwrap_or_default())?;
                VisualShape::Mesh(mesh.visual_mesh())
            }
            "sphere" => VisualShape::Sphere { radius: at(0) },
            "ellipsoid" => VisualShape::Sphere {
                radius: at(0).max(at(1)).max(at(2)),
            },
            "capsule" => VisualShape::Capsule {
                radius: at(0),
                half_length: at(1),
            },
            "cylinder" => VisualShape::Cylinder {
                radius: at(0),
                half_length: at(1),
            },
            "box" => VisualShape::Box {
                half_extents: Vec3::new(at(0), at(1), at(2)),
            },
            _ => return Ok(()),
        };
        let rgba = match numbers(g, "rgba", 4)? {
            Some(c) => Some([c[0], c[1], c[2], c[3]].map(|x| x.clamp(0.0, 1.0) as f32)),
            None => g
                .get("material")
                .and_then(|m| self.meshes.materials.get(m).copied()),
        };
        // MuJoCo's own default geom colour.
        const MUJOCO_GREY: [f32; 4] = [0.5, 0.5, 0.5, 1.0];
        let color = rgba.unwrap_or(MUJOCO_GREY);
        if color[3] <= 0.0 {
            return Ok(());
        }
        if let Some(v) = self.visuals.as_mut() {
            v.push((
                Visual {
                    name: name.to_string(),
                    joint: 0,
                    link: None,
                    placement: frame,
                    shape,
                    color,
                },
                parent.to_string(),
            ));
        }
        Ok(())
    }

    /// A geom as a collider of its body, or as an obstacle where it is a
    /// plane or a box of the world body.
    pub(super) fn geom(
        &mut self,
        el: &El,
        parent: &str,
        childclass: &str,
    ) -> Result<(), ParseError> {
        let g = self
            .defaults
            .apply(el, el.get("class").unwrap_or(childclass));
        let name = g
            .get("name")
            .map_or_else(|| format!("geom{}", self.geoms.len()), str::to_string);
        let kind = g.get("type").unwrap_or("sphere");
        let bits = |key: &str| -> Result<u32, ParseError> {
            match numbers(&g, key, 1)? {
                None => Ok(1),
                Some(v) if v[0] >= 0.0 && v[0] <= u32::MAX as Real && v[0].fract() == 0.0 => {
                    Ok(v[0] as u32)
                }
                Some(v) => Err(g.err(format!(
                    "{key}=\"{}\": expected a non-negative integer",
                    v[0]
                ))),
            }
        };
        let (group, mask) = (bits("contype")?, bits("conaffinity")?);
        if self.visuals.is_some() {
            self.visual_geom(&g, &name, kind, parent)?;
        }
        // A mesh that collides with nothing is only seen: nothing to read.
        if kind == "mesh" && group == 0 && mask == 0 {
            return Ok(());
        }
        let (kind, size, frame) = self.geom_shape(&g)?;
        if parent == "world" && (kind == "plane" || kind == "box") {
            if kind == "plane" {
                let normal = frame.rotation.col(2);
                self.obstacles.push(Obstacle::Plane {
                    normal,
                    offset: normal.dot(frame.translation),
                });
                return Ok(());
            }
            if let Ok((Shape::Box { half_extents }, pose, _)) =
                geom_collider(kind, &size, frame, &g)?
            {
                self.obstacles.push(Obstacle::Box { pose, half_extents });
                return Ok(());
            }
        }
        let collider = if kind == "mesh" {
            let processed = self.mesh_of(&g, g.get("mesh").unwrap_or_default())?;
            // A placeholder until `resolve_hulls` puts the hull in.
            self.pending_hulls
                .push((self.geoms.len(), processed, name.clone(), g.pos()));
            Ok((Shape::Sphere { radius: 0.0 }, frame, None))
        } else {
            geom_collider(kind, &size, frame, &g)?
        };
        match collider {
            Ok((shape, pose, note)) => {
                if let Some(note) = note {
                    self.warnings.push(Warning {
                        position: g.pos(),
                        message: format!("geom `{name}`: {note}"),
                    });
                }
                let mut c = Collider::new(&name, 0, pose, shape);
                c.group = group;
                c.mask = mask;
                c.frictionless = numbers(&g, "condim", 1)?.is_some_and(|d| d[0] == 1.0);
                self.geoms.push((c, parent.to_string()));
            }
            Err(reason) => self.warnings.push(Warning {
                position: g.pos(),
                message: format!("geom `{name}`: {reason}"),
            }),
        }
        Ok(())
    }

    /// The convex hulls of the colliding mesh geoms, each distinct mesh's
    /// computed once and all of them on every core (they are most of the
    /// time a model with colliding meshes takes to load), put in their
    /// geoms' placeholders. A flat mesh has none: its geoms are dropped,
    /// with one warning for all.
    fn resolve_hulls(&mut self) {
        let pending = std::mem::take(&mut self.pending_hulls);
        let mut distinct: Vec<Rc<ProcessedMesh>> = Vec::new();
        let which: Vec<usize> = pending
            .iter()
            .map(|(_, mesh, _, _)| {
                distinct
                    .iter()
                    .position(|d| Rc::ptr_eq(d, mesh))
                    .unwrap_or_else(|| {
                        distinct.push(mesh.clone());
                        distinct.len() - 1
                    })
            })
            .collect();
        // The largest first, so that no core is left with one at the end.
        let mut order: Vec<usize> = (0..distinct.len()).collect();
        order.sort_by_key(|&k| std::cmp::Reverse(distinct[k].vertex_count()));
        let points: Vec<Vec<Vec3>> = order
            .iter()
            .map(|&k| distinct[k].local_vertices())
            .collect();
        let computed =
            crate::parallel::map_on_every_core(&points, |p| ConvexHull::new(p).map(Arc::new));
        let mut hulls: Vec<Option<Arc<ConvexHull>>> = vec![None; distinct.len()];
        for ((&k, points), hull) in order.iter().zip(&points).zip(computed) {
            // A hull whose worker panicked (a bug) is computed here instead.
            hulls[k] = hull.unwrap_or_else(|| ConvexHull::new(points).map(Arc::new));
        }
        let mut dropped = vec![false; self.geoms.len()];
        for ((geom, _, name, position), k) in pending.into_iter().zip(which) {
            match &hulls[k] {
                Some(hull) => self.geoms[geom].0.shape = Shape::Hull(hull.clone()),
                None => {
                    dropped[geom] = true;
                    self.mesh_colliders_dropped += 1;
                    if self.mesh_colliders_dropped == 1 {
                        self.warnings.push(Warning {
                            position,
                            message: format!(
                                "geom `{name}` (and every other colliding mesh geom): its mesh is flat (no convex hull), so it does not collide"
                            ),
                        });
                    }
                }
            }
        }
        let mut k = 0;
        self.geoms.retain(|_| {
            k += 1;
            !dropped[k - 1]
        });
    }

    /// `<contact>`: excluded body pairs; explicit pairs are not read.
    pub(super) fn contact(&mut self, el: &El) {
        for c in &el.children {
            match (c.tag.as_str(), c.get("body1"), c.get("body2")) {
                ("exclude", Some(a), Some(b)) => {
                    self.excludes.push((a.to_string(), b.to_string(), c.pos()))
                }
                (t, _, _) => self.warnings.push(Warning {
                    position: c.pos(),
                    message: format!("<contact><{t}> is not supported and was not read"),
                }),
            }
        }
    }

    pub(super) fn next_name(&mut self, el: &El, what: &str) -> String {
        let n = if what == "joint" {
            let n = self.joint_count;
            self.joint_count += 1;
            n
        } else {
            let n = self.body_count;
            self.body_count += 1;
            n
        };
        el.get("name")
            .map_or_else(|| format!("{what}{n}"), str::to_string)
    }

    pub(super) fn body(
        &mut self,
        el: &El,
        parent: &str,
        inherited: &str,
    ) -> Result<(), ParseError> {
        let name = self.next_name(el, "body");
        let childclass = el.get("childclass").unwrap_or(inherited).to_string();
        let body_frame = self.compiler.frame(el)?;
        // Joints in order, each about its own anchor in the body frame.
        let joints: Vec<El> = el
            .children
            .iter()
            .filter(|c| c.tag == "joint" || c.tag == "freejoint")
            .map(|c| {
                let mut j = self
                    .defaults
                    .apply(c, c.get("class").unwrap_or(&childclass));
                if c.tag == "freejoint" {
                    j.attrs.retain(|(k, _)| k == "name");
                    j.attrs.push(("type".into(), "free".into()));
                }
                j
            })
            .collect();
        let mut link = parent.to_string();
        let mut origin = body_frame;
        for (k, j) in joints.iter().enumerate() {
            let jname = self.next_name(j, "joint");
            let kind = match j.get("type").unwrap_or("hinge") {
                "hinge" => JointKind::Revolute,
                "slide" => JointKind::Prismatic,
                "ball" => JointKind::Spherical,
                "free" => JointKind::Floating,
                other => {
                    return Err(j.err(format!(
                    "joint `{jname}`: unknown type `{other}`; expected hinge, slide, ball or free"
                )))
                }
            };
            let anchor = numbers(j, "pos", 3)?.map_or(Vec3::ZERO, |p| vec3(&p));
            let axis = numbers(j, "axis", 3)?.map_or(Vec3::Z, |a| vec3(&a));
            if kind.uses_axis() && axis.normalized().is_none() {
                return Err(j.err(format!("joint `{jname}`: zero axis")));
            }
            let axis = axis.normalized().unwrap_or(Vec3::Z);
            let reference = numbers(j, "ref", 1)?.map_or(0.0, |r| r[0]);
            let mut placement = match kind {
                JointKind::Floating => {
                    if parent != "world" || k > 0 {
                        return Err(j.err(format!(
                            "joint `{jname}`: a free joint must be the only joint of a body on the world"
                        )));
                    }
                    // Its q is the body's world pose: the placement is the world.
                    self.free_poses.push((jname.clone(), body_frame));
                    Pose::IDENTITY
                }
                _ => origin.compose(&Pose::from_translation(anchor)),
            };
            // `ref` is the joint value of the body as stated: turn (or slide) back by it.
            match kind {
                JointKind::Revolute => {
                    placement = placement.compose(&Pose::new(
                        Mat3::from_axis_angle(axis, -self.compiler.angle(reference)),
                        Vec3::ZERO,
                    ))
                }
                JointKind::Prismatic => {
                    placement = placement.compose(&Pose::from_translation(axis.scale(-reference)))
                }
                _ => {}
            }
            let child = format!("{name}/{jname}");
            let mut spec = JointSpec::new(&jname, kind, &link, &child, placement, axis);
            let limited = match j.get("limited") {
                Some("true") => true,
                Some("false") => false,
                _ => j.get("range").is_some(),
            };
            if limited && matches!(kind, JointKind::Revolute | JointKind::Prismatic) {
                let r = numbers(j, "range", 2)?
                    .ok_or_else(|| j.err(format!("joint `{jname}`: limited without a range")))?;
                let (lo, hi) = if kind == JointKind::Revolute {
                    (self.compiler.angle(r[0]), self.compiler.angle(r[1]))
                } else {
                    (r[0], r[1])
                };
                if lo > hi {
                    return Err(j.err(format!(
                        "joint `{jname}`: range [{}, {}] is inverted",
                        r[0], r[1]
                    )));
                }
                spec = spec.with_limits(lo, hi);
            } else if kind == JointKind::Revolute {
                spec.kind = JointKind::Continuous;
            }
            spec.armature = numbers(j, "armature", 1)?.map_or(0.0, |a| a[0]);
            spec.damping = numbers(j, "damping", 1)?.map_or(0.0, |a| a[0]);
            spec.friction = numbers(j, "frictionloss", 1)?.map_or(0.0, |a| a[0]);
            if numbers(j, "stiffness", 1)?.is_some_and(|k| k[0] != 0.0) && !self.warned_stiffness {
                self.warned_stiffness = true;
                self.warnings.push(Warning {
                    position: j.pos(),
                    message: format!(
                        "joint `{jname}` (and maybe others): joint stiffness (springs) is not read"
                    ),
                });
            }
            if spec.armature < 0.0 || spec.damping < 0.0 {
                return Err(j.err(format!("joint `{jname}`: negative armature or damping")));
            }
            self.builder = std::mem::take(&mut self.builder)
                .link(&child)
                .joint_spec(spec);
            link = child;
            // The next joint (or the body) sits back at the body frame.
            origin = match kind {
                // A free joint's child is the body frame itself.
                JointKind::Floating => Pose::IDENTITY,
                _ => Pose::from_translation(-anchor),
            };
        }
        // The body itself, welded after its joints.
        let inertia = self.body_inertia(el, &name, &childclass)?;
        self.masses.push((name.clone(), inertia));
        self.builder = std::mem::take(&mut self.builder)
            .link_with_inertia(&name, inertia)
            .joint(
                &format!("{name}/weld"),
                JointKind::Fixed,
                &link,
                &name,
                origin,
                Vec3::Z,
            );
        for c in &el.children {
            if c.tag != "joint" && c.tag != "freejoint" {
                self.element(c, &name, &childclass)?;
            }
        }
        Ok(())
    }

    pub(super) fn body_inertia(
        &mut self,
        el: &El,
        name: &str,
        childclass: &str,
    ) -> Result<Inertia, ParseError> {
        let stated = el.children.iter().find(|c| c.tag == "inertial");
        let from_geoms = match self.compiler.inertia_from_geom {
            Some(v) => v,
            None => stated.is_none(),
        };
        if !from_geoms {
            return match stated {
                Some(i) => {
                    let inertia = inertial(i, &self.compiler)?;
                    if inertia.mass <= 0.0 && self.compiler.inertia_from_geom == Some(false) {
                        return Err(i.err(format!(
                            "body `{name}`: zero mass with inertiafromgeom=\"false\""
                        )));
                    }
                    Ok(inertia)
                }
                None if self.compiler.inertia_from_geom == Some(false) => Err(el.err(format!(
                    "body `{name}` has no <inertial> and inertiafromgeom=\"false\""
                ))),
                None => Ok(Inertia::ZERO),
            };
        }
        let mut total = Inertia::ZERO;
        for g in el.children.iter().filter(|c| c.tag == "geom") {
            let g = self.defaults.apply(g, g.get("class").unwrap_or(childclass));
            let group = numbers(&g, "group", 1)?.map_or(0, |v| v[0] as i64);
            let (lo, hi) = self.compiler.inertia_groups;
            if group < lo || group > hi {
                continue;
            }
            match self.geom_inertia(&g)? {
                Some((i, frame)) => total = total.combined(&i.transformed(&frame)),
                None => {
                    let kind = g.get("type").unwrap_or("sphere");
                    if kind != "plane" {
                        self.warnings.push(Warning {
                            position: g.pos(),
                            message: format!(
                                "{kind} geom of body `{name}` adds no inertia (not supported)"
                            ),
                        });
                    }
                }
            }
        }
        Ok(total)
    }

    pub(super) fn finish(mut self) -> Result<Loaded, ParseError> {
        if let Some(target) = self.compiler.total_mass {
            let sum: Real = self.masses.iter().map(|(_, i)| i.mass).sum();
            if sum > 0.0 {
                let k = target / sum;
                for l in self.builder.links.iter_mut() {
                    l.inertia = Inertia::new(
                        l.inertia.mass * k,
                        l.inertia.com,
                        l.inertia.inertia_com.scale(k),
                    );
                }
            }
        }
        let mut model: Model = self
            .builder
            .build()
            .map_err(|e| ParseError::new(None, e.problem.to_string()))?;
        for (name, parent, pose) in &self.sites {
            let f = model.frame_id(parent).ok_or_else(|| {
                ParseError::new(
                    None,
                    format!("site `{name}`: its body `{parent}` is not in the model"),
                )
            })?;
            model
                .add_operational_frame(name, f, *pose)
                .map_err(|e| ParseError::new(None, format!("site `{name}`: {e}")))?;
        }
        let mut shapes = Vec::new();
        for (mut v, body) in self.visuals.take().unwrap_or_default() {
            if let Some(f) = model.frame_id(&body) {
                let frame = &model.frames()[f];
                v.joint = frame.parent_joint;
                v.placement = frame.placement.compose(&v.placement);
                v.link = Some(f);
                shapes.push(v);
            }
        }
        self.resolve_hulls();
        let mut geometry = Geometry::default();
        for (mut c, body) in self.geoms {
            if let Some(f) = model.frame_id(&body) {
                let frame = &model.frames()[f];
                c.joint = frame.parent_joint;
                c.placement = frame.placement.compose(&c.placement);
                c.link = Some(f);
                geometry.colliders.push(c);
            }
        }
        for (a, b, position) in self.excludes {
            let joint = |name: &str| model.frame_id(name).map(|f| model.frames()[f].parent_joint);
            match (joint(&a), joint(&b)) {
                (Some(ja), Some(jb)) => geometry.excluded.push((ja, jb)),
                _ => self.warnings.push(Warning {
                    position,
                    message: format!("<exclude body1=\"{a}\" body2=\"{b}\">: no such body"),
                }),
            }
        }
        let mut initial = kinetree::model::configuration::neutral(&model);
        for (name, pose) in &self.free_poses {
            if let Some(j) = model.joint_id(name) {
                let i = model.joints()[j].idx_q;
                let r = Quat::from_rotation(&pose.rotation);
                initial[i..i + 3].copy_from_slice(&pose.translation.0);
                initial[i + 3..i + 7].copy_from_slice(&r.0);
            }
        }
        Ok(Loaded {
            model,
            warnings: self.warnings,
            geometry,
            obstacles: self.obstacles,
            collision_warnings: Vec::new(),
            meshes: Vec::new(),
            visuals: Vec::new(),
            shapes,
            initial_q: Some(initial),
        })
    }
}
