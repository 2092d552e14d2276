//! The compiled, immutable model: joints in topological order, frames, inertias.

use super::joint::{JointKind, JointMotion};
use crate::math::tolerance::ROUNDING_SLACK;
use crate::math::{DimError, Mat3, Real, Vec3};
use crate::spatial::{Inertia, Pose, SpatialInertia};

/// Index of a joint in [`Model::joints`]; 0 is the universe (the world).
pub type JointId = usize;
/// Index of a frame in [`Model::frames`].
pub type FrameId = usize;

/// A joint with at least one degree of freedom (fixed joints become frames).
#[derive(Clone, Debug)]
pub struct Joint {
    /// The joint's name (the file's).
    pub name: String,
    /// What kind of motion it allows.
    pub kind: JointKind,
    /// Unit axis in the joint frame (revolute, prismatic) or the plane's normal (planar).
    pub axis: Vec3,
    /// The parent joint; always lower than this joint's index.
    pub parent: JointId,
    /// `parent_joint_from_joint`: the joint frame in its parent's frame at `q = 0`.
    pub placement: Pose,
    /// First index of this joint in `q`, and its size.
    pub idx_q: usize,
    /// Its size in `q`.
    pub nq: usize,
    /// First index of this joint in `v` (and in every velocity-sized vector), and its size.
    pub idx_v: usize,
    /// Its size in `v`.
    pub nv: usize,
    /// For a mimic joint: `q = multiplier · q[source] + offset`.
    pub mimic: Option<Mimic>,
    /// Viscous damping (N·m·s/rad or N·s/m) and dry friction (N·m or N), from URDF `<dynamics>`.
    pub damping: Real,
    /// Dry friction (N·m or N), from URDF `<dynamics>` or MJCF `frictionloss`.
    pub friction: Real,
    pub(crate) motion: JointMotion,
    /// When the placement's rotation permutes axes with signs (the ±90° turns
    /// URDF chains are full of): column k is `sign · e[index]`. Lets chain
    /// products pick columns instead of multiplying matrices.
    pub(crate) placement_columns: Option<[(usize, Real); 3]>,
}

/// The columns of `r` as `(index, sign)` when each is a signed unit axis
/// (entries within 1e-12 of 0 or ±1, as a rotation written in degrees or
/// by `rpy` multiples of π/2 gives them).
pub(crate) fn signed_permutation(r: &Mat3) -> Option<[(usize, Real); 3]> {
    let mut out = [(0, 1.0); 3];
    for (k, slot) in out.iter_mut().enumerate() {
        let col = r.col(k);
        let big: Vec<usize> = (0..3).filter(|&m| col.0[m].abs() > 0.5).collect();
        if big.len() != 1 {
            return None;
        }
        let m = big[0];
        if (col.0[m].abs() - 1.0).abs() > ROUNDING_SLACK
            || (0..3).any(|i| i != m && col.0[i].abs() > ROUNDING_SLACK)
        {
            return None;
        }
        *slot = (m, col.0[m].signum());
    }
    Some(out)
}

/// A joint whose value follows another joint's.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mimic {
    /// The joint followed (never itself a mimic: chains are resolved at build time).
    pub source: JointId,
    /// `q = multiplier · q[source] + offset`.
    pub multiplier: Real,
    /// See `multiplier` (rad or m).
    pub offset: Real,
}

/// What a frame stands for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameKind {
    /// A link (body) of the source file.
    Body,
    /// The frame of a moving joint.
    Joint,
    /// A fixed joint, merged into its parent body.
    FixedJoint,
    /// A frame added by the user (a tool tip, a marker).
    Operational,
}

/// A named frame rigidly attached to a joint.
#[derive(Clone, Debug)]
pub struct Frame {
    /// The frame's name (the file's link, joint or site name).
    pub name: String,
    /// What it stands for.
    pub kind: FrameKind,
    /// The joint that carries the frame.
    pub parent_joint: JointId,
    /// The frame this one hangs from in the source tree (itself for the root link).
    pub parent_frame: FrameId,
    /// `joint_from_frame`.
    pub placement: Pose,
}

/// An articulated body, compiled by [`crate::model::ModelBuilder`]. Algorithms take
/// `&Model` and a reusable [`crate::Data`].
///
/// Its fields are private so that the caches the recursions use stay in
/// step with what they are computed from: read them through the accessors,
/// change what users legitimately change (inertias, limits, armature,
/// damping and friction, gravity, added frames) through the `set_*` and
/// `add_*` methods, which check their inputs and update the caches.
///
/// Architecture invariant: `joints[0]` is the universe; every joint's parent
/// has a lower index; `idx_q`/`idx_v` grow in joint order.
#[derive(Clone, Debug)]
pub struct Model {
    pub(crate) name: String,
    pub(crate) joints: Vec<Joint>,
    pub(crate) frames: Vec<Frame>,
    /// Lumped inertia of each joint's body (its link and every link fixed to it), in the joint frame.
    pub(crate) inertias: Vec<Inertia>,
    /// Configuration size.
    pub(crate) nq: usize,
    /// Velocity size.
    pub(crate) nv: usize,
    /// Position limits, per entry of `q` (`±∞` where there is none).
    pub(crate) lower: Vec<Real>,
    pub(crate) upper: Vec<Real>,
    /// Velocity and effort limits, per entry of `v` (`∞` where there is none).
    pub(crate) velocity_limit: Vec<Real>,
    pub(crate) effort_limit: Vec<Real>,
    /// Per velocity DOF: rotor inertia added to the mass matrix's diagonal
    /// (and so to inverse and forward dynamics), as MuJoCo's `armature`.
    pub(crate) armature: Vec<Real>,
    /// Gravity in world axes (m/s²).
    pub(crate) gravity: Vec3,
    /// For each joint, its ancestors and itself, root first (universe excluded).
    pub(crate) supports: Vec<Vec<JointId>>,
    /// `inertias` in the form the recursive algorithms use.
    pub(crate) body_inertias: Vec<SpatialInertia>,
    /// For each entry of `v`, the previous entry on its path to the root
    /// (`usize::MAX` at a root): the sparsity of the mass matrix.
    pub(crate) dof_parent: Vec<usize>,
    /// For each joint, the size of `v` over its subtree (itself included),
    /// which occupies `idx_v .. idx_v + subtree_nv` (depth-first numbering).
    pub(crate) subtree_nv: Vec<usize>,
}

impl Model {
    /// The model's name (the file's robot or model name).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The joints in topological order; `joints()[0]` is the universe.
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    /// The named frames: bodies, joints, fixed joints and added frames.
    pub fn frames(&self) -> &[Frame] {
        &self.frames
    }

    /// Each joint's body inertia (its link and every link fixed to it), in
    /// the joint frame; `inertias()[0]` is what is welded to the world.
    pub fn inertias(&self) -> &[Inertia] {
        &self.inertias
    }

    /// Configuration size.
    pub fn nq(&self) -> usize {
        self.nq
    }

    /// Velocity size (that of every velocity-sized vector).
    pub fn nv(&self) -> usize {
        self.nv
    }

    /// Lower position limits, per entry of `q` (`-∞` where there is none).
    pub fn lower(&self) -> &[Real] {
        &self.lower
    }

    /// Upper position limits, per entry of `q` (`∞` where there is none).
    pub fn upper(&self) -> &[Real] {
        &self.upper
    }

    /// Velocity limits, per entry of `v` (m/s or rad/s; `∞` where there is none).
    pub fn velocity_limit(&self) -> &[Real] {
        &self.velocity_limit
    }

    /// Effort limits, per entry of `v` (N or N·m; `∞` where there is none).
    pub fn effort_limit(&self) -> &[Real] {
        &self.effort_limit
    }

    /// Rotor inertia per entry of `v`, added to the mass matrix's diagonal
    /// (MuJoCo's `armature`; kg·m² or kg).
    pub fn armature(&self) -> &[Real] {
        &self.armature
    }

    /// Gravity in world axes (m/s²).
    pub fn gravity(&self) -> Vec3 {
        self.gravity
    }

    /// Number of joints including the universe.
    pub fn njoints(&self) -> usize {
        self.joints.len()
    }

    /// Degrees of freedom: `nv` less those of mimic joints, which follow others.
    pub fn dof(&self) -> usize {
        self.nv
            - self
                .joints
                .iter()
                .filter(|j| j.mimic.is_some())
                .map(|j| j.nv)
                .sum::<usize>()
    }

    /// Mass of the moving bodies (kg): what dynamics sees. Links welded to the
    /// world are left out, as Pinocchio does; see [`Model::base_mass`].
    pub fn total_mass(&self) -> Real {
        // Folded from +0 so that a massless model weighs 0, not -0.
        self.inertias[1..].iter().fold(0.0, |m, i| m + i.mass)
    }

    /// Mass of the links welded to the world (kg).
    pub fn base_mass(&self) -> Real {
        self.inertias[0].mass
    }

    /// The joint named `name` (the universe is `universe`).
    pub fn joint_id(&self, name: &str) -> Option<JointId> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// The frame named `name`, links first, then joints, then the others.
    pub fn frame_id(&self, name: &str) -> Option<FrameId> {
        let find = |kind: FrameKind| {
            self.frames
                .iter()
                .position(|f| f.kind == kind && f.name == name)
        };
        find(FrameKind::Body)
            .or_else(|| find(FrameKind::Operational))
            .or_else(|| find(FrameKind::Joint))
            .or_else(|| find(FrameKind::FixedJoint))
    }

    /// The ancestors of `joint` and the joint itself, root first.
    pub fn support(&self, joint: JointId) -> &[JointId] {
        &self.supports[joint]
    }

    /// How many joints lie between a frame and the world.
    pub fn frame_depth(&self, frame: FrameId) -> usize {
        self.supports[self.frames[frame].parent_joint].len()
    }

    /// The body frame with the most joints between it and the world (the
    /// first such when tied): the "end effector" of benchmarks.
    pub fn deepest_body_frame(&self) -> Option<FrameId> {
        let mut best: Option<(FrameId, usize)> = None;
        for (i, f) in self.frames.iter().enumerate() {
            if f.kind != FrameKind::Body {
                continue;
            }
            let d = self.frame_depth(i);
            if best.is_none_or(|(_, bd)| d > bd) {
                best = Some((i, d));
            }
        }
        best.map(|(i, _)| i)
    }

    /// Names of the entries of `v`, as the reference files' `v_labels`: a
    /// 1-DOF joint's name, or `name:k` for each entry of a multi-DOF joint.
    pub fn v_labels(&self) -> Vec<String> {
        let mut out = Vec::with_capacity(self.nv);
        for j in &self.joints[1..] {
            if j.nv == 1 {
                out.push(j.name.clone());
            } else {
                out.extend((0..j.nv).map(|k| format!("{}:{k}", j.name)));
            }
        }
        out
    }

    /// That `data` was made for a model of this one's shape (joints, nq, nv):
    /// a `Data` of another model would index out of its buffers.
    pub(crate) fn check_data(&self, data: &crate::data::Data) -> Result<(), DimError> {
        let ours = crate::data::Data::shape_of(self);
        for (k, what) in ["data: joints", "data: nq", "data: nv"]
            .into_iter()
            .enumerate()
        {
            if data.shape[k] != ours[k] {
                return Err(DimError {
                    what,
                    expected: ours[k],
                    got: data.shape[k],
                });
            }
        }
        Ok(())
    }

    pub(crate) fn check_q(&self, q: &[Real]) -> Result<(), DimError> {
        if q.len() == self.nq {
            Ok(())
        } else {
            Err(DimError {
                what: "q",
                expected: self.nq,
                got: q.len(),
            })
        }
    }

    pub(crate) fn check_v(&self, what: &'static str, v: &[Real]) -> Result<(), DimError> {
        if v.len() == self.nv {
            Ok(())
        } else {
            Err(DimError {
                what,
                expected: self.nv,
                got: v.len(),
            })
        }
    }
}
