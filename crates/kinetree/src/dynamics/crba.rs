//! The joint-space mass matrix by the composite rigid body algorithm, and
//! its sparse `Lᵀ D L` factorization (Featherstone's LTDL), which follows the
//! tree: a branch's entries never fill in across branches.

use crate::data::Data;
use crate::kinematics::compute_joint_jacobians;
use crate::math::Vec3;
use crate::math::{DimError, Real};
use crate::model::JointKind;
use crate::model::Model;
use crate::spatial::{Force, Motion, SpatialInertia};

/// `M(q)`, nv × nv, symmetric positive (semi-)definite, into `data.mass_matrix`
/// (row-major, both triangles).
pub fn crba<'d>(model: &Model, data: &'d mut Data, q: &[Real]) -> Result<&'d [Real], DimError> {
    // World-frame columns of every joint (data.joint_jacobians) and placements.
    compute_joint_jacobians(model, data, q)?;
    let nv = model.nv;
    // Composite inertias in world axes: adding them needs no transform.
    let composite = &mut data.dynamics.composite;
    for ((c, body), pose) in composite
        .iter_mut()
        .zip(&model.inertias)
        .zip(&data.world_from_joint)
        .skip(1)
    {
        *c = SpatialInertia::from_center_form(body, pose);
    }
    // Plain slices, so that stores into M are not feared to move the Vecs.
    let cols = data.joint_jacobians.cols.as_slice();
    let forces = data.dynamics.u_cols.as_mut_slice();
    let m = data.mass_matrix.as_mut_slice();
    let composite = composite.as_mut_slice();
    for i in (1..model.njoints()).rev() {
        let j = &model.joints[i];
        for col in j.idx_v..j.idx_v + j.nv {
            let c = &cols[col];
            // A floating joint's first three columns are pure translations: I (v, 0) = (m v, h × v).
            forces[col] = if j.kind == JointKind::Floating && col < j.idx_v + 3 {
                let v = Vec3::new(c[0], c[1], c[2]);
                Force::new(v.scale(composite[i].mass), composite[i].h.cross(v))
            } else {
                composite[i].apply(Motion::from_array(c))
            };
        }
        // Joint i's rows against the columns of its subtree, which is
        // contiguous in v: M[r][c] = S_rᵀ I_c S_c (upper triangle).
        let end = j.idx_v + model.subtree_nv[i];
        for r in j.idx_v..j.idx_v + j.nv {
            let s = Force::from_array(&cols[r]);
            for (c, f) in (r..end).zip(&forces[r..end]) {
                let x = s.linear.dot(f.linear) + s.angular.dot(f.angular);
                m[r * nv + c] = x;
                m[c * nv + r] = x;
            }
        }
        if j.parent != 0 {
            let c = composite[i];
            composite[j.parent].add_assign(&c);
        }
    }
    // Rotor inertias (MJCF armature) on the diagonal.
    for (k, &arm) in model.armature.iter().enumerate() {
        if arm != 0.0 {
            m[k * nv + k] += arm;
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
    model.check_data(data)?;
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
    model.check_data(data)?;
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
