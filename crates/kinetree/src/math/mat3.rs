//! The 3×3 matrix (row-major): rotations, inertias, skew products.

use super::tolerance::NORM_EPSILON;
use std::ops::{Add, Mul, Sub};

use super::{sin_cos, Quat, Real, Vec3};

/// A 3×3 matrix, row-major.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mat3(pub [[Real; 3]; 3]);

impl Default for Mat3 {
    fn default() -> Self {
        Mat3::IDENTITY
    }
}

impl Mat3 {
    /// The identity.
    pub const IDENTITY: Mat3 = Mat3([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);
    /// The zero matrix.
    pub const ZERO: Mat3 = Mat3([[0.0; 3]; 3]);

    /// The matrix whose columns are `c0, c1, c2`.
    #[inline(always)]
    pub fn from_cols(c0: Vec3, c1: Vec3, c2: Vec3) -> Mat3 {
        Mat3([
            [c0.0[0], c1.0[0], c2.0[0]],
            [c0.0[1], c1.0[1], c2.0[1]],
            [c0.0[2], c1.0[2], c2.0[2]],
        ])
    }
    /// Column `c`.
    #[inline(always)]
    pub fn col(&self, c: usize) -> Vec3 {
        Vec3([self.0[0][c], self.0[1][c], self.0[2][c]])
    }
    /// The transpose.
    #[inline(always)]
    pub fn transpose(&self) -> Mat3 {
        let m = &self.0;
        Mat3([
            [m[0][0], m[1][0], m[2][0]],
            [m[0][1], m[1][1], m[2][1]],
            [m[0][2], m[1][2], m[2][2]],
        ])
    }
    /// `self · v`.
    #[inline(always)]
    pub fn mul_vec(&self, v: Vec3) -> Vec3 {
        let m = &self.0;
        let [x, y, z] = v.0;
        Vec3([
            m[0][0] * x + m[0][1] * y + m[0][2] * z,
            m[1][0] * x + m[1][1] * y + m[1][2] * z,
            m[2][0] * x + m[2][1] * y + m[2][2] * z,
        ])
    }
    /// `selfᵀ · v`, without forming the transpose.
    #[inline(always)]
    pub fn tr_mul_vec(&self, v: Vec3) -> Vec3 {
        let m = &self.0;
        let [x, y, z] = v.0;
        Vec3([
            m[0][0] * x + m[1][0] * y + m[2][0] * z,
            m[0][1] * x + m[1][1] * y + m[2][1] * z,
            m[0][2] * x + m[1][2] * y + m[2][2] * z,
        ])
    }
    /// `self · o`.
    #[inline(always)]
    pub fn mul_mat(&self, o: &Mat3) -> Mat3 {
        let a = &self.0;
        let b = &o.0;
        // Written out row by row so that it is unrolled whatever the context.
        let row = |r: &[Real; 3]| {
            [
                r[0] * b[0][0] + r[1] * b[1][0] + r[2] * b[2][0],
                r[0] * b[0][1] + r[1] * b[1][1] + r[2] * b[2][1],
                r[0] * b[0][2] + r[1] * b[1][2] + r[2] * b[2][2],
            ]
        };
        Mat3([row(&a[0]), row(&a[1]), row(&a[2])])
    }
    /// `R · S · Rᵀ` for a symmetric `S` (`self`), using the symmetry.
    #[inline(always)]
    pub fn rotate_symmetric(&self, r: &Mat3) -> Mat3 {
        let t = r.mul_mat(self);
        let rr = &r.0;
        let row =
            |i: usize, j: usize| t.0[i][0] * rr[j][0] + t.0[i][1] * rr[j][1] + t.0[i][2] * rr[j][2];
        let (s00, s01, s02) = (row(0, 0), row(0, 1), row(0, 2));
        let (s11, s12, s22) = (row(1, 1), row(1, 2), row(2, 2));
        Mat3([[s00, s01, s02], [s01, s11, s12], [s02, s12, s22]])
    }
    /// `self · [p]×`: each row crossed with `p`.
    #[inline(always)]
    pub fn mul_skew(&self, p: Vec3) -> Mat3 {
        let row = |i: usize| Vec3(self.0[i]).cross(p).0;
        Mat3([row(0), row(1), row(2)])
    }
    /// `[p]× · self`: `p` crossed with each column.
    #[inline(always)]
    pub fn skew_mul(p: Vec3, m: &Mat3) -> Mat3 {
        Mat3::from_cols(p.cross(m.col(0)), p.cross(m.col(1)), p.cross(m.col(2)))
    }
    /// The skew-symmetric matrix `[v]×` with `[v]× w = v × w`.
    pub fn skew(v: Vec3) -> Mat3 {
        let [x, y, z] = v.0;
        Mat3([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    }
    /// `s · self`.
    #[inline(always)]
    pub fn scale(&self, s: Real) -> Mat3 {
        let a = &self.0;
        let row = |i: usize| [a[i][0] * s, a[i][1] * s, a[i][2] * s];
        Mat3([row(0), row(1), row(2)])
    }
    /// `u vᵀ`.
    #[inline(always)]
    pub fn outer(u: Vec3, v: Vec3) -> Mat3 {
        let row = |x: Real| [x * v.0[0], x * v.0[1], x * v.0[2]];
        Mat3([row(u.0[0]), row(u.0[1]), row(u.0[2])])
    }
    /// Whether every entry is finite.
    pub fn is_finite(&self) -> bool {
        self.0.iter().flatten().all(|v| v.is_finite())
    }
    /// The largest entry-wise difference to `o`.
    pub fn max_abs_diff(&self, o: &Mat3) -> Real {
        let mut d: Real = 0.0;
        for i in 0..3 {
            for j in 0..3 {
                d = d.max((self.0[i][j] - o.0[i][j]).abs());
            }
        }
        d
    }

    /// Rotation of `angle` radians about the unit vector `axis` (Rodrigues).
    #[inline]
    pub fn from_axis_angle(axis: Vec3, angle: Real) -> Mat3 {
        let (s, c) = sin_cos(angle);
        Self::from_axis_sin_cos(axis, s, c)
    }
    /// The rotation about the unit `axis` whose angle has sine `s` and cosine `c`.
    #[inline(always)]
    pub fn from_axis_sin_cos(axis: Vec3, s: Real, c: Real) -> Mat3 {
        let [x, y, z] = axis.0;
        let t = 1.0 - c;
        Mat3([
            [t * x * x + c, t * x * y - s * z, t * x * z + s * y],
            [t * x * y + s * z, t * y * y + c, t * y * z - s * x],
            [t * x * z - s * y, t * y * z + s * x, t * z * z + c],
        ])
    }
    /// URDF's roll-pitch-yaw: `Rz(yaw) · Ry(pitch) · Rx(roll)`.
    pub fn from_rpy(roll: Real, pitch: Real, yaw: Real) -> Mat3 {
        let (sr, cr) = roll.sin_cos();
        let (sp, cp) = pitch.sin_cos();
        let (sy, cy) = yaw.sin_cos();
        Mat3([
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ])
    }
    /// The rotation vector (axis × angle, angle in [0, π]) of a rotation matrix.
    pub fn log(&self) -> Vec3 {
        Quat::from_rotation(self).log()
    }
    /// The rotation `exp([w]×)`.
    pub fn exp(w: Vec3) -> Mat3 {
        let angle = w.norm();
        if angle < NORM_EPSILON {
            return Mat3::IDENTITY + Mat3::skew(w);
        }
        Mat3::from_axis_angle(w.scale(1.0 / angle), angle)
    }
}

impl Mul for Mat3 {
    type Output = Mat3;
    #[inline(always)]
    fn mul(self, o: Mat3) -> Mat3 {
        self.mul_mat(&o)
    }
}
impl Mul<Vec3> for Mat3 {
    type Output = Vec3;
    #[inline(always)]
    fn mul(self, v: Vec3) -> Vec3 {
        self.mul_vec(v)
    }
}

impl Add for Mat3 {
    type Output = Mat3;
    #[inline(always)]
    fn add(self, o: Mat3) -> Mat3 {
        let (a, b) = (&self.0, &o.0);
        let row = |i: usize| [a[i][0] + b[i][0], a[i][1] + b[i][1], a[i][2] + b[i][2]];
        Mat3([row(0), row(1), row(2)])
    }
}

impl Sub for Mat3 {
    type Output = Mat3;
    #[inline(always)]
    fn sub(self, o: Mat3) -> Mat3 {
        let (a, b) = (&self.0, &o.0);
        let row = |i: usize| [a[i][0] - b[i][0], a[i][1] - b[i][1], a[i][2] - b[i][2]];
        Mat3([row(0), row(1), row(2)])
    }
}
