//! Mixing motions: blends of two poses with per-joint weights, crossfades,
//! additive layers and time warps. Everything works joint by joint on `q`,
//! so it applies to any model.

use super::clip::layout;
use crate::math::slerp;
use crate::math::{DimError, Quat, Real};
use crate::model::Model;

fn check(model: &Model, qs: [&[Real]; 3], mask: Option<&[Real]>) -> Result<(), DimError> {
    for q in qs {
        model.check_q(q)?;
    }
    if let Some(m) = mask {
        if m.len() != model.njoints() {
            return Err(DimError {
                what: "joint mask (one weight per joint)",
                expected: model.njoints(),
                got: m.len(),
            });
        }
    }
    Ok(())
}

/// `out = a` at weight 0, `b` at weight 1, joint by joint (numbers linearly,
/// rotations by slerp). `mask`, one factor per joint (`model.njoints()`
/// long), scales the weight: 0 keeps the joint as in `a`.
pub fn blend(
    model: &Model,
    a: &[Real],
    b: &[Real],
    weight: Real,
    mask: Option<&[Real]>,
    out: &mut [Real],
) -> Result<(), DimError> {
    check(model, [a, b, out], mask)?;
    for (i, j) in model.joints.iter().enumerate().skip(1) {
        let w = weight * mask.map_or(1.0, |m| m[i]);
        let r = j.idx_q..j.idx_q + j.nq;
        let (ja, jb) = (&a[r.clone()], &b[r.clone()]);
        let o = &mut out[r];
        let (ns, quat_at) = layout(j.kind);
        for c in 0..ns {
            o[c] = ja[c] + w * (jb[c] - ja[c]);
        }
        if let Some(at) = quat_at {
            let q = slerp(Quat::at(ja, at), Quat::at(jb, at), w);
            o[at..at + 4].copy_from_slice(&q.0);
        }
    }
    Ok(())
}

/// An additive layer: `out = base ⊕ weight · (layer ⊖ reference)`, joint by
/// joint (numbers add their difference; rotations compose `base · (reference⁻¹ · layer)^weight`).
pub fn add_layer(
    model: &Model,
    base: &[Real],
    layer: &[Real],
    reference: &[Real],
    weight: Real,
    mask: Option<&[Real]>,
    out: &mut [Real],
) -> Result<(), DimError> {
    check(model, [base, layer, reference], mask)?;
    model.check_q(out)?;
    for (i, j) in model.joints.iter().enumerate().skip(1) {
        let w = weight * mask.map_or(1.0, |m| m[i]);
        let r = j.idx_q..j.idx_q + j.nq;
        let (b, l, f) = (&base[r.clone()], &layer[r.clone()], &reference[r.clone()]);
        let o = &mut out[r];
        let (ns, quat_at) = layout(j.kind);
        for c in 0..ns {
            o[c] = b[c] + w * (l[c] - f[c]);
        }
        if let Some(at) = quat_at {
            let delta = Quat::at(f, at).conjugate() * Quat::at(l, at);
            let scaled = slerp(Quat::IDENTITY, delta, w);
            let q = (Quat::at(b, at) * scaled)
                .normalized()
                .unwrap_or(Quat::IDENTITY);
            o[at..at + 4].copy_from_slice(&q.0);
        }
    }
    Ok(())
}

/// The weight of the incoming clip in a crossfade that starts at `start` and
/// lasts `duration`: 0 before, 1 after, smoothstep between (no jump in speed).
pub fn crossfade_weight(t: Real, start: Real, duration: Real) -> Real {
    if duration <= 0.0 {
        return if t >= start { 1.0 } else { 0.0 };
    }
    let u = ((t - start) / duration).clamp(0.0, 1.0);
    u * u * (3.0 - 2.0 * u)
}

/// A monotone, piecewise-linear map from playback time to clip time
/// (speed changes, holds, retiming to match another motion).
#[derive(Clone, Debug, PartialEq)]
pub struct TimeWarp {
    points: Vec<(Real, Real)>,
}

impl TimeWarp {
    /// `points` are `(playback time, clip time)` pairs, both non-decreasing,
    /// playback times strictly increasing. `None` otherwise.
    pub fn new(points: Vec<(Real, Real)>) -> Option<TimeWarp> {
        let ok = !points.is_empty()
            && points.iter().all(|(a, b)| a.is_finite() && b.is_finite())
            && points
                .windows(2)
                .all(|w| w[1].0 > w[0].0 && w[1].1 >= w[0].1);
        ok.then_some(TimeWarp { points })
    }
    /// Playing at a constant `speed` (> 0) from clip time `offset`.
    pub fn speed(speed: Real, offset: Real) -> Option<TimeWarp> {
        TimeWarp::new(vec![(0.0, offset), (1.0, offset + speed)]).filter(|_| speed > 0.0)
    }
    /// The clip time at playback time `t` (extended linearly past the ends).
    pub fn apply(&self, t: Real) -> Real {
        let p = &self.points;
        if p.len() == 1 {
            return p[0].1 + (t - p[0].0);
        }
        let k = p.partition_point(|x| x.0 <= t).clamp(1, p.len() - 1) - 1;
        let (a, b) = (p[k], p[k + 1]);
        a.1 + (t - a.0) * (b.1 - a.1) / (b.0 - a.0)
    }
}
