//! `SpatialMatrix`: a symmetric 6×6 operator from motions to forces, stored as
//! blocks `[[A, B], [Bᵀ, C]]` (A: linear–linear, B: linear–angular, C:
//! angular–angular). Composite and articulated inertias are of this kind.

use crate::math::Mat3;
use crate::spatial::{Force, Motion, Pose, SpatialInertia};

/// A symmetric 6×6 matrix `[[a, b], [bᵀ, c]]` mapping motions to forces: an articulated inertia.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpatialMatrix {
    /// The linear–linear block.
    pub a: Mat3,
    /// The linear–angular block.
    pub b: Mat3,
    /// The angular–angular block.
    pub c: Mat3,
}

impl Default for SpatialMatrix {
    fn default() -> Self {
        SpatialMatrix::ZERO
    }
}

impl SpatialMatrix {
    /// Zero.
    pub const ZERO: SpatialMatrix = SpatialMatrix {
        a: Mat3::ZERO,
        b: Mat3::ZERO,
        c: Mat3::ZERO,
    };

    /// The force `self · m`.
    #[inline(always)]
    pub fn apply(&self, m: Motion) -> Force {
        Force::new(
            self.a.mul_vec(m.linear) + self.b.mul_vec(m.angular),
            self.b.tr_mul_vec(m.linear) + self.c.mul_vec(m.angular),
        )
    }

    /// `self += o`.
    #[inline(always)]
    pub fn add_assign(&mut self, o: &SpatialMatrix) {
        self.a = self.a + o.a;
        self.b = self.b + o.b;
        self.c = self.c + o.c;
    }

    /// `self -= a bᵀ`, block by block. Only valid inside a sum of such terms
    /// that is symmetric as a whole (the lower-left block is implied).
    #[inline(always)]
    pub fn sub_outer_pair(&mut self, a: Force, b: Force) {
        self.a = self.a - Mat3::outer(a.linear, b.linear);
        self.b = self.b - Mat3::outer(a.linear, b.angular);
        self.c = self.c - Mat3::outer(a.angular, b.angular);
    }

    /// The same operator for motions and forces expressed in frame `a`, given
    /// `a_from_b` (`self` acts in `b`): `X* · self · X⁻¹`.
    pub fn transformed(&self, a_from_b: &Pose) -> SpatialMatrix {
        let r = &a_from_b.rotation;
        let a = self.a.rotate_symmetric(r);
        let b = r.mul_mat(&self.b).mul_mat(&r.transpose());
        let c = self.c.rotate_symmetric(r);
        // Shift the reference point by p: with P = [p]×,
        // A' = A, B' = B - A P, C' = C + P B + (P B)ᵀ - P A P.
        let p = a_from_b.translation;
        let ap = a.mul_skew(p);
        let pb = Mat3::skew_mul(p, &b);
        let pap = Mat3::skew_mul(p, &ap);
        let b2 = b - ap;
        let c2 = c + pb + pb.transpose() - pap;
        SpatialMatrix { a, b: b2, c: c2 }
    }
}

impl From<&SpatialInertia> for SpatialMatrix {
    fn from(i: &SpatialInertia) -> SpatialMatrix {
        SpatialMatrix {
            a: Mat3::IDENTITY.scale(i.mass),
            b: Mat3::skew(-i.h),
            c: i.rot_origin,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vec3;
    use crate::spatial::Inertia;

    #[test]
    fn matrix_form_agrees_with_rigid_form_and_transforms() {
        let inertia = Inertia::new(
            2.5,
            Vec3::new(0.1, -0.3, 0.2),
            Mat3([[0.3, 0.01, -0.02], [0.01, 0.4, 0.03], [-0.02, 0.03, 0.5]]),
        );
        let rigid = SpatialInertia::from(&inertia);
        let m = SpatialMatrix::from(&rigid);
        let v = Motion::new(Vec3::new(0.3, 1.0, -2.0), Vec3::new(0.7, -0.1, 0.4));
        let (f1, f2) = (rigid.apply(v), m.apply(v));
        assert!(
            f1.linear.max_abs_diff(f2.linear) < 1e-14
                && f1.angular.max_abs_diff(f2.angular) < 1e-14
        );
        // Transforming the operator equals transforming the body.
        let x = Pose::from_xyz_rpy(Vec3::new(1.0, -0.5, 0.25), Vec3::new(0.3, -1.2, 2.0));
        let moved = SpatialMatrix::from(&SpatialInertia::from(&inertia.transformed(&x)));
        let t = m.transformed(&x);
        assert!(t.a.max_abs_diff(&moved.a) < 1e-13);
        assert!(t.b.max_abs_diff(&moved.b) < 1e-13);
        assert!(t.c.max_abs_diff(&moved.c) < 1e-13);
        // X* I X⁻¹ v = X* (I (X⁻¹ v)).
        let lhs = t.apply(v);
        let rhs = x.act_force(m.apply(x.act_inv_motion(v)));
        assert!(
            lhs.linear.max_abs_diff(rhs.linear) < 1e-13
                && lhs.angular.max_abs_diff(rhs.angular) < 1e-13
        );
    }
}
