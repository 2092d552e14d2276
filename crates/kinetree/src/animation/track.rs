//! Tracks: one joint's `q` over key times, sampled step, linear or cubic
//! (natural splines on numbers, spherical Béziers on quaternions).

use crate::math::{slerp, Quat, Real, Vec3};
use crate::model::{JointId, JointKind, Model};

/// How values between keys are found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interpolation {
    /// The value of the key at or before the time.
    Step,
    /// Straight lines; rotations by slerp along the shorter arc.
    Linear,
    /// C1 curves: cubic Hermite segments with Bessel (non-uniform Catmull–Rom)
    /// tangents for numbers, spherical Bézier segments for rotations; C2 for
    /// numbers when the track carries a natural spline ([`Track::with_natural_spline`]).
    Cubic,
}

impl Interpolation {
    /// The interpolation named `step`, `linear` or `cubic`.
    pub fn from_name(s: &str) -> Option<Interpolation> {
        match s {
            "step" => Some(Interpolation::Step),
            "linear" => Some(Interpolation::Linear),
            "cubic" => Some(Interpolation::Cubic),
            _ => None,
        }
    }
}

/// What happens outside the keys.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Wrap {
    /// The first key before the start, the last after the end.
    Clamp,
    /// Time taken modulo the clip's duration.
    Loop,
}

/// Key times of a track.
#[derive(Clone, Debug, PartialEq)]
pub enum Times {
    /// `start + k · step` for `k` in `0..count` (motion capture).
    Uniform {
        /// The first time (s).
        start: Real,
        /// The time between keys (s, positive).
        step: Real,
        /// How many keys.
        count: usize,
    },
    /// Strictly increasing times (keyframes).
    Keys(Vec<Real>),
}

impl Times {
    /// How many keys.
    pub fn len(&self) -> usize {
        match self {
            Times::Uniform { count, .. } => *count,
            Times::Keys(t) => t.len(),
        }
    }
    /// Whether there are no keys.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// The time of key `k` (s).
    pub fn at(&self, k: usize) -> Real {
        match self {
            Times::Uniform { start, step, .. } => start + k as Real * step,
            Times::Keys(t) => t[k],
        }
    }
    /// The first key time (s).
    pub fn first(&self) -> Real {
        self.at(0)
    }
    /// The last key time (s).
    pub fn last(&self) -> Real {
        self.at(self.len().saturating_sub(1))
    }
    /// The segment `k` (keys `k`, `k + 1`) holding `t`, and the fraction `u`
    /// in [0, 1] along it; `(last, 0)` at or after the last key.
    #[inline]
    pub(crate) fn segment(&self, t: Real) -> (usize, Real) {
        let n = self.len();
        if n < 2 || t <= self.first() || t.is_nan() {
            return (0, 0.0);
        }
        if t >= self.last() {
            return (n - 1, 0.0);
        }
        match self {
            Times::Uniform { start, step, .. } => {
                let f = (t - start) / step;
                let k = (f as usize).min(n - 2);
                (k, (f - k as Real).clamp(0.0, 1.0))
            }
            Times::Keys(ts) => {
                let k = ts.partition_point(|&x| x <= t).saturating_sub(1).min(n - 2);
                (k, ((t - ts[k]) / (ts[k + 1] - ts[k])).clamp(0.0, 1.0))
            }
        }
    }
}

/// Where a joint's `q` keeps numbers and where a quaternion: `(scalars, quaternion offset)`.
/// The scalars are always `q[0..scalars]`.
pub(crate) fn layout(kind: JointKind) -> (usize, Option<usize>) {
    match kind {
        JointKind::Spherical => (0, Some(0)),
        JointKind::Floating => (3, Some(3)),
        JointKind::Fixed => (0, None),
        other => (other.nq(), None),
    }
}

/// One joint's values over time.
#[derive(Clone, Debug, PartialEq)]
pub struct Track {
    /// The joint the track drives.
    pub joint: JointId,
    /// Its key times.
    pub times: Times,
    /// The joint's `nq` values per key, key after key.
    pub values: Vec<Real>,
    /// Second time derivatives of the scalar coordinates at each key (a
    /// natural cubic spline), when the track was made C2.
    curvature: Option<Vec<Real>>,
}

impl Track {
    /// A track of `joint` with `values` (its `nq` values per key), linear between keys.
    pub fn new(joint: JointId, times: Times, values: Vec<Real>) -> Track {
        Track {
            joint,
            times,
            values,
            curvature: None,
        }
    }

    /// Makes the scalar coordinates a natural cubic spline through the keys
    /// (continuous acceleration; zero acceleration at the ends), used by
    /// [`Interpolation::Cubic`]. Rotations stay C1.
    pub fn with_natural_spline(mut self, model: &Model) -> Track {
        let Some(joint) = model.joints.get(self.joint) else {
            return self;
        };
        let (ns, _) = layout(joint.kind);
        let (n, nq) = (self.times.len(), joint.nq);
        if n < 3 || ns == 0 || self.values.len() != n * nq {
            return self;
        }
        let mut curvature = vec![0.0; n * ns];
        let h: Vec<Real> = (0..n - 1)
            .map(|k| self.times.at(k + 1) - self.times.at(k))
            .collect();
        let (mut diag, mut rhs) = (vec![0.0; n], vec![0.0; n]);
        for c in 0..ns {
            let p = |k: usize| self.values[k * nq + c];
            // Thomas algorithm on the interior equations; M_0 = M_{n-1} = 0.
            for k in 1..n - 1 {
                let r = 6.0 * ((p(k + 1) - p(k)) / h[k] - (p(k) - p(k - 1)) / h[k - 1]);
                let d = 2.0 * (h[k - 1] + h[k]);
                if k == 1 {
                    diag[k] = d;
                    rhs[k] = r;
                } else {
                    let w = h[k - 1] / diag[k - 1];
                    diag[k] = d - w * h[k - 1];
                    rhs[k] = r - w * rhs[k - 1];
                }
            }
            let mut next = 0.0;
            for k in (1..n - 1).rev() {
                let m = (rhs[k] - h[k] * next) / diag[k];
                curvature[k * ns + c] = m;
                next = m;
            }
        }
        self.curvature = Some(curvature);
        self
    }

    /// Writes the joint's values at time `t` (already wrapped) into `out` (`nq` long).
    #[inline]
    pub(crate) fn sample_into(
        &self,
        kind: JointKind,
        nq: usize,
        t: Real,
        interp: Interpolation,
        out: &mut [Real],
    ) {
        let (k, u) = self.times.segment(t);
        self.sample_segment(kind, nq, k, u, interp, out);
    }

    /// Writes the joint's values at fraction `u` of segment `k` into `out`.
    #[inline(always)]
    pub(crate) fn sample_segment(
        &self,
        kind: JointKind,
        nq: usize,
        k: usize,
        u: Real,
        interp: Interpolation,
        out: &mut [Real],
    ) {
        let key = |i: usize| &self.values[i * nq..(i + 1) * nq];
        if u == 0.0 || interp == Interpolation::Step {
            copy_small(out, key(k));
            return;
        }
        let (ns, quat_at) = layout(kind);
        let (a, b) = (key(k), key(k + 1));
        match interp {
            Interpolation::Step => copy_small(out, a),
            Interpolation::Linear => {
                for c in 0..ns {
                    out[c] = a[c] + u * (b[c] - a[c]);
                }
                if let Some(o) = quat_at {
                    let r = slerp(Quat::at(a, o), Quat::at(b, o), u);
                    out[o..o + 4].copy_from_slice(&r.0);
                }
            }
            Interpolation::Cubic => self.cubic(k, u, nq, ns, quat_at, out),
        }
    }

    #[inline(never)]
    fn cubic(
        &self,
        k: usize,
        u: Real,
        nq: usize,
        ns: usize,
        quat_at: Option<usize>,
        out: &mut [Real],
    ) {
        let n = self.times.len();
        let t = |i: usize| self.times.at(i);
        let v = |i: usize, c: usize| self.values[i * nq + c];
        let h = t(k + 1) - t(k);
        let hp = if k > 0 { t(k) - t(k - 1) } else { 0.0 };
        let hn = if k + 2 < n { t(k + 2) - t(k + 1) } else { 0.0 };
        for c in 0..ns {
            out[c] = match &self.curvature {
                Some(m) => {
                    let (m0, m1) = (m[k * ns + c], m[(k + 1) * ns + c]);
                    let (s0, s1) = (1.0 - u, u);
                    m0 * h * h * (s0 * s0 * s0 - s0) / 6.0
                        + m1 * h * h * (s1 * s1 * s1 - s1) / 6.0
                        + v(k, c) * s0
                        + v(k + 1, c) * s1
                }
                None => {
                    let d = (v(k + 1, c) - v(k, c)) / h;
                    let m0 = if k > 0 {
                        bessel(hp, (v(k, c) - v(k - 1, c)) / hp, h, d)
                    } else {
                        d
                    };
                    let m1 = if k + 2 < n {
                        bessel(h, d, hn, (v(k + 2, c) - v(k + 1, c)) / hn)
                    } else {
                        d
                    };
                    hermite(v(k, c), m0 * h, v(k + 1, c), m1 * h, u)
                }
            };
        }
        if let Some(o) = quat_at {
            let q = |i: usize| Quat::at(&self.values[i * nq..(i + 1) * nq], o);
            let (q0, q1) = (q(k), q(k + 1));
            let d = (q0.conjugate() * q1).log().scale(1.0 / h);
            let w0 = if k > 0 {
                let dp = (q(k - 1).conjugate() * q0).log().scale(1.0 / hp);
                bessel_vec(hp, dp, h, d)
            } else {
                d
            };
            let w1 = if k + 2 < n {
                let dn = (q1.conjugate() * q(k + 2)).log().scale(1.0 / hn);
                bessel_vec(h, d, hn, dn)
            } else {
                d
            };
            let ca = q0 * Quat::exp(w0.scale(h / 3.0));
            let cb = q1 * Quat::exp(w1.scale(-h / 3.0));
            let r = spherical_bezier(q0, ca, cb, q1, u);
            out[o..o + 4].copy_from_slice(&r.0);
        }
    }
}

/// The tangent at a key from the slopes `d0` (interval `h0` before) and `d1`
/// (interval `h1` after): the slope of the parabola through three keys.
#[inline]
fn bessel(h0: Real, d0: Real, h1: Real, d1: Real) -> Real {
    (h1 * d0 + h0 * d1) / (h0 + h1)
}

fn bessel_vec(h0: Real, d0: Vec3, h1: Real, d1: Vec3) -> Vec3 {
    (d0.scale(h1) + d1.scale(h0)).scale(1.0 / (h0 + h1))
}

/// Cubic Hermite between `p0` and `p1` with end derivatives (per unit `u`) `m0`, `m1`.
#[inline]
pub(crate) fn hermite(p0: Real, m0: Real, p1: Real, m1: Real, u: Real) -> Real {
    let (u2, u3) = (u * u, u * u * u);
    (2.0 * u3 - 3.0 * u2 + 1.0) * p0
        + (u3 - 2.0 * u2 + u) * m0
        + (-2.0 * u3 + 3.0 * u2) * p1
        + (u3 - u2) * m1
}

/// De Casteljau's construction with slerp: a cubic Bézier on the sphere whose
/// end velocities are `3 log(q0⁻¹ a)` and `3 log(b⁻¹ q1)` per unit `u`.
fn spherical_bezier(q0: Quat, a: Quat, b: Quat, q1: Quat, u: Real) -> Quat {
    let (p0, p1, p2) = (slerp(q0, a, u), slerp(a, b, u), slerp(b, q1, u));
    let (r0, r1) = (slerp(p0, p1, u), slerp(p1, p2, u));
    slerp(r0, r1, u)
}

/// `dst = src` for a joint's few values, without a call to `memcpy`.
#[inline(always)]
fn copy_small(dst: &mut [Real], src: &[Real]) {
    match (dst.len(), src.len()) {
        (1, 1) => dst[0] = src[0],
        (4, 4) => dst[..4].copy_from_slice(&src[..4]),
        (7, 7) => dst[..7].copy_from_slice(&src[..7]),
        _ => dst.copy_from_slice(src),
    }
}

/// [`slerp`] of two pairs at once (two joints' rotations), in SSE2 lanes
/// where both arcs are small (the common case between neighbouring frames);
/// equal to two calls of [`slerp`] bit for bit.
#[inline(always)]
pub(crate) fn slerp_pair(p: (Quat, Quat, Real), q: (Quat, Quat, Real)) -> (Quat, Quat) {
    use crate::batch::lanes::{Lane, Lanes};
    let mut d = Lanes::<2, false>([p.0.dot(&p.1), q.0.dot(&q.1)]);
    let sign = Lanes::<2, false>(d.0.map(|v| if v < 0.0 { -1.0 } else { 1.0 }));
    d *= sign;
    let x = Lanes::<2, false>::splat(1.0) - d;
    if !(x.0[0] < 1e-2 && x.0[1] < 1e-2) {
        return (slerp(p.0, p.1, p.2), slerp(q.0, q.1, q.2));
    }
    let k = Lanes::<2, false>::splat;
    let p2 = x * (k(2.0) + x * (k(1.0 / 3.0) + x * k(8.0 / 45.0)));
    let w = |a: Lanes<2, false>| {
        let b = k(1.0) - a * a;
        a * (k(1.0)
            + b * p2 * k(1.0 / 6.0)
            + b * (k(7.0) - k(3.0) * a * a) * p2 * p2 * k(1.0 / 360.0))
    };
    let u = Lanes::<2, false>([p.2, q.2]);
    let (wa, wb) = (w(k(1.0) - u), w(u) * sign);
    let c = |i: usize| Lanes::<2, false>([p.0 .0[i], q.0 .0[i]]);
    let e = |i: usize| Lanes::<2, false>([p.1 .0[i], q.1 .0[i]]);
    let r = [0, 1, 2, 3].map(|i| wa * c(i) + wb * e(i));
    let n2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2] + r[3] * r[3];
    if !((n2.0[0] - 1.0).abs() < 1e-6 && (n2.0[1] - 1.0).abs() < 1e-6) {
        return (slerp(p.0, p.1, p.2), slerp(q.0, q.1, q.2));
    }
    let inv = k(1.5) - k(0.5) * n2;
    let out = r.map(|v| v * inv);
    (Quat(out.map(|v| v.0[0])), Quat(out.map(|v| v.0[1])))
}
