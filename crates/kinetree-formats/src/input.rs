//! Typed JSON inputs (key files, batch lines, request bodies, option values):
//! read with serde into structures that reject unknown fields, and errors that
//! name the field's path and, for a misspelt field, the one meant.

use std::fmt;

use kinetree::math::Real;
use serde::de::DeserializeOwned;
use serde_json::Value;

/// Why a JSON input was refused. Its `Display` is the message the CLI prints:
/// the field's path, the problem, and the name meant where a name is a slip.
#[derive(Clone, Debug, PartialEq)]
pub enum InputError {
    /// Not JSON (serde's message, with line and column).
    Syntax(String),
    /// A field missing, unknown or of the wrong kind, at `path`
    /// (`goals[0].keys[1]`; empty at the top).
    Field {
        /// Where.
        path: String,
        /// serde's message, with "did you mean" for a misspelt name.
        message: String,
    },
    /// A configuration or velocity that is not an object keyed by joint name.
    NotAnObject {
        /// `q`, `v`, `v0`, …
        what: String,
        /// What it was (`an array`, …).
        found: &'static str,
    },
    /// A joint the model lacks (or a fixed one).
    UnknownJoint {
        /// `q`, `v`, …
        what: String,
        /// The name given.
        name: String,
        /// A joint of the model whose name is one slip away.
        meant: Option<String>,
    },
    /// A joint's value of the wrong form.
    Value {
        /// `q`, `v`, …
        what: String,
        /// The joint.
        joint: String,
        /// What is wrong with it.
        problem: ValueProblem,
    },
    /// A ball or free joint's quaternion whose norm is not 1.
    NotUnit {
        /// The joint.
        joint: String,
        /// Its norm.
        norm: Real,
    },
    /// A mimic joint given a value its relation disagrees with.
    Mimic {
        /// The mimic joint.
        joint: String,
        /// The value given.
        got: Real,
        /// The relation: `multiplier × source + offset = expected`.
        multiplier: Real,
        /// See `multiplier`.
        source: String,
        /// See `multiplier`.
        offset: Real,
        /// See `multiplier`.
        expected: Real,
    },
    /// A pose without its `rotation`.
    MissingRotation,
    /// A key file with no keys.
    NoKeys,
    /// A goal key with both a rotation matrix and a quaternion.
    TwoRotations {
        /// The goal.
        goal: usize,
        /// The key.
        key: usize,
    },
}

/// What is wrong with one joint's value.
#[derive(Clone, Debug, PartialEq)]
pub enum ValueProblem {
    /// Not a number (what it was).
    NotANumber(&'static str),
    /// A number that is not finite.
    NotFinite(Real),
    /// An array where one number was expected (its length).
    ArrayForOne(usize),
    /// An array of another length.
    Count {
        /// The joint's size.
        expected: usize,
        /// The array's.
        found: usize,
    },
    /// Not an array where `expected` numbers were (what it was).
    NotAnArray {
        /// The joint's size.
        expected: usize,
        /// What it was.
        found: &'static str,
    },
}

impl fmt::Display for ValueProblem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ValueProblem::NotANumber(found) => write!(f, "expected a number, found {found}"),
            ValueProblem::NotFinite(x) => write!(f, "{x} is not a finite number"),
            ValueProblem::ArrayForOne(n) => {
                write!(f, "expected a single number, found an array of {n}")
            }
            ValueProblem::Count { expected, found } => {
                write!(f, "expected {expected} values, found {found}")
            }
            ValueProblem::NotAnArray { expected, found } => {
                write!(f, "expected an array of {expected} numbers, found {found}")
            }
        }
    }
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            InputError::Syntax(e) => write!(f, "invalid JSON: {e}"),
            InputError::Field { path, message } if path.is_empty() => f.write_str(message),
            InputError::Field { path, message } => write!(f, "{path}: {message}"),
            InputError::NotAnObject { what, found } => write!(
                f,
                "`{what}` must be an object keyed by joint name, found {found}"
            ),
            InputError::UnknownJoint {
                what,
                name,
                meant: Some(close),
            } => write!(
                f,
                "`{what}` names joint `{name}`, which the model does not have; did you mean `{close}`?"
            ),
            InputError::UnknownJoint { what, name, .. } => write!(
                f,
                "`{what}` names joint `{name}`, which the model does not have (or which is fixed)"
            ),
            InputError::Value {
                what,
                joint,
                problem,
            } => write!(f, "`{what}.{joint}`: {problem}"),
            InputError::NotUnit { joint, norm } => write!(
                f,
                "`q.{joint}`: the quaternion [x, y, z, w] has norm {norm}, expected 1"
            ),
            InputError::Mimic {
                joint,
                got,
                multiplier,
                source,
                offset,
                expected,
            } => write!(
                f,
                "`q.{joint}` = {got} disagrees with its mimic relation: {multiplier} × {source} + {offset} = {expected}"
            ),
            InputError::MissingRotation => {
                f.write_str("missing field `rotation` (3 rows of 3 numbers)")
            }
            InputError::NoKeys => f.write_str("no keys: give \"joints\" and/or \"goals\""),
            InputError::TwoRotations { goal, key } => write!(
                f,
                "goals[{goal}].keys[{key}]: give `rotation` or `quaternion`, not both"
            ),
        }
    }
}

impl std::error::Error for InputError {}

/// Reads `text` as a `T`; the error names the path of the offending field
/// (`goals[0].keys[1]`), the problem, and a close field name when one is.
///
/// # Errors
/// Invalid JSON (with its line and column), a missing or unknown field, or
/// a value of the wrong kind.
pub fn from_str<T: DeserializeOwned>(text: &str) -> Result<T, InputError> {
    // Syntax first, so that its errors say where the text is broken.
    let value: Value = serde_json::from_str(text).map_err(|e| InputError::Syntax(e.to_string()))?;
    from_value(&value)
}

/// Reads an already parsed value as a `T` (as [`from_str`]).
///
/// # Errors
/// A missing or unknown field, or a value of the wrong kind.
pub fn from_value<T: DeserializeOwned>(value: &Value) -> Result<T, InputError> {
    serde_path_to_error::deserialize(value).map_err(explain)
}

fn explain<E: std::fmt::Display>(e: serde_path_to_error::Error<E>) -> InputError {
    let mut path = e.path().to_string();
    let message = with_suggestion(&e.inner().to_string());
    // The path of an unknown field ends with that field: say it once.
    if let Some(field) = message
        .strip_prefix("unknown field `")
        .and_then(|r| r.split('`').next())
    {
        if path == field {
            path.clear();
        } else if let Some(parent) = path.strip_suffix(&format!(".{field}")) {
            path = parent.to_string();
        }
    }
    if path == "." {
        path.clear();
    }
    InputError::Field { path, message }
}

/// Adds "did you mean `x`?" to serde's "unknown field `y`, expected …" (or
/// "unknown variant …"), and drops the position serde appends for text input.
fn with_suggestion(message: &str) -> String {
    let message = match message.rfind(" at line ") {
        Some(i) if message[i..].contains(" column ") => &message[..i],
        _ => message,
    };
    let Some(rest) = message
        .strip_prefix("unknown field `")
        .or_else(|| message.strip_prefix("unknown variant `"))
    else {
        return message.to_string();
    };
    let Some((unknown, expected)) = rest.split_once('`') else {
        return message.to_string();
    };
    let candidates: Vec<&str> = expected.split('`').skip(1).step_by(2).collect();
    match did_you_mean(unknown, candidates.iter().copied()) {
        Some(close) => format!("{message}; did you mean `{close}`?"),
        None => message.to_string(),
    }
}

/// The candidate closest to `word` when it is close enough to be a slip:
/// within an edit distance of a third of the word's length (at least one).
pub fn did_you_mean<'a>(
    word: &str,
    candidates: impl IntoIterator<Item = &'a str>,
) -> Option<&'a str> {
    let limit = (word.chars().count() / 3).max(1);
    candidates
        .into_iter()
        .map(|c| (edit_distance(&word.to_lowercase(), &c.to_lowercase()), c))
        .filter(|&(d, _)| d <= limit)
        .min_by_key(|&(d, _)| d)
        .map(|(_, c)| c)
}

/// Edit distance by characters, a swap of neighbours counting as one edit
/// (the optimal string alignment distance): `modle` is one slip from `model`.
fn edit_distance(a: &str, b: &str) -> usize {
    let (a, b): (Vec<char>, Vec<char>) = (a.chars().collect(), b.chars().collect());
    let width = b.len() + 1;
    let mut d = vec![0usize; (a.len() + 1) * width];
    for i in 0..=a.len() {
        d[i * width] = i;
    }
    for (j, x) in d.iter_mut().enumerate().take(width) {
        *x = j;
    }
    for i in 1..=a.len() {
        for j in 1..=b.len() {
            let cost = usize::from(a[i - 1] != b[j - 1]);
            let mut best = (d[(i - 1) * width + j] + 1)
                .min(d[i * width + j - 1] + 1)
                .min(d[(i - 1) * width + j - 1] + cost);
            if i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] {
                best = best.min(d[(i - 2) * width + j - 2] + 1);
            }
            d[i * width + j] = best;
        }
    }
    d[a.len() * width + b.len()]
}

/// A target or key pose as the JSON inputs give it: a translation, and a
/// rotation as three rows (row-major) or none (a position only).
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "a pose {\"translation\": [x, y, z], \"rotation\": [[…], […], […]]}"
)]
pub struct PoseInput {
    /// Meters, in the frame the input states.
    pub translation: [f64; 3],
    /// Rows of the rotation matrix.
    pub rotation: Option<[[f64; 3]; 3]>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Key {
        t: f64,
        position: Option<[f64; 3]>,
        rotation: Option<[[f64; 3]; 3]>,
    }

    #[derive(Debug, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Keys {
        goals: Vec<Goal>,
    }

    #[derive(Debug, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Goal {
        keys: Vec<Key>,
    }

    #[test]
    fn unknown_fields_name_their_path_and_the_field_meant() {
        let e = from_str::<Keys>(
            r#"{"goals": [{"keys": [{"t": 0}, {"t": 1, "positon": [0, 0, 0]}]}]}"#,
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.starts_with("goals[0].keys[1]: unknown field `positon`"),
            "{e}"
        );
        assert!(e.ends_with("did you mean `position`?"), "{e}");
        let e = from_str::<Keys>(r#"{"goal": []}"#).unwrap_err().to_string();
        assert!(
            e.contains("unknown field `goal`") && e.ends_with("did you mean `goals`?"),
            "{e}"
        );
        // Far from every field: no guess.
        let e = from_str::<Keys>(r#"{"speed": 1}"#).unwrap_err().to_string();
        assert!(
            e.contains("unknown field `speed`") && !e.contains("did you mean"),
            "{e}"
        );
        // Wrong kinds and missing fields name the path too.
        let e = from_str::<Keys>(r#"{"goals": [{"keys": [{"t": "soon"}]}]}"#)
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("goals[0].keys[0].t: invalid type"), "{e}");
        let e = from_str::<Keys>(r#"{"goals": [{"keys": [{}]}]}"#)
            .unwrap_err()
            .to_string();
        assert!(e.contains("missing field `t`"), "{e}");
        let e = from_str::<Keys>(r#"{"goals": []} x"#)
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("invalid JSON") && e.contains("column 15"),
            "{e}"
        );
    }

    #[test]
    fn close_names_are_slips_far_ones_are_not() {
        let names = ["left_elbow", "left_knee", "right_elbow"];
        assert_eq!(did_you_mean("left_elbw", names), Some("left_elbow"));
        assert_eq!(did_you_mean("Left_Knee", names), Some("left_knee"));
        assert_eq!(did_you_mean("neck", names), None);
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        assert_eq!(edit_distance("modle", "model"), 1);
        assert_eq!(did_you_mean("modle", ["model"]), Some("model"));
        assert_eq!(edit_distance("", "abc"), 3);
    }
}
