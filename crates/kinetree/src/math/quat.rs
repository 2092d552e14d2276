//! The unit quaternion `[x, y, z, w]` (Hamilton) and the one slerp.

use std::ops::Mul;

use super::tolerance::{NORM_EPSILON, SERIES_ANGLE, TINY};
use super::{sin_cos, Mat3, Real, Vec3};

/// A unit quaternion `[x, y, z, w]` (Hamilton), for rotations.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quat(pub [Real; 4]);

impl Default for Quat {
    fn default() -> Self {
        Quat::IDENTITY
    }
}

impl Quat {
    /// No rotation.
    pub const IDENTITY: Quat = Quat([0.0, 0.0, 0.0, 1.0]);

    /// The quaternion stored at `q[at..at + 4]` (a ball or free joint's
    /// entries of a configuration).
    #[inline(always)]
    pub fn at(q: &[Real], at: usize) -> Quat {
        Quat([q[at], q[at + 1], q[at + 2], q[at + 3]])
    }

    /// Spherical linear interpolation along the shorter arc (see [`slerp`]).
    #[inline(always)]
    pub fn slerp(&self, o: &Quat, t: Real) -> Quat {
        slerp(*self, *o, t)
    }

    /// The quaternion `x i + y j + z k + w`.
    pub fn new(x: Real, y: Real, z: Real, w: Real) -> Quat {
        Quat([x, y, z, w])
    }
    /// Its Euclidean norm.
    pub fn norm(&self) -> Real {
        self.0.iter().map(|v| v * v).sum::<Real>().sqrt()
    }
    /// The unit quaternion along `self`, or `None` for a zero or non-finite one.
    pub fn normalized(&self) -> Option<Quat> {
        let n = self.norm();
        if n > NORM_EPSILON && n.is_finite() {
            let [x, y, z, w] = self.0;
            Some(Quat([x / n, y / n, z / n, w / n]))
        } else {
            None
        }
    }
    /// `[-x, -y, -z, w]`: the inverse rotation of a unit quaternion.
    pub fn conjugate(&self) -> Quat {
        let [x, y, z, w] = self.0;
        Quat([-x, -y, -z, w])
    }
    /// The rotation matrix of a unit quaternion.
    #[inline]
    pub fn to_rotation(&self) -> Mat3 {
        let [x, y, z, w] = self.0;
        let (xx, yy, zz) = (x * x, y * y, z * z);
        let (xy, xz, yz) = (x * y, x * z, y * z);
        let (wx, wy, wz) = (w * x, w * y, w * z);
        Mat3([
            [1.0 - 2.0 * (yy + zz), 2.0 * (xy - wz), 2.0 * (xz + wy)],
            [2.0 * (xy + wz), 1.0 - 2.0 * (xx + zz), 2.0 * (yz - wx)],
            [2.0 * (xz - wy), 2.0 * (yz + wx), 1.0 - 2.0 * (xx + yy)],
        ])
    }
    /// The quaternion (with `w ≥ 0`) of a rotation matrix (Shepperd's method).
    pub fn from_rotation(m: &Mat3) -> Quat {
        let r = &m.0;
        let tr = r[0][0] + r[1][1] + r[2][2];
        let q = if tr > 0.0 {
            let s = (tr + 1.0).sqrt() * 2.0;
            Quat([
                (r[2][1] - r[1][2]) / s,
                (r[0][2] - r[2][0]) / s,
                (r[1][0] - r[0][1]) / s,
                0.25 * s,
            ])
        } else if r[0][0] > r[1][1] && r[0][0] > r[2][2] {
            let s = (1.0 + r[0][0] - r[1][1] - r[2][2]).sqrt() * 2.0;
            Quat([
                0.25 * s,
                (r[0][1] + r[1][0]) / s,
                (r[0][2] + r[2][0]) / s,
                (r[2][1] - r[1][2]) / s,
            ])
        } else if r[1][1] > r[2][2] {
            let s = (1.0 + r[1][1] - r[0][0] - r[2][2]).sqrt() * 2.0;
            Quat([
                (r[0][1] + r[1][0]) / s,
                0.25 * s,
                (r[1][2] + r[2][1]) / s,
                (r[0][2] - r[2][0]) / s,
            ])
        } else {
            let s = (1.0 + r[2][2] - r[0][0] - r[1][1]).sqrt() * 2.0;
            Quat([
                (r[0][2] + r[2][0]) / s,
                (r[1][2] + r[2][1]) / s,
                0.25 * s,
                (r[1][0] - r[0][1]) / s,
            ])
        };
        let q = q.normalized().unwrap_or(Quat::IDENTITY);
        if q.0[3] < 0.0 {
            Quat([-q.0[0], -q.0[1], -q.0[2], -q.0[3]])
        } else {
            q
        }
    }
    /// `exp(w / 2)`: the rotation by the rotation vector `w`.
    pub fn exp(w: Vec3) -> Quat {
        let angle = w.norm();
        let half = 0.5 * angle;
        // sin(half)/angle, with its series near zero.
        let k = if angle < SERIES_ANGLE {
            0.5 - angle * angle / 48.0
        } else {
            half.sin() / angle
        };
        Quat([w.0[0] * k, w.0[1] * k, w.0[2] * k, half.cos()])
    }
    /// The rotation vector of this unit quaternion, angle in [0, π].
    pub fn log(&self) -> Vec3 {
        let [mut x, mut y, mut z, mut w] = self.0;
        if w < 0.0 {
            x = -x;
            y = -y;
            z = -z;
            w = -w;
        }
        let s = (x * x + y * y + z * z).sqrt();
        let angle = 2.0 * s.atan2(w);
        // angle / sin(angle/2), with its series near zero.
        let k = if s < SERIES_ANGLE {
            2.0 / w.max(TINY)
        } else {
            angle / s
        };
        Vec3([x * k, y * k, z * k])
    }
    /// The four-component dot product.
    pub fn dot(&self, o: &Quat) -> Real {
        (0..4).map(|i| self.0[i] * o.0[i]).sum()
    }
}

impl Mul for Quat {
    type Output = Quat;
    /// The Hamilton product `self ⊗ o`: the rotation `o` then `self`.
    #[inline(always)]
    fn mul(self, o: Quat) -> Quat {
        let [x1, y1, z1, w1] = self.0;
        let [x2, y2, z2, w2] = o.0;
        Quat([
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
        ])
    }
}

/// Slerp along the shorter arc, renormalised; plain normalised lerp where
/// the arc is tiny (where the two agree to rounding).
#[inline(always)]
pub fn slerp(a: Quat, b: Quat, u: Real) -> Quat {
    let mut d = a.dot(&b);
    let sign = if d < 0.0 {
        d = -d;
        -1.0
    } else {
        1.0
    };
    let x = 1.0 - d;
    let (wa, wb) = if x < 1e-2 {
        // sin(aφ)/sin φ = a (1 + (1 − a²) φ²/6 + (1 − a²)(7 − 3a²) φ⁴/360 + …), with
        // φ² = acos(1 − x)² = 2x + x²/3 + 8x³/45 + …: exact to ~1e-10 without acos or sin.
        let p2 = x * (2.0 + x * (1.0 / 3.0 + x * 8.0 / 45.0));
        let w = |a: Real| {
            let b = 1.0 - a * a;
            a * (1.0 + b * p2 * (1.0 / 6.0) + b * (7.0 - 3.0 * a * a) * p2 * p2 * (1.0 / 360.0))
        };
        (w(1.0 - u), w(u))
    } else {
        let theta = d.min(1.0).acos();
        let inv = 1.0 / (1.0 - d * d).sqrt();
        let (sa, _) = sin_cos((1.0 - u) * theta);
        let (sb, _) = sin_cos(u * theta);
        (sa * inv, sb * inv)
    };
    let wb = wb * sign;
    let r = [
        wa * a.0[0] + wb * b.0[0],
        wa * a.0[1] + wb * b.0[1],
        wa * a.0[2] + wb * b.0[2],
        wa * a.0[3] + wb * b.0[3],
    ];
    let n2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2] + r[3] * r[3];
    // Exact weights give a unit result up to rounding (and unit inputs up to
    // their own error): one Newton step for 1/√n² then suffices, without a
    // square root or a division. Anything further off is normalised in full.
    let inv = if (n2 - 1.0).abs() < 1e-6 {
        1.5 - 0.5 * n2
    } else if n2 > 1e-24 && n2.is_finite() {
        1.0 / n2.sqrt()
    } else {
        return a;
    };
    Quat(r.map(|x| x * inv))
}
