//! A glTF node hierarchy as a kinetree [`Model`] and its animations as
//! [`Clip`]s, so that FK, Jacobians, IK and the animation tools work on
//! characters as on robots. Each node is a link and, when animated, a
//! joint: spherical where only its rotation moves, floating where its
//! translation moves; other nodes are welded. Scale is not a joint motion:
//! nodes with a scale other than one are placed without it (a warning);
//! `Gltf::world` keeps it for sampling and skinning.

use kinetree::animation::{AnimationError, Clip};
use kinetree::math::{Mat3, Quat, Vec3};
use kinetree::model::{FrameId, JointKind, Model, ModelBuilder};
use kinetree::spatial::Pose;

use super::{Gltf, Local, Path};
use crate::diagnostics::{ParseError, Warning};

/// The model of a glTF hierarchy and where each node went.
#[derive(Clone, Debug)]
pub struct GltfSkeleton {
    /// The node hierarchy as a model (one joint per node the skins and animations use).
    pub model: Model,
    /// Per node: its link frame.
    pub frames: Vec<FrameId>,
    /// Per node: the joint that moves it (0: welded).
    pub joints: Vec<usize>,
}

/// A local transform's translation and rotation, and its scale along the
/// three axes (what a model cannot keep).
fn rigid(local: &Local) -> (Vec3, Quat, [f64; 3]) {
    match *local {
        Local::Trs(t, r, s) => (Vec3(t), Quat(r).normalized().unwrap_or(Quat::IDENTITY), s),
        Local::Matrix(m) => {
            let cols = [0, 1, 2].map(|c| Vec3([m[0][c], m[1][c], m[2][c]]));
            let scale = cols.map(|c| c.norm());
            let [x, y, z] = cols.map(|c| c.normalized().unwrap_or(Vec3::X));
            let r = Mat3::from_cols(x, y, z);
            (
                Vec3([m[0][3], m[1][3], m[2][3]]),
                Quat::from_rotation(&r),
                scale,
            )
        }
    }
}

impl Gltf {
    /// The link each node becomes in [`Gltf::skeleton`]'s model: the node's
    /// name, or `node<i>`; a repeat, or `world`, gets `#<i>`.
    pub fn link_names(&self) -> Vec<String> {
        let mut names: Vec<String> = Vec::with_capacity(self.nodes.len());
        for (i, node) in self.nodes.iter().enumerate() {
            let base = node.name.clone().unwrap_or_else(|| format!("node{i}"));
            let name = if base == "world" || names.contains(&base) {
                format!("{base}#{i}")
            } else {
                base
            };
            names.push(name);
        }
        names
    }
}

impl Gltf {
    /// The kinetree model of the node hierarchy (see the module notes).
    pub fn skeleton(&self, warnings: &mut Vec<Warning>) -> Result<GltfSkeleton, ParseError> {
        let n = self.nodes.len();
        let (mut rotates, mut translates) = (vec![false; n], vec![false; n]);
        for a in &self.animations {
            for c in &a.channels {
                match c.path {
                    Path::Rotation => rotates[c.node] = true,
                    Path::Translation => translates[c.node] = true,
                    Path::Scale => warnings.push(Warning {
                        position: None,
                        message: format!(
                            "node {} has a scale animation: the model does not scale",
                            c.node
                        ),
                    }),
                }
            }
        }
        warnings.dedup();
        let names = self.link_names();
        let mut b = ModelBuilder::new("gltf").link("world");
        for &i in &self.order {
            let (t, r, scale) = rigid(&self.nodes[i].local);
            if scale.iter().any(|x| (x - 1.0).abs() > 1e-6) {
                warnings.push(Warning {
                    position: None,
                    message: format!(
                        "node `{}` has scale {scale:?}: the model places it without scale",
                        names[i]
                    ),
                });
            }
            let parent = self.parents[i].map_or("world", |p| names[p].as_str());
            let (kind, origin) = if translates[i] {
                (JointKind::Floating, Pose::IDENTITY)
            } else if rotates[i] {
                (JointKind::Spherical, Pose::from_translation(t))
            } else {
                (JointKind::Fixed, Pose::new(r.to_rotation(), t))
            };
            b = b
                .link(&names[i])
                .joint(&names[i], kind, parent, &names[i], origin, Vec3::Z);
        }
        let model = b
            .build()
            .map_err(|e| ParseError::new(None, format!("glTF hierarchy: {}", e.problem)))?;
        let frames = names
            .iter()
            // `frame_id` finds the link (body) frame first.
            .map(|name| model.frame_id(name).unwrap_or(0))
            .collect();
        let joints = names
            .iter()
            .map(|name| model.joint_id(name).unwrap_or(0))
            .collect();
        Ok(GltfSkeleton {
            model,
            frames,
            joints,
        })
    }

    /// The configuration of the skeleton with animation `animation` at time `t`.
    pub fn q_at(&self, skel: &GltfSkeleton, animation: Option<usize>, t: f64, q: &mut [f64]) {
        let locals = self.locals_at(animation, t);
        for (i, &j) in skel.joints.iter().enumerate() {
            if j == 0 {
                continue;
            }
            let joint = &skel.model.joints()[j];
            let (tr, r, _) = rigid(&locals[i]);
            let slot = &mut q[joint.idx_q..joint.idx_q + joint.nq];
            match joint.kind {
                JointKind::Spherical => slot.copy_from_slice(&r.0),
                JointKind::Floating => {
                    slot[..3].copy_from_slice(&tr.0);
                    slot[3..].copy_from_slice(&r.0);
                }
                _ => {}
            }
        }
    }

    /// Animation `animation` resampled at `fps` as a clip on the skeleton.
    pub fn clip(
        &self,
        skel: &GltfSkeleton,
        animation: usize,
        fps: f64,
    ) -> Result<Clip, AnimationError> {
        let duration = self.animations.get(animation).map_or(0.0, |a| a.duration());
        let step = 1.0 / fps.max(1e-6);
        let count = (duration / step).ceil().max(0.0) as usize + 1;
        let nq = skel.model.nq();
        let mut frames = vec![0.0; count * nq.max(1)];
        let neutral = kinetree::model::configuration::neutral(&skel.model);
        for (k, q) in frames.chunks_exact_mut(nq.max(1)).enumerate() {
            if nq == 0 {
                break;
            }
            q.copy_from_slice(&neutral);
            self.q_at(skel, Some(animation), (k as f64 * step).min(duration), q);
        }
        if nq == 0 {
            return Clip::new(&skel.model, "gltf", Vec::new(), Vec::new());
        }
        Clip::from_frames(&skel.model, "gltf", 0.0, step, &frames)
    }
}
