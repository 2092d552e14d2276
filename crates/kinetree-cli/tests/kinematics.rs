//! `kinetree fk` and `jacobian`: batches against the reference values, reference
//! axes, mimics, and bad inputs answered by clear errors.

#![allow(clippy::unwrap_used)]

mod common;

use common::{corpus, fails_with, kinetree, stderr, stdout};
use serde_json::Value;

fn max_pose_error(got: &Value, expected: &Value) -> f64 {
    let mut e: f64 = 0.0;
    for k in 0..3 {
        e = e.max(
            (got["translation"][k].as_f64().unwrap()
                - expected["translation"][k].as_f64().unwrap())
            .abs(),
        );
        for c in 0..3 {
            e = e.max(
                (got["rotation"][k][c].as_f64().unwrap()
                    - expected["rotation"][k][c].as_f64().unwrap())
                .abs(),
            );
        }
    }
    e
}

#[test]
fn fk_and_jacobian_batches_match_the_reference() {
    let Some(c) = corpus() else { return };
    for (robot, reference, floating) in [
        ("ur5_robot", "ur5_robot.json", false),
        ("human", "human.free-flyer.json", true),
        ("panda", "panda.json", false),
    ] {
        let r: Value = serde_json::from_str(
            &std::fs::read_to_string(c.join("reference").join(reference)).unwrap(),
        )
        .unwrap();
        let samples = r["samples"].as_array().unwrap();
        let batch: String = samples
            .iter()
            .enumerate()
            .map(|(i, s)| format!("{}\n", serde_json::json!({"id": i, "q": s["q"]})))
            .collect();
        let urdf = c.join("urdf").join(format!("{robot}.urdf"));
        let mut args = vec!["fk", urdf.to_str().unwrap(), "--batch", "-"];
        if floating {
            args.push("--floating-base");
        }
        let o = kinetree(&args, Some(&batch));
        assert!(o.status.success(), "{}", stderr(&o));
        let lines: Vec<Value> = stdout(&o)
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect();
        assert_eq!(lines.len(), samples.len());
        for (i, (line, s)) in lines.iter().zip(samples).enumerate() {
            assert_eq!(line["id"], i);
            let frames = s["frames"].as_object().unwrap();
            assert_eq!(line["frames"].as_object().unwrap().len(), frames.len());
            for (link, pose) in frames {
                let e = max_pose_error(&line["frames"][link], pose);
                assert!(e < 1e-9, "{robot} sample {i} {link}: {e}");
            }
        }
        let Some(jacs) = samples[0].get("jacobians").and_then(Value::as_object) else {
            continue;
        };
        for (link, _) in jacs {
            let mut args = vec![
                "jacobian",
                urdf.to_str().unwrap(),
                "--frame",
                link,
                "--batch",
                "-",
            ];
            if floating {
                args.push("--floating-base");
            }
            let o = kinetree(&args, Some(&batch));
            assert!(o.status.success(), "{}", stderr(&o));
            for (line, s) in stdout(&o).lines().zip(samples) {
                let v: Value = serde_json::from_str(line).unwrap();
                assert_eq!(v["columns"], r["v_labels"]);
                let expected = &s["jacobians"][link];
                for row in 0..6 {
                    for col in 0..r["nv"].as_u64().unwrap() as usize {
                        let d = (v["jacobian"][row][col].as_f64().unwrap()
                            - expected[row][col].as_f64().unwrap())
                        .abs();
                        assert!(d < 1e-9, "{robot} {link} [{row}][{col}]: {d}");
                    }
                }
            }
        }
    }
}

#[test]
fn single_q_and_reference_axes() {
    let o = kinetree(
        &[
            "fk",
            "builtin:planar2",
            "--q",
            r#"{"joint1": 0, "joint2": 1.5707963267948966}"#,
        ],
        None,
    );
    let v: Value = serde_json::from_str(&stdout(&o)).unwrap();
    let tip = &v["frames"]["tip"]["translation"];
    assert!(
        (tip[0].as_f64().unwrap() - 1.0).abs() < 1e-12
            && (tip[1].as_f64().unwrap() - 1.0).abs() < 1e-12
    );
    // At q = 0 the tip is at (2, 0): world and local-world-aligned differ by the arm.
    let lwa = kinetree(&["jacobian", "builtin:planar2", "--frame", "tip"], None);
    let world = kinetree(
        &[
            "jacobian",
            "builtin:planar2",
            "--frame",
            "tip",
            "--reference",
            "world",
        ],
        None,
    );
    let (a, b): (Value, Value) = (
        serde_json::from_str(&stdout(&lwa)).unwrap(),
        serde_json::from_str(&stdout(&world)).unwrap(),
    );
    assert_eq!(a["jacobian"][1], serde_json::json!([2.0, 1.0]));
    assert_eq!(b["jacobian"][1], serde_json::json!([0.0, -1.0]));
    assert_eq!(a["columns"], serde_json::json!(["joint1", "joint2"]));
}

#[test]
fn mimic_values_are_checked() {
    let Some(c) = corpus() else { return };
    let panda = c.join("urdf/panda.urdf");
    let p = panda.to_str().unwrap();
    let ok = kinetree(
        &[
            "fk",
            p,
            "--q",
            r#"{"panda_finger_joint1": 0.02, "panda_finger_joint2": 0.02}"#,
        ],
        None,
    );
    assert!(ok.status.success(), "{}", stderr(&ok));
    fails_with(
        &[
            "fk",
            p,
            "--q",
            r#"{"panda_finger_joint1": 0.02, "panda_finger_joint2": 0.03}"#,
        ],
        None,
        &["panda_finger_joint2", "mimic"],
    );
}

#[test]
fn bad_inputs_get_clear_errors() {
    let dir = std::env::temp_dir().join(format!("kinetree-cli-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.urdf");
    std::fs::write(&bad, "<robot name=\"r\">\n  <link name=\"a\"/>\n  <joint name=\"j\" type=\"revolute\">\n    <parent link=\"a\"/><child link=\"ghost\"/>\n  </joint>\n</robot>\n").unwrap();
    let b = bad.to_str().unwrap();
    fails_with(
        &["info", b],
        None,
        &["bad.urdf", "line 3", "child link `ghost`"],
    );
    let trunc = dir.join("trunc.urdf");
    std::fs::write(
        &trunc,
        "<robot name=\"r\">\n  <link name=\"a\"/>\n  <joint name=",
    )
    .unwrap();
    fails_with(
        &["fk", trunc.to_str().unwrap()],
        None,
        &["trunc.urdf", "line 3", "malformed XML"],
    );
    let bin = dir.join("binary.urdf");
    std::fs::write(&bin, [0xff, 0xfe, 0x00, 0x41]).unwrap();
    fails_with(
        &["info", bin.to_str().unwrap()],
        None,
        &["binary.urdf", "UTF-8"],
    );
    fails_with(
        &["info", "/no/such/file.urdf"],
        None,
        &["/no/such/file.urdf", "cannot read"],
    );
    fails_with(&["info", "model.obj"], None, &["model.obj"]);
    fails_with(
        &["info", "builtin:nothing"],
        None,
        &["builtin:nothing", "builtin:planar2"],
    );
    fails_with(
        &["fk", "builtin:planar2", "--q", r#"{"elbow": 1}"#],
        None,
        &["elbow", "does not have"],
    );
    fails_with(
        &["fk", "builtin:planar2", "--q", r#"{"joint1": [1, 2]}"#],
        None,
        &["joint1", "single number"],
    );
    fails_with(
        &["fk", "builtin:planar2", "--q", r#"{"joint1": "x"}"#],
        None,
        &["joint1", "expected a number"],
    );
    fails_with(
        &["fk", "builtin:planar2", "--q", r#"{"joint1": 1e999}"#],
        None,
        &["--q", "not JSON"],
    );
    fails_with(
        &["fk", "builtin:planar2", "--q", "[1, 2]"],
        None,
        &["object keyed by joint name"],
    );
    fails_with(
        &["fk", "builtin:planar2", "--q", "{"],
        None,
        &["--q", "not JSON"],
    );
    fails_with(
        &[
            "fk",
            "builtin:humanoid",
            "--q",
            r#"{"root_joint": [0, 0, 0, 0, 0, 0, 0]}"#,
        ],
        None,
        &["root_joint", "norm 0"],
    );
    fails_with(
        &[
            "fk",
            "builtin:humanoid",
            "--q",
            r#"{"root_joint": [0, 0, 0, 1]}"#,
        ],
        None,
        &["root_joint", "expected 7 values"],
    );
    fails_with(
        &["jacobian", "builtin:planar2", "--frame", "hand"],
        None,
        &["hand", "tip"],
    );
    fails_with(
        &[
            "jacobian",
            "builtin:planar2",
            "--frame",
            "tip",
            "--reference",
            "sideways",
        ],
        None,
        &["sideways"],
    );
    fails_with(
        &["fk", "builtin:planar2", "--batch", "/no/such.jsonl"],
        None,
        &["/no/such.jsonl"],
    );
    fails_with(&["bench", "builtin:planar2", "--iters", "0"], None, &["0"]);
    fails_with(&["frobnicate"], None, &["frobnicate"]);
    // A batch with good and bad lines: every line answered, bad ones named by line.
    let o = kinetree(
        &["fk", "builtin:planar2", "--batch", "-"],
        Some("{\"id\": 1, \"q\": {}}\nnot json\n\n{\"id\": 3, \"q\": {\"x\": 0}}\n{\"id\": 4, \"q\": {\"joint1\": 0.5}}\n"),
    );
    assert_eq!(o.status.code(), Some(1));
    let out: Vec<Value> = stdout(&o)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(out.len(), 4);
    assert!(out[0]["frames"].is_object() && out[3]["frames"].is_object());
    assert!(out[1]["error"].is_string() && out[2]["error"].is_string());
    assert_eq!(out[2]["id"], 3);
    let err = stderr(&o);
    assert!(err.contains("line 2") && err.contains("line 4"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}
