//! The joint-space mass matrix by the composite rigid body algorithm, and
//! its sparse `Lᵀ D L` factorization (Featherstone's LTDL), which follows the
//! tree: a branch's entries never fill in across branches.

use crate::data::Data;
use crate::math::{DimError, Real};
use crate::model::Model;
use crate::spatial::{Force, SpatialMatrix};

/// `M(q)`, nv × nv, symmetric positive (semi-)definite, into `data.mass_matrix`
/// (row-major, both triangles).
pub fn crba<'d>(model: &Model, data: &'d mut Data, q: &[Real]) -> Result<&'d [Real], DimError> {
    model.check_q(q)?;
    let nv = model.nv;
    let s = &mut data.dynamics;
    for (i, j) in model.joints.iter().enumerate().skip(1) {
        data.parent_from_joint[i] = j
            .motion
            .local_pose(&j.placement, &q[j.idx_q..j.idx_q + j.nq]);
        s.inertia[i] = SpatialMatrix::from(&model.body_inertias[i]);
    }
    let m = &mut data.mass_matrix;
    for i in (1..model.njoints()).rev() {
        let j = &model.joints[i];
        for k in 0..j.nv {
            let col = j.idx_v + k;
            let (lin, ang) = j.motion.motion_column(k);
            let mut f: Force = s.inertia[i].apply(crate::spatial::Motion::new(lin, ang));
            // Walk up the support, carrying the force into each ancestor's frame.
            let mut a = i;
            loop {
                let ja = &model.joints[a];
                for l in 0..ja.nv {
                    let (sl, sa) = ja.motion.motion_column(l);
                    let row = ja.idx_v + l;
                    let x = sl.dot(f.linear) + sa.dot(f.angular);
                    m[row * nv + col] = x;
                    m[col * nv + row] = x;
                }
                if ja.parent == 0 {
                    break;
                }
                f = data.parent_from_joint[a].act_force(f);
                a = ja.parent;
            }
        }
        if j.parent != 0 {
            let moved = s.inertia[i].transformed(&data.parent_from_joint[i]);
            s.inertia[j.parent].add_assign(&moved);
        }
    }
    // Entries between joints on different branches are never written: they
    // keep the zeros `Data::new` put there.
    Ok(&data.mass_matrix)
}

/// Alias of [`crba`].
pub fn mass_matrix<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[Real],
) -> Result<&'d [Real], DimError> {
    crba(model, data, q)
}

/// Factorizes `data.mass_matrix` (from [`crba`]) as `Lᵀ D L`, following the
/// tree. Fails, naming the entry of `v`, where a pivot is not positive.
pub fn mass_matrix_factor(model: &Model, data: &mut Data) -> Result<(), super::DynamicsError> {
    let nv = model.nv;
    let h = &mut data.dynamics.mass_factor;
    h.copy_from_slice(&data.mass_matrix);
    let parent = &model.dof_parent;
    for k in (0..nv).rev() {
        let hkk = h[k * nv + k];
        if !(hkk > 0.0 && hkk.is_finite()) {
            let joint = model
                .joints
                .iter()
                .find(|j| (j.idx_v..j.idx_v + j.nv).contains(&k))
                .map(|j| j.name.clone())
                .unwrap_or_default();
            return Err(super::DynamicsError::Singular { joint });
        }
        let mut i = parent[k];
        while i != usize::MAX {
            let a = h[k * nv + i] / hkk;
            let mut j = i;
            while j != usize::MAX {
                h[i * nv + j] -= a * h[k * nv + j];
                j = parent[j];
            }
            h[k * nv + i] = a;
            i = parent[i];
        }
    }
    Ok(())
}

/// `b ← M⁻¹ b`, using the factorization from [`mass_matrix_factor`].
pub fn mass_matrix_solve(model: &Model, data: &Data, b: &mut [Real]) -> Result<(), DimError> {
    model.check_v("b", b)?;
    let nv = model.nv;
    let h = &data.dynamics.mass_factor;
    let parent = &model.dof_parent;
    // Lᵀ z = b
    for k in (0..nv).rev() {
        let mut i = parent[k];
        while i != usize::MAX {
            b[i] -= h[k * nv + i] * b[k];
            i = parent[i];
        }
    }
    for k in 0..nv {
        b[k] /= h[k * nv + k];
    }
    // L x = z
    for k in 0..nv {
        let mut i = parent[k];
        while i != usize::MAX {
            b[k] -= h[k * nv + i] * b[i];
            i = parent[i];
        }
    }
    Ok(())
}
