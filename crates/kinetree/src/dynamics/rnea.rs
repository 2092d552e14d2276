//! Inverse dynamics by the recursive Newton–Euler algorithm (Featherstone),
//! in joint frames: a forward pass for velocities and accelerations, a
//! backward pass for forces.

use crate::data::Data;
use crate::math::{DimError, Real};
use crate::model::Model;
use crate::spatial::{Force, Motion};

/// `τ = ID(q, v, a)` with gravity: the torques that give acceleration `a` at
/// `(q, v)`. `external` (optional, one per joint, index 0 unused) are forces
/// applied to each joint's body, in the joint frame. Result in `data.tau`.
pub fn rnea<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[Real],
    v: &[Real],
    a: &[Real],
    external: Option<&[Force]>,
) -> Result<&'d [Real], DimError> {
    model.check_q(q)?;
    model.check_data(data)?;
    model.check_v("v", v)?;
    model.check_v("a", a)?;
    check_external(model, external)?;
    run(model, data, q, Some(v), Some(a), external);
    // Rotor inertias (MJCF armature) resist acceleration of their own DOF.
    for ((t, &arm), &ak) in data.tau.iter_mut().zip(&model.armature).zip(a) {
        *t += arm * ak;
    }
    Ok(&data.tau)
}

/// Alias of [`rnea`].
pub fn inverse_dynamics<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[Real],
    v: &[Real],
    a: &[Real],
    external: Option<&[Force]>,
) -> Result<&'d [Real], DimError> {
    rnea(model, data, q, v, a, external)
}

/// The torques that hold the model still against gravity: `rnea(q, 0, 0)`.
pub fn gravity_torque<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[Real],
) -> Result<&'d [Real], DimError> {
    model.check_q(q)?;
    model.check_data(data)?;
    run(model, data, q, None, None, None);
    Ok(&data.tau)
}

/// Coriolis, centrifugal and gravity torques: `rnea(q, v, 0)`.
pub fn nonlinear_effects<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[Real],
    v: &[Real],
) -> Result<&'d [Real], DimError> {
    model.check_q(q)?;
    model.check_data(data)?;
    model.check_v("v", v)?;
    run(model, data, q, Some(v), None, None);
    Ok(&data.tau)
}

pub(crate) fn check_external(model: &Model, external: Option<&[Force]>) -> Result<(), DimError> {
    match external {
        Some(f) if f.len() != model.njoints() => Err(DimError {
            what: "external forces (one per joint, universe included)",
            expected: model.njoints(),
            got: f.len(),
        }),
        _ => Ok(()),
    }
}

/// `S · x` for a joint's slice `x` of a velocity-sized vector.
#[inline(always)]
pub(crate) fn joint_motion(model: &Model, joint: usize, x: &[Real]) -> Motion {
    let j = &model.joints[joint];
    let mut m = Motion::ZERO;
    for (k, &xk) in x[j.idx_v..j.idx_v + j.nv].iter().enumerate() {
        let (lin, ang) = j.motion.motion_column(k);
        m.linear += lin.scale(xk);
        m.angular += ang.scale(xk);
    }
    m
}

fn run(
    model: &Model,
    data: &mut Data,
    q: &[Real],
    v: Option<&[Real]>,
    a: Option<&[Real]>,
    external: Option<&[Force]>,
) {
    let s = &mut data.dynamics;
    s.v[0] = Motion::ZERO;
    s.a[0] = Motion::new(-model.gravity, crate::math::Vec3::ZERO);
    for (i, j) in model.joints.iter().enumerate().skip(1) {
        let x = j
            .motion
            .local_pose(&j.placement, &q[j.idx_q..j.idx_q + j.nq]);
        data.parent_from_joint[i] = x;
        let vj = v.map_or(Motion::ZERO, |v| joint_motion(model, i, v));
        let vi = x.act_inv_motion(s.v[j.parent]) + vj;
        let mut ai = x.act_inv_motion(s.a[j.parent]) + vi.cross_motion(vj);
        if let Some(a) = a {
            ai += joint_motion(model, i, a);
        }
        s.v[i] = vi;
        s.a[i] = ai;
        let inertia = &model.body_inertias[i];
        let mut f = inertia.apply(ai) + vi.cross_force(inertia.apply(vi));
        if let Some(ext) = external {
            f -= ext[i];
        }
        s.f[i] = f;
    }
    for i in (1..model.njoints()).rev() {
        let j = &model.joints[i];
        let f = s.f[i];
        for k in 0..j.nv {
            let (lin, ang) = j.motion.motion_column(k);
            data.tau[j.idx_v + k] = lin.dot(f.linear) + ang.dot(f.angular);
        }
        if j.parent != 0 {
            let fp = data.parent_from_joint[i].act_force(f);
            s.f[j.parent] += fp;
        }
    }
}
