//! Rotations as sequences of axis rotations (Euler and Tait–Bryan angles), as
//! motion-capture channels state them: `R = R(a1) · R(a2) · R(a3)`, each about
//! the rotating frame's own axes.

use crate::math::{Mat3, Real, Vec3};

/// A coordinate axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Axis {
    /// The x axis.
    X,
    /// The y axis.
    Y,
    /// The z axis.
    Z,
}

impl Axis {
    /// 0, 1 or 2.
    pub fn index(self) -> usize {
        match self {
            Axis::X => 0,
            Axis::Y => 1,
            Axis::Z => 2,
        }
    }
    /// The unit vector.
    pub fn unit(self) -> Vec3 {
        match self {
            Axis::X => Vec3::X,
            Axis::Y => Vec3::Y,
            Axis::Z => Vec3::Z,
        }
    }
    /// `X`, `Y` or `Z`.
    pub fn letter(self) -> char {
        match self {
            Axis::X => 'X',
            Axis::Y => 'Y',
            Axis::Z => 'Z',
        }
    }
    /// The axis of index `i` (clamped to 2).
    pub fn from_index(i: usize) -> Axis {
        match i {
            0 => Axis::X,
            1 => Axis::Y,
            _ => Axis::Z,
        }
    }
}

/// The rotation by `angle` (rad) about `axis`.
#[inline]
pub fn axis_rotation(axis: Axis, angle: Real) -> Mat3 {
    let (s, c) = crate::math::sin_cos(angle);
    match axis {
        Axis::X => Mat3([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]]),
        Axis::Y => Mat3([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]),
        Axis::Z => Mat3([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]),
    }
}

/// `R(axes[0], angles[0]) · R(axes[1], angles[1]) · …` (any number of axes).
pub fn rotation_from_angles(axes: &[Axis], angles: &[Real]) -> Mat3 {
    axes.iter().zip(angles).fold(Mat3::IDENTITY, |r, (&a, &x)| {
        r.mul_mat(&axis_rotation(a, x))
    })
}

/// The angles `[a1, a2, a3]` with `R = R(order[0], a1) · R(order[1], a2) · R(order[2], a3)`,
/// for three distinct axes (Tait–Bryan); `a2` lies in [-π/2, π/2]. At gimbal
/// lock (`|a2| = π/2`) the third angle is set to zero. `None` when two axes repeat.
pub fn angles_from_rotation(order: [Axis; 3], r: &Mat3) -> Option<[Real; 3]> {
    let (i, j, k) = (order[0].index(), order[1].index(), order[2].index());
    if i == j || j == k || i == k {
        return None;
    }
    // +1 for the cyclic orders XYZ, YZX, ZXY; -1 for the others.
    let s = if j == (i + 1) % 3 { 1.0 } else { -1.0 };
    let m = &r.0;
    let sin_b = (s * m[i][k]).clamp(-1.0, 1.0);
    let b = sin_b.asin();
    let cos_b = (m[i][i] * m[i][i] + m[i][j] * m[i][j]).sqrt();
    if cos_b > 1e-9 {
        let a = (-s * m[j][k]).atan2(m[k][k]);
        let c = (-s * m[i][j]).atan2(m[i][i]);
        Some([a, b, c])
    } else {
        let a = (s * m[k][j]).atan2(m[j][j]);
        Some([a, b, 0.0])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::random::Rng;

    const ORDERS: [[Axis; 3]; 6] = [
        [Axis::X, Axis::Y, Axis::Z],
        [Axis::X, Axis::Z, Axis::Y],
        [Axis::Y, Axis::X, Axis::Z],
        [Axis::Y, Axis::Z, Axis::X],
        [Axis::Z, Axis::X, Axis::Y],
        [Axis::Z, Axis::Y, Axis::X],
    ];

    #[test]
    fn every_order_round_trips() {
        let mut rng = Rng::new(7);
        for order in ORDERS {
            for _ in 0..200 {
                let angles = [
                    rng.uniform(-3.1, 3.1),
                    rng.uniform(-1.5, 1.5),
                    rng.uniform(-3.1, 3.1),
                ];
                let r = rotation_from_angles(&order, &angles);
                let back = angles_from_rotation(order, &r).unwrap();
                for (a, b) in angles.iter().zip(back) {
                    assert!((a - b).abs() < 1e-9, "{order:?} {angles:?} {back:?}");
                }
            }
        }
    }

    #[test]
    fn gimbal_lock_keeps_the_rotation() {
        for order in ORDERS {
            for b in [std::f64::consts::FRAC_PI_2, -std::f64::consts::FRAC_PI_2] {
                let r = rotation_from_angles(&order, &[0.7, b, -0.4]);
                let back = angles_from_rotation(order, &r).unwrap();
                let r2 = rotation_from_angles(&order, &back);
                assert!(r.max_abs_diff(&r2) < 1e-9, "{order:?}");
            }
        }
    }

    #[test]
    fn repeated_axes_are_refused() {
        let r = Mat3::IDENTITY;
        assert!(angles_from_rotation([Axis::Z, Axis::X, Axis::Z], &r).is_none());
    }
}
