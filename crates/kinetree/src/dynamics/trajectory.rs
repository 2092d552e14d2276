//! Inverse dynamics along a motion: joint values sampled over time, their
//! velocities and accelerations by finite differences on the configuration
//! space, and the torques that follow them.

use crate::batch::{self, BatchOptions};
use crate::math::{DimError, Real};
use crate::model::{configuration, Model};

/// Velocities, accelerations and torques at each sample of a motion.
#[derive(Clone, Debug, Default)]
pub struct TorqueProfile {
    /// Velocities at each sample (finite differences).
    pub v: Vec<Vec<Real>>,
    /// Accelerations at each sample.
    pub a: Vec<Vec<Real>>,
    /// The torques that produce them (RNEA).
    pub tau: Vec<Vec<Real>>,
}

/// Why a motion could not be differentiated.
#[derive(Clone, Debug, PartialEq)]
pub enum MotionError {
    /// A configuration has the wrong size.
    Dim(DimError),
    /// Fewer than two samples (how many were given).
    TooFewSamples(usize),
    /// Times must increase strictly; the sample index where they do not.
    TimesNotIncreasing(usize),
    /// The batch of torques failed (sizes are checked before: not expected).
    Batch(String),
}

impl std::fmt::Display for MotionError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            MotionError::Dim(e) => e.fmt(f),
            MotionError::TooFewSamples(n) => {
                write!(f, "a motion needs at least 3 samples, got {n}")
            }
            MotionError::TimesNotIncreasing(k) => {
                write!(f, "sample {k}: times must increase strictly")
            }
            MotionError::Batch(e) => f.write_str(e),
        }
    }
}

impl std::error::Error for MotionError {}

impl From<DimError> for MotionError {
    fn from(e: DimError) -> Self {
        MotionError::Dim(e)
    }
}

/// Second-order finite differences (central inside, one-sided at the ends,
/// for uneven steps too), taken with `difference` so that rotations are
/// differentiated on their manifold; then the torques of every sample by
/// the batch RNEA (FMA rounding: within 1e-12 relative of the scalar `rnea`).
pub fn inverse_dynamics_along(
    model: &Model,
    times: &[Real],
    qs: &[Vec<Real>],
) -> Result<TorqueProfile, MotionError> {
    let n = times.len();
    if n < 3 || qs.len() != n {
        return Err(MotionError::TooFewSamples(n.min(qs.len())));
    }
    for k in 1..n {
        // Written so that NaN times fail too.
        if times[k].partial_cmp(&times[k - 1]) != Some(std::cmp::Ordering::Greater) {
            return Err(MotionError::TimesNotIncreasing(k));
        }
    }
    for q in qs {
        model.check_q(q)?;
    }
    let nv = model.nv;
    // Tangent steps d[k] = q[k+1] ⊖ q[k].
    let mut d = vec![vec![0.0; nv]; n - 1];
    for k in 0..n - 1 {
        configuration::difference(model, &qs[k], &qs[k + 1], &mut d[k])?;
    }
    let mut out = TorqueProfile::default();
    for k in 0..n {
        // Use the three samples around k (shifted inward at the ends).
        let c = k.clamp(1, n - 2);
        let (h0, h1) = (times[c] - times[c - 1], times[c + 1] - times[c]);
        let mut v = vec![0.0; nv];
        let mut a = vec![0.0; nv];
        for i in 0..nv {
            let (s0, s1) = (d[c - 1][i] / h0, d[c][i] / h1);
            let acc = 2.0 * (s1 - s0) / (h0 + h1);
            // Velocity at c by the three-point formula, then moved to k along the constant acceleration.
            let vc = (h1 * s0 + h0 * s1) / (h0 + h1);
            v[i] = vc + acc * (times[k] - times[c]);
            a[i] = acc;
        }
        out.v.push(v);
        out.a.push(a);
    }
    // Every sample's torques at once, in SIMD lanes on every core.
    let rows = |x: &[Vec<Real>]| x.concat();
    let mut tau = vec![0.0; n * nv];
    batch::rnea(
        model,
        &rows(qs),
        &rows(&out.v),
        &rows(&out.a),
        &mut tau,
        &BatchOptions::default(),
    )
    .map_err(|e| MotionError::Batch(e.to_string()))?;
    out.tau = (0..n).map(|k| tau[k * nv..(k + 1) * nv].to_vec()).collect();
    Ok(out)
}
