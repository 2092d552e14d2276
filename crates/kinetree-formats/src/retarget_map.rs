//! The retargeting map file of `kinetree retarget --map`, typed; unknown
//! fields are errors naming their path, and a bone or link the model lacks
//! is named with the closest name it has.
//!
//! ```json
//! {"source_up": "y", "scale": "auto",
//!  "root": {"source": "Hips", "target": "pelvis"},
//!  "bodies": [
//!    {"source": "LeftUpLeg", "target": "left_hip_roll_link", "position_weight": 1, "orientation_weight": 0},
//!    {"source": "LeftFoot", "target": "left_ankle_roll_link", "position_weight": 10, "orientation_weight": 1,
//!     "contact": true, "rotation_offset": [0, 0, 0, 1], "position_offset": [0, 0, 0]}
//!  ]}
//! ```
//!
//! The map completes the automatic one: a body it names replaces the
//! automatic pair of the same source or target; `"auto": false` keeps only
//! the map's bodies.

use serde::Deserialize;

use kinetree::math::{Quat, Real, Vec3};
use kinetree::model::{FrameId, FrameKind, Model};
use kinetree::retarget::{
    auto_mapping, Body, BodyPair, Mapping, Mode, RetargetReport, Scale, BODY_POSITION_WEIGHT,
    FOOT_POSITION_WEIGHT, TRUNK_ORIENTATION_WEIGHT,
};
use serde_json::{json, Value};

use crate::input::{did_you_mean, InputError};

/// The whole map file.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapFile {
    /// The source's up axis, `y` or `z` (default: the format's: y for BVH and glTF).
    pub source_up: Option<Up>,
    /// The target's up axis (default: the format's: z for robots).
    pub target_up: Option<Up>,
    /// `auto` or a number.
    pub scale: Option<ScaleInput>,
    /// Whether the automatic map completes this one (default true).
    #[serde(default = "yes")]
    pub auto: bool,
    /// The root pair (the pelvis), from which every position is chained.
    pub root: Option<Names>,
    /// Key bodies.
    #[serde(default)]
    pub bodies: Vec<BodyInput>,
}

fn yes() -> bool {
    true
}

/// An up axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Up {
    /// Y up (BVH, glTF, most animation tools).
    Y,
    /// Z up (robots, Blender, MuJoCo).
    Z,
}

impl Up {
    /// As a world axis.
    pub fn axis(self) -> Vec3 {
        match self {
            Up::Y => Vec3::Y,
            Up::Z => Vec3::Z,
        }
    }
}

/// `"auto"` or a positive number.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(untagged, expecting = "\"auto\" or a positive number")]
pub enum ScaleInput {
    /// A factor.
    Number(f64),
    /// `"auto"`.
    Word(String),
}

impl ScaleInput {
    /// The scale it says.
    pub fn scale(&self) -> Result<Scale, InputError> {
        match self {
            ScaleInput::Number(s) if s.is_finite() && *s > 0.0 => Ok(Scale::Uniform(*s)),
            ScaleInput::Word(w) if w == "auto" => Ok(Scale::Auto),
            other => Err(InputError::Field {
                path: "scale".into(),
                message: format!("expected \"auto\" or a positive number, not {other:?}"),
            }),
        }
    }
}

/// A source bone and a target body.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Names {
    /// The source's bone (BVH joint, glTF node, link).
    pub source: String,
    /// The target's link or bone.
    pub target: String,
}

/// One key body of the map.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodyInput {
    /// The source's bone.
    pub source: String,
    /// The target's link or bone.
    pub target: String,
    /// Default 1 (30 for a contact body, as the automatic mapping's feet).
    pub position_weight: Option<f64>,
    /// Default 0 (1 for a contact body).
    pub orientation_weight: Option<f64>,
    /// Whether its contacts are detected and held (default false).
    #[serde(default)]
    pub contact: bool,
    /// `[qx, qy, qz, qw]`: target frame = aligned source frame · offset (default: from the rest poses).
    pub rotation_offset: Option<[f64; 4]>,
    /// Added to the target position, in the target body's axes (m).
    pub position_offset: Option<[f64; 3]>,
}

/// The mapping to use: the automatic one, completed or replaced by `map`.
/// The automatic one may fail (a target without named feet) where the map
/// gives the root itself or turns `auto` off.
pub fn mapping(
    map: Option<&MapFile>,
    source: &Body,
    target: &Body,
    mode: Mode,
) -> Result<Mapping, String> {
    let automatic = auto_mapping(source, target, mode);
    match (map, automatic) {
        (Some(f), auto) => {
            let auto = match auto {
                Ok(a) => a,
                Err(_) if !f.auto || f.root.is_some() => Mapping::default(),
                Err(e) => {
                    return Err(format!(
                        "the automatic map failed ({e}); give a \"root\" and the bodies, or \"auto\": false"
                    ))
                }
            };
            f.resolve(source.model, target.model, &auto)
                .map_err(|e| e.to_string())
        }
        (None, Ok(a)) => Ok(a),
        (None, Err(e)) => Err(e.to_string()),
    }
}

/// The body frame named `name` (a link, bone or body; a joint's name finds its child link).
fn frame_named(model: &Model, name: &str, path: &str, which: &str) -> Result<FrameId, InputError> {
    if let Some(f) = model.frame_id(name) {
        let f = match model.frames()[f].kind {
            FrameKind::Joint => {
                // A joint name: the body it moves.
                let j = model.frames()[f].parent_joint;
                model
                    .frames()
                    .iter()
                    .position(|fr| fr.kind == FrameKind::Body && fr.parent_joint == j)
                    .unwrap_or(f)
            }
            _ => f,
        };
        return Ok(f);
    }
    let names = model.frames().iter().map(|f| f.name.as_str());
    let meant = did_you_mean(name, names);
    Err(InputError::Field {
        path: path.into(),
        message: match meant {
            Some(m) => format!("the {which} has no bone or link `{name}`; did you mean `{m}`?"),
            None => format!("the {which} has no bone or link `{name}`"),
        },
    })
}

fn finite(values: &[f64], path: String) -> Result<(), InputError> {
    if values.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(InputError::Field {
            path,
            message: "expected finite numbers".into(),
        })
    }
}

impl MapFile {
    /// The mapping this file says, completing `automatic` unless `auto` is false.
    pub fn resolve(
        &self,
        source: &Model,
        target: &Model,
        automatic: &Mapping,
    ) -> Result<Mapping, InputError> {
        let mut given: Vec<BodyPair> = Vec::new();
        if let Some(r) = &self.root {
            let s = frame_named(source, &r.source, "root.source", "source")?;
            let t = frame_named(target, &r.target, "root.target", "target")?;
            let auto_root = automatic.bodies.first();
            given.push(BodyPair {
                name: "root".into(),
                source: s,
                target: t,
                position_weight: auto_root.map_or(BODY_POSITION_WEIGHT, |b| b.position_weight),
                orientation_weight: auto_root.map_or(1.0, |b| b.orientation_weight),
                contact: false,
                rotation_offset: None,
                position_offset: Vec3::ZERO,
            });
        }
        for (i, b) in self.bodies.iter().enumerate() {
            let path = |f: &str| format!("bodies[{i}].{f}");
            let s = frame_named(source, &b.source, &path("source"), "source")?;
            let t = frame_named(target, &b.target, &path("target"), "target")?;
            // A contact body weighs as the automatic mapping's feet.
            let pw = b.position_weight.unwrap_or(if b.contact {
                FOOT_POSITION_WEIGHT
            } else {
                BODY_POSITION_WEIGHT
            });
            let ow = b.orientation_weight.unwrap_or(if b.contact {
                TRUNK_ORIENTATION_WEIGHT
            } else {
                0.0
            });
            for (name, w) in [("position_weight", pw), ("orientation_weight", ow)] {
                if !(w.is_finite() && w >= 0.0) {
                    return Err(InputError::Field {
                        path: path(name),
                        message: format!("expected a finite weight at least 0, not {w}"),
                    });
                }
            }
            let rotation_offset = match b.rotation_offset {
                Some(r) => {
                    finite(&r, path("rotation_offset"))?;
                    let q = Quat(r);
                    if (q.norm() - 1.0).abs() > 1e-6 {
                        return Err(InputError::Field {
                            path: path("rotation_offset"),
                            message: format!(
                                "expected a unit quaternion [qx, qy, qz, qw], norm {}",
                                q.norm()
                            ),
                        });
                    }
                    Some(q)
                }
                None => None,
            };
            let position_offset = match b.position_offset {
                Some(p) => {
                    finite(&p, path("position_offset"))?;
                    Vec3(p)
                }
                None => Vec3::ZERO,
            };
            given.push(BodyPair {
                name: b.source.clone(),
                source: s,
                target: t,
                position_weight: pw as Real,
                orientation_weight: ow as Real,
                contact: b.contact,
                rotation_offset,
                position_offset,
            });
        }
        let mut bodies = Vec::new();
        // The root first: the map's, else the automatic one.
        if self.root.is_none() {
            if let Some(r) = automatic.bodies.first().filter(|_| self.auto) {
                if !given
                    .iter()
                    .any(|g| g.source == r.source || g.target == r.target)
                {
                    bodies.push(r.clone());
                }
            }
        }
        bodies.extend(given.iter().cloned());
        if self.auto {
            for a in automatic.bodies.iter().skip(1) {
                if !bodies
                    .iter()
                    .any(|b| b.source == a.source || b.target == a.target)
                {
                    bodies.push(a.clone());
                }
            }
        }
        if bodies.is_empty() {
            return Err(InputError::Field {
                path: "bodies".into(),
                message: "no bodies are mapped".into(),
            });
        }
        Ok(Mapping { bodies })
    }
}

fn mapping_json(s: &Model, t: &Model, mapping: &Mapping) -> Value {
    Value::Array(
        mapping
            .bodies
            .iter()
            .map(|b| json!({"name": b.name, "source": s.frames()[b.source].name, "target": t.frames()[b.target].name,
                "position_weight": b.position_weight, "orientation_weight": b.orientation_weight, "contact": b.contact}))
            .collect(),
    )
}

/// The report as JSON (what `kinetree retarget --report` writes and
/// `kinetree.retarget` returns), with the map used.
pub fn report_json(r: &RetargetReport, source: &Model, target: &Model, mapping: &Mapping) -> Value {
    let map = &mapping_json(source, target, mapping);
    json!({
        "mode": r.mode,
        "frames": r.frames,
        "seconds": r.seconds,
        "frames_per_second": r.frames_per_second,
        "root_scale": r.root_scale,
        "contact_thresholds": {"height": r.contact_height, "speed": r.contact_speed, "units": "the source's (height over its floor; per second)"},
        "source_floor": r.source_floor,
        "target_ground": r.target_ground,
        "map": map,
        "bodies": r.bodies.iter().map(|b| json!({
            "name": b.name, "source": b.source, "target": b.target,
            "mean_position_error": b.mean_position_error, "max_position_error": b.max_position_error,
            "mean_orientation_error": b.mean_orientation_error, "max_orientation_error": b.max_orientation_error,
            "mean_segment_direction_error_deg": b.mean_segment_direction_error,
        })).collect::<Vec<_>>(),
        "mean_segment_direction_error_deg": r.mean_segment_direction_error,
        "max_segment_direction_error_deg": r.max_segment_direction_error,
        "contact_phases": r.phases.iter().map(|p| json!({
            "body": p.body, "start": p.start, "end": p.end, "flat": p.flat,
            "slip": p.slip, "height_variation": p.height_variation,
        })).collect::<Vec<_>>(),
        "max_slip": r.max_slip,
        "frames_at_limits": r.frames_at_limits.len(),
        "limit_violations": r.limit_violations,
        "unconverged_frames": r.unconverged_frames,
        "max_joint_jump": {"value": r.max_joint_jump, "joint": r.max_jump_joint, "frame": r.max_jump_frame},
        "max_penetration": r.max_penetration,
    })
}
