//! Rigid-body inertia: mass, center of mass and rotational inertia.

use crate::math::{Mat3, Real, Vec3};
use crate::spatial::{Force, Motion, Pose};

/// The inertia of a rigid body, expressed in some body frame `b`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inertia {
    /// Mass (kg).
    pub mass: Real,
    /// Center of mass in frame `b` (m).
    pub com: Vec3,
    /// Rotational inertia about the center of mass, in the axes of `b` (kg·m²).
    pub inertia_com: Mat3,
}

impl Default for Inertia {
    fn default() -> Self {
        Inertia::ZERO
    }
}

impl Inertia {
    /// No mass.
    pub const ZERO: Inertia = Inertia {
        mass: 0.0,
        com: Vec3::ZERO,
        inertia_com: Mat3::ZERO,
    };

    /// From mass (kg), centre of mass (m) and the inertia about it (kg·m²).
    pub fn new(mass: Real, com: Vec3, inertia_com: Mat3) -> Inertia {
        Inertia {
            mass,
            com,
            inertia_com,
        }
    }

    /// The same body, expressed in frame `a`, given `a_from_b`.
    pub fn transformed(&self, a_from_b: &Pose) -> Inertia {
        let r = &a_from_b.rotation;
        Inertia {
            mass: self.mass,
            com: a_from_b.transform_point(self.com),
            inertia_com: r.mul_mat(&self.inertia_com).mul_mat(&r.transpose()),
        }
    }

    /// The inertia of two bodies rigidly joined (both in the same frame).
    pub fn combined(&self, o: &Inertia) -> Inertia {
        let m = self.mass + o.mass;
        if m <= 0.0 {
            return Inertia::ZERO;
        }
        let com = (self.com.scale(self.mass) + o.com.scale(o.mass)).scale(1.0 / m);
        // Parallel-axis theorem for each part about the new center.
        let shift = |i: &Inertia| {
            let d = i.com - com;
            let dd = Mat3::IDENTITY.scale(d.dot(d));
            let outer = Mat3::from_cols(d.scale(d.0[0]), d.scale(d.0[1]), d.scale(d.0[2]));
            i.inertia_com + (dd - outer).scale(i.mass)
        };
        Inertia {
            mass: m,
            com,
            inertia_com: shift(self) + shift(o),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spatial_form_transforms_and_adds_like_the_body() {
        let a = Inertia::new(
            1.5,
            Vec3::new(0.1, 0.2, -0.3),
            Mat3([[0.2, 0.01, 0.0], [0.01, 0.3, 0.02], [0.0, 0.02, 0.4]]),
        );
        let b = Inertia::new(0.5, Vec3::new(-0.4, 0.0, 0.3), Mat3::IDENTITY.scale(0.05));
        let x = Pose::from_xyz_rpy(Vec3::new(0.5, -1.0, 2.0), Vec3::new(1.0, -0.3, 0.7));
        let direct = SpatialInertia::from(&a.transformed(&x));
        let via = SpatialInertia::from(&a).transformed(&x);
        let centred = SpatialInertia::from_center_form(&a, &x);
        assert!((direct.h - centred.h).norm() < 1e-14);
        assert!(direct.rot_origin.max_abs_diff(&centred.rot_origin) < 1e-13);
        assert!((direct.h - via.h).norm() < 1e-14);
        assert!(direct.rot_origin.max_abs_diff(&via.rot_origin) < 1e-13);
        let mut sum = SpatialInertia::from(&a);
        sum.add_assign(&SpatialInertia::from(&b));
        let combined = SpatialInertia::from(&a.combined(&b));
        assert!((sum.h - combined.h).norm() < 1e-14);
        assert!(sum.rot_origin.max_abs_diff(&combined.rot_origin) < 1e-13);
    }

    #[test]
    fn combining_two_points_gives_the_textbook_dumbbell() {
        let a = Inertia::new(1.0, Vec3::new(-1.0, 0.0, 0.0), Mat3::ZERO);
        let b = Inertia::new(1.0, Vec3::new(1.0, 0.0, 0.0), Mat3::ZERO);
        let c = a.combined(&b);
        assert_eq!(c.mass, 2.0);
        assert!(c.com.norm() < 1e-15);
        // About y and z: 2 · 1 · 1²; about x: 0.
        assert!((c.inertia_com.0[1][1] - 2.0).abs() < 1e-15);
        assert!((c.inertia_com.0[2][2] - 2.0).abs() < 1e-15);
        assert!(c.inertia_com.0[0][0].abs() < 1e-15);
    }
}

/// A rigid body's inertia in the form the recursive algorithms use: mass,
/// first moment `h = m·c`, and rotational inertia about the frame origin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpatialInertia {
    /// Mass (kg).
    pub mass: Real,
    /// `m · c`: the first moment (kg·m).
    pub h: Vec3,
    /// The inertia about the frame's origin (kg·m²).
    pub rot_origin: Mat3,
}

impl SpatialInertia {
    /// No mass.
    pub const ZERO: SpatialInertia = SpatialInertia {
        mass: 0.0,
        h: Vec3::ZERO,
        rot_origin: Mat3::ZERO,
    };

    /// The momentum `I·v` of a body moving at `v`.
    #[inline(always)]
    pub fn apply(&self, v: Motion) -> Force {
        Force::new(
            v.linear.scale(self.mass) - self.h.cross(v.angular),
            self.rot_origin.mul_vec(v.angular) + self.h.cross(v.linear),
        )
    }
}

impl SpatialInertia {
    /// The same body seen from frame `a`, given `a_from_b` (`self` in `b`).
    #[inline(always)]
    pub fn transformed(&self, a_from_b: &Pose) -> SpatialInertia {
        let r = &a_from_b.rotation;
        let p = a_from_b.translation;
        let u = r.mul_vec(self.h);
        // R I Rᵀ - (p uᵀ + u pᵀ) - m p pᵀ + (2 u·p + m |p|²) 1
        let w = u + p.scale(0.5 * self.mass);
        let diag = 2.0 * u.dot(p) + self.mass * p.dot(p);
        let mut rot = self.rot_origin.rotate_symmetric(r) - Mat3::outer(p, w) - Mat3::outer(w, p);
        rot.0[0][0] += diag;
        rot.0[1][1] += diag;
        rot.0[2][2] += diag;
        SpatialInertia {
            mass: self.mass,
            h: u + p.scale(self.mass),
            rot_origin: rot,
        }
    }

    /// `self += o`.
    #[inline(always)]
    pub fn add_assign(&mut self, o: &SpatialInertia) {
        self.mass += o.mass;
        self.h += o.h;
        self.rot_origin = self.rot_origin + o.rot_origin;
    }
}

impl SpatialInertia {
    /// A body given about its center of mass in frame `b`, seen from frame
    /// `a` (`a_from_b`): cheaper than [`SpatialInertia::transformed`] because
    /// the inertia about the center rotates without the shift terms.
    #[inline(always)]
    pub fn from_center_form(i: &Inertia, a_from_b: &Pose) -> SpatialInertia {
        let m = i.mass;
        if m == 0.0 && i.inertia_com == Mat3::ZERO {
            return SpatialInertia::ZERO;
        }
        let c = a_from_b.transform_point(i.com);
        let mc = c.scale(m);
        // I_o = R I_c Rᵀ + m (|c|² 1 - c cᵀ)
        let mut rot = i.inertia_com.rotate_symmetric(&a_from_b.rotation) - Mat3::outer(mc, c);
        let d = mc.dot(c);
        rot.0[0][0] += d;
        rot.0[1][1] += d;
        rot.0[2][2] += d;
        SpatialInertia {
            mass: m,
            h: mc,
            rot_origin: rot,
        }
    }
}

impl From<&Inertia> for SpatialInertia {
    fn from(i: &Inertia) -> SpatialInertia {
        let c = i.com;
        let cx = Mat3::skew(c);
        SpatialInertia {
            mass: i.mass,
            h: c.scale(i.mass),
            rot_origin: i.inertia_com - cx.mul_mat(&cx).scale(i.mass),
        }
    }
}
