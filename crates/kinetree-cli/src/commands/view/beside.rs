//! A second body drawn beside the model: the source of a retargeted
//! motion next to the result (`view TARGET --motion OUT.jsonl --beside
//! SOURCE`). Its skeleton is turned into the model's up axis, scaled to the
//! model's height, stood on the model's ground and set off to the side of
//! its path, and played at the page's time.

use anyhow::{anyhow, bail};
use kinetree::animation::{Clip, Interpolation, Wrap};
use kinetree::math::{Mat3, Real, Vec3};
use kinetree::{Data, Model};
use serde_json::{json, Value};

use super::super::render::clip_of;
use crate::picture::skeleton::skeleton;
use crate::source::{self, Source};

/// Samples of the source clip read to find its floor and path.
const SURVEY_SAMPLES: usize = 240;
/// The two bodies stand this many model heights apart.
const APART: Real = 0.8;
/// A path shorter than this share of the height is standing in place.
const IN_PLACE: Real = 0.1;

pub struct Beside {
    src: Source,
    clip: Clip,
    /// Source world → model world: `rotation · p · scale + offset`.
    rotation: Mat3,
    scale: Real,
    offset: Vec3,
}

/// The joints' points of `model` at `q`.
fn points(model: &Model, data: &mut Data, q: &[Real]) -> anyhow::Result<Vec<Vec3>> {
    Ok(skeleton(model, data, q)?.points)
}

/// The lowest and highest of `points` along `up`.
fn span(points: &[Vec3], up: Vec3) -> (Real, Real) {
    points
        .iter()
        .fold((Real::INFINITY, Real::NEG_INFINITY), |(lo, hi), p| {
            let h = p.dot(up);
            (lo.min(h), hi.max(h))
        })
}

impl Beside {
    /// Reads `spec` (a BVH or animated glTF) to stand beside `model`, whose
    /// up axis is y when `y_up`, playing `model_clip`.
    pub fn new(spec: &str, model: &Model, model_q: &[Real], y_up: bool) -> anyhow::Result<Beside> {
        let src = source::load(spec, false)?;
        src.print_warnings();
        let clip = clip_of(&src)?
            .ok_or_else(|| anyhow!("--beside {spec}: the file has no motion to play"))?;
        let up_s = if src.y_up(None) { Vec3::Y } else { Vec3::Z };
        let up_t = if y_up { Vec3::Y } else { Vec3::Z };
        // The least turn that takes the source's up onto the model's.
        let rotation = if up_s == up_t {
            Mat3::IDENTITY
        } else {
            let axis = up_s.cross(up_t);
            Mat3::from_axis_angle(axis, std::f64::consts::FRAC_PI_2)
        };
        let (ms, mut ds) = (&src.model, Data::new(&src.model));
        let mut q = vec![0.0; ms.nq()];
        let mut floor = Real::INFINITY;
        let (mut first, mut last) = (Vec3::ZERO, Vec3::ZERO);
        let mut height: Real = 0.0;
        for k in 0..SURVEY_SAMPLES {
            let t = clip.start() + clip.duration() * k as Real / (SURVEY_SAMPLES - 1) as Real;
            clip.sample(ms, t, Interpolation::Linear, Wrap::Clamp, &mut q)
                .map_err(|e| anyhow!("--beside {spec}: {e}"))?;
            let p: Vec<Vec3> = points(ms, &mut ds, &q)?
                .into_iter()
                .map(|p| rotation.mul_vec(p))
                .collect();
            let (lo, hi) = span(&p[1..], up_t);
            floor = floor.min(lo);
            height = height.max(hi - lo);
            let root = p.get(1).copied().unwrap_or(Vec3::ZERO);
            if k == 0 {
                first = root;
            }
            last = root;
        }
        let mut dt = Data::new(model);
        let target = points(model, &mut dt, model_q)?;
        let (ground, top) = span(&target[1..], up_t);
        let h_t = top - ground;
        if !(height.is_finite() && height > 0.0 && h_t.is_finite() && h_t > 0.0) {
            bail!("--beside {spec}: a body of no height cannot be stood beside the model");
        }
        let scale = h_t / height;
        let flat = |v: Vec3| v - up_t * v.dot(up_t);
        let travel = flat(last - first) * scale;
        let lateral = if travel.norm() > IN_PLACE * h_t {
            up_t.cross(travel).normalized().unwrap_or(Vec3::X)
        } else if y_up {
            Vec3::X
        } else {
            Vec3::Y
        };
        let root_t = target.get(1).copied().unwrap_or(Vec3::ZERO);
        let offset = flat(root_t) - flat(first * scale)
            + lateral * (APART * h_t)
            + up_t * (ground - floor * scale);
        Ok(Beside {
            src,
            clip,
            rotation,
            scale,
            offset,
        })
    }

    /// The file's name (not its folder), for the page.
    pub fn label(&self) -> &str {
        let l = self.src.label.as_str();
        l.rsplit(['/', '\\']).next().unwrap_or(l)
    }

    /// Its skeleton at time `t` (clamped to its clip), in the model's world.
    pub fn at(&self, t: Real) -> Result<Value, String> {
        let model = &self.src.model;
        let mut q = vec![0.0; model.nq()];
        let t = self.clip.start() + (t - self.clip.start()).clamp(0.0, self.clip.duration());
        self.clip
            .sample(model, t, Interpolation::Linear, Wrap::Clamp, &mut q)
            .map_err(|e| e.to_string())?;
        let s = skeleton(model, &mut Data::new(model), &q).map_err(|e| e.to_string())?;
        let points: Vec<[Real; 3]> = s
            .points
            .iter()
            .map(|p| (self.rotation.mul_vec(*p) * self.scale + self.offset).0)
            .collect();
        Ok(json!({"points": points, "bones": s.bones, "root": s.root}))
    }
}
