//! Small fixed-size linear algebra: the one place that fixes precision (`Real = f64`).
//!
//! `Mat3` is row-major (`m[row][col]`). `Quat` stores `[x, y, z, w]`, Hamilton
//! convention, as URDF tools and the corpus write it.

use std::ops::{Add, AddAssign, Index, IndexMut, Mul, Neg, Sub, SubAssign};

/// The scalar type used everywhere.
pub type Real = f64;

/// `(sin x, cos x)`, within 2 ulp of the exact values for |x| < 2²⁰, where the
/// joint angles of FK live; larger or non-finite arguments go to the standard
/// library. One argument reduction serves both, which makes it about twice
/// as fast as the library's `sin_cos` on the forward-kinematics hot path.
#[inline]
pub fn sin_cos(x: Real) -> (Real, Real) {
    // Large, infinite or NaN arguments (NaN fails every comparison).
    if x.is_nan() || x.abs() >= 1048576.0 {
        return x.sin_cos();
    }
    // x = k·π/2 + r with |r| ≤ π/4; π/2 split in three so that k·P1 and k·P2 are exact.
    const P1: Real = 1.5707963267341256;
    const P2: Real = 6.077100506303966e-11;
    const P3: Real = 2.0222662487959506e-21;
    const TWO_OVER_PI: Real = std::f64::consts::FRAC_2_PI;
    // Round to nearest by truncating x·2/π ± ½ (a single instruction, unlike `round`).
    let t = x * TWO_OVER_PI;
    let k = (t + 0.5_f64.copysign(t)) as i64 as Real;
    let r = ((x - k * P1) - k * P2) - k * P3;
    let (s, c) = sin_cos_polynomials(r, |x| x);
    match (k as i64) & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

/// Sine and cosine of `r` (|r| ≤ π/4) by minimax polynomials (the classic
/// fdlibm coefficients), evaluated in two halves (Estrin) so that the
/// multiplications overlap. Generic so that [`sin_cos_lanes`] runs the very
/// same operations on two numbers at once.
#[inline(always)]
fn sin_cos_polynomials<T>(r: T, k: impl Fn(Real) -> T) -> (T, T)
where
    T: Copy + std::ops::Add<Output = T> + std::ops::Mul<Output = T>,
{
    let r2 = r * r;
    let (r4, r6) = (r2 * r2, r2 * r2 * r2);
    let s_lo = k(-1.666_666_666_666_663_2e-1)
        + r2 * k(8.333_333_333_322_49e-3)
        + r4 * k(-1.984_126_982_985_795e-4);
    let s_hi = k(2.755_731_370_707_007e-6)
        + r2 * k(-2.505_076_025_340_686_3e-8)
        + r4 * k(1.589_690_995_211_55e-10);
    let s = r + r * r2 * (s_lo + r6 * s_hi);
    let c_lo = k(0.0416666666666666)
        + r2 * k(-1.388_888_888_887_411e-3)
        + r4 * k(2.480_158_728_947_673e-5);
    let c_hi = k(-2.755_731_435_139_066_3e-7)
        + r2 * k(2.087_572_321_298_175e-9)
        + r4 * k(-1.135_964_755_778_819_5e-11);
    let c = k(1.0) + k(-0.5) * r2 + r4 * (c_lo + r6 * c_hi);
    (s, c)
}

/// Two numbers side by side, so that the same arithmetic on both runs in
/// one SSE2 instruction (two samples of a chain, two angles).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Lanes(pub [Real; 2]);

impl Lanes {
    #[inline(always)]
    pub(crate) fn splat(x: Real) -> Lanes {
        Lanes([x, x])
    }
}

impl std::ops::Add for Lanes {
    type Output = Lanes;
    #[inline(always)]
    fn add(self, o: Lanes) -> Lanes {
        Lanes([self.0[0] + o.0[0], self.0[1] + o.0[1]])
    }
}
impl std::ops::Sub for Lanes {
    type Output = Lanes;
    #[inline(always)]
    fn sub(self, o: Lanes) -> Lanes {
        Lanes([self.0[0] - o.0[0], self.0[1] - o.0[1]])
    }
}
impl std::ops::Mul for Lanes {
    type Output = Lanes;
    #[inline(always)]
    fn mul(self, o: Lanes) -> Lanes {
        Lanes([self.0[0] * o.0[0], self.0[1] * o.0[1]])
    }
}

/// [`sin_cos`] of two angles at once, equal to it bit for bit.
#[inline]
pub(crate) fn sin_cos_lanes(x: Lanes) -> (Lanes, Lanes) {
    let [a, b] = x.0;
    if a.is_nan() || b.is_nan() || a.abs() >= 1048576.0 || b.abs() >= 1048576.0 {
        let ((sa, ca), (sb, cb)) = (sin_cos(a), sin_cos(b));
        return (Lanes([sa, sb]), Lanes([ca, cb]));
    }
    const P1: Real = 1.5707963267341256;
    const P2: Real = 6.077100506303966e-11;
    const P3: Real = 2.0222662487959506e-21;
    const TWO_OVER_PI: Real = std::f64::consts::FRAC_2_PI;
    let k = x.0.map(|v| {
        let t = v * TWO_OVER_PI;
        (t + 0.5_f64.copysign(t)) as i64 as Real
    });
    let r = Lanes([
        ((a - k[0] * P1) - k[0] * P2) - k[0] * P3,
        ((b - k[1] * P1) - k[1] * P2) - k[1] * P3,
    ]);
    let (s, c) = sin_cos_polynomials(r, Lanes::splat);
    let quadrant = |i: usize| match (k[i] as i64) & 3 {
        0 => (s.0[i], c.0[i]),
        1 => (c.0[i], -s.0[i]),
        2 => (-s.0[i], -c.0[i]),
        _ => (-c.0[i], s.0[i]),
    };
    let ((sa, ca), (sb, cb)) = (quadrant(0), quadrant(1));
    (Lanes([sa, sb]), Lanes([ca, cb]))
}

/// A 3-vector.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Vec3(pub [Real; 3]);

impl Vec3 {
    pub const ZERO: Vec3 = Vec3([0.0; 3]);
    pub const X: Vec3 = Vec3([1.0, 0.0, 0.0]);
    pub const Y: Vec3 = Vec3([0.0, 1.0, 0.0]);
    pub const Z: Vec3 = Vec3([0.0, 0.0, 1.0]);

    #[inline(always)]
    pub const fn new(x: Real, y: Real, z: Real) -> Self {
        Vec3([x, y, z])
    }
    #[inline(always)]
    pub fn x(self) -> Real {
        self.0[0]
    }
    #[inline(always)]
    pub fn y(self) -> Real {
        self.0[1]
    }
    #[inline(always)]
    pub fn z(self) -> Real {
        self.0[2]
    }
    #[inline(always)]
    pub fn dot(self, o: Vec3) -> Real {
        self.0[0] * o.0[0] + self.0[1] * o.0[1] + self.0[2] * o.0[2]
    }
    #[inline(always)]
    pub fn cross(self, o: Vec3) -> Vec3 {
        let [a0, a1, a2] = self.0;
        let [b0, b1, b2] = o.0;
        Vec3([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])
    }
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
    #[inline(always)]
    pub fn scale(self, s: Real) -> Vec3 {
        Vec3([self.0[0] * s, self.0[1] * s, self.0[2] * s])
    }
    /// The unit vector along `self`, or `None` when it has (nearly) no length.
    pub fn normalized(self) -> Option<Vec3> {
        let n = self.norm();
        if n > 1e-12 && n.is_finite() {
            Some(self.scale(1.0 / n))
        } else {
            None
        }
    }
    pub fn is_finite(self) -> bool {
        self.0.iter().all(|v| v.is_finite())
    }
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

/// A 3×3 matrix, row-major.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mat3(pub [[Real; 3]; 3]);

impl Default for Mat3 {
    fn default() -> Self {
        Mat3::IDENTITY
    }
}

impl Mat3 {
    pub const IDENTITY: Mat3 = Mat3([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);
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
    #[inline(always)]
    pub fn col(&self, c: usize) -> Vec3 {
        Vec3([self.0[0][c], self.0[1][c], self.0[2][c]])
    }
    #[inline(always)]
    pub fn transpose(&self) -> Mat3 {
        let m = &self.0;
        Mat3([
            [m[0][0], m[1][0], m[2][0]],
            [m[0][1], m[1][1], m[2][1]],
            [m[0][2], m[1][2], m[2][2]],
        ])
    }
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
    #[inline(always)]
    pub fn scale(&self, s: Real) -> Mat3 {
        let a = &self.0;
        let row = |i: usize| [a[i][0] * s, a[i][1] * s, a[i][2] * s];
        Mat3([row(0), row(1), row(2)])
    }
    #[inline(always)]
    pub fn add(&self, o: &Mat3) -> Mat3 {
        let (a, b) = (&self.0, &o.0);
        let row = |i: usize| [a[i][0] + b[i][0], a[i][1] + b[i][1], a[i][2] + b[i][2]];
        Mat3([row(0), row(1), row(2)])
    }
    /// `u vᵀ`.
    #[inline(always)]
    pub fn outer(u: Vec3, v: Vec3) -> Mat3 {
        let row = |x: Real| [x * v.0[0], x * v.0[1], x * v.0[2]];
        Mat3([row(u.0[0]), row(u.0[1]), row(u.0[2])])
    }
    #[inline(always)]
    pub fn sub(&self, o: &Mat3) -> Mat3 {
        let (a, b) = (&self.0, &o.0);
        let row = |i: usize| [a[i][0] - b[i][0], a[i][1] - b[i][1], a[i][2] - b[i][2]];
        Mat3([row(0), row(1), row(2)])
    }
    pub fn is_finite(&self) -> bool {
        self.0.iter().flatten().all(|v| v.is_finite())
    }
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
        if angle < 1e-12 {
            return Mat3::add(&Mat3::IDENTITY, &Mat3::skew(w));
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

/// A unit quaternion `[x, y, z, w]` (Hamilton), for rotations.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quat(pub [Real; 4]);

impl Default for Quat {
    fn default() -> Self {
        Quat::IDENTITY
    }
}

impl Quat {
    pub const IDENTITY: Quat = Quat([0.0, 0.0, 0.0, 1.0]);

    pub fn new(x: Real, y: Real, z: Real, w: Real) -> Quat {
        Quat([x, y, z, w])
    }
    pub fn norm(&self) -> Real {
        self.0.iter().map(|v| v * v).sum::<Real>().sqrt()
    }
    /// The unit quaternion along `self`, or `None` for a zero or non-finite one.
    pub fn normalized(&self) -> Option<Quat> {
        let n = self.norm();
        if n > 1e-12 && n.is_finite() {
            let [x, y, z, w] = self.0;
            Some(Quat([x / n, y / n, z / n, w / n]))
        } else {
            None
        }
    }
    pub fn conjugate(&self) -> Quat {
        let [x, y, z, w] = self.0;
        Quat([-x, -y, -z, w])
    }
    /// Hamilton product `self ⊗ o`.
    pub fn mul(&self, o: &Quat) -> Quat {
        let [x1, y1, z1, w1] = self.0;
        let [x2, y2, z2, w2] = o.0;
        Quat([
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
        ])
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
        let k = if angle < 1e-8 {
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
        let k = if s < 1e-8 {
            2.0 / w.max(1e-300)
        } else {
            angle / s
        };
        Vec3([x * k, y * k, z * k])
    }
    pub fn dot(&self, o: &Quat) -> Real {
        (0..4).map(|i| self.0[i] * o.0[i]).sum()
    }
    /// Spherical linear interpolation along the shorter arc.
    pub fn slerp(&self, o: &Quat, t: Real) -> Quat {
        let d = Quat::mul(&self.conjugate(), o);
        self.mul(&Quat::exp(d.log().scale(t)))
    }
}

/// Sizes that do not agree with what a model expects.
#[derive(Clone, Debug, PartialEq)]
pub struct DimError {
    pub what: &'static str,
    pub expected: usize,
    pub got: usize,
}

impl std::fmt::Display for DimError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} has {} values, expected {}",
            self.what, self.got, self.expected
        )
    }
}

impl std::error::Error for DimError {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sin_cos_lanes_equal_the_scalar_version() {
        let mut x: f64 = -50.0;
        while x < 50.0 {
            let (s, c) = sin_cos_lanes(Lanes([x, -0.7 * x]));
            assert_eq!((s.0[0], c.0[0]), sin_cos(x));
            assert_eq!((s.0[1], c.0[1]), sin_cos(-0.7 * x));
            x += 0.0173;
        }
    }

    #[test]
    fn sin_cos_is_within_two_ulp_of_the_library() {
        let mut x: f64 = -1100.0;
        let mut worst: f64 = 0.0;
        while x < 1100.0 {
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            worst = worst.max((s - s0).abs()).max((c - c0).abs());
            x += 0.0137;
        }
        assert!(worst < 4.5e-16, "{worst:e}");
        for x in [
            0.0,
            -0.0,
            1e-300,
            std::f64::consts::FRAC_PI_4,
            std::f64::consts::PI,
            1e6,
            3e9,
            -1e300,
        ] {
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            assert!(
                (s - s0).abs() <= 4.5e-16 * s0.abs().max(1.0)
                    && (c - c0).abs() <= 4.5e-16 * c0.abs().max(1.0),
                "{x}"
            );
        }
        assert!(sin_cos(f64::NAN).0.is_nan() && sin_cos(f64::INFINITY).1.is_nan());
    }

    #[test]
    fn rpy_matches_composition() {
        let (r, p, y) = (0.3, -0.7, 1.9);
        let m = Mat3::from_axis_angle(Vec3::Z, y)
            * Mat3::from_axis_angle(Vec3::Y, p)
            * Mat3::from_axis_angle(Vec3::X, r);
        assert!(m.max_abs_diff(&Mat3::from_rpy(r, p, y)) < 1e-15);
    }

    #[test]
    fn quaternion_matrix_round_trip_and_log_exp() {
        let q = Quat::new(0.1, -0.5, 0.7, 0.4).normalized().unwrap();
        let back = Quat::from_rotation(&q.to_rotation());
        assert!((back.dot(&q).abs() - 1.0).abs() < 1e-14);
        let w = Vec3::new(0.4, -1.1, 2.5);
        let e = Quat::exp(w);
        assert!(e.log().max_abs_diff(w) < 1e-13);
        assert!(Mat3::exp(w).max_abs_diff(&e.to_rotation()) < 1e-14);
        assert!(Mat3::exp(w).log().max_abs_diff(w) < 1e-12);
    }

    #[test]
    fn structured_products_match_plain_ones() {
        let r = Quat::new(0.3, -0.2, 0.5, 0.8)
            .normalized()
            .unwrap()
            .to_rotation();
        let s = Mat3([[2.0, 0.3, -0.1], [0.3, 1.5, 0.2], [-0.1, 0.2, 1.0]]);
        let plain = r.mul_mat(&s).mul_mat(&r.transpose());
        assert!(s.rotate_symmetric(&r).max_abs_diff(&plain) < 1e-15);
        let p = Vec3::new(0.4, -1.0, 0.7);
        assert!(s.mul_skew(p).max_abs_diff(&s.mul_mat(&Mat3::skew(p))) < 1e-15);
        assert!(Mat3::skew_mul(p, &s).max_abs_diff(&Mat3::skew(p).mul_mat(&s)) < 1e-15);
    }

    #[test]
    fn log_near_pi_and_zero() {
        let w = Vec3::new(0.0, 0.0, std::f64::consts::PI - 1e-9);
        assert!(Mat3::exp(w).log().max_abs_diff(w) < 1e-7);
        let tiny = Vec3::new(1e-10, -2e-10, 3e-10);
        assert!(Quat::exp(tiny).log().max_abs_diff(tiny) < 1e-20);
    }
}

impl Mul for Quat {
    type Output = Quat;
    /// The Hamilton product `self ⊗ o` (as [`Quat::mul`]).
    #[inline(always)]
    fn mul(self, o: Quat) -> Quat {
        Quat::mul(&self, &o)
    }
}

impl Add for Mat3 {
    type Output = Mat3;
    #[inline(always)]
    fn add(self, o: Mat3) -> Mat3 {
        Mat3::add(&self, &o)
    }
}

impl Sub for Mat3 {
    type Output = Mat3;
    #[inline(always)]
    fn sub(self, o: Mat3) -> Mat3 {
        Mat3::sub(&self, &o)
    }
}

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

#[cfg(test)]
mod operator_tests {
    use super::*;

    #[test]
    fn operators_agree_with_the_named_methods() {
        let a = Quat([0.1, -0.2, 0.3, 0.9]).normalized().unwrap_or_default();
        let b = Quat([-0.4, 0.1, 0.2, 0.8]).normalized().unwrap_or_default();
        assert_eq!(a * b, Quat::mul(&a, &b));
        let m = Mat3::from_rpy(0.1, 0.2, 0.3);
        let n = Mat3::from_rpy(-0.3, 0.5, 0.1);
        assert_eq!(m + n, Mat3::add(&m, &n));
        assert_eq!(m - n, Mat3::sub(&m, &n));
        let v: Vec3 = [1.0, 2.0, 3.0].into();
        assert_eq!(<[Real; 3]>::from(v), [1.0, 2.0, 3.0]);
        assert_eq!(Mat3::from(m.0), m);
        assert_eq!(<[Real; 4]>::from(a), a.0);
    }
}
