//! The 3-vector.

use std::ops::{Add, AddAssign, Index, IndexMut, Mul, Neg, Sub, SubAssign};

use super::tolerance::NORM_EPSILON;
use super::Real;

/// A 3-vector.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Vec3(pub [Real; 3]);

impl Vec3 {
    /// The zero vector.
    pub const ZERO: Vec3 = Vec3([0.0; 3]);
    /// The unit x axis.
    pub const X: Vec3 = Vec3([1.0, 0.0, 0.0]);
    /// The unit y axis.
    pub const Y: Vec3 = Vec3([0.0, 1.0, 0.0]);
    /// The unit z axis.
    pub const Z: Vec3 = Vec3([0.0, 0.0, 1.0]);

    /// The vector `(x, y, z)`.
    #[inline(always)]
    pub const fn new(x: Real, y: Real, z: Real) -> Self {
        Vec3([x, y, z])
    }
    /// Its x component.
    #[inline(always)]
    pub fn x(self) -> Real {
        self.0[0]
    }
    /// Its y component.
    #[inline(always)]
    pub fn y(self) -> Real {
        self.0[1]
    }
    /// Its z component.
    #[inline(always)]
    pub fn z(self) -> Real {
        self.0[2]
    }
    /// The dot product.
    #[inline(always)]
    pub fn dot(self, o: Vec3) -> Real {
        self.0[0] * o.0[0] + self.0[1] * o.0[1] + self.0[2] * o.0[2]
    }
    /// The cross product `self × o`.
    #[inline(always)]
    pub fn cross(self, o: Vec3) -> Vec3 {
        let [a0, a1, a2] = self.0;
        let [b0, b1, b2] = o.0;
        Vec3([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])
    }
    /// `|self|²`.
    #[inline(always)]
    pub fn norm_squared(self) -> Real {
        self.dot(self)
    }
    /// The length; finite wherever it is representable (the squares of
    /// coordinates past 1e154 overflow, so those are scaled first).
    #[inline(always)]
    pub fn norm(self) -> Real {
        let s = self.norm_squared();
        if s.is_finite() {
            s.sqrt()
        } else {
            self.norm_scaled()
        }
    }
    #[cold]
    fn norm_scaled(self) -> Real {
        let m = self.0.iter().fold(0.0, |a: Real, b| a.max(b.abs()));
        if !m.is_finite() || m == 0.0 {
            return self.norm_squared().sqrt();
        }
        m * self.scale(1.0 / m).norm_squared().sqrt()
    }
    /// `s · self`.
    #[inline(always)]
    pub fn scale(self, s: Real) -> Vec3 {
        Vec3([self.0[0] * s, self.0[1] * s, self.0[2] * s])
    }
    /// The unit vector along `self`, or `None` when it has (nearly) no length.
    pub fn normalized(self) -> Option<Vec3> {
        let n = self.norm();
        if n > NORM_EPSILON && n.is_finite() {
            Some(self.scale(1.0 / n))
        } else {
            None
        }
    }
    /// Whether every component is finite.
    pub fn is_finite(self) -> bool {
        self.0.iter().all(|v| v.is_finite())
    }
    /// The largest component-wise difference to `o`.
    pub fn max_abs_diff(self, o: Vec3) -> Real {
        (0..3)
            .map(|i| (self.0[i] - o.0[i]).abs())
            .fold(0.0, Real::max)
    }
}

impl Add for Vec3 {
    type Output = Vec3;
    #[inline(always)]
    fn add(self, o: Vec3) -> Vec3 {
        Vec3([self.0[0] + o.0[0], self.0[1] + o.0[1], self.0[2] + o.0[2]])
    }
}
impl AddAssign for Vec3 {
    #[inline(always)]
    fn add_assign(&mut self, o: Vec3) {
        *self = *self + o;
    }
}
impl Sub for Vec3 {
    type Output = Vec3;
    #[inline(always)]
    fn sub(self, o: Vec3) -> Vec3 {
        Vec3([self.0[0] - o.0[0], self.0[1] - o.0[1], self.0[2] - o.0[2]])
    }
}
impl SubAssign for Vec3 {
    #[inline(always)]
    fn sub_assign(&mut self, o: Vec3) {
        *self = *self - o;
    }
}
impl Neg for Vec3 {
    type Output = Vec3;
    #[inline(always)]
    fn neg(self) -> Vec3 {
        Vec3([-self.0[0], -self.0[1], -self.0[2]])
    }
}
impl Mul<Real> for Vec3 {
    type Output = Vec3;
    #[inline(always)]
    fn mul(self, s: Real) -> Vec3 {
        self.scale(s)
    }
}
impl Index<usize> for Vec3 {
    type Output = Real;
    #[inline(always)]
    fn index(&self, i: usize) -> &Real {
        &self.0[i]
    }
}
impl IndexMut<usize> for Vec3 {
    #[inline(always)]
    fn index_mut(&mut self, i: usize) -> &mut Real {
        &mut self.0[i]
    }
}
