//! The key file of `kinetree animate`: joint keys (splines through values)
//! and effector goal keys with contacts (IK frame by frame), read into typed
//! structures; unknown fields are errors naming their path.
//!
//! ```json
//! {"fps": 30, "duration": 2, "interpolation": "cubic", "seed": {"left_elbow": -0.3},
//!  "joints": {"left_elbow": [{"t": 0, "value": -0.2}, {"t": 1, "value": -1.5}]},
//!  "goals": [{"frame": "right_hand", "kind": "position", "timing": "minimum-jerk",
//!             "keys": [{"t": 0, "position": [0.1, -0.3, 1.2]}]}],
//!  "contacts": [{"frame": "left_foot", "from": 0.3, "to": 0.7, "kind": "pose"}],
//!  "tolerance": 1e-5}
//! ```

use serde::Deserialize;
use serde_json::{Map, Value};

use kinetree::animation::keyframe::{Smoothness, Timing};
use kinetree::ik::GoalKind;

/// Frames per second when the file does not say.
pub const DEFAULT_FPS: f64 = 30.0;

/// A whole key file. Every field is optional, but there must be keys.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KeyFile {
    /// Frames per second of the motion written (default [`DEFAULT_FPS`]).
    pub fps: Option<f64>,
    /// Seconds (default: the last key's time).
    pub duration: Option<f64>,
    /// Curves through joint keys: `cubic` (C1, the default) or `spline` (C2).
    #[serde(default)]
    pub interpolation: Interpolation,
    /// Joint values the first frame starts from (`q` keyed by joint name).
    pub seed: Option<Map<String, Value>>,
    /// Keys per joint name.
    #[serde(default)]
    pub joints: Map<String, Value>,
    /// Effector goals over time.
    #[serde(default)]
    pub goals: Vec<GoalKeysInput>,
    /// Intervals in which a frame keeps the place it had at `from`.
    #[serde(default)]
    pub contacts: Vec<ContactInput>,
    /// IK tolerance on position (m) and rotation (rad) errors.
    pub tolerance: Option<f64>,
}

/// One key of a joint: its value at time `t` (as in `q`: a number, or the
/// joint's array).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointKeyInput {
    /// Seconds.
    pub t: f64,
    /// A number, or `nq` numbers.
    pub value: Value,
}

/// The interpolation of joint keys.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Interpolation {
    /// Continuous velocity (C1).
    #[default]
    Cubic,
    /// Continuous acceleration too (C2; numbers).
    Spline,
}

impl Interpolation {
    /// The library's name for it.
    pub fn smoothness(self) -> Smoothness {
        match self {
            Interpolation::Cubic => Smoothness::C1,
            Interpolation::Spline => Smoothness::C2,
        }
    }
}

/// What a goal or contact holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum KindInput {
    /// The frame's origin.
    Position,
    /// Origin and orientation.
    Pose,
    /// The orientation only.
    Orientation,
}

impl KindInput {
    /// The library's goal kind.
    pub fn goal_kind(self) -> GoalKind {
        match self {
            KindInput::Position => GoalKind::Position,
            KindInput::Pose => GoalKind::Pose,
            KindInput::Orientation => GoalKind::Orientation,
        }
    }
}

/// How a goal moves between its keys.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TimingInput {
    /// Straight between keys.
    #[default]
    Linear,
    /// A spline through the keys.
    Spline,
    /// At rest at every key (10τ³ − 15τ⁴ + 6τ⁵ per segment).
    MinimumJerk,
}

impl TimingInput {
    /// The library's timing.
    pub fn timing(self) -> Timing {
        match self {
            TimingInput::Linear => Timing::Linear,
            TimingInput::Spline => Timing::Spline,
            TimingInput::MinimumJerk => Timing::MinimumJerk,
        }
    }
}

/// Goal keys of one frame.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GoalKeysInput {
    /// A link or frame of the model.
    pub frame: String,
    /// Default `position`.
    pub kind: Option<KindInput>,
    /// Default `linear`.
    #[serde(default)]
    pub timing: TimingInput,
    /// The goal's weight beside others (default 1).
    pub weight: Option<f64>,
    /// At least one key.
    pub keys: Vec<GoalKeyInput>,
}

/// A goal's target at time `t`, in world axes.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GoalKeyInput {
    /// Seconds.
    pub t: f64,
    /// Meters (default the origin).
    pub position: Option<[f64; 3]>,
    /// Three rows of a rotation matrix ...
    pub rotation: Option<[[f64; 3]; 3]>,
    /// ... or a quaternion `[x, y, z, w]` (not both).
    pub quaternion: Option<[f64; 4]>,
}

/// A frame held in place from `from` to `to` (foot locking).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactInput {
    /// A link or frame of the model.
    pub frame: String,
    /// Seconds.
    pub from: f64,
    /// Seconds, not before `from`.
    pub to: f64,
    /// Default `pose`.
    pub kind: Option<KindInput>,
}

/// Reads a key file's text.
///
/// # Errors
/// Not JSON, an unknown field or value (with the path and the name meant), a
/// value of the wrong kind, or no keys at all.
pub fn parse_key_file(text: &str) -> Result<KeyFile, crate::input::InputError> {
    let keys: KeyFile = crate::input::from_str(text)?;
    if keys.joints.is_empty() && keys.goals.is_empty() && keys.contacts.is_empty() {
        return Err(crate::input::InputError::NoKeys);
    }
    for (i, g) in keys.goals.iter().enumerate() {
        for (k, key) in g.keys.iter().enumerate() {
            if key.rotation.is_some() && key.quaternion.is_some() {
                return Err(crate::input::InputError::TwoRotations { goal: i, key: k });
            }
        }
    }
    Ok(keys)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn misspelt_and_unknown_fields_are_errors_with_the_name_meant() {
        let e = parse_key_file(r#"{"goal": []}"#).unwrap_err().to_string();
        assert!(
            e.contains("unknown field `goal`") && e.contains("did you mean `goals`?"),
            "{e}"
        );
        let e = parse_key_file(
            r#"{"goals": [{"frame": "hand", "keys": [{"t": 0, "positon": [0, 0, 1]}]}]}"#,
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.starts_with("goals[0].keys[0]: unknown field `positon`"),
            "{e}"
        );
        assert!(e.ends_with("did you mean `position`?"), "{e}");
        let e = parse_key_file(
            r#"{"goals": [{"frame": "hand", "timing": "minimum_jerk", "keys": []}]}"#,
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("unknown variant `minimum_jerk`") && e.contains("`minimum-jerk`"),
            "{e}"
        );
        let e = parse_key_file(r#"{"interpolation": "linear", "joints": {"a": []}}"#)
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("interpolation: unknown variant `linear`"),
            "{e}"
        );
        assert_eq!(
            parse_key_file("{}").unwrap_err(),
            crate::input::InputError::NoKeys
        );
        let e = parse_key_file(
            r#"{"goals": [{"frame": "h", "keys": [{"t": 0, "rotation": [[1,0,0],[0,1,0],[0,0,1]], "quaternion": [0,0,0,1]}]}]}"#,
        )
        .unwrap_err().to_string();
        assert!(e.contains("not both"), "{e}");
    }

    #[test]
    fn a_full_key_file_reads() {
        let k = parse_key_file(
            r#"{"fps": 24, "interpolation": "spline", "joints": {"a": [{"t": 0, "value": 1}]},
                "goals": [{"frame": "h", "kind": "pose", "timing": "minimum-jerk", "weight": 2,
                           "keys": [{"t": 1, "position": [1, 2, 3], "quaternion": [0, 0, 0, 1]}]}],
                "contacts": [{"frame": "f", "from": 0, "to": 1}], "tolerance": 1e-4}"#,
        )
        .unwrap();
        assert_eq!(k.fps, Some(24.0));
        assert_eq!(k.interpolation, Interpolation::Spline);
        assert_eq!(k.goals[0].timing, TimingInput::MinimumJerk);
        assert_eq!(k.goals[0].kind, Some(KindInput::Pose));
        assert_eq!(k.contacts[0].kind, None);
    }
}
