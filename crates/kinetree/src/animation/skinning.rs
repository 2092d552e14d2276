//! Skinning: a mesh's vertices moved by the joints they are bound to, with
//! up to four influences each. Any model's clip can drive it: the joint
//! matrices are `world_from_bone · bone_from_mesh` (the inverse bind), from
//! forward kinematics ([`bone_matrices`]) or from a file's own scene (glTF).
//!
//! Linear blend skinning moves a vertex by `Σ wᵢ Jᵢ p`; dual-quaternion
//! skinning blends the joints' rigid motions as dual quaternions, which
//! keeps volume where joints twist and equals linear skinning where a
//! vertex has one influence. Joint matrices are affine (`Mat4`, row-major);
//! dual quaternions take their rotation part.

use std::fmt;

use crate::data::Data;
use crate::math::{linear_part, mul4, transform_point4, Mat4, Quat, Real, Vec3};
use crate::model::{FrameId, Model};
use crate::spatial::Pose;

/// How a skinned vertex is deformed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SkinMethod {
    /// `v = Σ wᵢ Jᵢ p`.
    Linear,
    /// Blend the joints' rigid motions as dual quaternions (keeps volume where
    /// joints twist; equal to linear where a vertex has one influence).
    DualQuaternion,
}

/// A mesh bound to joints: per vertex a position (and a normal, when the
/// mesh has them), four joint indices and their weights (summing to one).
#[derive(Clone, Copy, Debug)]
pub struct SkinBinding<'a> {
    /// Rest positions, in the mesh's frame.
    pub positions: &'a [[Real; 3]],
    /// Rest normals (empty, or one per vertex).
    pub normals: &'a [[Real; 3]],
    /// Indices into the joint matrices.
    pub joints: &'a [[usize; 4]],
    /// Their weights; a zero weight is skipped.
    pub weights: &'a [[Real; 4]],
}

/// Why a skin could not be evaluated.
#[derive(Clone, Debug, PartialEq)]
pub enum SkinError {
    /// The binding's lists, the output or the bones and inverse binds do
    /// not have matching lengths.
    Lengths {
        /// Which list.
        what: &'static str,
        /// The length expected.
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// A vertex names a joint past the joint matrices.
    JointIndex {
        /// The vertex.
        vertex: usize,
        /// The joint it names.
        joint: usize,
        /// How many joint matrices there are.
        joints: usize,
    },
    /// A bone names a frame the model lacks.
    NoSuchFrame(FrameId),
}

impl fmt::Display for SkinError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SkinError::Lengths {
                what,
                expected,
                got,
            } => write!(f, "{what} has {got} entries, expected {expected}"),
            SkinError::JointIndex {
                vertex,
                joint,
                joints,
            } => write!(
                f,
                "vertex {vertex} is bound to joint {joint}, but there are {joints} joint matrices"
            ),
            SkinError::NoSuchFrame(b) => write!(f, "bone frame {b} is not in the model"),
        }
    }
}

impl std::error::Error for SkinError {}

impl SkinBinding<'_> {
    /// The number of vertices.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// Whether the mesh has no vertices.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// That the lists agree and every influence with a weight names one of
    /// `joints` joint matrices.
    pub fn check(&self, joints: usize) -> Result<(), SkinError> {
        let n = self.positions.len();
        for (what, len) in [
            ("joints", self.joints.len()),
            ("weights", self.weights.len()),
        ] {
            if len != n {
                return Err(SkinError::Lengths {
                    what,
                    expected: n,
                    got: len,
                });
            }
        }
        if !self.normals.is_empty() && self.normals.len() != n {
            return Err(SkinError::Lengths {
                what: "normals",
                expected: n,
                got: self.normals.len(),
            });
        }
        for (vertex, (js, ws)) in self.joints.iter().zip(self.weights).enumerate() {
            for (&joint, &w) in js.iter().zip(ws) {
                if w != 0.0 && joint >= joints {
                    return Err(SkinError::JointIndex {
                        vertex,
                        joint,
                        joints,
                    });
                }
            }
        }
        Ok(())
    }
}

/// Joint matrices for a model's pose: `world_from_frame(bones[k]) ·
/// inverse_bind[k]`, from the frame placements in `data` (after
/// [`crate::kinematics::frames_forward_kinematics`]), into `out`.
///
/// # Errors
/// Bones and inverse binds of different lengths, or a bone the model lacks.
pub fn bone_matrices(
    model: &Model,
    data: &Data,
    bones: &[FrameId],
    inverse_bind: &[Mat4],
    out: &mut Vec<Mat4>,
) -> Result<(), SkinError> {
    if inverse_bind.len() != bones.len() {
        return Err(SkinError::Lengths {
            what: "inverse binds",
            expected: bones.len(),
            got: inverse_bind.len(),
        });
    }
    out.clear();
    for (&b, ib) in bones.iter().zip(inverse_bind) {
        if b >= model.frames().len() || b >= data.world_from_frame.len() {
            return Err(SkinError::NoSuchFrame(b));
        }
        out.push(mul4(&pose_matrix(&data.world_from_frame[b]), ib));
    }
    Ok(())
}

/// The affine matrix of a pose.
pub fn pose_matrix(p: &Pose) -> Mat4 {
    crate::math::affine(&p.rotation, p.translation)
}

/// Reusable skinning state: allocation-free once warm.
#[derive(Clone, Debug, Default)]
pub struct Skinner {
    duals: Vec<([Real; 4], [Real; 4])>,
}

impl Skinner {
    /// Skinned positions of `binding` with joint matrices `joints`, into
    /// `out` (one per vertex).
    ///
    /// # Errors
    /// See [`SkinBinding::check`]; `out` of another length than the vertices.
    pub fn skin(
        &mut self,
        binding: &SkinBinding,
        joints: &[Mat4],
        method: SkinMethod,
        out: &mut [[Real; 3]],
    ) -> Result<(), SkinError> {
        binding.check(joints.len())?;
        check_out(binding.len(), out.len())?;
        let vertices = binding
            .positions
            .iter()
            .zip(binding.joints.iter().zip(binding.weights))
            .zip(out.iter_mut());
        match method {
            SkinMethod::Linear => {
                for ((p, (js, ws)), o) in vertices {
                    let mut acc = [0.0; 3];
                    for (&j, &w) in js.iter().zip(ws) {
                        if w == 0.0 {
                            continue;
                        }
                        let moved = transform_point4(&joints[j], *p);
                        for (a, m) in acc.iter_mut().zip(moved) {
                            *a += w * m;
                        }
                    }
                    *o = acc;
                }
            }
            SkinMethod::DualQuaternion => {
                self.duals.clear();
                self.duals.extend(joints.iter().map(to_dual));
                for ((p, (js, ws)), o) in vertices {
                    *o = dual_quaternion_point(&self.duals, js, ws, *p);
                }
            }
        }
        Ok(())
    }

    /// Skinned normals of `binding` into `out` (one per vertex; nothing
    /// when the mesh has none): the joints' rotations blended as the
    /// positions are (the linear blend of the matrices' 3×3 parts, or the
    /// blended dual quaternion's rotation), renormalised.
    ///
    /// # Errors
    /// See [`SkinBinding::check`]; `out` of another length than the normals.
    pub fn skin_normals(
        &mut self,
        binding: &SkinBinding,
        joints: &[Mat4],
        method: SkinMethod,
        out: &mut [[Real; 3]],
    ) -> Result<(), SkinError> {
        binding.check(joints.len())?;
        check_out(binding.normals.len(), out.len())?;
        if method == SkinMethod::DualQuaternion {
            self.duals.clear();
            self.duals.extend(joints.iter().map(to_dual));
        }
        let vertices = binding
            .normals
            .iter()
            .zip(binding.joints.iter().zip(binding.weights))
            .zip(out.iter_mut());
        for ((n, (js, ws)), o) in vertices {
            let v = match method {
                SkinMethod::Linear => {
                    let mut acc = Vec3::ZERO;
                    for (&j, &w) in js.iter().zip(ws) {
                        if w != 0.0 {
                            acc += linear_part(&joints[j]).mul_vec(Vec3(*n)).scale(w);
                        }
                    }
                    acc.0
                }
                SkinMethod::DualQuaternion => {
                    // A direction: the blended motion's rotation only (the translation cancels).
                    let moved = dual_quaternion_point(&self.duals, js, ws, *n);
                    let origin = dual_quaternion_point(&self.duals, js, ws, [0.0; 3]);
                    [
                        moved[0] - origin[0],
                        moved[1] - origin[1],
                        moved[2] - origin[2],
                    ]
                }
            };
            let len = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            *o = if len > 0.0 { v.map(|x| x / len) } else { *n };
        }
        Ok(())
    }
}

fn check_out(expected: usize, got: usize) -> Result<(), SkinError> {
    if expected == got {
        Ok(())
    } else {
        Err(SkinError::Lengths {
            what: "the output",
            expected,
            got,
        })
    }
}

/// A rigid joint matrix as a dual quaternion `(real, dual)`, both `[x, y, z, w]`.
fn to_dual(m: &Mat4) -> ([Real; 4], [Real; 4]) {
    let q = Quat::from_rotation(&linear_part(m));
    let t = Quat([m[0][3], m[1][3], m[2][3], 0.0]);
    // dual = ½ t ⊗ q
    let d = (t * q).0.map(|x| 0.5 * x);
    (q.0, d)
}

/// A point moved by the blend of its joints' dual quaternions.
fn dual_quaternion_point(
    duals: &[([Real; 4], [Real; 4])],
    js: &[usize; 4],
    ws: &[Real; 4],
    p: [Real; 3],
) -> [Real; 3] {
    let (mut real, mut dual) = ([0.0; 4], [0.0; 4]);
    let mut first: Option<[Real; 4]> = None;
    for (&j, &w) in js.iter().zip(ws) {
        if w == 0.0 {
            continue;
        }
        let (q, d) = duals[j];
        // Keep every rotation on the first one's hemisphere.
        let s = match first {
            None => {
                first = Some(q);
                1.0
            }
            Some(f) if (0..4).map(|k| f[k] * q[k]).sum::<Real>() < 0.0 => -1.0,
            Some(_) => 1.0,
        };
        for k in 0..4 {
            real[k] += w * s * q[k];
            dual[k] += w * s * d[k];
        }
    }
    let n = real.iter().map(|x| x * x).sum::<Real>().sqrt();
    if n == 0.0 {
        return p;
    }
    let (real, dual) = (Quat(real.map(|x| x / n)), Quat(dual.map(|x| x / n)));
    // t = 2 dual ⊗ conj(real)
    let t = (dual * real.conjugate()).0;
    let v = real.to_rotation().mul_vec(Vec3(p));
    [
        v.0[0] + 2.0 * t[0],
        v.0[1] + 2.0 * t[1],
        v.0[2] + 2.0 * t[2],
    ]
}
