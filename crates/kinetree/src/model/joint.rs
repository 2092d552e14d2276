//! Joint kinds: their configuration (`nq`) and velocity (`nv`) sizes, their
//! transform as a function of `q`, their motion subspace, and the
//! configuration-space operations (integrate, difference) on their slice of `q`.

use crate::math::tolerance::SERIES_ANGLE;
use crate::math::{Mat3, Quat, Real, Vec3};
use crate::spatial::Pose;

/// What a joint allows, as a user names it (URDF's types plus spherical).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum JointKind {
    /// Rotation about an axis, within limits. q: angle (rad).
    Revolute,
    /// Rotation about an axis without limits. q: angle (rad), not wrapped.
    Continuous,
    /// Translation along an axis. q: distance (m).
    Prismatic,
    /// Free rotation. q: unit quaternion `[x, y, z, w]`; v: angular velocity in the child frame.
    Spherical,
    /// Motion in the plane normal to the axis. q: `[x, y, θ]`; v: `[vx, vy, ω]` in the child frame.
    Planar,
    /// Six degrees of freedom. q: `[x, y, z, qx, qy, qz, qw]`;
    /// v: `[linear, angular]`, both in the child frame.
    Floating,
    /// No motion: merged into its parent body at build time.
    Fixed,
}

impl JointKind {
    /// The name used by URDF and by kinetree's JSON.
    pub fn name(self) -> &'static str {
        match self {
            JointKind::Revolute => "revolute",
            JointKind::Continuous => "continuous",
            JointKind::Prismatic => "prismatic",
            JointKind::Spherical => "spherical",
            JointKind::Planar => "planar",
            JointKind::Floating => "floating",
            JointKind::Fixed => "fixed",
        }
    }
    /// The kind a URDF names (`revolute`, `continuous`, `prismatic`, `fixed`, `floating`, `planar`) or `spherical`.
    pub fn from_name(s: &str) -> Option<JointKind> {
        Some(match s {
            "revolute" => JointKind::Revolute,
            "continuous" => JointKind::Continuous,
            "prismatic" => JointKind::Prismatic,
            "spherical" | "ball" => JointKind::Spherical,
            "planar" => JointKind::Planar,
            "floating" | "free" => JointKind::Floating,
            "fixed" => JointKind::Fixed,
            _ => return None,
        })
    }
    /// Configuration size.
    pub fn nq(self) -> usize {
        match self {
            JointKind::Revolute | JointKind::Continuous | JointKind::Prismatic => 1,
            JointKind::Spherical => 4,
            JointKind::Planar => 3,
            JointKind::Floating => 7,
            JointKind::Fixed => 0,
        }
    }
    /// Velocity size (degrees of freedom).
    pub fn nv(self) -> usize {
        match self {
            JointKind::Revolute | JointKind::Continuous | JointKind::Prismatic => 1,
            JointKind::Spherical | JointKind::Planar => 3,
            JointKind::Floating => 6,
            JointKind::Fixed => 0,
        }
    }
    /// Whether the joint's axis matters.
    pub fn uses_axis(self) -> bool {
        matches!(
            self,
            JointKind::Revolute | JointKind::Continuous | JointKind::Prismatic | JointKind::Planar
        )
    }
}

/// The joint's motion, specialised so that the hot loops do the least work.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum JointMotion {
    /// The world (joint 0).
    Universe,
    RevoluteX,
    RevoluteY,
    RevoluteZ,
    Revolute(Vec3),
    Prismatic(Vec3),
    Spherical,
    /// Translation along `u` and `w`, rotation about `n = u × w`.
    Planar {
        u: Vec3,
        w: Vec3,
        n: Vec3,
    },
    Floating,
}

impl JointMotion {
    pub(crate) fn new(kind: JointKind, axis: Vec3) -> JointMotion {
        match kind {
            JointKind::Revolute | JointKind::Continuous => {
                if axis == Vec3::X {
                    JointMotion::RevoluteX
                } else if axis == Vec3::Y {
                    JointMotion::RevoluteY
                } else if axis == Vec3::Z {
                    JointMotion::RevoluteZ
                } else {
                    JointMotion::Revolute(axis)
                }
            }
            JointKind::Prismatic => JointMotion::Prismatic(axis),
            JointKind::Spherical => JointMotion::Spherical,
            JointKind::Planar => {
                let n = axis;
                // Any in-plane unit vector: the world axis least aligned with n.
                let helper = if n.x().abs() < 0.9 { Vec3::X } else { Vec3::Y };
                let u = (helper - n.scale(helper.dot(n)))
                    .normalized()
                    .unwrap_or(Vec3::X);
                let w = n.cross(u);
                JointMotion::Planar { u, w, n }
            }
            JointKind::Floating => JointMotion::Floating,
            JointKind::Fixed => JointMotion::Universe,
        }
    }

    /// A rotation about one of the joint frame's axes.
    pub(crate) fn is_axis_rotation(&self) -> bool {
        matches!(
            self,
            JointMotion::RevoluteX | JointMotion::RevoluteY | JointMotion::RevoluteZ
        )
    }

    /// The axis of an axis rotation (0, 1, 2 for x, y, z; 2 otherwise).
    pub(crate) fn axis_index(&self) -> usize {
        match self {
            JointMotion::RevoluteX => 0,
            JointMotion::RevoluteY => 1,
            _ => 2,
        }
    }

    /// `world_from_parent · placement · M(q)`. For a rotation about a frame
    /// axis the product only mixes two columns, so no local pose is formed:
    /// what the kinematic chains (IK, workspace) spend their time on.
    #[inline(always)]
    pub(crate) fn world_pose(
        &self,
        world: &Pose,
        placement: &Pose,
        columns: Option<[(usize, Real); 3]>,
        q: &[Real],
    ) -> Pose {
        let axis = match *self {
            JointMotion::RevoluteX => 0,
            JointMotion::RevoluteY => 1,
            JointMotion::RevoluteZ => 2,
            _ => return world.compose(&self.local_pose(placement, q)),
        };
        let t = world.translation + world.rotation.mul_vec(placement.translation);
        let a = match columns {
            Some(cols) => {
                let w = &world.rotation;
                let [c0, c1, c2] = cols.map(|(m, sign)| w.col(m) * sign);
                Mat3::from_cols(c0, c1, c2)
            }
            None => world.rotation.mul_mat(&placement.rotation),
        };
        let (s, c) = crate::math::sin_cos(q[0]);
        let (c0, c1, c2) = (a.col(0), a.col(1), a.col(2));
        let r = match axis {
            0 => Mat3::from_cols(c0, c1 * c + c2 * s, c2 * c - c1 * s),
            1 => Mat3::from_cols(c0 * c - c2 * s, c1, c0 * s + c2 * c),
            _ => Mat3::from_cols(c0 * c + c1 * s, c1 * c - c0 * s, c2),
        };
        Pose::new(r, t)
    }

    /// `parent_from_child = placement · M(q)` for this joint's slice of `q`.
    #[inline(always)]
    pub(crate) fn local_pose(&self, placement: &Pose, q: &[Real]) -> Pose {
        let r = &placement.rotation;
        match *self {
            JointMotion::Universe => *placement,
            // Right-multiplying by an axis rotation only mixes two columns.
            JointMotion::RevoluteX => {
                let (s, c) = crate::math::sin_cos(q[0]);
                let (c0, c1, c2) = (r.col(0), r.col(1), r.col(2));
                Pose::new(
                    Mat3::from_cols(c0, c1 * c + c2 * s, c2 * c - c1 * s),
                    placement.translation,
                )
            }
            JointMotion::RevoluteY => {
                let (s, c) = crate::math::sin_cos(q[0]);
                let (c0, c1, c2) = (r.col(0), r.col(1), r.col(2));
                Pose::new(
                    Mat3::from_cols(c0 * c - c2 * s, c1, c0 * s + c2 * c),
                    placement.translation,
                )
            }
            JointMotion::RevoluteZ => {
                let (s, c) = crate::math::sin_cos(q[0]);
                let (c0, c1, c2) = (r.col(0), r.col(1), r.col(2));
                Pose::new(
                    Mat3::from_cols(c0 * c + c1 * s, c1 * c - c0 * s, c2),
                    placement.translation,
                )
            }
            JointMotion::Revolute(axis) => {
                let (s, c) = crate::math::sin_cos(q[0]);
                Pose::new(
                    r.mul_mat(&Mat3::from_axis_sin_cos(axis, s, c)),
                    placement.translation,
                )
            }
            JointMotion::Prismatic(axis) => {
                Pose::new(*r, placement.translation + r.mul_vec(axis.scale(q[0])))
            }
            // A floating base usually sits on the world with no offset.
            JointMotion::Floating if placement.is_identity() => self.joint_pose(q),
            // Skeletons (BVH, glTF) place joints by offsets alone: skip the rotation product.
            JointMotion::Spherical | JointMotion::Floating
                if placement.rotation == Mat3::IDENTITY =>
            {
                let m = self.joint_pose(q);
                Pose::new(m.rotation, placement.translation + m.translation)
            }
            _ => placement.compose(&self.joint_pose(q)),
        }
    }

    /// `M(q)`: the child frame in the joint's own frame.
    #[inline(always)]
    pub(crate) fn joint_pose(&self, q: &[Real]) -> Pose {
        match *self {
            JointMotion::Universe => Pose::IDENTITY,
            JointMotion::RevoluteX => Pose::new(Mat3::from_axis_angle(Vec3::X, q[0]), Vec3::ZERO),
            JointMotion::RevoluteY => Pose::new(Mat3::from_axis_angle(Vec3::Y, q[0]), Vec3::ZERO),
            JointMotion::RevoluteZ => Pose::new(Mat3::from_axis_angle(Vec3::Z, q[0]), Vec3::ZERO),
            JointMotion::Revolute(axis) => Pose::new(Mat3::from_axis_angle(axis, q[0]), Vec3::ZERO),
            JointMotion::Prismatic(axis) => Pose::from_translation(axis.scale(q[0])),
            JointMotion::Spherical => Pose::new(Quat::at(q, 0).to_rotation(), Vec3::ZERO),
            JointMotion::Planar { u, w, n } => Pose::new(
                Mat3::from_axis_angle(n, q[2]),
                u.scale(q[0]) + w.scale(q[1]),
            ),
            JointMotion::Floating => {
                Pose::new(Quat::at(q, 3).to_rotation(), Vec3::new(q[0], q[1], q[2]))
            }
        }
    }

    /// Column `k` of the motion subspace: `(linear, angular)` velocity of the
    /// child frame per unit of `v[k]`, in the child frame's axes, at its origin.
    #[inline(always)]
    pub(crate) fn motion_column(&self, k: usize) -> (Vec3, Vec3) {
        match *self {
            JointMotion::Universe => (Vec3::ZERO, Vec3::ZERO),
            JointMotion::RevoluteX => (Vec3::ZERO, Vec3::X),
            JointMotion::RevoluteY => (Vec3::ZERO, Vec3::Y),
            JointMotion::RevoluteZ => (Vec3::ZERO, Vec3::Z),
            JointMotion::Revolute(axis) => (Vec3::ZERO, axis),
            JointMotion::Prismatic(axis) => (axis, Vec3::ZERO),
            JointMotion::Spherical => (Vec3::ZERO, unit(k)),
            JointMotion::Planar { u, w, n } => match k {
                0 => (u, Vec3::ZERO),
                1 => (w, Vec3::ZERO),
                _ => (Vec3::ZERO, n),
            },
            JointMotion::Floating => {
                if k < 3 {
                    (unit(k), Vec3::ZERO)
                } else {
                    (Vec3::ZERO, unit(k - 3))
                }
            }
        }
    }

    /// Column `k` of the motion subspace in world axes, for a joint placed at
    /// `world_from_joint`: `(R v, R w)`, the angular part and the linear
    /// velocity of the point at the joint origin. Specialised so that aligned
    /// axes cost a column read.
    #[inline(always)]
    pub(crate) fn world_column(&self, world_from_joint: &Pose, k: usize) -> (Vec3, Vec3) {
        let r = &world_from_joint.rotation;
        match *self {
            JointMotion::RevoluteX => (Vec3::ZERO, r.col(0)),
            JointMotion::RevoluteY => (Vec3::ZERO, r.col(1)),
            JointMotion::RevoluteZ => (Vec3::ZERO, r.col(2)),
            JointMotion::Revolute(axis) => (Vec3::ZERO, r.mul_vec(axis)),
            JointMotion::Prismatic(axis) => (r.mul_vec(axis), Vec3::ZERO),
            JointMotion::Spherical => (Vec3::ZERO, r.col(k.min(2))),
            JointMotion::Floating if k < 3 => (r.col(k), Vec3::ZERO),
            JointMotion::Floating => (Vec3::ZERO, r.col((k - 3).min(2))),
            _ => {
                let (v, w) = self.motion_column(k);
                (r.mul_vec(v), r.mul_vec(w))
            }
        }
    }

    /// `q_out = q ⊕ v` on this joint's slices.
    pub(crate) fn integrate(&self, q: &[Real], v: &[Real], out: &mut [Real]) {
        match *self {
            JointMotion::Universe => {}
            JointMotion::Spherical => {
                let r = Quat::at(q, 0) * Quat::exp(Vec3::new(v[0], v[1], v[2]));
                put_quat(out, 0, &r.normalized().unwrap_or(Quat::IDENTITY));
            }
            JointMotion::Floating => {
                let m = JointMotion::Floating.joint_pose(q);
                let step = Pose::exp(Vec3::new(v[0], v[1], v[2]), Vec3::new(v[3], v[4], v[5]));
                let r = m.compose(&step);
                out[..3].copy_from_slice(&r.translation.0);
                // Compose quaternions directly so no precision is lost through matrices.
                let qr = (Quat::at(q, 3) * Quat::exp(Vec3::new(v[3], v[4], v[5])))
                    .normalized()
                    .unwrap_or(Quat::IDENTITY);
                put_quat(out, 3, &qr);
            }
            JointMotion::Planar { .. } => {
                let (s0, c0) = q[2].sin_cos();
                let (dx, dy) = se2_exp_translation(v[0], v[1], v[2]);
                out[0] = q[0] + c0 * dx - s0 * dy;
                out[1] = q[1] + s0 * dx + c0 * dy;
                out[2] = q[2] + v[2];
            }
            _ => out[0] = q[0] + v[0],
        }
    }

    /// `v_out = q1 ⊖ q0`: the velocity that moves `q0` to `q1` in unit time.
    pub(crate) fn difference(&self, kind: JointKind, q0: &[Real], q1: &[Real], out: &mut [Real]) {
        match *self {
            JointMotion::Universe => {}
            JointMotion::Spherical => {
                let d = (Quat::at(q0, 0).conjugate() * Quat::at(q1, 0)).log();
                out[..3].copy_from_slice(&d.0);
            }
            JointMotion::Floating => {
                let m0 = JointMotion::Floating.joint_pose(q0);
                let m1 = JointMotion::Floating.joint_pose(q1);
                let (v, w) = m0.inverse_compose(&m1).log();
                out[..3].copy_from_slice(&v.0);
                out[3..6].copy_from_slice(&w.0);
            }
            JointMotion::Planar { .. } => {
                let dth = wrap_angle(q1[2] - q0[2]);
                let (s0, c0) = q0[2].sin_cos();
                let (ex, ey) = (q1[0] - q0[0], q1[1] - q0[1]);
                let (bx, by) = (c0 * ex + s0 * ey, -s0 * ex + c0 * ey);
                let (vx, vy) = se2_log_translation(bx, by, dth);
                out[0] = vx;
                out[1] = vy;
                out[2] = dth;
            }
            _ => {
                let d = q1[0] - q0[0];
                out[0] = if kind == JointKind::Continuous {
                    wrap_angle(d)
                } else {
                    d
                };
            }
        }
    }
}

fn unit(k: usize) -> Vec3 {
    let mut v = Vec3::ZERO;
    v.0[k.min(2)] = 1.0;
    v
}

/// Stores `r` as `[x, y, z, w]` at `q[at..at + 4]`.
#[inline(always)]
pub(crate) fn put_quat(q: &mut [Real], at: usize, r: &Quat) {
    q[at..at + 4].copy_from_slice(&r.0);
}

/// An angle mapped to (-π, π] (one already there is returned as it is,
/// without the remainder, a library call on the baseline x86-64 target).
pub fn wrap_angle(a: Real) -> Real {
    use std::f64::consts::{PI, TAU};
    if a > -PI && a <= PI {
        return a;
    }
    let r = (a + PI).rem_euclid(TAU) - PI;
    if r <= -PI {
        r + TAU
    } else {
        r
    }
}

/// Translation part of the SE(2) exponential of a body twist `(vx, vy, ω)`.
fn se2_exp_translation(vx: Real, vy: Real, w: Real) -> (Real, Real) {
    let (a, b) = if w.abs() < SERIES_ANGLE {
        (1.0 - w * w / 6.0, w / 2.0)
    } else {
        (w.sin() / w, (1.0 - w.cos()) / w)
    };
    (a * vx - b * vy, b * vx + a * vy)
}

/// Inverse of [`se2_exp_translation`] for a given `ω`.
fn se2_log_translation(dx: Real, dy: Real, w: Real) -> (Real, Real) {
    let (a, b) = if w.abs() < SERIES_ANGLE {
        (1.0 - w * w / 6.0, w / 2.0)
    } else {
        (w.sin() / w, (1.0 - w.cos()) / w)
    };
    let det = a * a + b * b;
    ((a * dx + b * dy) / det, (-b * dx + a * dy) / det)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn specialised_revolute_equals_generic() {
        let placement = Pose::from_xyz_rpy(Vec3::new(0.1, 0.2, 0.3), Vec3::new(0.4, -0.5, 0.6));
        for (special, axis) in [
            (JointMotion::RevoluteX, Vec3::X),
            (JointMotion::RevoluteY, Vec3::Y),
            (JointMotion::RevoluteZ, Vec3::Z),
        ] {
            let a = special.local_pose(&placement, &[0.77]);
            let b = placement.compose(&JointMotion::Revolute(axis).joint_pose(&[0.77]));
            assert!(a.rotation.max_abs_diff(&b.rotation) < 1e-15);
        }
    }

    #[test]
    fn wrap_angle_range() {
        use std::f64::consts::PI;
        assert!((wrap_angle(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(-PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(0.5) - 0.5).abs() < 1e-15);
        assert!((wrap_angle(-7.0) - (-7.0 + 2.0 * PI)).abs() < 1e-12);
    }

    #[test]
    fn planar_difference_inverts_integrate() {
        let m = JointMotion::new(JointKind::Planar, Vec3::Z);
        let q = [0.3, -0.2, 1.0];
        let v = [0.5, 0.7, -1.3];
        let mut q1 = [0.0; 3];
        m.integrate(&q, &v, &mut q1);
        let mut d = [0.0; 3];
        m.difference(JointKind::Planar, &q, &q1, &mut d);
        for k in 0..3 {
            assert!((d[k] - v[k]).abs() < 1e-12, "{d:?}");
        }
    }
}
