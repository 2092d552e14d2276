//! The 4×4 affine matrix (row-major, `m[row][col]`) of skinning and glTF:
//! a rotation that may carry scale or shear, and a translation.

use super::{Mat3, Real, Vec3};

/// A 4×4 matrix, row-major; the last row of an affine one is `[0, 0, 0, 1]`.
pub type Mat4 = [[Real; 4]; 4];

/// The identity.
pub const IDENTITY4: Mat4 = [
    [1.0, 0.0, 0.0, 0.0],
    [0.0, 1.0, 0.0, 0.0],
    [0.0, 0.0, 1.0, 0.0],
    [0.0, 0.0, 0.0, 1.0],
];

/// `a · b`.
pub fn mul4(a: &Mat4, b: &Mat4) -> Mat4 {
    let mut m = [[0.0; 4]; 4];
    for (r, row) in m.iter_mut().enumerate() {
        for (c, x) in row.iter_mut().enumerate() {
            *x = (0..4).map(|k| a[r][k] * b[k][c]).sum();
        }
    }
    m
}

/// The affine matrix of `linear` (3×3) and `translation`.
pub fn affine(linear: &Mat3, translation: Vec3) -> Mat4 {
    let mut m = IDENTITY4;
    for (r, row) in m.iter_mut().enumerate().take(3) {
        row[..3].copy_from_slice(&linear.0[r]);
        row[3] = translation.0[r];
    }
    m
}

/// The 3×3 part of an affine matrix.
pub fn linear_part(m: &Mat4) -> Mat3 {
    Mat3([
        [m[0][0], m[0][1], m[0][2]],
        [m[1][0], m[1][1], m[1][2]],
        [m[2][0], m[2][1], m[2][2]],
    ])
}

/// `m · [p, 1]`: a point through an affine matrix.
#[inline]
pub fn transform_point4(m: &Mat4, p: [Real; 3]) -> [Real; 3] {
    let row = |r: usize| m[r][0] * p[0] + m[r][1] * p[1] + m[r][2] * p[2] + m[r][3];
    [row(0), row(1), row(2)]
}
