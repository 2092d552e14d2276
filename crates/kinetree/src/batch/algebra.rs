//! The spatial algebra of `crate::math` and `crate::spatial` in lanes:
//! vectors, rotations, poses, spatial vectors and inertias whose every
//! number holds one configuration per lane. Same conventions: row-major
//! matrices, `[linear; angular]` spatial vectors at the frame origin,
//! `Pose` as `a_from_b`. Model constants enter through `splat` / `from_*`.

// Index loops, not iterator closures: everything here must inline into the
// AVX2 context (see driver.rs), and closures are where inlining stops.
#![allow(clippy::needless_range_loop)]

use super::lanes::{fma, Lane, Shuffles};
use crate::math::{Mat3, Vec3};
use crate::spatial::{Pose, SpatialInertia};

/// A 3-vector in lanes.
#[derive(Clone, Copy, Debug)]
pub(crate) struct V3<L>(pub [L; 3]);

/// A row-major 3×3 matrix in lanes.
#[derive(Clone, Copy, Debug)]
pub(crate) struct M3<L>(pub [[L; 3]; 3]);

/// A rigid transform `a_from_b` in lanes.
#[derive(Clone, Copy, Debug)]
pub(crate) struct LPose<L> {
    pub rotation: M3<L>,
    pub translation: V3<L>,
}

/// A spatial vector (motion or force, as its name in the kernels says) in lanes.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Spatial<L> {
    pub linear: V3<L>,
    pub angular: V3<L>,
}

/// A rigid body's spatial inertia (mass, `m·c`, inertia about the origin) in lanes.
#[derive(Clone, Copy, Debug)]
pub(crate) struct LInertia<L> {
    pub mass: L,
    pub h: V3<L>,
    pub rot_origin: M3<L>,
}

/// A symmetric 6×6 operator `[[A, B], [Bᵀ, C]]` (articulated inertia) in lanes.
#[derive(Clone, Copy, Debug)]
pub(crate) struct LMatrix<L> {
    pub a: M3<L>,
    pub b: M3<L>,
    pub c: M3<L>,
}

impl<L: Lane> V3<L> {
    #[inline(always)]
    pub fn zero() -> Self {
        V3([L::splat(0.0); 3])
    }
    #[inline(always)]
    pub fn splat(v: Vec3) -> Self {
        V3([L::splat(v.0[0]), L::splat(v.0[1]), L::splat(v.0[2])])
    }
    #[inline(always)]
    pub fn add(self, o: Self) -> Self {
        V3([self.0[0] + o.0[0], self.0[1] + o.0[1], self.0[2] + o.0[2]])
    }
    #[inline(always)]
    pub fn sub(self, o: Self) -> Self {
        V3([self.0[0] - o.0[0], self.0[1] - o.0[1], self.0[2] - o.0[2]])
    }
    #[inline(always)]
    pub fn neg(self) -> Self {
        V3([-self.0[0], -self.0[1], -self.0[2]])
    }
    #[inline(always)]
    pub fn scale(self, s: L) -> Self {
        V3([self.0[0] * s, self.0[1] * s, self.0[2] * s])
    }
    /// `self · s + o`.
    #[inline(always)]
    pub fn scale_add(self, s: L, o: Self) -> Self {
        V3([
            fma(self.0[0], s, o.0[0]),
            fma(self.0[1], s, o.0[1]),
            fma(self.0[2], s, o.0[2]),
        ])
    }
    #[inline(always)]
    pub fn dot(self, o: Self) -> L {
        fma(
            self.0[0],
            o.0[0],
            fma(self.0[1], o.0[1], self.0[2] * o.0[2]),
        )
    }
    #[inline(always)]
    pub fn cross(self, o: Self) -> Self {
        let [a, b, c] = self.0;
        let [x, y, z] = o.0;
        V3([
            fma(b, z, -(c * y)),
            fma(c, x, -(a * z)),
            fma(a, y, -(b * x)),
        ])
    }
}

impl<L: Lane> M3<L> {
    #[inline(always)]
    pub fn identity() -> Self {
        let (o, z) = (L::splat(1.0), L::splat(0.0));
        M3([[o, z, z], [z, o, z], [z, z, o]])
    }
    #[inline(always)]
    pub fn zero() -> Self {
        M3([[L::splat(0.0); 3]; 3])
    }
    #[inline(always)]
    pub fn splat(m: &Mat3) -> Self {
        let mut out = M3::zero();
        for r in 0..3 {
            for c in 0..3 {
                out.0[r][c] = L::splat(m.0[r][c]);
            }
        }
        out
    }
    #[inline(always)]
    pub fn col(&self, c: usize) -> V3<L> {
        V3([self.0[0][c], self.0[1][c], self.0[2][c]])
    }
    #[inline(always)]
    pub fn from_cols(c0: V3<L>, c1: V3<L>, c2: V3<L>) -> Self {
        M3([
            [c0.0[0], c1.0[0], c2.0[0]],
            [c0.0[1], c1.0[1], c2.0[1]],
            [c0.0[2], c1.0[2], c2.0[2]],
        ])
    }
    #[inline(always)]
    pub fn transpose(&self) -> Self {
        let m = &self.0;
        M3([
            [m[0][0], m[1][0], m[2][0]],
            [m[0][1], m[1][1], m[2][1]],
            [m[0][2], m[1][2], m[2][2]],
        ])
    }
    #[inline(always)]
    pub fn mul_vec(&self, v: V3<L>) -> V3<L> {
        V3([
            V3(self.0[0]).dot(v),
            V3(self.0[1]).dot(v),
            V3(self.0[2]).dot(v),
        ])
    }
    #[inline(always)]
    pub fn tr_mul_vec(&self, v: V3<L>) -> V3<L> {
        let r = &self.0;
        let mut out = V3::zero();
        for c in 0..3 {
            out.0[c] = fma(r[0][c], v.0[0], fma(r[1][c], v.0[1], r[2][c] * v.0[2]));
        }
        out
    }
    #[inline(always)]
    pub fn mul_mat(&self, o: &Self) -> Self {
        let mut out = M3::zero();
        for r in 0..3 {
            let row = self.0[r];
            for c in 0..3 {
                out.0[r][c] = fma(
                    row[0],
                    o.0[0][c],
                    fma(row[1], o.0[1][c], row[2] * o.0[2][c]),
                );
            }
        }
        out
    }
    /// `self · m` for a constant `m` (broadcast entries).
    #[inline(always)]
    pub fn mul_const(&self, m: &Mat3) -> Self {
        let mut out = M3::zero();
        for r in 0..3 {
            let row = self.0[r];
            for c in 0..3 {
                let (a, b, d) = (
                    L::splat(m.0[0][c]),
                    L::splat(m.0[1][c]),
                    L::splat(m.0[2][c]),
                );
                out.0[r][c] = fma(row[0], a, fma(row[1], b, row[2] * d));
            }
        }
        out
    }
    #[inline(always)]
    pub fn add(&self, o: &Self) -> Self {
        let mut out = *self;
        for r in 0..3 {
            for c in 0..3 {
                out.0[r][c] += o.0[r][c];
            }
        }
        out
    }
    #[inline(always)]
    pub fn sub(&self, o: &Self) -> Self {
        let mut out = *self;
        for r in 0..3 {
            for c in 0..3 {
                out.0[r][c] -= o.0[r][c];
            }
        }
        out
    }
    /// `u vᵀ`.
    #[inline(always)]
    pub fn outer(u: V3<L>, v: V3<L>) -> Self {
        let mut out = M3::zero();
        for r in 0..3 {
            for c in 0..3 {
                out.0[r][c] = u.0[r] * v.0[c];
            }
        }
        out
    }
    /// `self - u vᵀ`.
    #[inline(always)]
    pub fn sub_outer(&self, u: V3<L>, v: V3<L>) -> Self {
        let mut out = *self;
        for r in 0..3 {
            for c in 0..3 {
                out.0[r][c] = fma(-u.0[r], v.0[c], self.0[r][c]);
            }
        }
        out
    }
    /// `R · self · Rᵀ` for symmetric `self` (the symmetric result built from its upper triangle).
    #[inline(always)]
    pub fn rotate_symmetric(&self, r: &Self) -> Self {
        let t = r.mul_mat(self);
        let e = |i: usize, j: usize| V3(t.0[i]).dot(V3(r.0[j]));
        let (s00, s01, s02) = (e(0, 0), e(0, 1), e(0, 2));
        let (s11, s12, s22) = (e(1, 1), e(1, 2), e(2, 2));
        M3([[s00, s01, s02], [s01, s11, s12], [s02, s12, s22]])
    }
    /// `self + d·1`.
    #[inline(always)]
    pub fn add_diagonal(mut self, d: L) -> Self {
        for k in 0..3 {
            self.0[k][k] += d;
        }
        self
    }
    /// `self · [p]×`: each row crossed with `p`.
    #[inline(always)]
    pub fn mul_skew(&self, p: V3<L>) -> Self {
        M3([
            V3(self.0[0]).cross(p).0,
            V3(self.0[1]).cross(p).0,
            V3(self.0[2]).cross(p).0,
        ])
    }
    /// `[p]× · self`: `p` crossed with each column.
    #[inline(always)]
    pub fn skew_mul(p: V3<L>, m: &Self) -> Self {
        M3::from_cols(p.cross(m.col(0)), p.cross(m.col(1)), p.cross(m.col(2)))
    }
}

impl<L: Lane> LPose<L> {
    #[inline(always)]
    pub fn identity() -> Self {
        LPose {
            rotation: M3::identity(),
            translation: V3::zero(),
        }
    }
    #[inline(always)]
    pub fn compose(&self, o: &Self) -> Self {
        LPose {
            rotation: self.rotation.mul_mat(&o.rotation),
            translation: self.rotation.mul_vec(o.translation).add(self.translation),
        }
    }
    /// `self · p` for a constant pose `p`.
    #[inline(always)]
    pub fn compose_const(&self, p: &Pose) -> Self {
        LPose {
            rotation: self.rotation.mul_const(&p.rotation),
            translation: self.transform_point(V3::splat(p.translation)),
        }
    }
    #[inline(always)]
    pub fn transform_point(&self, p: V3<L>) -> V3<L> {
        self.rotation.mul_vec(p).add(self.translation)
    }
    /// A motion given in frame `a`, expressed in frame `b`.
    #[inline(always)]
    pub fn act_inv_motion(&self, m: Spatial<L>) -> Spatial<L> {
        Spatial {
            linear: self
                .rotation
                .tr_mul_vec(m.linear.sub(self.translation.cross(m.angular))),
            angular: self.rotation.tr_mul_vec(m.angular),
        }
    }
    /// A force given in frame `b`, expressed in frame `a`.
    #[inline(always)]
    pub fn act_force(&self, f: Spatial<L>) -> Spatial<L> {
        let linear = self.rotation.mul_vec(f.linear);
        Spatial {
            linear,
            angular: self
                .rotation
                .mul_vec(f.angular)
                .add(self.translation.cross(linear)),
        }
    }
    /// Every lane's pose into `out[l · stride]`, four numbers at a time: the
    /// lanes of four consecutive entries are transposed, which the compiler
    /// turns into a few shuffles and whole-register stores.
    #[inline(always)]
    pub fn store(&self, shuffles: Shuffles, out: &mut [Pose], stride: usize) {
        let r = &self.rotation.0;
        let t = &self.translation.0;
        let groups = [
            [&r[0][0], &r[0][1], &r[0][2], &r[1][0]],
            [&r[1][1], &r[1][2], &r[2][0], &r[2][1]],
            [&r[2][2], &t[0], &t[1], &t[2]],
        ];
        let [a, b, c] = [
            L::transpose4(shuffles, groups[0]),
            L::transpose4(shuffles, groups[1]),
            L::transpose4(shuffles, groups[2]),
        ];
        for l in 0..L::WIDTH {
            let (a, b, c) = (a[l], b[l], c[l]);
            out[l * stride] = Pose {
                rotation: Mat3([[a[0], a[1], a[2]], [a[3], b[0], b[1]], [b[2], b[3], c[0]]]),
                translation: Vec3([c[1], c[2], c[3]]),
            };
        }
    }
}

impl<L: Lane> Spatial<L> {
    #[inline(always)]
    pub fn zero() -> Self {
        Spatial {
            linear: V3::zero(),
            angular: V3::zero(),
        }
    }
    #[inline(always)]
    pub fn add(self, o: Self) -> Self {
        Spatial {
            linear: self.linear.add(o.linear),
            angular: self.angular.add(o.angular),
        }
    }
    /// `self · s + o`.
    #[inline(always)]
    pub fn scale_add(self, s: L, o: Self) -> Self {
        Spatial {
            linear: self.linear.scale_add(s, o.linear),
            angular: self.angular.scale_add(s, o.angular),
        }
    }
    /// `self · o` (a power, for a motion and a force).
    #[inline(always)]
    pub fn dot(self, o: Self) -> L {
        fma(
            self.linear.0[0],
            o.linear.0[0],
            fma(
                self.linear.0[1],
                o.linear.0[1],
                fma(self.linear.0[2], o.linear.0[2], self.angular.dot(o.angular)),
            ),
        )
    }
    /// `self ×ₘ m` for motions.
    #[inline(always)]
    pub fn cross_motion(self, m: Self) -> Self {
        Spatial {
            linear: self
                .angular
                .cross(m.linear)
                .add(self.linear.cross(m.angular)),
            angular: self.angular.cross(m.angular),
        }
    }
    /// `self ×* f`: a motion acting on a force.
    #[inline(always)]
    pub fn cross_force(self, f: Self) -> Self {
        Spatial {
            linear: self.angular.cross(f.linear),
            angular: self
                .angular
                .cross(f.angular)
                .add(self.linear.cross(f.linear)),
        }
    }
}

/// `I · v` for a model's constant body inertia.
#[inline(always)]
pub(crate) fn apply_const_inertia<L: Lane>(i: &SpatialInertia, v: Spatial<L>) -> Spatial<L> {
    let h = V3::splat(i.h);
    Spatial {
        linear: v.linear.scale(L::splat(i.mass)).sub(h.cross(v.angular)),
        angular: M3::splat(&i.rot_origin)
            .mul_vec(v.angular)
            .add(h.cross(v.linear)),
    }
}

impl<L: Lane> LInertia<L> {
    #[inline(always)]
    pub fn zero() -> Self {
        LInertia {
            mass: L::splat(0.0),
            h: V3::zero(),
            rot_origin: M3::zero(),
        }
    }
    /// A body inertia about its centre (`i`) seen from frame `a`, the body
    /// in frame `b = a_from_b`: `I_o = R I_c Rᵀ + m (|c|² 1 - c cᵀ)`.
    #[inline(always)]
    pub fn from_center_form(i: &crate::spatial::Inertia, a_from_b: &LPose<L>) -> Self {
        let m = L::splat(i.mass);
        let c = a_from_b.transform_point(V3::splat(i.com));
        let mc = c.scale(m);
        let rot = M3::splat(&i.inertia_com)
            .rotate_symmetric(&a_from_b.rotation)
            .sub(&M3::outer(mc, c))
            .add_diagonal(mc.dot(c));
        LInertia {
            mass: m,
            h: mc,
            rot_origin: rot,
        }
    }
    #[inline(always)]
    pub fn apply(&self, v: Spatial<L>) -> Spatial<L> {
        Spatial {
            linear: v.linear.scale(self.mass).sub(self.h.cross(v.angular)),
            angular: self
                .rot_origin
                .mul_vec(v.angular)
                .add(self.h.cross(v.linear)),
        }
    }
    #[inline(always)]
    pub fn add_assign(&mut self, o: &Self) {
        self.mass += o.mass;
        self.h = self.h.add(o.h);
        self.rot_origin = self.rot_origin.add(&o.rot_origin);
    }
}

impl<L: Lane> LMatrix<L> {
    /// The operator of a model's constant body inertia.
    #[inline(always)]
    pub fn from_inertia(i: &SpatialInertia) -> Self {
        let z = L::splat(0.0);
        let h = V3::<L>::splat(i.h).neg();
        let [x, y, w] = h.0;
        LMatrix {
            a: M3::identity().scale_all(L::splat(i.mass)),
            b: M3([[z, -w, y], [w, z, -x], [-y, x, z]]),
            c: M3::splat(&i.rot_origin),
        }
    }
    #[inline(always)]
    pub fn apply(&self, m: Spatial<L>) -> Spatial<L> {
        Spatial {
            linear: self.a.mul_vec(m.linear).add(self.b.mul_vec(m.angular)),
            angular: self.b.tr_mul_vec(m.linear).add(self.c.mul_vec(m.angular)),
        }
    }
    #[inline(always)]
    pub fn add_assign(&mut self, o: &Self) {
        self.a = self.a.add(&o.a);
        self.b = self.b.add(&o.b);
        self.c = self.c.add(&o.c);
    }
    /// `self -= a bᵀ` (the blocks it touches of the symmetric whole).
    #[inline(always)]
    pub fn sub_outer_pair(&mut self, a: Spatial<L>, b: Spatial<L>) {
        self.a = self.a.sub_outer(a.linear, b.linear);
        self.b = self.b.sub_outer(a.linear, b.angular);
        self.c = self.c.sub_outer(a.angular, b.angular);
    }
    /// `X* · self · X⁻¹` for `x = a_from_b`: the operator expressed in frame `a`.
    #[inline(always)]
    pub fn transformed(&self, x: &LPose<L>) -> Self {
        let r = &x.rotation;
        let a = self.a.rotate_symmetric(r);
        let b = r.mul_mat(&self.b).mul_mat(&r.transpose());
        let c = self.c.rotate_symmetric(r);
        let p = x.translation;
        let ap = a.mul_skew(p);
        let pb = M3::skew_mul(p, &b);
        let pap = M3::skew_mul(p, &ap);
        LMatrix {
            a,
            b: b.sub(&ap),
            c: c.add(&pb).add(&pb.transpose()).sub(&pap),
        }
    }
}

impl<L: Lane> M3<L> {
    /// Every entry times `s`.
    #[inline(always)]
    pub fn scale_all(&self, s: L) -> Self {
        let mut out = *self;
        for r in 0..3 {
            for c in 0..3 {
                out.0[r][c] = out.0[r][c] * s;
            }
        }
        out
    }
}
