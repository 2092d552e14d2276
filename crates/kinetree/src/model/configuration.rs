//! Configuration-space operations: `q` lives on a manifold (quaternions for
//! spherical and floating joints), velocities in a vector space of size `nv`.

use super::compiled::Model;
use super::joint::{put_quat, JointKind};
use crate::math::{DimError, Quat, Real};
use crate::random::Rng;

/// The configuration at rest: zero angles and offsets, identity rotations.
pub fn neutral(model: &Model) -> Vec<Real> {
    let mut q = vec![0.0; model.nq];
    for j in &model.joints[1..] {
        match j.kind {
            JointKind::Spherical => put_quat(&mut q, j.idx_q, &Quat::IDENTITY),
            JointKind::Floating => put_quat(&mut q, j.idx_q + 3, &Quat::IDENTITY),
            _ => {}
        }
    }
    apply_mimic(model, &mut q);
    q
}

/// A configuration drawn uniformly within the position limits. Unbounded
/// angles are drawn in [-π, π], unbounded translations in [-1, 1] m, rotations
/// uniformly; mimic joints follow their source.
pub fn random(model: &Model, rng: &mut Rng) -> Vec<Real> {
    let mut q = neutral(model);
    random_into(model, rng, &mut q);
    q
}

/// [`random`] into an existing buffer of size `nq` (no allocation).
pub fn random_into(model: &Model, rng: &mut Rng, q: &mut [Real]) {
    use std::f64::consts::PI;
    if q.len() != model.nq {
        return;
    }
    for j in &model.joints[1..] {
        let i = j.idx_q;
        let bounded = |k: usize, default: Real| {
            let (lo, hi) = (model.lower[k], model.upper[k]);
            (
                if lo.is_finite() { lo } else { -default },
                if hi.is_finite() { hi } else { default },
            )
        };
        match j.kind {
            JointKind::Revolute | JointKind::Continuous => {
                let (lo, hi) = bounded(i, PI);
                q[i] = rng.uniform(lo, hi);
            }
            JointKind::Prismatic => {
                let (lo, hi) = bounded(i, 1.0);
                q[i] = rng.uniform(lo, hi);
            }
            JointKind::Spherical => put_quat(q, i, &rng.unit_quaternion()),
            JointKind::Planar => {
                q[i] = rng.uniform(-1.0, 1.0);
                q[i + 1] = rng.uniform(-1.0, 1.0);
                q[i + 2] = rng.uniform(-PI, PI);
            }
            JointKind::Floating => {
                for k in 0..3 {
                    let (lo, hi) = bounded(i + k, 1.0);
                    q[i + k] = rng.uniform(lo, hi);
                }
                put_quat(q, i + 3, &rng.unit_quaternion());
            }
            JointKind::Fixed => {}
        }
    }
    apply_mimic(model, q);
}

/// `out = q ⊕ v`: the configuration reached from `q` moving at `v` for unit time.
pub fn integrate(model: &Model, q: &[Real], v: &[Real], out: &mut [Real]) -> Result<(), DimError> {
    model.check_q(q)?;
    model.check_v("v", v)?;
    if out.len() != model.nq {
        return Err(DimError {
            what: "output q",
            expected: model.nq,
            got: out.len(),
        });
    }
    for j in &model.joints[1..] {
        let (qs, vs) = (j.idx_q..j.idx_q + j.nq, j.idx_v..j.idx_v + j.nv);
        j.motion.integrate(&q[qs.clone()], &v[vs], &mut out[qs]);
    }
    Ok(())
}

/// `out = q1 ⊖ q0`: the velocity that takes `q0` to `q1` in unit time
/// (geodesic: continuous angles wrap, rotations take the shorter arc).
pub fn difference(
    model: &Model,
    q0: &[Real],
    q1: &[Real],
    out: &mut [Real],
) -> Result<(), DimError> {
    model.check_q(q0)?;
    model.check_q(q1)?;
    model.check_v("output v", out)?;
    for j in &model.joints[1..] {
        let (qs, vs) = (j.idx_q..j.idx_q + j.nq, j.idx_v..j.idx_v + j.nv);
        j.motion
            .difference(j.kind, &q0[qs.clone()], &q1[qs], &mut out[vs]);
    }
    Ok(())
}

/// `q0 ⊕ t (q1 ⊖ q0)`: `q0` at `t = 0`, `q1` at `t = 1`.
pub fn interpolate(
    model: &Model,
    q0: &[Real],
    q1: &[Real],
    t: Real,
) -> Result<Vec<Real>, DimError> {
    let mut v = vec![0.0; model.nv];
    difference(model, q0, q1, &mut v)?;
    v.iter_mut().for_each(|x| *x *= t);
    let mut out = vec![0.0; model.nq];
    integrate(model, q0, &v, &mut out)?;
    Ok(out)
}

/// Makes every quaternion in `q` unit length (a zero one becomes the identity).
pub fn normalize(model: &Model, q: &mut [Real]) -> Result<(), DimError> {
    model.check_q(q)?;
    for j in &model.joints[1..] {
        let at = match j.kind {
            JointKind::Spherical => j.idx_q,
            JointKind::Floating => j.idx_q + 3,
            _ => continue,
        };
        let r = Quat::at(q, at).normalized().unwrap_or(Quat::IDENTITY);
        put_quat(q, at, &r);
    }
    Ok(())
}

/// Sets each mimic joint's value from its source.
pub fn apply_mimic(model: &Model, q: &mut [Real]) {
    for j in &model.joints[1..] {
        if let Some(m) = j.mimic {
            let src = model.joints[m.source].idx_q;
            if let (Some(&s), true) = (q.get(src), j.idx_q < q.len()) {
                q[j.idx_q] = m.multiplier * s + m.offset;
            }
        }
    }
}

/// Whether every bounded entry of `q` lies within its limits (with `tolerance`).
pub fn within_limits(model: &Model, q: &[Real], tolerance: Real) -> bool {
    q.len() == model.nq
        && q.iter()
            .zip(model.lower.iter().zip(&model.upper))
            .all(|(x, (lo, hi))| *x >= lo - tolerance && *x <= hi + tolerance)
}
