//! Conversions to and from plain arrays (and, behind features, the math
//! types of nalgebra, glam and mint).

use super::{Mat3, Quat, Real, Vec3};

impl From<[Real; 3]> for Vec3 {
    fn from(a: [Real; 3]) -> Vec3 {
        Vec3(a)
    }
}

impl From<Vec3> for [Real; 3] {
    fn from(v: Vec3) -> [Real; 3] {
        v.0
    }
}

/// Rows of the matrix.
impl From<[[Real; 3]; 3]> for Mat3 {
    fn from(rows: [[Real; 3]; 3]) -> Mat3 {
        Mat3(rows)
    }
}

/// Rows of the matrix.
impl From<Mat3> for [[Real; 3]; 3] {
    fn from(m: Mat3) -> [[Real; 3]; 3] {
        m.0
    }
}

/// `[x, y, z, w]`, as stored (not normalised: see [`Quat::normalized`]).
impl From<[Real; 4]> for Quat {
    fn from(a: [Real; 4]) -> Quat {
        Quat(a)
    }
}

/// `[x, y, z, w]`.
impl From<Quat> for [Real; 4] {
    fn from(q: Quat) -> [Real; 4] {
        q.0
    }
}
