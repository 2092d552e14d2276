//! `Pose`: a rigid transform `a_from_b`, mapping points of frame `b` into frame `a`.

use crate::math::tolerance::POSE_SERIES_ANGLE;
use crate::math::{Mat3, Quat, Real, Vec3};

/// A rigid transform: `p_a = rotation · p_b + translation`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Pose {
    /// `a_from_b`'s rotation: the columns are b's axes in a.
    pub rotation: Mat3,
    /// b's origin in a (m).
    pub translation: Vec3,
}

impl Pose {
    /// No rotation, no translation.
    pub const IDENTITY: Pose = Pose {
        rotation: Mat3::IDENTITY,
        translation: Vec3::ZERO,
    };

    /// From a rotation and a translation.
    pub fn new(rotation: Mat3, translation: Vec3) -> Pose {
        Pose {
            rotation,
            translation,
        }
    }
    /// A pure translation.
    pub fn from_translation(t: Vec3) -> Pose {
        Pose::new(Mat3::IDENTITY, t)
    }
    /// URDF's `<origin xyz rpy>`.
    pub fn from_xyz_rpy(xyz: Vec3, rpy: Vec3) -> Pose {
        Pose::new(Mat3::from_rpy(rpy.0[0], rpy.0[1], rpy.0[2]), xyz)
    }
    /// `self · o`: with `self = a_from_b`, `o = b_from_c`, gives `a_from_c`.
    #[inline(always)]
    pub fn compose(&self, o: &Pose) -> Pose {
        Pose {
            rotation: self.rotation.mul_mat(&o.rotation),
            translation: self.rotation.mul_vec(o.translation) + self.translation,
        }
    }
    /// `b_from_a` for `self = a_from_b`.
    pub fn inverse(&self) -> Pose {
        let rt = self.rotation.transpose();
        Pose {
            rotation: rt,
            translation: -rt.mul_vec(self.translation),
        }
    }
    /// `selfᵀ · o` = `inverse(self) · o`, without forming the inverse.
    pub fn inverse_compose(&self, o: &Pose) -> Pose {
        let rt = self.rotation.transpose();
        Pose {
            rotation: rt.mul_mat(&o.rotation),
            translation: rt.mul_vec(o.translation - self.translation),
        }
    }
    /// `R p + t`: a point of b in a.
    #[inline(always)]
    pub fn transform_point(&self, p: Vec3) -> Vec3 {
        self.rotation.mul_vec(p) + self.translation
    }
    /// Whether exactly the identity.
    pub fn is_identity(&self) -> bool {
        self.rotation == Mat3::IDENTITY && self.translation == Vec3::ZERO
    }
    /// Whether every entry is finite.
    pub fn is_finite(&self) -> bool {
        self.rotation.is_finite() && self.translation.is_finite()
    }

    /// `exp` of a body twist `[v, w]` (linear, angular), as used to integrate a
    /// floating joint: the pose reached after moving with constant body velocity
    /// for one unit of time.
    pub fn exp(v: Vec3, w: Vec3) -> Pose {
        let theta = w.norm();
        let r = Mat3::exp(w);
        // V = I + (1 - cos θ)/θ² [w] + (θ - sin θ)/θ³ [w]²
        let (a, b) = if theta < POSE_SERIES_ANGLE {
            let t2 = theta * theta;
            (0.5 - t2 / 24.0, 1.0 / 6.0 - t2 / 120.0)
        } else {
            let t2 = theta * theta;
            (
                (1.0 - theta.cos()) / t2,
                (theta - theta.sin()) / (t2 * theta),
            )
        };
        let wx = Mat3::skew(w);
        let v_mat = Mat3::IDENTITY + wx.scale(a) + wx.mul_mat(&wx).scale(b);
        Pose::new(r, v_mat.mul_vec(v))
    }

    /// The body twist `[v, w]` whose `exp` is `self` (inverse of [`Pose::exp`]).
    pub fn log(&self) -> (Vec3, Vec3) {
        let w = Quat::from_rotation(&self.rotation).log();
        let theta = w.norm();
        let wx = Mat3::skew(w);
        // V⁻¹ = I - [w]/2 + (1/θ² - (1 + cos θ)/(2 θ sin θ)) [w]²
        let c: Real = if theta < POSE_SERIES_ANGLE {
            1.0 / 12.0 + theta * theta / 720.0
        } else {
            1.0 / (theta * theta) - (1.0 + theta.cos()) / (2.0 * theta * theta.sin())
        };
        let v_inv = Mat3::IDENTITY + wx.scale(-0.5) + wx.mul_mat(&wx).scale(c);
        (v_inv.mul_vec(self.translation), w)
    }
}

impl std::ops::Mul for Pose {
    type Output = Pose;
    /// `a_from_b * b_from_c = a_from_c` (as [`Pose::compose`]).
    #[inline(always)]
    fn mul(self, o: Pose) -> Pose {
        self.compose(&o)
    }
}

impl std::ops::Mul<Vec3> for Pose {
    type Output = Vec3;
    /// `a_from_b * p_b = p_a`: the point mapped (as [`Pose::transform_point`]).
    #[inline(always)]
    fn mul(self, p: Vec3) -> Vec3 {
        self.transform_point(p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn compose_inverse_is_identity() {
        let a = Pose::from_xyz_rpy(Vec3::new(1.0, -2.0, 0.5), Vec3::new(0.3, 0.2, -1.0));
        let i = a.compose(&a.inverse());
        assert!(i.rotation.max_abs_diff(&Mat3::IDENTITY) < 1e-15);
        assert!(i.translation.norm() < 1e-15);
        let b = Pose::from_xyz_rpy(Vec3::new(0.1, 0.2, 0.3), Vec3::new(-0.3, 1.2, 0.4));
        let d = a.inverse_compose(&b);
        let e = a.inverse().compose(&b);
        assert!(d.rotation.max_abs_diff(&e.rotation) < 1e-15);
        assert!(d.translation.max_abs_diff(e.translation) < 1e-15);
    }

    #[test]
    fn exp_log_round_trip() {
        for (v, w) in [
            (Vec3::new(0.3, -1.0, 2.0), Vec3::new(0.5, 1.2, -0.7)),
            (Vec3::new(0.3, -1.0, 2.0), Vec3::new(1e-9, 0.0, 0.0)),
            (Vec3::new(0.0, 0.0, 0.0), Vec3::new(0.0, 0.0, 3.0)),
        ] {
            let (v2, w2) = Pose::exp(v, w).log();
            assert!(v2.max_abs_diff(v) < 1e-10, "{v2:?} vs {v:?}");
            assert!(w2.max_abs_diff(w) < 1e-10);
        }
    }
}
