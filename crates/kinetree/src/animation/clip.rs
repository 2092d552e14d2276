//! Clips: per-joint tracks of joint values over time, sampled at any time
//! with step, linear or cubic interpolation, clamped or looping.
//!
//! A track holds a joint's own `q` values (its slice of the configuration),
//! so a clip plays on any model: a BVH skeleton, a URDF robot, a glTF rig.
//! Scalar coordinates (angles, translations) are interpolated as numbers;
//! quaternions (spherical joints, a floating base's rotation) on the sphere.

use std::fmt;

use crate::math::{slerp, DimError, Quat, Real};
use crate::model::{JointId, Model};

pub(crate) use super::track::{layout, slerp_pair};
pub use super::track::{Interpolation, Times, Track, Wrap};

/// Why a clip could not be made.
#[derive(Clone, Debug, PartialEq)]
pub enum AnimationError {
    /// A size does not fit the model.
    Dim(DimError),
    /// A track names a joint the model lacks.
    UnknownJoint(JointId),
    /// A track has no keys, or times that are not finite and strictly increasing.
    BadTimes {
        /// The joint, by name or index.
        joint: String,
        /// What is wrong with it.
        reason: String,
    },
    /// Values of the wrong count or not finite.
    BadValues {
        /// The joint.
        joint: String,
        /// What is wrong.
        reason: String,
    },
}

impl fmt::Display for AnimationError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            AnimationError::Dim(e) => write!(f, "{e}"),
            AnimationError::UnknownJoint(j) => write!(f, "no joint with index {j}"),
            AnimationError::BadTimes { joint, reason } => {
                write!(f, "joint `{joint}`: key times {reason}")
            }
            AnimationError::BadValues { joint, reason } => {
                write!(f, "joint `{joint}`: key values {reason}")
            }
        }
    }
}

impl std::error::Error for AnimationError {}

impl From<DimError> for AnimationError {
    fn from(e: DimError) -> Self {
        AnimationError::Dim(e)
    }
}

/// A motion: tracks for some joints, a rest configuration for the others.
#[derive(Clone, Debug, PartialEq)]
pub struct Clip {
    /// The clip's name (the file's take or animation name).
    pub name: String,
    tracks: Vec<Track>,
    rest: Vec<Real>,
    start: Real,
    end: Real,
    /// For clips of whole configurations at uniform times (motion capture):
    /// the same keys frame after frame, so that playback reads two
    /// neighbouring rows instead of one place in every track.
    frames: Option<Frames>,
}

/// Whole configurations at `start + k · step`, `count × nq` values.
#[derive(Clone, Debug, PartialEq)]
struct Frames {
    times: Times,
    nq: usize,
    data: Vec<Real>,
}

impl Clip {
    /// Checks every track against the model: known joint, finite increasing
    /// times, `nq` finite values per key (quaternions made unit and kept on
    /// one hemisphere from key to key, so interpolation takes the short path).
    pub fn new(
        model: &Model,
        name: &str,
        rest: Vec<Real>,
        mut tracks: Vec<Track>,
    ) -> Result<Clip, AnimationError> {
        model.check_q(&rest)?;
        let (mut start, mut end) = (Real::INFINITY, Real::NEG_INFINITY);
        for tr in &mut tracks {
            let joint = model
                .joints
                .get(tr.joint)
                .filter(|_| tr.joint > 0)
                .ok_or(AnimationError::UnknownJoint(tr.joint))?;
            let bad_times = |reason: &str| AnimationError::BadTimes {
                joint: joint.name.clone(),
                reason: reason.to_string(),
            };
            let n = tr.times.len();
            if n == 0 {
                return Err(bad_times("are empty"));
            }
            match &tr.times {
                Times::Uniform { start, step, .. } => {
                    if !(start.is_finite() && step.is_finite() && *step > 0.0) {
                        return Err(bad_times("need a finite start and a positive step"));
                    }
                }
                Times::Keys(t) => {
                    if t.iter().any(|x| !x.is_finite()) {
                        return Err(bad_times("are not finite"));
                    }
                    if t.windows(2).any(|w| w[1] <= w[0]) {
                        return Err(bad_times("do not strictly increase"));
                    }
                }
            }
            if tr.values.len() != n * joint.nq {
                return Err(AnimationError::BadValues {
                    joint: joint.name.clone(),
                    reason: format!(
                        "number {}, expected {} keys × {} values",
                        tr.values.len(),
                        n,
                        joint.nq
                    ),
                });
            }
            if tr.values.iter().any(|x| !x.is_finite()) {
                return Err(AnimationError::BadValues {
                    joint: joint.name.clone(),
                    reason: "are not finite".to_string(),
                });
            }
            if let (_, Some(o)) = layout(joint.kind) {
                let mut previous = Quat::IDENTITY;
                for k in 0..n {
                    let at = k * joint.nq + o;
                    let mut r = Quat::at(&tr.values, at)
                        .normalized()
                        .unwrap_or(Quat::IDENTITY);
                    if k > 0 && r.dot(&previous) < 0.0 {
                        r = Quat(r.0.map(|x| -x));
                    }
                    tr.values[at..at + 4].copy_from_slice(&r.0);
                    previous = r;
                }
            }
            start = start.min(tr.times.first());
            end = end.max(tr.times.last());
        }
        if tracks.is_empty() {
            (start, end) = (0.0, 0.0);
        }
        Ok(Clip {
            name: name.to_string(),
            tracks,
            rest,
            start,
            end,
            frames: None,
        })
    }

    /// A clip from whole configurations at uniform times (`frames` holds
    /// `count × nq` values): one track per moving joint.
    pub fn from_frames(
        model: &Model,
        name: &str,
        start: Real,
        step: Real,
        frames: &[Real],
    ) -> Result<Clip, AnimationError> {
        let nq = model.nq.max(1);
        if frames.is_empty() || !frames.len().is_multiple_of(nq) {
            return Err(AnimationError::Dim(DimError {
                what: "frames (a multiple of nq)",
                expected: model.nq,
                got: frames.len(),
            }));
        }
        let count = frames.len() / nq;
        let tracks = model.joints[1..]
            .iter()
            .enumerate()
            .filter(|(_, j)| j.nq > 0)
            .map(|(i, j)| {
                let mut values = Vec::with_capacity(count * j.nq);
                for f in frames.chunks_exact(nq) {
                    values.extend_from_slice(&f[j.idx_q..j.idx_q + j.nq]);
                }
                Track::new(i + 1, Times::Uniform { start, step, count }, values)
            })
            .collect();
        let mut clip = Clip::new(model, name, frames[..model.nq].to_vec(), tracks)?;
        // Rows from the checked tracks (unit quaternions on one hemisphere).
        let mut data = Vec::with_capacity(count * model.nq);
        for k in 0..count {
            let row = data.len();
            data.extend_from_slice(&clip.rest);
            for tr in &clip.tracks {
                let j = &model.joints[tr.joint];
                data[row + j.idx_q..row + j.idx_q + j.nq]
                    .copy_from_slice(&tr.values[k * j.nq..(k + 1) * j.nq]);
            }
        }
        clip.frames = Some(Frames {
            times: Times::Uniform { start, step, count },
            nq: model.nq,
            data,
        });
        Ok(clip)
    }

    /// Its tracks, one per animated joint.
    pub fn tracks(&self) -> &[Track] {
        &self.tracks
    }
    /// The configuration of joints without a track.
    pub fn rest(&self) -> &[Real] {
        &self.rest
    }
    /// Time of the first key.
    pub fn start(&self) -> Real {
        self.start
    }
    /// Time of the last key.
    pub fn end(&self) -> Real {
        self.end
    }
    /// The pose at `t` and its velocity (a central difference over ±`h`
    /// seconds, one-sided at the clip's ends): what hands a motion over to
    /// physics, as a ragdoll that starts moving the way the clip did.
    pub fn state_at(
        &self,
        model: &Model,
        t: Real,
        interp: Interpolation,
        h: Real,
    ) -> Result<(Vec<Real>, Vec<Real>), DimError> {
        let mut q = vec![0.0; model.nq];
        self.sample(model, t, interp, Wrap::Clamp, &mut q)?;
        let (a, b) = ((t - h).max(self.start()), (t + h).min(self.end()));
        let mut v = vec![0.0; model.nv];
        if b > a {
            let (mut qa, mut qb) = (vec![0.0; model.nq], vec![0.0; model.nq]);
            self.sample(model, a, interp, Wrap::Clamp, &mut qa)?;
            self.sample(model, b, interp, Wrap::Clamp, &mut qb)?;
            crate::model::configuration::difference(model, &qa, &qb, &mut v)?;
            v.iter_mut().for_each(|x| *x /= b - a);
        }
        Ok((q, v))
    }

    /// `end - start` (s).
    pub fn duration(&self) -> Real {
        self.end - self.start
    }

    /// The clip time that `t` maps to under `wrap`.
    pub fn wrap_time(&self, t: Real, wrap: Wrap) -> Real {
        let d = self.duration();
        match wrap {
            Wrap::Clamp => t.clamp(self.start, self.end),
            Wrap::Loop if d > 0.0 && t.is_finite() => self.start + (t - self.start).rem_euclid(d),
            Wrap::Loop => self.start,
        }
    }

    /// The configuration at time `t`, written into `out` (`nq` long). Allocates nothing.
    pub fn sample(
        &self,
        model: &Model,
        t: Real,
        interp: Interpolation,
        wrap: Wrap,
        out: &mut [Real],
    ) -> Result<(), DimError> {
        model.check_q(out)?;
        if self.rest.len() != model.nq {
            return Err(DimError {
                what: "clip made for another model: rest q",
                expected: model.nq,
                got: self.rest.len(),
            });
        }
        let t = self.wrap_time(t, wrap);
        if let Some(f) = &self.frames {
            if f.nq == model.nq && interp != Interpolation::Cubic {
                self.sample_frames(model, f, t, interp, out);
                return Ok(());
            }
        }
        out.copy_from_slice(&self.rest);
        // Tracks of one recording share their times: find the segment once.
        let mut cached: Option<(&Times, (usize, Real))> = None;
        for tr in &self.tracks {
            let Some(j) = model.joints.get(tr.joint) else {
                continue;
            };
            if tr.values.len() != tr.times.len() * j.nq || j.idx_q + j.nq > out.len() {
                continue;
            }
            let segment = match cached {
                Some((times, seg)) if uniform_equal(times, &tr.times) => seg,
                _ => {
                    let seg = tr.times.segment(t);
                    cached = Some((&tr.times, seg));
                    seg
                }
            };
            let (k, u) = segment;
            let o = &mut out[j.idx_q..j.idx_q + j.nq];
            tr.sample_segment(j.kind, j.nq, k, u, interp, o);
        }
        Ok(())
    }
}

impl Clip {
    /// Step or linear playback from whole frames (see [`Frames`]).
    fn sample_frames(
        &self,
        model: &Model,
        f: &Frames,
        t: Real,
        interp: Interpolation,
        out: &mut [Real],
    ) {
        let nq = f.nq;
        let (k, u) = f.times.segment(t);
        let a = &f.data[k * nq..(k + 1) * nq];
        if u == 0.0 || interp == Interpolation::Step || k + 1 >= f.times.len() {
            out.copy_from_slice(a);
            return;
        }
        let b = &f.data[(k + 1) * nq..(k + 2) * nq];
        let mut pending: Option<(Quat, Quat, usize)> = None;
        for j in &model.joints[1..] {
            let at = j.idx_q;
            let (ns, quat_at) = layout(j.kind);
            for c in at..at + ns {
                out[c] = a[c] + u * (b[c] - a[c]);
            }
            let Some(o) = quat_at else { continue };
            let this = (Quat::at(a, at + o), Quat::at(b, at + o), at + o);
            // Rotations are interpolated two at a time.
            match pending.take() {
                None => pending = Some(this),
                Some(first) => {
                    let (r0, r1) = slerp_pair((first.0, first.1, u), (this.0, this.1, u));
                    out[first.2..first.2 + 4].copy_from_slice(&r0.0);
                    out[this.2..this.2 + 4].copy_from_slice(&r1.0);
                }
            }
        }
        if let Some((qa, qb, at)) = pending {
            out[at..at + 4].copy_from_slice(&slerp(qa, qb, u).0);
        }
    }
}

/// Whether two key time lists are the same uniform grid (cheap to compare).
#[inline]
fn uniform_equal(a: &Times, b: &Times) -> bool {
    match (a, b) {
        (
            Times::Uniform { start, step, count },
            Times::Uniform {
                start: s2,
                step: t2,
                count: c2,
            },
        ) => start == s2 && step == t2 && count == c2,
        _ => false,
    }
}
