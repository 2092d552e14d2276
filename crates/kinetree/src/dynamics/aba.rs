//! Forward dynamics by the articulated body algorithm (Featherstone), in
//! joint frames: velocities forward, articulated inertias and bias forces
//! backward, accelerations forward. O(n), no mass matrix.

use super::rnea::{check_external, joint_motion};
use super::DynamicsError;
use crate::data::Data;
use crate::math::tolerance::SINGULAR_PIVOT;
use crate::math::{Real, Vec3};
use crate::model::Model;
use crate::spatial::{Force, Motion, SpatialMatrix};

/// `a = FD(q, v, τ)` with gravity and optional external forces (one per
/// joint, in the joint frame, index 0 unused). Result in `data.ddq`.
pub fn aba<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[Real],
    v: &[Real],
    tau: &[Real],
    external: Option<&[Force]>,
) -> Result<&'d [Real], DynamicsError> {
    model.check_q(q)?;
    model.check_data(data)?;
    model.check_v("v", v)?;
    model.check_v("tau", tau)?;
    check_external(model, external)?;
    let s = &mut data.dynamics;
    s.v[0] = Motion::ZERO;
    for (i, j) in model.joints.iter().enumerate().skip(1) {
        let x = j
            .motion
            .local_pose(&j.placement, &q[j.idx_q..j.idx_q + j.nq]);
        data.parent_from_joint[i] = x;
        let vj = joint_motion(model, i, v);
        let vi = x.act_inv_motion(s.v[j.parent]) + vj;
        s.v[i] = vi;
        s.c[i] = vi.cross_motion(vj);
        let inertia = &model.body_inertias[i];
        s.inertia[i] = SpatialMatrix::from(inertia);
        let mut p = vi.cross_force(inertia.apply(vi));
        if let Some(ext) = external {
            p -= ext[i];
        }
        s.f[i] = p;
    }
    for i in (1..model.njoints()).rev() {
        let j = &model.joints[i];
        let ia = s.inertia[i];
        let nvj = j.nv;
        let mut d = [0.0; 36];
        for k in 0..nvj {
            let (lin, ang) = j.motion.motion_column(k);
            let u = ia.apply(Motion::new(lin, ang));
            s.u_cols[j.idx_v + k] = u;
            s.u[j.idx_v + k] =
                tau[j.idx_v + k] - (lin.dot(s.f[i].linear) + ang.dot(s.f[i].angular));
        }
        for k in 0..nvj {
            let (lin, ang) = j.motion.motion_column(k);
            for l in 0..nvj {
                let u = s.u_cols[j.idx_v + l];
                d[k * nvj + l] = lin.dot(u.linear) + ang.dot(u.angular);
            }
            d[k * nvj + k] += model.armature[j.idx_v + k];
        }
        if !invert_spd(&mut d, nvj, &mut s.d_inv[i]) {
            return Err(DynamicsError::Singular {
                joint: j.name.clone(),
            });
        }
        if j.parent == 0 {
            continue;
        }
        // Articulated inertia and bias force seen through the joint.
        let dinv = &s.d_inv[i];
        let mut ia_reduced = ia;
        let mut du = [0.0; 6];
        for k in 0..nvj {
            for l in 0..nvj {
                du[k] += dinv[k * nvj + l] * s.u[j.idx_v + l];
            }
        }
        let mut pa = s.f[i];
        for k in 0..nvj {
            let uk = s.u_cols[j.idx_v + k];
            // W_k = Σ_l U_l D⁻¹_lk; I_a -= W_k U_kᵀ.
            let mut w = Force::ZERO;
            for l in 0..nvj {
                w += s.u_cols[j.idx_v + l].scale(dinv[l * nvj + k]);
            }
            ia_reduced.sub_outer_pair(w, uk);
            pa += uk.scale(du[k]);
        }
        pa += ia_reduced.apply(s.c[i]);
        let x = &data.parent_from_joint[i];
        let moved = ia_reduced.transformed(x);
        s.inertia[j.parent].add_assign(&moved);
        s.f[j.parent] += x.act_force(pa);
    }
    s.a[0] = Motion::new(-model.gravity, Vec3::ZERO);
    for (i, j) in model.joints.iter().enumerate().skip(1) {
        let a_prime = data.parent_from_joint[i].act_inv_motion(s.a[j.parent]) + s.c[i];
        let nvj = j.nv;
        let mut rhs = [0.0; 6];
        for (k, r) in rhs.iter_mut().enumerate().take(nvj) {
            let u = s.u_cols[j.idx_v + k];
            *r = s.u[j.idx_v + k] - (u.linear.dot(a_prime.linear) + u.angular.dot(a_prime.angular));
        }
        let dinv = &s.d_inv[i];
        for k in 0..nvj {
            let mut x = 0.0;
            for (l, r) in rhs.iter().enumerate().take(nvj) {
                x += dinv[k * nvj + l] * r;
            }
            data.ddq[j.idx_v + k] = x;
        }
        s.a[i] = a_prime + joint_motion(model, i, &data.ddq);
    }
    Ok(&data.ddq)
}

/// Alias of [`aba`].
pub fn forward_dynamics<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[Real],
    v: &[Real],
    tau: &[Real],
    external: Option<&[Force]>,
) -> Result<&'d [Real], DynamicsError> {
    aba(model, data, q, v, tau, external)
}

/// Inverts the symmetric positive definite `n × n` matrix `m` (row-major,
/// overwritten) into `out`, by Cholesky. False when a pivot is not positive
/// enough to trust (a massless body).
fn invert_spd(m: &mut [Real; 36], n: usize, out: &mut [Real; 36]) -> bool {
    if n == 1 {
        if !(m[0] > SINGULAR_PIVOT && m[0].is_finite()) {
            return false;
        }
        out[0] = 1.0 / m[0];
        return true;
    }
    let scale = (0..n).map(|k| m[k * n + k].abs()).fold(0.0, Real::max);
    // (NaN scales fail too: no comparison with NaN holds.)
    if scale.is_nan()
        || scale <= SINGULAR_PIVOT
        || !crate::linalg::cholesky_factor(&mut m[..n * n], n)
    {
        return false;
    }
    if (0..n).any(|k| m[k * n + k] * m[k * n + k] <= SINGULAR_PIVOT * scale) {
        return false;
    }
    for col in 0..n {
        let mut e = [0.0; 6];
        e[col] = 1.0;
        crate::linalg::cholesky_substitute(&m[..n * n], n, &mut e[..n]);
        for r in 0..n {
            out[r * n + col] = e[r];
        }
    }
    true
}
