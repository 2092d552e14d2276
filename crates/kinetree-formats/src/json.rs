//! kinetree's JSON conventions (those of the corpus's reference files):
//! configurations keyed by joint name, poses as translation plus row-major
//! rotation, Jacobians as 6 rows of `nv` values with a `columns` list.

use kinetree::kinematics::Jacobian;
use kinetree::math::{Quat, Real};
use kinetree::model::{configuration, JointKind, Model};
use kinetree::spatial::Pose;
use serde_json::{json, Map, Value};

use crate::input::{InputError, PoseInput, ValueProblem};

/// Reads `q` from an object keyed by joint name. A joint left out takes its
/// neutral value; a mimic joint left out follows its source, and one given
/// must agree with it.
pub fn q_from_json(model: &Model, value: &Value) -> Result<Vec<Real>, InputError> {
    let obj = value.as_object().ok_or_else(|| InputError::NotAnObject {
        what: "q".into(),
        found: kind_of(value),
    })?;
    let mut q = configuration::neutral(model);
    let mut given = vec![false; model.njoints()];
    for (name, v) in obj {
        let id = model
            .joint_id(name)
            .filter(|&i| i > 0)
            .ok_or_else(|| unknown_joint("q", name, model))?;
        let j = &model.joints()[id];
        let values = numbers(v, j.nq).map_err(|problem| InputError::Value {
            what: "q".into(),
            joint: name.clone(),
            problem,
        })?;
        let slot = &mut q[j.idx_q..j.idx_q + j.nq];
        slot.copy_from_slice(&values);
        let quat_at = match j.kind {
            JointKind::Spherical => Some(0),
            JointKind::Floating => Some(3),
            _ => None,
        };
        if let Some(at) = quat_at {
            let r = Quat([slot[at], slot[at + 1], slot[at + 2], slot[at + 3]]);
            let n = r.norm();
            if (n - 1.0).abs() > UNIT_QUATERNION_TOLERANCE {
                return Err(InputError::NotUnit {
                    joint: name.clone(),
                    norm: n,
                });
            }
            if let Some(u) = r.normalized() {
                slot[at..at + 4].copy_from_slice(&u.0);
            }
        }
        given[id] = true;
    }
    for (id, j) in model.joints().iter().enumerate() {
        let Some(m) = j.mimic else { continue };
        let expected = m.multiplier * q[model.joints()[m.source].idx_q] + m.offset;
        let got = q[j.idx_q];
        if given[id] && (got - expected).abs() > MIMIC_TOLERANCE * (1.0 + expected.abs()) {
            return Err(InputError::Mimic {
                joint: j.name.clone(),
                got,
                multiplier: m.multiplier,
                source: model.joints()[m.source].name.clone(),
                offset: m.offset,
                expected,
            });
        }
        q[j.idx_q] = expected;
    }
    Ok(q)
}

/// Reads a velocity-sized vector keyed by joint name (a multi-DOF joint as an
/// array); joints left out are zero.
pub fn v_from_json(model: &Model, what: &str, value: &Value) -> Result<Vec<Real>, InputError> {
    let obj = value.as_object().ok_or_else(|| InputError::NotAnObject {
        what: what.into(),
        found: kind_of(value),
    })?;
    let mut v = vec![0.0; model.nv()];
    for (name, x) in obj {
        let id = model
            .joint_id(name)
            .filter(|&i| i > 0)
            .ok_or_else(|| unknown_joint(what, name, model))?;
        let j = &model.joints()[id];
        let values = numbers(x, j.nv).map_err(|problem| InputError::Value {
            what: what.into(),
            joint: name.clone(),
            problem,
        })?;
        v[j.idx_v..j.idx_v + j.nv].copy_from_slice(&values);
    }
    Ok(v)
}

/// The joints of `q` outside their limits, each said as "`name` = value is
/// outside its limits [lower, upper]" (mimic joints follow their source and
/// are not listed; continuous joints have none).
pub fn outside_limits(model: &Model, q: &[Real]) -> Vec<String> {
    let mut out = Vec::new();
    for j in &model.joints()[1..] {
        if j.nq != 1 || j.mimic.is_some() {
            continue;
        }
        let (x, lo, hi) = (q[j.idx_q], model.lower()[j.idx_q], model.upper()[j.idx_q]);
        if x < lo - LIMIT_SLACK || x > hi + LIMIT_SLACK {
            out.push(format!(
                "`{}` = {x} is outside its limits [{lo}, {hi}]",
                j.name
            ));
        }
    }
    out
}

/// Values this close outside a limit (rounding in a file) count as within.
pub const LIMIT_SLACK: Real = 1e-9;

/// A velocity-sized vector keyed by joint name (a multi-DOF joint as an array).
pub fn v_to_json(model: &Model, v: &[Real]) -> Value {
    let mut m = Map::new();
    for j in &model.joints()[1..] {
        let s = &v[j.idx_v..j.idx_v + j.nv];
        m.insert(
            j.name.clone(),
            if j.nv == 1 { json!(s[0]) } else { json!(s) },
        );
    }
    Value::Object(m)
}

/// A configuration keyed by joint name.
pub fn q_to_json(model: &Model, q: &[Real]) -> Value {
    let mut m = Map::new();
    for j in &model.joints()[1..] {
        let s = &q[j.idx_q..j.idx_q + j.nq];
        m.insert(
            j.name.clone(),
            if j.nq == 1 { json!(s[0]) } else { json!(s) },
        );
    }
    Value::Object(m)
}

/// `{"translation": [x, y, z], "rotation": [[…], […], […]]}`, row-major.
pub fn pose_to_json(pose: &Pose) -> Value {
    json!({
        "translation": pose.translation.0,
        "rotation": pose.rotation.0,
    })
}

/// A pose from `{"translation", "rotation"}` (the inverse of [`pose_to_json`]);
/// any other field is an error.
///
/// # Errors
/// A missing `rotation`, an unknown field, or values that are not 3 (or
/// 3 × 3) numbers.
pub fn pose_from_json(value: &Value) -> Result<Pose, InputError> {
    let input: PoseInput = crate::input::from_value(value)?;
    let rotation = input.rotation.ok_or(InputError::MissingRotation)?;
    Ok(pose_from_parts(input.translation, rotation))
}

/// A pose from a translation and the rows of a rotation matrix.
pub fn pose_from_parts(translation: [Real; 3], rotation: [[Real; 3]; 3]) -> Pose {
    let mut pose = Pose::from_translation(kinetree::math::Vec3(translation));
    pose.rotation.0 = rotation;
    pose
}

/// A joint the model lacks, with the joint meant when the name is a slip.
fn unknown_joint(what: &str, name: &str, model: &Model) -> InputError {
    let names = model.joints()[1..].iter().map(|j| j.name.as_str());
    InputError::UnknownJoint {
        what: what.into(),
        name: name.into(),
        meant: crate::input::did_you_mean(name, names).map(str::to_string),
    }
}

/// A Jacobian as 6 rows of `nv` values.
pub fn jacobian_to_json(j: &Jacobian) -> Value {
    Value::Array((0..6).map(|r| json!(j.row(r))).collect())
}

/// `n` finite numbers: a number when `n == 1`, else an array of `n`.
fn numbers(v: &Value, n: usize) -> Result<Vec<Real>, ValueProblem> {
    let finite = |x: &Value| -> Result<Real, ValueProblem> {
        let f = x.as_f64().ok_or(ValueProblem::NotANumber(kind_of(x)))?;
        if f.is_finite() {
            Ok(f)
        } else {
            Err(ValueProblem::NotFinite(f))
        }
    };
    match v {
        Value::Array(items) if n == 1 => Err(ValueProblem::ArrayForOne(items.len())),
        Value::Array(items) => {
            if items.len() != n {
                return Err(ValueProblem::Count {
                    expected: n,
                    found: items.len(),
                });
            }
            items.iter().map(finite).collect()
        }
        _ if n == 1 => Ok(vec![finite(v)?]),
        _ => Err(ValueProblem::NotAnArray {
            expected: n,
            found: kind_of(v),
        }),
    }
}

/// How far from 1 a quaternion's norm in a configuration may be.
const UNIT_QUATERNION_TOLERANCE: Real = 1e-6;

/// How far (relative) a mimic joint's given value may be from its relation's.
const MIMIC_TOLERANCE: Real = 1e-9;

fn kind_of(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}
