//! `Data`: the reusable workspace of the algorithms, one per thread. Sized once
//! from a [`Model`]; algorithms write into it and allocate nothing.

use crate::kinematics::Jacobian;
use crate::math::{Real, Vec3};
use crate::model::Model;
use crate::spatial::{Force, Motion, Pose, SpatialInertia, SpatialMatrix};

/// The workspace of the algorithms for one model: every buffer sized once, so that the algorithms allocate nothing. It remembers the shape of the model it was made for, and every algorithm refuses a `Data` of another shape.
#[derive(Clone, Debug)]
pub struct Data {
    /// `parent_from_joint` at the last `q` given to forward kinematics.
    pub parent_from_joint: Vec<Pose>,
    /// `world_from_joint`, per joint.
    pub world_from_joint: Vec<Pose>,
    /// `world_from_frame`, per frame (after [`crate::kinematics::update_frame_placements`]).
    pub world_from_frame: Vec<Pose>,
    /// Every joint's columns in world axes at the world origin (after
    /// [`crate::kinematics::compute_joint_jacobians`]).
    pub joint_jacobians: Jacobian,
    /// Center of mass of the whole model in world axes (after [`crate::kinematics::center_of_mass`]).
    pub com: Vec3,
    /// Joint torques (nv), the output of [`crate::dynamics::rnea`] and its relatives.
    pub tau: Vec<Real>,
    /// Joint accelerations (nv), the output of [`crate::dynamics::aba`].
    pub ddq: Vec<Real>,
    /// The joint-space mass matrix (nv × nv, row-major, both triangles), from
    /// [`crate::dynamics::crba`] (which also leaves `joint_jacobians` filled).
    pub mass_matrix: Vec<Real>,
    /// Scratch of the dynamics algorithms; its contents between calls mean nothing.
    pub(crate) dynamics: DynamicsScratch,
    /// The shape of the model this was made for: joints, nq, nv.
    pub(crate) shape: [usize; 3],
}

/// Per-joint intermediate quantities of RNEA, CRBA and ABA, in joint frames.
#[derive(Clone, Debug)]
pub(crate) struct DynamicsScratch {
    /// Body velocity and acceleration.
    pub v: Vec<Motion>,
    pub a: Vec<Motion>,
    /// Body force (RNEA) or bias force (ABA).
    pub f: Vec<Force>,
    /// Velocity-product acceleration `v × vJ` (ABA).
    pub c: Vec<Motion>,
    /// Articulated inertia (ABA).
    pub inertia: Vec<SpatialMatrix>,
    /// Composite rigid-body inertia in world axes (CRBA).
    pub composite: Vec<SpatialInertia>,
    /// `U = I_A S`, per entry of `v`.
    pub u_cols: Vec<Force>,
    /// `u = τ - Sᵀ p_A`, per entry of `v`, then `D⁻¹ u`.
    pub u: Vec<Real>,
    /// `D⁻¹ = (Sᵀ I_A S)⁻¹` per joint, row-major nv_j × nv_j (at most 6 × 6).
    pub d_inv: Vec<[Real; 36]>,
    /// The sparse factorization `M = Lᵀ D L` (nv × nv, row-major).
    pub mass_factor: Vec<Real>,
}

impl Data {
    /// A workspace for `model`.
    pub fn new(model: &Model) -> Data {
        Data {
            shape: Data::shape_of(model),
            parent_from_joint: vec![Pose::IDENTITY; model.njoints()],
            world_from_joint: vec![Pose::IDENTITY; model.njoints()],
            world_from_frame: vec![Pose::IDENTITY; model.frames.len()],
            joint_jacobians: Jacobian::zeros(model.nv),
            com: Vec3::ZERO,
            tau: vec![0.0; model.nv],
            ddq: vec![0.0; model.nv],
            mass_matrix: vec![0.0; model.nv * model.nv],
            dynamics: DynamicsScratch {
                v: vec![Motion::ZERO; model.njoints()],
                a: vec![Motion::ZERO; model.njoints()],
                f: vec![Force::ZERO; model.njoints()],
                c: vec![Motion::ZERO; model.njoints()],
                inertia: vec![SpatialMatrix::ZERO; model.njoints()],
                composite: vec![SpatialInertia::ZERO; model.njoints()],
                u_cols: vec![Force::ZERO; model.nv],
                u: vec![0.0; model.nv],
                d_inv: vec![[0.0; 36]; model.njoints()],
                mass_factor: vec![0.0; model.nv * model.nv],
            },
        }
    }

    /// Joints, nq and nv of `model`: what a `Data` must have been made for.
    pub(crate) fn shape_of(model: &Model) -> [usize; 3] {
        [model.njoints(), model.nq, model.nv]
    }

    /// Grows the frame buffer after frames were added to the model.
    pub fn sync_frames(&mut self, model: &Model) {
        self.world_from_frame
            .resize(model.frames.len(), Pose::IDENTITY);
    }
}
