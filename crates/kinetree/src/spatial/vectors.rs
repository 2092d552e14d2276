//! Spatial vectors: `Motion` (a twist or spatial acceleration) and `Force`
//! (a wrench), both `[linear; angular]` and taken at the origin of the frame
//! they are expressed in; their cross products; and how a `Pose` carries them
//! between frames.

use std::ops::{Add, AddAssign, Neg, Sub, SubAssign};

use crate::math::{Real, Vec3};
use crate::spatial::Pose;

/// A spatial velocity or acceleration: linear part at the frame origin, angular part.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Motion {
    /// Linear velocity of the point at the frame's origin (m/s).
    pub linear: Vec3,
    /// Angular velocity (rad/s).
    pub angular: Vec3,
}

/// A spatial force: force, and moment about the frame origin.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Force {
    /// Force (N), at the frame's origin.
    pub linear: Vec3,
    /// Torque about the frame's origin (N·m).
    pub angular: Vec3,
}

macro_rules! vector_ops {
    ($t:ident) => {
        impl $t {
            /// Zero.
            pub const ZERO: $t = $t {
                linear: Vec3::ZERO,
                angular: Vec3::ZERO,
            };
            /// From its linear and angular parts.
            #[inline(always)]
            pub fn new(linear: Vec3, angular: Vec3) -> $t {
                $t { linear, angular }
            }
            /// Both parts times `s`.
            #[inline(always)]
            pub fn scale(self, s: Real) -> $t {
                $t::new(self.linear.scale(s), self.angular.scale(s))
            }
            /// `[linear; angular]`.
            pub fn to_array(self) -> [Real; 6] {
                let (l, a) = (self.linear.0, self.angular.0);
                [l[0], l[1], l[2], a[0], a[1], a[2]]
            }
            /// From `[linear; angular]`.
            pub fn from_array(x: &[Real; 6]) -> $t {
                $t::new(Vec3::new(x[0], x[1], x[2]), Vec3::new(x[3], x[4], x[5]))
            }
        }
        impl Add for $t {
            type Output = $t;
            #[inline(always)]
            fn add(self, o: $t) -> $t {
                $t::new(self.linear + o.linear, self.angular + o.angular)
            }
        }
        impl AddAssign for $t {
            #[inline(always)]
            fn add_assign(&mut self, o: $t) {
                self.linear += o.linear;
                self.angular += o.angular;
            }
        }
        impl Sub for $t {
            type Output = $t;
            #[inline(always)]
            fn sub(self, o: $t) -> $t {
                $t::new(self.linear - o.linear, self.angular - o.angular)
            }
        }
        impl SubAssign for $t {
            #[inline(always)]
            fn sub_assign(&mut self, o: $t) {
                self.linear -= o.linear;
                self.angular -= o.angular;
            }
        }
        impl Neg for $t {
            type Output = $t;
            #[inline(always)]
            fn neg(self) -> $t {
                $t::new(-self.linear, -self.angular)
            }
        }
    };
}

vector_ops!(Motion);
vector_ops!(Force);

impl Motion {
    /// `self ×ₘ m`: the rate of change of `m` carried by a frame moving at `self`.
    #[inline(always)]
    pub fn cross_motion(self, m: Motion) -> Motion {
        Motion::new(
            self.angular.cross(m.linear) + self.linear.cross(m.angular),
            self.angular.cross(m.angular),
        )
    }
    /// `self ×* f`: the rate of change of the force `f` carried by a frame moving at `self`.
    #[inline(always)]
    pub fn cross_force(self, f: Force) -> Force {
        Force::new(
            self.angular.cross(f.linear),
            self.angular.cross(f.angular) + self.linear.cross(f.linear),
        )
    }
    /// The power `self · f`.
    #[inline(always)]
    pub fn dot(self, f: Force) -> Real {
        self.linear.dot(f.linear) + self.angular.dot(f.angular)
    }
}

impl Pose {
    /// A motion given in frame `b`, expressed in frame `a` (for `self = a_from_b`).
    #[inline(always)]
    pub fn act_motion(&self, m: Motion) -> Motion {
        let angular = self.rotation.mul_vec(m.angular);
        Motion::new(
            self.rotation.mul_vec(m.linear) + self.translation.cross(angular),
            angular,
        )
    }
    /// A motion given in frame `a`, expressed in frame `b`.
    #[inline(always)]
    pub fn act_inv_motion(&self, m: Motion) -> Motion {
        Motion::new(
            self.rotation
                .tr_mul_vec(m.linear - self.translation.cross(m.angular)),
            self.rotation.tr_mul_vec(m.angular),
        )
    }
    /// A force given in frame `b`, expressed in frame `a`.
    #[inline(always)]
    pub fn act_force(&self, f: Force) -> Force {
        let linear = self.rotation.mul_vec(f.linear);
        Force::new(
            linear,
            self.rotation.mul_vec(f.angular) + self.translation.cross(linear),
        )
    }
    /// A force given in frame `a`, expressed in frame `b`.
    #[inline(always)]
    pub fn act_inv_force(&self, f: Force) -> Force {
        Force::new(
            self.rotation.tr_mul_vec(f.linear),
            self.rotation
                .tr_mul_vec(f.angular - self.translation.cross(f.linear)),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn actions_invert_and_preserve_power() {
        let x = Pose::from_xyz_rpy(Vec3::new(0.3, -1.0, 2.0), Vec3::new(0.4, 0.1, -0.9));
        let m = Motion::new(Vec3::new(1.0, 2.0, 3.0), Vec3::new(-0.5, 0.2, 0.7));
        let f = Force::new(Vec3::new(-2.0, 0.5, 1.0), Vec3::new(0.3, 0.3, -1.0));
        let back = x.act_inv_motion(x.act_motion(m));
        assert!(back.linear.max_abs_diff(m.linear) < 1e-14);
        let fb = x.act_inv_force(x.act_force(f));
        assert!(fb.angular.max_abs_diff(f.angular) < 1e-14);
        // Power is frame-independent.
        assert!((x.act_motion(m).dot(x.act_force(f)) - m.dot(f)).abs() < 1e-13);
        // The cross products are dual: (v × m) · f = -m · (v ×* f).
        let v = Motion::new(Vec3::new(0.1, -0.4, 0.2), Vec3::new(0.9, 0.3, -0.2));
        assert!((v.cross_motion(m).dot(f) + m.dot(v.cross_force(f))).abs() < 1e-13);
    }
}
