//! Energy, momentum and the center-of-mass Jacobian.

use super::rnea::joint_motion;
use crate::data::Data;
use crate::kinematics::forward_kinematics;
use crate::math::{DimError, Real, Vec3};
use crate::model::Model;
use crate::spatial::{Force, Motion};

/// Body velocities in joint frames, from `q` (placements) and `v`.
fn body_velocities(model: &Model, data: &mut Data, q: &[Real], v: &[Real]) -> Result<(), DimError> {
    model.check_v("v", v)?;
    forward_kinematics(model, data, q)?;
    data.dynamics.v[0] = Motion::ZERO;
    for (i, j) in model.joints.iter().enumerate().skip(1) {
        let vi = data.parent_from_joint[i].act_inv_motion(data.dynamics.v[j.parent])
            + joint_motion(model, i, v);
        data.dynamics.v[i] = vi;
    }
    Ok(())
}

/// Kinetic energy `½ vᵀ M(q) v` (J).
pub fn kinetic_energy(
    model: &Model,
    data: &mut Data,
    q: &[Real],
    v: &[Real],
) -> Result<Real, DimError> {
    body_velocities(model, data, q, v)?;
    let mut e = 0.0;
    for i in 1..model.njoints() {
        let vi = data.dynamics.v[i];
        e += vi.dot(model.body_inertias[i].apply(vi));
    }
    Ok(0.5 * e)
}

/// Potential energy in the model's gravity field, zero at the world origin (J).
pub fn potential_energy(model: &Model, data: &mut Data, q: &[Real]) -> Result<Real, DimError> {
    forward_kinematics(model, data, q)?;
    let mut e = 0.0;
    for (i, inertia) in model.inertias.iter().enumerate().skip(1) {
        let c = data.world_from_joint[i].transform_point(inertia.com);
        e -= inertia.mass * model.gravity.dot(c);
    }
    Ok(e)
}

/// Linear momentum (kg·m/s) and angular momentum about the center of mass
/// (kg·m²/s), in world axes.
pub fn momentum(
    model: &Model,
    data: &mut Data,
    q: &[Real],
    v: &[Real],
) -> Result<(Vec3, Vec3), DimError> {
    body_velocities(model, data, q, v)?;
    let mut total = Force::ZERO;
    let (mut mass, mut first_moment) = (0.0, Vec3::ZERO);
    for (i, inertia) in model.inertias.iter().enumerate().skip(1) {
        let pose = &data.world_from_joint[i];
        total += pose.act_force(model.body_inertias[i].apply(data.dynamics.v[i]));
        mass += inertia.mass;
        first_moment += pose.transform_point(inertia.com).scale(inertia.mass);
    }
    let com = if mass > 0.0 {
        first_moment.scale(1.0 / mass)
    } else {
        Vec3::ZERO
    };
    // Moment about the origin, carried to the center of mass.
    Ok((total.linear, total.angular - com.cross(total.linear)))
}

/// The Jacobian of the center of mass (3 × nv, one `Vec3` per column):
/// `ċ = J_c v`. `out` must hold `nv` columns.
pub fn center_of_mass_jacobian(
    model: &Model,
    data: &mut Data,
    q: &[Real],
    out: &mut [Vec3],
) -> Result<(), DimError> {
    if out.len() != model.nv {
        return Err(DimError {
            what: "center-of-mass Jacobian columns",
            expected: model.nv,
            got: out.len(),
        });
    }
    forward_kinematics(model, data, q)?;
    // Subtree mass and first moment (world), accumulated leaf to root in the
    // linear part of the scratch motions.
    let s = &mut data.dynamics;
    for (i, inertia) in model.inertias.iter().enumerate() {
        let c = data.world_from_joint[i].transform_point(inertia.com);
        s.v[i] = Motion::new(c.scale(inertia.mass), Vec3::new(inertia.mass, 0.0, 0.0));
    }
    for i in (1..model.njoints()).rev() {
        let p = model.joints[i].parent;
        let child = s.v[i];
        s.v[p] += child;
    }
    let total = model.total_mass();
    let inv = if total > 0.0 { 1.0 / total } else { 0.0 };
    for (i, j) in model.joints.iter().enumerate().skip(1) {
        let pose = &data.world_from_joint[i];
        let (h, m) = (s.v[i].linear, s.v[i].angular.x());
        for k in 0..j.nv {
            let (lin, ang) = j.motion.motion_column(k);
            let w = pose.rotation.mul_vec(ang);
            let v0 = pose.rotation.mul_vec(lin) + pose.translation.cross(w);
            // Σ m (v0 + w × c) over the subtree.
            out[j.idx_v + k] = (v0.scale(m) + w.cross(h)).scale(inv);
        }
    }
    Ok(())
}
