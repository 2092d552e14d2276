//! Dynamics kernels: RNEA (and its gravity and nonlinear-effects forms),
//! CRBA and ABA — the recursions of `crate::dynamics`, one configuration
//! per lane, in the same frames and order.

// Index loops, not iterator closures: everything here must inline into the
// AVX2 context (see driver.rs), and closures are where inlining stops.
#![allow(clippy::needless_range_loop)]

use super::algebra::{apply_const_inertia, LInertia, LMatrix, LPose, Spatial, V3};
use super::driver::{load_rows, store_rows, Kernel, Stopped};
use super::joints::{column, column_power, joint_motion, local_pose, world_column, world_pose};
use super::lanes::{fma, Lane};
use crate::math::tolerance::{SINGULAR_PIVOT, TINY};
use crate::math::Real;
use crate::model::{JointKind, Model};

/// The terms of RNEA a caller asks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Terms {
    /// `τ = ID(q, v, a)`, rotor inertias included.
    Full,
    /// `τ = ID(q, 0, 0)`: gravity alone.
    Gravity,
    /// `τ = ID(q, v, 0)`: Coriolis, centrifugal and gravity.
    Nonlinear,
}

/// Lanes of the inputs and the recursion's per-joint state.
pub(crate) struct DynamicsScratch<L> {
    q: Vec<L>,
    v: Vec<L>,
    x: Vec<L>,
    out: Vec<L>,
    pose: Vec<LPose<L>>,
    vel: Vec<Spatial<L>>,
    acc: Vec<Spatial<L>>,
    force: Vec<Spatial<L>>,
    bias: Vec<Spatial<L>>,
    inertia: Vec<LMatrix<L>>,
    composite: Vec<LInertia<L>>,
    cols: Vec<Spatial<L>>,
    u_cols: Vec<Spatial<L>>,
    d_inv: Vec<[L; 36]>,
}

fn scratch<L: Lane>(model: &Model, out: usize, articulated: bool) -> DynamicsScratch<L> {
    let z = L::splat(0.0);
    let (nj, nv) = (model.njoints(), model.nv);
    let per_joint = |n: usize| if articulated { n } else { 0 };
    DynamicsScratch {
        q: vec![z; model.nq],
        v: vec![z; nv],
        x: vec![z; nv],
        out: vec![z; out],
        pose: vec![LPose::identity(); nj],
        vel: vec![Spatial::zero(); nj],
        acc: vec![Spatial::zero(); nj],
        force: vec![Spatial::zero(); nj],
        bias: vec![Spatial::zero(); per_joint(nj)],
        inertia: vec![LMatrix::from_inertia(&crate::spatial::SpatialInertia::ZERO); per_joint(nj)],
        composite: vec![LInertia::zero(); nj],
        cols: vec![Spatial::zero(); nv],
        u_cols: vec![Spatial::zero(); nv],
        d_inv: vec![[z; 36]; per_joint(nj)],
    }
}

/// Inverse dynamics in each configuration.
pub(crate) struct Rnea<'a> {
    pub model: &'a Model,
    pub qs: &'a [Real],
    pub vs: &'a [Real],
    pub accs: &'a [Real],
    pub terms: Terms,
}

impl Kernel for Rnea<'_> {
    type Out = Real;
    type Scratch<L: Lane> = DynamicsScratch<L>;
    fn stride(&self) -> usize {
        self.model.nv
    }
    fn scratch<L: Lane>(&self) -> DynamicsScratch<L> {
        scratch(self.model, self.model.nv, false)
    }
    fn scratch_sizes(&self) -> [usize; 4] {
        let m = self.model;
        [m.nq, m.nv, m.njoints(), 2 * (m.nv) + usize::from(false)]
    }
    #[inline(always)]
    fn block<L: Lane>(
        &self,
        s: &mut DynamicsScratch<L>,
        first: usize,
        out: &mut [Real],
    ) -> Result<(), Stopped> {
        let model = self.model;
        let (nq, nv) = (model.nq, model.nv);
        let with_v = self.terms != Terms::Gravity;
        let with_a = self.terms == Terms::Full;
        load_rows(self.qs, nq, first, &mut s.q);
        if with_v {
            load_rows(self.vs, nv, first, &mut s.v);
        }
        if with_a {
            load_rows(self.accs, nv, first, &mut s.x);
        }
        s.vel[0] = Spatial::zero();
        s.acc[0] = Spatial {
            linear: V3::splat(-model.gravity),
            angular: V3::zero(),
        };
        for (i, j) in model.joints.iter().enumerate().skip(1) {
            let x = local_pose(j, &s.q[j.idx_q..j.idx_q + j.nq]);
            s.pose[i] = x;
            let inertia = &model.body_inertias[i];
            let mut ai = x.act_inv_motion(s.acc[j.parent]);
            if with_a {
                ai = ai.add(joint_motion(j, &s.x[j.idx_v..j.idx_v + j.nv]));
            }
            let f = if with_v {
                let vj = joint_motion(j, &s.v[j.idx_v..j.idx_v + j.nv]);
                let vi = x.act_inv_motion(s.vel[j.parent]).add(vj);
                s.vel[i] = vi;
                ai = ai.add(vi.cross_motion(vj));
                apply_const_inertia(inertia, ai)
                    .add(vi.cross_force(apply_const_inertia(inertia, vi)))
            } else {
                apply_const_inertia(inertia, ai)
            };
            s.acc[i] = ai;
            s.force[i] = f;
        }
        for i in (1..model.njoints()).rev() {
            let j = &model.joints[i];
            let f = s.force[i];
            for k in 0..j.nv {
                s.out[j.idx_v + k] = column_power(j, k, &f);
            }
            if j.parent != 0 {
                let fp = s.pose[i].act_force(f);
                s.force[j.parent] = s.force[j.parent].add(fp);
            }
        }
        if with_a {
            // Rotor inertias (MJCF armature) resist acceleration of their own DOF.
            for ((t, &arm), &ak) in s.out.iter_mut().zip(&model.armature).zip(&s.x) {
                *t = fma(L::splat(arm), ak, *t);
            }
        }
        store_rows(&s.out, nv, out);
        Ok(())
    }
}

/// The joint-space mass matrix (nv × nv, row-major, both triangles) in each configuration.
pub(crate) struct Crba<'a> {
    pub model: &'a Model,
    pub qs: &'a [Real],
}

impl Kernel for Crba<'_> {
    type Out = Real;
    type Scratch<L: Lane> = DynamicsScratch<L>;
    fn stride(&self) -> usize {
        self.model.nv * self.model.nv
    }
    fn scratch<L: Lane>(&self) -> DynamicsScratch<L> {
        scratch(self.model, self.model.nv * self.model.nv, false)
    }
    fn scratch_sizes(&self) -> [usize; 4] {
        let m = self.model;
        [
            m.nq,
            m.nv,
            m.njoints(),
            2 * (m.nv * m.nv) + usize::from(false),
        ]
    }
    #[inline(always)]
    fn block<L: Lane>(
        &self,
        s: &mut DynamicsScratch<L>,
        first: usize,
        out: &mut [Real],
    ) -> Result<(), Stopped> {
        let model = self.model;
        let nv = model.nv;
        load_rows(self.qs, model.nq, first, &mut s.q);
        // World placements, world-axes columns and composite inertias, as the scalar CRBA.
        for (i, j) in model.joints.iter().enumerate().skip(1) {
            let pose = world_pose(j, &s.pose[j.parent], &s.q[j.idx_q..j.idx_q + j.nq]);
            for k in 0..j.nv {
                let (v_joint, w) = world_column(j, &pose, k);
                s.cols[j.idx_v + k] = Spatial {
                    linear: v_joint.add(pose.translation.cross(w)),
                    angular: w,
                };
            }
            s.composite[i] = LInertia::from_center_form(&model.inertias[i], &pose);
            s.pose[i] = pose;
        }
        let zero = L::splat(0.0);
        s.out.iter_mut().for_each(|m| *m = zero);
        for i in (1..model.njoints()).rev() {
            let j = &model.joints[i];
            let c = s.composite[i];
            for col in j.idx_v..j.idx_v + j.nv {
                let m = s.cols[col];
                // A floating joint's first three columns are pure translations: I (v, 0) = (m v, h × v).
                s.u_cols[col] = if j.kind == JointKind::Floating && col < j.idx_v + 3 {
                    Spatial {
                        linear: m.linear.scale(c.mass),
                        angular: c.h.cross(m.linear),
                    }
                } else {
                    c.apply(m)
                };
            }
            let end = j.idx_v + model.subtree_nv[i];
            for r in j.idx_v..j.idx_v + j.nv {
                let sr = s.cols[r];
                for col in r..end {
                    let x = sr.dot(s.u_cols[col]);
                    s.out[r * nv + col] = x;
                    s.out[col * nv + r] = x;
                }
            }
            if j.parent != 0 {
                let mut p = s.composite[j.parent];
                p.add_assign(&c);
                s.composite[j.parent] = p;
            }
        }
        for (k, &arm) in model.armature.iter().enumerate() {
            if arm != 0.0 {
                s.out[k * nv + k] += L::splat(arm);
            }
        }
        store_rows(&s.out, nv * nv, out);
        Ok(())
    }
}

/// Forward dynamics in each configuration.
pub(crate) struct Aba<'a> {
    pub model: &'a Model,
    pub qs: &'a [Real],
    pub vs: &'a [Real],
    pub taus: &'a [Real],
}

impl Kernel for Aba<'_> {
    type Out = Real;
    type Scratch<L: Lane> = DynamicsScratch<L>;
    fn stride(&self) -> usize {
        self.model.nv
    }
    fn scratch<L: Lane>(&self) -> DynamicsScratch<L> {
        scratch(self.model, self.model.nv, true)
    }
    fn scratch_sizes(&self) -> [usize; 4] {
        let m = self.model;
        [m.nq, m.nv, m.njoints(), 2 * (m.nv) + usize::from(true)]
    }
    #[inline(always)]
    fn block<L: Lane>(
        &self,
        s: &mut DynamicsScratch<L>,
        first: usize,
        out: &mut [Real],
    ) -> Result<(), Stopped> {
        let model = self.model;
        let (nq, nv) = (model.nq, model.nv);
        load_rows(self.qs, nq, first, &mut s.q);
        load_rows(self.vs, nv, first, &mut s.v);
        load_rows(self.taus, nv, first, &mut s.x);
        s.vel[0] = Spatial::zero();
        for (i, j) in model.joints.iter().enumerate().skip(1) {
            let x = local_pose(j, &s.q[j.idx_q..j.idx_q + j.nq]);
            s.pose[i] = x;
            let vj = joint_motion(j, &s.v[j.idx_v..j.idx_v + j.nv]);
            let vi = x.act_inv_motion(s.vel[j.parent]).add(vj);
            s.vel[i] = vi;
            s.bias[i] = vi.cross_motion(vj);
            let inertia = &model.body_inertias[i];
            s.inertia[i] = LMatrix::from_inertia(inertia);
            s.force[i] = vi.cross_force(apply_const_inertia(inertia, vi));
        }
        // s.out holds u = τ - Sᵀ p, then the accelerations.
        for i in (1..model.njoints()).rev() {
            let j = &model.joints[i];
            let ia = s.inertia[i];
            let n = j.nv;
            let mut d = [L::splat(0.0); 36];
            for k in 0..n {
                s.u_cols[j.idx_v + k] = ia.apply(column(j, k));
                s.out[j.idx_v + k] = s.x[j.idx_v + k] - column_power(j, k, &s.force[i]);
            }
            for k in 0..n {
                for l in 0..n {
                    d[k * n + l] = column_power(j, k, &s.u_cols[j.idx_v + l]);
                }
                d[k * n + k] += L::splat(model.armature[j.idx_v + k]);
            }
            if let Some(lane) = invert_spd(&mut d, n, &mut s.d_inv[i]) {
                return Err(Stopped {
                    configuration: first + lane,
                    joint: i,
                });
            }
            if j.parent == 0 {
                continue;
            }
            let dinv = &s.d_inv[i];
            let mut ia_reduced = ia;
            let mut du = [L::splat(0.0); 6];
            for (k, duk) in du.iter_mut().enumerate().take(n) {
                for l in 0..n {
                    *duk = fma(dinv[k * n + l], s.out[j.idx_v + l], *duk);
                }
            }
            let mut pa = s.force[i];
            for k in 0..n {
                let uk = s.u_cols[j.idx_v + k];
                // W_k = Σ_l U_l D⁻¹_lk; I_a -= W_k U_kᵀ.
                let mut w = Spatial::zero();
                for l in 0..n {
                    w = s.u_cols[j.idx_v + l].scale_add(dinv[l * n + k], w);
                }
                ia_reduced.sub_outer_pair(w, uk);
                pa = uk.scale_add(du[k], pa);
            }
            pa = pa.add(ia_reduced.apply(s.bias[i]));
            let x = &s.pose[i];
            let moved = ia_reduced.transformed(x);
            s.inertia[j.parent].add_assign(&moved);
            s.force[j.parent] = s.force[j.parent].add(x.act_force(pa));
        }
        s.acc[0] = Spatial {
            linear: V3::splat(-model.gravity),
            angular: V3::zero(),
        };
        for (i, j) in model.joints.iter().enumerate().skip(1) {
            let a_prime = s.pose[i].act_inv_motion(s.acc[j.parent]).add(s.bias[i]);
            let n = j.nv;
            let mut rhs = [L::splat(0.0); 6];
            for (k, r) in rhs.iter_mut().enumerate().take(n) {
                *r = s.out[j.idx_v + k] - s.u_cols[j.idx_v + k].dot(a_prime);
            }
            let dinv = &s.d_inv[i];
            for k in 0..n {
                let mut x = L::splat(0.0);
                for (l, r) in rhs.iter().enumerate().take(n) {
                    x = fma(dinv[k * n + l], *r, x);
                }
                s.out[j.idx_v + k] = x;
            }
            s.acc[i] = a_prime.add(joint_motion(j, &s.out[j.idx_v..j.idx_v + n]));
        }
        store_rows(&s.out, nv, out);
        Ok(())
    }
}

/// Inverts each lane's symmetric positive definite `n × n` matrix `m`
/// (row-major, overwritten by its Cholesky factor) into `out`, with the
/// scalar ABA's tests of a pivot. The first lane that fails, if any.
#[inline(always)]
fn invert_spd<L: Lane>(m: &mut [L; 36], n: usize, out: &mut [L; 36]) -> Option<usize> {
    let failing = |ok: &dyn Fn(usize) -> bool| (0..L::WIDTH).find(|&l| !ok(l));
    if n == 1 {
        let d = m[0];
        out[0] = L::splat(1.0) / d;
        return failing(&|l| d.lane(l) > SINGULAR_PIVOT && d.lane(l).is_finite());
    }
    let scale = |l: usize| {
        (0..n)
            .map(|k| m[k * n + k].lane(l).abs())
            .fold(0.0, Real::max)
    };
    let scales: [Real; 8] = std::array::from_fn(|l| if l < L::WIDTH { scale(l) } else { 1.0 });
    if let Some(l) = failing(&|l| !scales[l].is_nan() && scales[l] > SINGULAR_PIVOT) {
        return Some(l);
    }
    for c in 0..n {
        let mut d = m[c * n + c];
        for k in 0..c {
            d = fma(-m[c * n + k], m[c * n + k], d);
        }
        if let Some(l) = failing(&|l| d.lane(l) > TINY && d.lane(l).is_finite()) {
            return Some(l);
        }
        let d = d.sqrt();
        m[c * n + c] = d;
        for r in c + 1..n {
            let mut x = m[r * n + c];
            for k in 0..c {
                x = fma(-m[r * n + k], m[c * n + k], x);
            }
            m[r * n + c] = x / d;
        }
    }
    if let Some(l) = failing(&|l| {
        (0..n).all(|k| {
            let p = m[k * n + k].lane(l);
            p * p > SINGULAR_PIVOT * scales[l]
        })
    }) {
        return Some(l);
    }
    for col in 0..n {
        let mut e = [L::splat(0.0); 6];
        e[col] = L::splat(1.0);
        for r in 0..n {
            let mut x = e[r];
            for k in 0..r {
                x = fma(-m[r * n + k], e[k], x);
            }
            e[r] = x / m[r * n + r];
        }
        for r in (0..n).rev() {
            let mut x = e[r];
            for k in r + 1..n {
                x = fma(-m[k * n + r], e[k], x);
            }
            e[r] = x / m[r * n + r];
        }
        for r in 0..n {
            out[r * n + col] = e[r];
        }
    }
    None
}
