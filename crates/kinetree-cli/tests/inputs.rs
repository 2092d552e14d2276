//! Every JSON input is read into a typed structure: unknown fields are
//! errors naming the field (and the one meant), errors name the flag or
//! field they concern, flags that would do nothing are refused, and values
//! outside joint limits are warned about (refused where they cannot be
//! honoured). One case per input the first-hour review found.

#![allow(clippy::unwrap_used)]

mod common;

use common::{fails_with, kinetree, scratch, stderr, stdout, warns};
use serde_json::Value;

const ARM: &str = "../../tests/data/urdf/branching_arm.urdf";

fn arm() -> String {
    std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join(ARM)
        .to_str()
        .unwrap()
        .to_string()
}

#[test]
fn key_files_refuse_unknown_and_misspelt_fields() {
    let dir = scratch("keys");
    let run = |name: &str, text: &str, needles: &[&str]| {
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        let out = dir.join("out.bvh");
        fails_with(
            &[
                "animate",
                path.to_str().unwrap(),
                "--model",
                "builtin:humanoid",
                "--out",
                out.to_str().unwrap(),
            ],
            None,
            needles,
        );
    };
    run(
        "goal.json",
        r#"{"goal": [{"frame": "left_hand", "keys": [{"t": 0, "position": [0, 0, 1]}]}]}"#,
        &["goal.json", "unknown field `goal`", "did you mean `goals`?"],
    );
    run(
        "positon.json",
        r#"{"goals": [{"frame": "left_hand", "keys": [{"t": 0, "positon": [0, 0, 1]}]}]}"#,
        &[
            "goals[0].keys[0]",
            "unknown field `positon`",
            "did you mean `position`?",
        ],
    );
    run(
        "timing.json",
        r#"{"goals": [{"frame": "left_hand", "timing": "minimum_jerk", "keys": [{"t": 0}]}]}"#,
        &[
            "goals[0].timing",
            "unknown variant `minimum_jerk`",
            "did you mean `minimum-jerk`?",
        ],
    );
    run(
        "joint.json",
        r#"{"joints": {"left_elbw": [{"t": 0, "value": -0.2}]}}"#,
        &["joints.left_elbw", "no moving joint"],
    );
    run(
        "value.json",
        r#"{"joints": {"left_elbow": [{"t": 0, "vlaue": -0.2}]}}"#,
        &["joints.left_elbow: [0]", "did you mean `value`?"],
    );
    run(
        "seed.json",
        r#"{"seed": {"left_elbw": 0}, "joints": {"left_elbow": [{"t": 0, "value": -0.2}]}}"#,
        &["seed", "did you mean `left_elbow`?"],
    );
    run(
        "broken.json",
        "{\"goals\": [",
        &["broken.json", "invalid JSON", "line 1"],
    );
}

#[test]
fn ik_refuses_q_and_names_the_flag_of_a_bad_target() {
    let target = r#"{"translation": [0.4, 0.1, 0.5]}"#;
    let base = ["ik", "builtin:arm6", "--frame", "tool0", "--position-only"];
    let with = |extra: &[&'static str]| {
        let mut a: Vec<&str> = base.to_vec();
        a.extend_from_slice(extra);
        a
    };
    // --q is not an ik option (the start is --seed).
    fails_with(&with(&["--target", target, "--q", "{}"]), None, &["--q"]);
    fails_with(
        &with(&[
            "--target",
            r#"{"translation": [0.4, 0.1, 0.5], "rotaton": []}"#,
        ]),
        None,
        &[
            "--target: unknown field `rotaton`",
            "did you mean `rotation`?",
        ],
    );
    fails_with(&with(&["--target", "5"]), None, &["--target", "a pose"]);
    fails_with(
        &["ik", "builtin:arm6", "--frame", "tool0", "--target", target],
        None,
        &["--target", "missing field `rotation`", "--position-only"],
    );
    // A seed outside the limits cannot be honoured: the solver starts within them.
    fails_with(
        &with(&["--target", target, "--seed", r#"{"elbow_joint": 9}"#]),
        None,
        &["--seed", "`elbow_joint` = 9 is outside its limits"],
    );
    fails_with(
        &with(&["--target", target, "--seed", r#"{"elbow_jont": 1}"#]),
        None,
        &["--seed", "did you mean `elbow_joint`?"],
    );
    // Batch lines: typed, each error on its line.
    let o = kinetree(
        &with(&["--batch", "-"]),
        Some(&format!(
            "{{\"id\": 1, \"taget\": {target}}}\n{{\"id\": 2, \"target\": {target}, \"seed\": {{\"elbow_joint\": 9}}}}\n{{\"id\": 3, \"target\": {target}, \"secondary_target\": {target}}}\n"
        )),
    );
    assert_eq!(o.status.code(), Some(1));
    let lines: Vec<Value> = stdout(&o)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 3);
    assert!(
        lines[0]["error"]
            .as_str()
            .unwrap()
            .contains("did you mean `target`?"),
        "{}",
        lines[0]
    );
    assert!(
        lines[1]["error"]
            .as_str()
            .unwrap()
            .contains("seed: `elbow_joint` = 9"),
        "{}",
        lines[1]
    );
    assert!(
        lines[2]["error"]
            .as_str()
            .unwrap()
            .contains("needs --secondary"),
        "{}",
        lines[2]
    );
    let err = stderr(&o);
    assert!(
        err.contains("line 1:") && err.contains("line 2:") && err.contains("line 3:"),
        "{err}"
    );
}

#[test]
fn values_outside_the_limits_are_warnings_in_fk_jacobian_and_dynamics() {
    let arm = arm();
    let q = r#"{"shoulder_pitch": 2.5, "extend": 0.05}"#;
    let needle = "warning: --q: `shoulder_pitch` = 2.5 is outside its limits [-1.8, 1.8]";
    for args in [
        vec!["fk", arm.as_str(), "--q", q],
        vec!["jacobian", arm.as_str(), "--frame", "tool_tip", "--q", q],
        vec!["dynamics", arm.as_str(), "--q", q],
    ] {
        let o = warns(&args, None, &[needle]);
        assert!(!stderr(&o).contains("`extend`"), "within its limits");
        // The answer is computed all the same, and has no warnings field.
        let v: Value = serde_json::from_str(&stdout(&o)).unwrap();
        assert!(v.get("warnings").is_none(), "{v}");
    }
    // In a batch, the warning names the line and is in the answer too.
    let o = kinetree(
        &["fk", arm.as_str(), "--batch", "-"],
        Some("{\"id\": 1, \"q\": {}}\n{\"id\": 2, \"q\": {\"camera_tilt\": -1.0}}\n"),
    );
    assert!(o.status.success());
    assert!(
        stderr(&o).contains("-: line 2: `camera_tilt` = -1 is outside its limits [-0.9, 1.2]"),
        "{}",
        stderr(&o)
    );
    let lines: Vec<Value> = stdout(&o)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert!(lines[0].get("warnings").is_none());
    assert_eq!(lines[1]["warnings"].as_array().unwrap().len(), 1);
    // Misspelt joints and fields are errors with the name meant.
    fails_with(
        &["fk", arm.as_str(), "--q", r#"{"elbw": 0.3}"#],
        None,
        &["--q", "`elbw`", "did you mean `elbow`?"],
    );
    let o = kinetree(
        &["dynamics", arm.as_str(), "--batch", "-"],
        Some("{\"id\": 1, \"q\": {}, \"taus\": {}}\n"),
    );
    assert_eq!(o.status.code(), Some(1));
    assert!(stdout(&o).contains("did you mean `tau`?"), "{}", stdout(&o));
    let o = kinetree(&["fk", arm.as_str(), "--batch", "-"], Some("[1, 2]\n"));
    assert!(
        stdout(&o).contains("expected a JSON object"),
        "{}",
        stdout(&o)
    );
}

#[test]
fn simulate_refuses_flags_that_would_do_nothing_and_warns_of_a_start_outside_limits() {
    let arm = arm();
    fn sim<'a>(arm: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
        let mut a = vec!["simulate", arm, "--duration", "0.01", "--dt", "0.001"];
        a.extend_from_slice(extra);
        a
    }
    let simulate = |extra: &[&'static str]| sim(&arm, extra);
    fails_with(
        &simulate(&["--friction", "0.3"]),
        None,
        &["--friction", "with contacts only"],
    );
    fails_with(
        &simulate(&["--drop", "0.1"]),
        None,
        &["--drop", "with contacts only"],
    );
    fails_with(
        &simulate(&["--omega", "3"]),
        None,
        &["--omega", "--controller pd"],
    );
    fails_with(
        &simulate(&["--target", "{}"]),
        None,
        &["--target", "--controller pd"],
    );
    fails_with(
        &simulate(&["--torques", "t.jsonl"]),
        None,
        &["--torques", "--controller torques"],
    );
    // One simulator: controllers drive the joints with contacts too, and
    // RK4, which cannot take impulses, is refused there by name.
    warns(
        &simulate(&["--ground", "--controller", "pd", "--target", "{}"]),
        None,
        &[],
    );
    fails_with(
        &simulate(&["--ground", "--integrator", "rk4"]),
        None,
        &["contacts need the semi-implicit Euler integrator", "Rk4"],
    );
    // Defaults are not "given": a plain run passes.
    warns(&simulate(&[]), None, &[]);
    warns(
        &simulate(&["--q0", r#"{"extend": 0.3}"#]),
        None,
        &[
            "warning:",
            "the start has `extend` = 0.3 is outside its limits",
        ],
    );
    // Motion and torque lines are typed too.
    fails_with(
        &["inverse-dynamics", arm.as_str()],
        Some("{\"t\": 0, \"qq\": {}}\n"),
        &["line 1", "unknown field `qq`", "did you mean `q`?"],
    );
}

#[test]
fn sample_refuses_flags_of_the_other_format() {
    let data = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/data");
    let tube = data.join("gltf/tube.gltf");
    let walk = data.join("bvh/walk.bvh");
    let (tube, walk) = (tube.to_str().unwrap(), walk.to_str().unwrap());
    fails_with(
        &["sample", tube, "--interp", "cubic"],
        None,
        &["--interp", "samplers"],
    );
    fails_with(&["sample", tube, "--frames", "0"], None, &["--frames"]);
    fails_with(
        &["sample", walk, "--animation", "bend"],
        None,
        &["--animation", "one motion"],
    );
    warns(
        &["sample", tube, "--animation", "bend", "--times", "0.5"],
        None,
        &[],
    );
    warns(
        &["sample", walk, "--frames", "0", "--interp", "cubic"],
        None,
        &[],
    );
}

#[test]
fn help_texts_name_every_model_format() {
    for command in [
        "info", "fk", "jacobian", "dynamics", "simulate", "ik", "render", "bench", "animate",
    ] {
        let o = kinetree(&[command, "--help"], None);
        let help = stdout(&o);
        for format in ["URDF", "MJCF", "BVH", "glTF", "builtin:NAME"] {
            assert!(
                help.contains(format),
                "{command} --help lacks {format}: {help}"
            );
        }
    }
    let o = kinetree(&["convert", "--help"], None);
    let help = stdout(&o);
    assert!(
        help.contains("OUT.glb") && help.contains("IN.gltf"),
        "{help}"
    );
}
