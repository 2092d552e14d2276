//! End-to-end runs of the `kinetree` binary: outputs against the corpus's
//! reference values, and every kind of bad input answered by a clear error.

#![allow(clippy::unwrap_used)]

mod common;

use std::io::Write;
use std::path::PathBuf;
use std::process::{Command, Stdio};

use common::{fails_with, kinetree, stderr, stdout};
use serde_json::Value;

fn corpus() -> Option<PathBuf> {
    kinetree_testkit::corpus()
}

/// A time budget (ms) for IK runs whose answers are asserted: they are bounded
/// by `--max-restarts`, never by the clock of a loaded machine.
const GENEROUS_MS: &str = "60000";

#[test]
fn info_on_builtins_text_and_json() {
    for name in ["planar2", "arm6", "humanoid"] {
        let o = kinetree(&["info", &format!("builtin:{name}")], None);
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(stdout(&o).contains("nq "));
    }
    let o = kinetree(&["info", "builtin:planar2", "--json"], None);
    let v: Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v["nq"], 2);
    assert_eq!(v["nv"], 2);
    assert_eq!(v["dof"], 2);
    assert_eq!(v["total_mass"], 2.0);
    assert_eq!(v["joints"][1]["parent_joint"], "joint1");
    assert_eq!(v["joints"][0]["parent_link"], "base");
    assert_eq!(v["joints"][0]["child_link"], "link1");
    let o = kinetree(
        &["info", "builtin:planar2", "--floating-base", "--json"],
        None,
    );
    let v: Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!((v["nq"].as_u64(), v["nv"].as_u64()), (Some(9), Some(8)));
}

#[test]
fn info_on_a_urdf_reports_mimic_and_limits() {
    let Some(c) = corpus() else { return };
    let panda = c.join("urdf/panda.urdf");
    let o = kinetree(&["info", panda.to_str().unwrap(), "--json"], None);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v["nq"], 9);
    assert_eq!(v["dof"], 8);
    let finger = v["joints"]
        .as_array()
        .unwrap()
        .iter()
        .find(|j| j["name"] == "panda_finger_joint2")
        .unwrap();
    assert_eq!(finger["mimic"]["joint"], "panda_finger_joint1");
    assert_eq!(finger["upper"][0], 0.04);
    assert!((v["total_mass"].as_f64().unwrap() - 16.822132).abs() < 1e-9);
}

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

#[test]
fn bench_prints_one_line_per_algorithm() {
    let o = kinetree(&["bench", "builtin:arm6", "--iters", "20"], None);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    for name in [
        "fk_joints",
        "fk_frames",
        "jacobian_all",
        "frame_jacobian",
        "com",
    ] {
        let line = out
            .lines()
            .find(|l| l.starts_with(&format!("{name} ")))
            .unwrap_or_else(|| panic!("no {name} in {out}"));
        let ns: f64 = line.split_whitespace().nth(1).unwrap().parse().unwrap();
        assert!(ns > 0.0 && ns < 1e7, "{line}");
    }
}

#[test]
fn dynamics_batch_matches_the_reference() {
    let Some(c) = corpus() else { return };
    for (robot, reference, floating) in [
        ("ur5_robot", "ur5_robot.json", false),
        ("solo12", "solo12.free-flyer.json", true),
    ] {
        let r: Value = serde_json::from_str(
            &std::fs::read_to_string(c.join("reference").join(reference)).unwrap(),
        )
        .unwrap();
        let samples = r["samples"].as_array().unwrap();
        let batch: String = samples
            .iter()
            .enumerate()
            .map(|(i, s)| format!("{}\n", serde_json::json!({"id": i, "q": s["q"], "v": s["v"], "a": s["a"], "tau": s["tau"]})))
            .collect();
        let urdf = c.join("urdf").join(format!("{robot}.urdf"));
        let mut args = vec!["dynamics", urdf.to_str().unwrap(), "--batch", "-"];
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
        let close = |g: &Value, w: &Value, what: &str| {
            let (g, w) = (g.as_f64().unwrap(), w.as_f64().unwrap());
            assert!(
                (g - w).abs() / w.abs().max(1.0) < 1e-9,
                "{robot} {what}: {g} vs {w}"
            );
        };
        for (line, s) in lines.iter().zip(samples) {
            assert_eq!(line["columns"], r["v_labels"]);
            for key in ["rnea", "gravity_torque", "nonlinear_effects", "aba"] {
                for (joint, want) in s[key].as_object().unwrap() {
                    let got = &line[key][joint];
                    match want {
                        Value::Array(ws) => ws
                            .iter()
                            .enumerate()
                            .for_each(|(k, w)| close(&got[k], w, key)),
                        w => close(got, w, key),
                    }
                }
            }
            for (rr, row) in s["mass_matrix"].as_array().unwrap().iter().enumerate() {
                for (cc, w) in row.as_array().unwrap().iter().enumerate() {
                    close(&line["mass_matrix"][rr][cc], w, "mass_matrix");
                }
            }
            for k in 0..3 {
                close(
                    &line["center_of_mass"][k],
                    &s["center_of_mass"][k],
                    "center_of_mass",
                );
            }
            close(
                &line["kinetic_energy"],
                &s["kinetic_energy"],
                "kinetic_energy",
            );
        }
    }
}

#[test]
fn simulate_and_inverse_dynamics_commands() {
    let dir = std::env::temp_dir().join(format!("kinetree-cli-sim-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("traj.jsonl");
    let o = kinetree(
        &[
            "simulate",
            "builtin:arm6",
            "--duration",
            "0.5",
            "--dt",
            "0.001",
            "--every",
            "100",
            "--out",
            out.to_str().unwrap(),
        ],
        None,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let lines: Vec<Value> = std::fs::read_to_string(&out)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 6);
    assert_eq!(lines[5]["t"], 0.5);
    // The passive arm falls: its potential energy drops.
    assert!(
        lines[5]["potential_energy"].as_f64().unwrap()
            < lines[0]["potential_energy"].as_f64().unwrap() - 1.0
    );
    // Gravity compensation holds it.
    let o = kinetree(
        &[
            "simulate",
            "builtin:arm6",
            "--duration",
            "0.2",
            "--dt",
            "0.001",
            "--controller",
            "gravity-compensation",
            "--every",
            "200",
        ],
        None,
    );
    let last: Value = serde_json::from_str(stdout(&o).lines().last().unwrap()).unwrap();
    assert!(last["q"]["elbow_joint"].as_f64().unwrap().abs() < 1e-9);
    // A torque schedule.
    let sched = dir.join("tau.jsonl");
    std::fs::write(
        &sched,
        "{\"t\": 0, \"tau\": {\"joint1\": 1.0}}\n{\"t\": 1, \"tau\": {\"joint1\": 1.0}}\n",
    )
    .unwrap();
    let o = kinetree(
        &[
            "simulate",
            "builtin:planar2",
            "--duration",
            "1",
            "--dt",
            "0.001",
            "--controller",
            "torques",
            "--torques",
            sched.to_str().unwrap(),
            "--every",
            "1000",
        ],
        None,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let last: Value = serde_json::from_str(stdout(&o).lines().last().unwrap()).unwrap();
    assert!(last["v"]["joint1"].as_f64().unwrap() > 0.1);
    // Inverse dynamics along the simulated motion gives back the torque.
    let traj = kinetree(
        &[
            "simulate",
            "builtin:planar2",
            "--duration",
            "0.2",
            "--dt",
            "0.001",
            "--controller",
            "torques",
            "--torques",
            sched.to_str().unwrap(),
            "--no-damping",
            "--no-friction",
        ],
        None,
    );
    let o = kinetree(
        &["inverse-dynamics", "builtin:planar2"],
        Some(&stdout(&traj)),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let mid: Value = serde_json::from_str(stdout(&o).lines().nth(100).unwrap()).unwrap();
    assert!(
        (mid["tau"]["joint1"].as_f64().unwrap() - 1.0).abs() < 1e-3,
        "{mid}"
    );
    assert!(mid["tau"]["joint2"].as_f64().unwrap().abs() < 1e-3, "{mid}");
    // Errors.
    let massless = dir.join("massless.urdf");
    std::fs::write(&massless, "<robot name=\"m\"><link name=\"a\"/><link name=\"b\"/><joint name=\"j\" type=\"continuous\"><parent link=\"a\"/><child link=\"b\"/></joint></robot>").unwrap();
    fails_with(
        &[
            "simulate",
            massless.to_str().unwrap(),
            "--duration",
            "1",
            "--dt",
            "0.01",
        ],
        None,
        &["singular", "no mass"],
    );
    let o = kinetree(&["dynamics", massless.to_str().unwrap()], None);
    assert!(!o.status.success() && stderr(&o).contains("no mass"));
    fails_with(
        &[
            "simulate",
            "builtin:planar2",
            "--duration",
            "1",
            "--dt",
            "0",
        ],
        None,
        &["--dt"],
    );
    fails_with(
        &[
            "simulate",
            "builtin:planar2",
            "--duration",
            "-1",
            "--dt",
            "0.1",
        ],
        None,
        &["--duration"],
    );
    fails_with(
        &[
            "simulate",
            "builtin:planar2",
            "--duration",
            "1",
            "--dt",
            "0.1",
            "--controller",
            "pd",
        ],
        None,
        &["--target"],
    );
    fails_with(
        &[
            "simulate",
            "builtin:planar2",
            "--duration",
            "1",
            "--dt",
            "0.1",
            "--controller",
            "torques",
        ],
        None,
        &["--torques"],
    );
    fails_with(
        &["inverse-dynamics", "builtin:planar2"],
        Some("{\"t\": 0, \"q\": {}}\n"),
        &["at least 3"],
    );
    fails_with(
        &["inverse-dynamics", "builtin:planar2"],
        Some("{\"q\": {}}\n"),
        &["line 1", "missing field `t`"],
    );
    std::fs::remove_dir_all(&dir).ok();
}

fn fk_pose(model: &str, frame: &str, q: &str) -> Value {
    let o = kinetree(&["fk", model, "--q", q], None);
    let v: Value = serde_json::from_str(&stdout(&o)).unwrap();
    v["frames"][frame].clone()
}

#[test]
fn ik_single_batch_and_errors() {
    let target = fk_pose(
        "builtin:arm6",
        "tool0",
        r#"{"shoulder_pan_joint": 0.4, "shoulder_lift_joint": -1.0, "elbow_joint": 1.2, "wrist_1_joint": -0.5, "wrist_2_joint": 0.8, "wrist_3_joint": 0.3}"#,
    );
    let t = target.to_string();
    let o = kinetree(
        &[
            "ik",
            "builtin:arm6",
            "--frame",
            "tool0",
            "--target",
            &t,
            "--max-time-ms",
            GENEROUS_MS,
            "--max-restarts",
            "200",
        ],
        None,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let r: Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(r["converged"], true);
    assert_eq!(r["status"], "converged");
    assert!(
        r["position_error"].as_f64().unwrap() <= 1e-5
            && r["rotation_error"].as_f64().unwrap() <= 1e-5
    );
    assert!(r["q"]["elbow_joint"].is_number() && r["time_us"].as_f64().unwrap() > 0.0);
    // The answer checks out by FK.
    let back = fk_pose("builtin:arm6", "tool0", &r["q"].to_string());
    for k in 0..3 {
        assert!(
            (back["translation"][k].as_f64().unwrap() - target["translation"][k].as_f64().unwrap())
                .abs()
                < 1e-5
        );
    }
    // Each solver by name, position-only ones included.
    for solver in ["lm", "dls", "adaptive-dls", "sdls", "pinv", "ccd", "fabrik"] {
        let o = kinetree(
            &[
                "ik",
                "builtin:arm6",
                "--frame",
                "tool0",
                "--target",
                &t,
                "--solver",
                solver,
                "--max-time-ms",
                GENEROUS_MS,
                "--max-restarts",
                "2000",
            ],
            None,
        );
        assert!(o.status.success(), "{solver}: {}", stderr(&o));
    }
    // Batch: good, unreachable, invalid (not a rotation), with its own seed.
    let far = r#"{"translation": [5, 0, 0], "rotation": [[1,0,0],[0,1,0],[0,0,1]]}"#;
    let skew = r#"{"translation": [0.3, 0, 0.3], "rotation": [[2,0,0],[0,1,0],[0,0,1]]}"#;
    let batch = format!(
        "{{\"id\": \"a\", \"target\": {t}}}\n{{\"id\": \"b\", \"target\": {far}}}\n{{\"id\": \"c\", \"target\": {skew}}}\n{{\"id\": \"d\", \"target\": {t}, \"seed\": {{\"elbow_joint\": 1.0}}}}\n"
    );
    let o = kinetree(
        &[
            "ik",
            "builtin:arm6",
            "--frame",
            "tool0",
            "--batch",
            "-",
            "--max-time-ms",
            GENEROUS_MS,
            "--max-restarts",
            "200",
        ],
        Some(&batch),
    );
    assert_eq!(
        o.status.code(),
        Some(1),
        "an invalid line makes the exit code 1"
    );
    let lines: Vec<Value> = stdout(&o)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 4);
    assert_eq!(lines[0]["id"], "a");
    assert_eq!(lines[0]["converged"], true);
    assert_eq!(lines[1]["converged"], false);
    assert_eq!(lines[1]["status"], "unreachable");
    assert!(lines[1]["position_error"].as_f64().unwrap().is_finite());
    assert!(lines[2]["error"].as_str().unwrap().contains("rotation"));
    assert_eq!(lines[3]["converged"], true);
    // Unknown frame: an error before any solving.
    fails_with(
        &["ik", "builtin:arm6", "--frame", "hand", "--target", &t],
        None,
        &["hand", "tool0"],
    );
    fails_with(
        &["ik", "builtin:arm6", "--frame", "tool0"],
        None,
        &["--target"],
    );
    fails_with(
        &[
            "ik",
            "builtin:arm6",
            "--frame",
            "tool0",
            "--target",
            &t,
            "--solver",
            "magic",
        ],
        None,
        &["magic"],
    );
    fails_with(
        &[
            "ik",
            "builtin:arm6",
            "--frame",
            "tool0",
            "--target",
            &t,
            "--tolerance=-1",
        ],
        None,
        &["--tolerance"],
    );
}

#[test]
fn ik_on_corpus_targets_with_a_base() {
    let Some(c) = corpus() else { return };
    // The corpus lines also hold the joint values they came from (`q_true`),
    // which an ik line does not take: only the target is sent.
    let targets: String = std::fs::read_to_string(c.join("ik/ur5_robot.jsonl"))
        .unwrap()
        .lines()
        .take(40)
        .map(|l| {
            let v: Value = serde_json::from_str(l).unwrap();
            format!(
                "{}\n",
                serde_json::json!({"id": v["id"], "target": v["target"], "seed": v["seed"]})
            )
        })
        .collect();
    let urdf = c.join("urdf/ur5_robot.urdf");
    let o = kinetree(
        &[
            "ik",
            urdf.to_str().unwrap(),
            "--frame",
            "tool0",
            "--base",
            "base_link",
            "--batch",
            "-",
            "--max-time-ms",
            GENEROUS_MS,
            "--max-restarts",
            "200",
        ],
        Some(&targets),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let lines: Vec<Value> = stdout(&o)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 40);
    assert!(lines.iter().all(|l| l["converged"] == true));
}

#[test]
fn ik_with_a_secondary_goal() {
    let args = |solver: &str| {
        vec![
            "ik".to_string(),
            "builtin:chain10".into(),
            "--frame".into(),
            "tip".into(),
            "--target".into(),
            r#"{"translation": [0.5, 0.3, 0.2]}"#.into(),
            "--position-only".into(),
            "--secondary".into(),
            "l5".into(),
            "--secondary-target".into(),
            r#"{"translation": [0.3, 0.2, 0.0]}"#.into(),
            "--solver".into(),
            solver.into(),
            "--max-time-ms".into(),
            GENEROUS_MS.into(),
            "--max-restarts".into(),
            "200".into(),
        ]
    };
    let a = args("lm");
    let o = kinetree(&a.iter().map(String::as_str).collect::<Vec<_>>(), None);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v["converged"], true);
    assert!(v["position_error"].as_f64().unwrap() <= 1e-5);
    // Reachable together: l5 0.36 m from the root, the tip 0.30 m from l5.
    assert!(
        v["secondary_position_error"].as_f64().unwrap() <= 1e-5,
        "{v}"
    );
    let a = args("ccd");
    let o = kinetree(&a.iter().map(String::as_str).collect::<Vec<_>>(), None);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("--secondary needs a numerical solver"),
        "{}",
        stderr(&o)
    );
}

/// The TRAC-IK protocol's goal, success ≥ 99.9 % on every corpus arm, on all
/// 2000 targets each (checked by FK inside `ik-bench`; timing is BENCHMARKS.md's).
#[test]
fn ik_bench_solves_the_corpus_arms() {
    let Some(c) = corpus() else { return };
    // Mean iterations with uniform random restarts were 19.8, 20.0 and 11.8;
    // restarts from the pool bring them to 14.4, 17.1 and 9.0.
    for (arm, most_iterations) in [
        ("panda", 16.0),
        ("ur5_robot", 18.5),
        ("talos_reduced", 10.5),
    ] {
        let meta = c.join(format!("ik/{arm}.meta.json"));
        // A budget of restarts, not of time: the rate must not depend on the load.
        let o = kinetree(
            &[
                "ik-bench",
                meta.to_str().unwrap(),
                "--max-time-ms",
                GENEROUS_MS,
                "--max-restarts",
                "200",
            ],
            None,
        );
        assert!(o.status.success(), "{}", stderr(&o));
        let v: Value = serde_json::from_str(stdout(&o).trim()).unwrap();
        assert_eq!(v["targets"], 2000, "{arm}");
        let rate = v["success_rate"].as_f64().unwrap();
        assert!(rate >= 0.999, "{arm}: {rate}");
        let iterations = v["mean_iterations"].as_f64().unwrap();
        assert!(iterations < most_iterations, "{arm}: {iterations}");
    }
}

#[test]
fn workspace_and_manipulability_commands() {
    let o = kinetree(
        &[
            "workspace",
            "builtin:planar2",
            "--frame",
            "tip",
            "--samples",
            "200000",
            "--json",
        ],
        None,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let v: Value = serde_json::from_str(&stdout(&o)).unwrap();
    let area = v["area"].as_f64().unwrap();
    assert!(
        (area - 4.0 * std::f64::consts::PI).abs() / (4.0 * std::f64::consts::PI) < 0.03,
        "{area}"
    );
    assert!((v["reach"].as_f64().unwrap() - 2.0).abs() < 0.01);
    assert_eq!(v["samples"], 200000);
    assert!(v["bounds"]["min"].is_array() && v.get("volume").is_none());
    let o = kinetree(
        &[
            "workspace",
            "builtin:arm6",
            "--frame",
            "tool0",
            "--samples",
            "20000",
            "--voxel",
            "0.1",
            "--json",
        ],
        None,
    );
    let v: Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert!(v["volume"].as_f64().unwrap() > 0.1 && v.get("area").is_none());
    let dir = std::env::temp_dir().join(format!("kinetree-ws-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let ply = dir.join("points.ply");
    let o = kinetree(
        &[
            "workspace",
            "builtin:arm6",
            "--frame",
            "tool0",
            "--samples",
            "1000",
            "--out",
            ply.to_str().unwrap(),
        ],
        None,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&ply).unwrap();
    assert!(text.starts_with("ply") && text.lines().count() == 1000 + 7);
    fails_with(
        &[
            "workspace",
            "builtin:arm6",
            "--frame",
            "tool0",
            "--out",
            dir.join("p.txt").to_str().unwrap(),
        ],
        None,
        &[".ply or .csv"],
    );
    fails_with(
        &[
            "workspace",
            "builtin:arm6",
            "--frame",
            "tool0",
            "--samples",
            "0",
        ],
        None,
        &["--samples"],
    );
    fails_with(
        &[
            "workspace",
            "builtin:arm6",
            "--frame",
            "tool0",
            "--voxel=-1",
        ],
        None,
        &["--voxel"],
    );
    fails_with(
        &["workspace", "builtin:arm6", "--frame", "nowhere"],
        None,
        &["nowhere"],
    );
    let o = kinetree(
        &[
            "manipulability",
            "builtin:planar2",
            "--frame",
            "tip",
            "--q",
            r#"{"joint2": 0.5}"#,
            "--rows",
            "planar-xy",
        ],
        None,
    );
    let v: Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert!((v["manipulability"].as_f64().unwrap() - 0.5f64.sin()).abs() < 1e-12);
    let o = kinetree(
        &[
            "manipulability",
            "builtin:planar2",
            "--frame",
            "tip",
            "--rows",
            "planar-xy",
        ],
        None,
    );
    let v: Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert!(v["condition_number"].is_null() || v["condition_number"].as_f64().unwrap() > 1e10);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bvh_info_sample_convert_and_animate() {
    let Some(c) = corpus() else { return };
    let dir = std::env::temp_dir().join(format!("kinetree-cli-bvh-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = c.join("bvh/stiff_neck.bvh");
    let f = file.to_str().unwrap();
    // info: joints, channels, frames, frame time, duration.
    let o = kinetree(&["info", f, "--json"], None);
    assert!(o.status.success(), "{}", stderr(&o));
    let info: Value = serde_json::from_str(&stdout(&o)).unwrap();
    let reference: Value = serde_json::from_str(
        &std::fs::read_to_string(c.join("bvh-reference/stiff_neck.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(info["bvh"]["frames"], reference["frame_count"]);
    assert_eq!(
        info["bvh"]["joints"].as_array().unwrap().len() as u64,
        reference["joint_count"].as_u64().unwrap()
    );
    let text = stdout(&kinetree(&["info", f], None));
    assert!(
        text.contains("frame time") && text.contains("duration"),
        "{text}"
    );
    // sample at the reference's frames: same positions.
    let frames: Vec<String> = reference["frames"]
        .as_array()
        .unwrap()
        .iter()
        .map(|fr| fr["frame"].to_string())
        .collect();
    let o = kinetree(&["sample", f, "--frames", &frames.join(",")], None);
    assert!(o.status.success(), "{}", stderr(&o));
    let got: Value = serde_json::from_str(&stdout(&o)).unwrap();
    for (g, r) in got["frames"]
        .as_array()
        .unwrap()
        .iter()
        .zip(reference["frames"].as_array().unwrap())
    {
        assert_eq!(g["frame"], r["frame"]);
        for (name, p) in r["joints"].as_object().unwrap() {
            for k in 0..3 {
                let d = (g["joints"][name][k].as_f64().unwrap() - p[k].as_f64().unwrap()).abs();
                assert!(d < 1e-6 * 100.0, "{name}: {d}");
            }
        }
        assert_eq!(
            g["end_sites"].as_object().unwrap().len(),
            r["end_sites"].as_object().unwrap().len()
        );
    }
    // --times with interpolation, between frames.
    let o = kinetree(
        &["sample", f, "--times", "0.05,0.1", "--interp", "cubic"],
        None,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    // convert: rescale and resample, then read back.
    let out = dir.join("half.bvh");
    let o = kinetree(
        &[
            "convert",
            f,
            out.to_str().unwrap(),
            "--fps",
            "15",
            "--scale",
            "0.01",
        ],
        None,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let o = kinetree(&["info", out.to_str().unwrap(), "--json"], None);
    let half: Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert!((half["bvh"]["frame_time"].as_f64().unwrap() - 1.0 / 15.0).abs() < 1e-12);
    // animate: joint keys and a goal on a URDF-free built-in, written as BVH.
    let keys = dir.join("keys.json");
    std::fs::write(
        &keys,
        r#"{"fps": 10, "joints": {"left_elbow": [{"t": 0, "value": -0.2}, {"t": 1, "value": -1.5}]},
            "goals": [{"frame": "right_hand", "kind": "position", "timing": "minimum-jerk",
                       "keys": [{"t": 0, "position": [0.1, -0.3, 1.2]}, {"t": 1, "position": [0.3, -0.2, 1.3]}]}]}"#,
    )
    .unwrap();
    let anim = dir.join("anim.bvh");
    let o = kinetree(
        &[
            "animate",
            keys.to_str().unwrap(),
            "--model",
            "builtin:humanoid",
            "--out",
            anim.to_str().unwrap(),
        ],
        None,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let summary: Value = serde_json::from_str(stdout(&o).trim()).unwrap();
    assert_eq!(summary["frames"], 11);
    assert_eq!(summary["converged"], 11, "{summary}");
    let o = kinetree(&["info", anim.to_str().unwrap(), "--json"], None);
    assert!(o.status.success(), "{}", stderr(&o));
    let a: Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(a["bvh"]["frames"], 11);
    // Bad inputs: errors that name the file and line, never a crash.
    let bad = dir.join("bad.bvh");
    std::fs::write(&bad, "HIERARCHY\nROOT a\n{\n OFFSET 0 0 0\n CHANNELS 3 Xrotation Yrotation Qrotation\n}\nMOTION\nFrames: 0\nFrame Time: 0.1\n").unwrap();
    let b = bad.to_str().unwrap();
    fails_with(
        &["info", b],
        None,
        &[b, "line 5", "unknown channel `Qrotation`"],
    );
    std::fs::write(&bad, [0u8, 159, 146, 150, 1, 2]).unwrap();
    fails_with(&["sample", b], None, &[b, "binary"]);
    std::fs::write(&bad, "").unwrap();
    fails_with(&["sample", b], None, &[b, "empty"]);
    fails_with(
        &["sample", "/nonexistent.bvh"],
        None,
        &["/nonexistent.bvh", "cannot read"],
    );
    fails_with(
        &["sample", f, "--frames", "99999"],
        None,
        &["past the last frame"],
    );
    fails_with(
        &["sample", f, "--times", "nan"],
        None,
        &["not a finite time"],
    );
    fails_with(
        &["convert", f, out.to_str().unwrap(), "--fps=-3"],
        None,
        &["positive frame rate"],
    );
    std::fs::write(&keys, r#"{"joints": {"nope": [{"t": 0, "value": 1}]}}"#).unwrap();
    fails_with(
        &[
            "animate",
            keys.to_str().unwrap(),
            "--model",
            "builtin:humanoid",
            "--out",
            anim.to_str().unwrap(),
        ],
        None,
        &["no moving joint `nope`"],
    );
    std::fs::write(
        &keys,
        r#"{"joints": {"left_elbow": [{"t": 1, "value": 1}, {"t": 0, "value": 0}]}}"#,
    )
    .unwrap();
    fails_with(
        &[
            "animate",
            keys.to_str().unwrap(),
            "--model",
            "builtin:humanoid",
            "--out",
            anim.to_str().unwrap(),
        ],
        None,
        &["strictly increase"],
    );
    std::fs::write(&keys, "{not json").unwrap();
    fails_with(
        &[
            "animate",
            keys.to_str().unwrap(),
            "--model",
            "builtin:humanoid",
            "--out",
            anim.to_str().unwrap(),
        ],
        None,
        &["invalid JSON"],
    );
    // BVH skeletons are models: FK works on them.
    let o = kinetree(&["fk", f], None);
    assert!(o.status.success(), "{}", stderr(&o));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn mjcf_models_work_in_every_command() {
    let Some(c) = corpus() else { return };
    let file = c.join("mjcf/cheetah.xml");
    let f = file.to_str().unwrap();
    let reference: Value = serde_json::from_str(
        &std::fs::read_to_string(c.join("mjcf-reference/cheetah.json")).unwrap(),
    )
    .unwrap();
    let sample = &reference["samples"][0];
    // fk: bodies by name, as MuJoCo places them.
    let q = sample["q"].to_string();
    let o = kinetree(&["fk", f, "--q", &q], None);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("<actuator> is not supported"),
        "warnings name what was left out"
    );
    let got: Value = serde_json::from_str(&stdout(&o)).unwrap();
    for (body, pose) in sample["frames"].as_object().unwrap() {
        for k in 0..3 {
            let d = (got["frames"][body]["translation"][k].as_f64().unwrap()
                - pose["translation"][k].as_f64().unwrap())
            .abs();
            assert!(d < 1e-9, "{body}: {d}");
        }
    }
    // dynamics: the mass matrix with armature, ordered by columns.
    let line = serde_json::json!({"id": 1, "q": sample["q"], "v": sample["v"], "a": sample["a"]})
        .to_string();
    let o = kinetree(&["dynamics", f, "--batch", "-"], Some(&line));
    assert!(o.status.success(), "{}", stderr(&o));
    let d: Value = serde_json::from_str(stdout(&o).lines().next().unwrap()).unwrap();
    let (m, e) = (&d["mass_matrix"], &sample["mass_matrix"]);
    for r in 0..9 {
        for col in 0..9 {
            let diff = (m[r][col].as_f64().unwrap() - e[r][col].as_f64().unwrap()).abs();
            assert!(diff < 1e-9 * 10.0, "M[{r}][{col}]: {diff}");
        }
    }
    // Bad MJCF: the file and the line.
    let dir = std::env::temp_dir().join(format!("kinetree-cli-mjcf-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.xml");
    std::fs::write(&bad, "<mujoco>\n<worldbody>\n<body>\n<joint type=\"screw\"/>\n</body>\n</worldbody>\n</mujoco>\n").unwrap();
    fails_with(
        &["info", bad.to_str().unwrap()],
        None,
        &["bad.xml", "line 4", "unknown type `screw`"],
    );
    std::fs::write(
        &bad,
        "<mujoco>\n<include file=\"nowhere.xml\"/>\n<worldbody/>\n</mujoco>\n",
    )
    .unwrap();
    fails_with(
        &["info", bad.to_str().unwrap()],
        None,
        &["bad.xml", "line 2", "cannot include `nowhere.xml`"],
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn gltf_sample_and_skin_match_the_reference() {
    let Some(c) = corpus() else { return };
    let file = c.join("gltf/Fox.gltf");
    let f = file.to_str().unwrap();
    let reference: Value =
        serde_json::from_str(&std::fs::read_to_string(c.join("gltf-reference/Fox.json")).unwrap())
            .unwrap();
    let anim = &reference["animations"][1];
    let sample = &anim["samples"][3];
    let t = sample["time"].as_f64().unwrap().to_string();
    let o = kinetree(&["sample", f, "--animation", "Walk", "--times", &t], None);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        stderr(&o)
            .matches("bufferViews[4] has a byteStride")
            .count(),
        1,
        "one warning per cause"
    );
    let got: Value = serde_json::from_str(&stdout(&o)).unwrap();
    let frame = &got["frames"][0];
    for (node, m) in sample["nodes"].as_object().unwrap() {
        for r in 0..4 {
            for k in 0..4 {
                let d = (frame["nodes"][node][r][k].as_f64().unwrap() - m[r][k].as_f64().unwrap())
                    .abs();
                assert!(d < 1e-3, "node {node}: {d}");
            }
        }
    }
    let vertices: Vec<String> = reference["skinned"]["vertices"].as_array().unwrap()[..5]
        .iter()
        .map(|v| v.to_string())
        .collect();
    let o = kinetree(
        &[
            "skin",
            f,
            "--animation",
            "1",
            "--times",
            &t,
            "--vertices",
            &vertices.join(","),
        ],
        None,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let got: Value = serde_json::from_str(&stdout(&o)).unwrap();
    for n in 0..5 {
        for k in 0..3 {
            let d = (got["frames"][0]["positions"][n][k].as_f64().unwrap()
                - sample["skinned_positions"][n][k].as_f64().unwrap())
            .abs();
            assert!(d < 1e-3, "vertex {n}: {d}");
        }
    }
    fails_with(
        &["skin", f, "--animation", "Fly"],
        None,
        &["no animation `Fly`", "Walk"],
    );
    fails_with(
        &["skin", f, "--vertices", "999999"],
        None,
        &["vertex 999999 does not exist"],
    );
    fails_with(
        &["sample", "/nonexistent.glb"],
        None,
        &["/nonexistent.glb", "cannot read"],
    );
}

#[test]
fn simulate_with_contacts_writes_contacts_and_refuses_bad_input() {
    // A floating humanoid (built in, bone capsules) dropped onto the ground.
    let o = kinetree(
        &[
            "simulate",
            "builtin:humanoid",
            "--floating-base",
            "--ground",
            "--self-collision",
            "--drop",
            "1.2",
            "--duration",
            "1.5",
            "--dt",
            "0.002",
            "--every",
            "250",
            "--push",
            "chest:0,40,0@0.2-0.3",
        ],
        None,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let lines: Vec<Value> = stdout(&o)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 4, "t = 0, 0.5, 1, 1.5");
    let last = lines.last().unwrap();
    assert!((last["t"].as_f64().unwrap() - 1.5).abs() < 1e-9);
    let contacts = last["contacts"].as_array().unwrap();
    assert!(!contacts.is_empty(), "lying on the ground: {last}");
    for c in contacts {
        for key in ["link", "shape", "point", "normal", "depth", "force"] {
            assert!(c.get(key).is_some(), "{key} missing in {c}");
        }
        assert!(c["depth"].as_f64().unwrap() < 2e-3, "{c}");
    }
    let err = stderr(&o);
    assert!(
        err.contains("µs/step") && err.contains("pushes did"),
        "{err}"
    );
    // A sphere-less BVH skeleton becomes a ragdoll written back as BVH.
    if let Some(c) = kinetree_testkit::corpus_for("the BVH ragdoll") {
        let bvh = c.join("bvh/01_01.bvh");
        let out = std::env::temp_dir().join("kinetree-ragdoll.bvh");
        let o = kinetree(
            &[
                "simulate",
                bvh.to_str().unwrap(),
                "--ground",
                "--from-clip",
                "0.5",
                "--duration",
                "0.5",
                "--dt",
                "0.002",
                "--every",
                "5",
                "-o",
                out.to_str().unwrap(),
            ],
            None,
        );
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(stderr(&o).contains("capsules along the bones"));
        let info = kinetree(&["info", out.to_str().unwrap()], None);
        assert!(stdout(&info).contains("51 frames"), "{}", stdout(&info));
    }
    let sim = |extra: &[&str]| {
        let mut a = vec![
            "simulate",
            "builtin:humanoid",
            "--floating-base",
            "--ground",
            "--duration",
            "0.1",
        ];
        a.extend_from_slice(extra);
        a.iter().map(|s| s.to_string()).collect::<Vec<_>>()
    };
    let check = |extra: &[&str], needles: &[&str]| {
        let a = sim(extra);
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        fails_with(&a, None, needles);
    };
    check(&["--dt", "0"], &["--dt", "positive"]);
    check(&["--dt", "-0.001"], &["--dt"]);
    check(
        &["--dt", "0.001", "--push", "chest:nan,0,0@0-1"],
        &["--push", "finite"],
    );
    check(
        &["--dt", "0.001", "--push", "nose:1,0,0@0-1"],
        &["no link or frame named `nose`"],
    );
    check(
        &["--dt", "0.001", "--push", "chest:1,0,0@1-0"],
        &["ends before it starts"],
    );
    check(
        &["--dt", "0.001", "--push", "chest:1,0@0-1"],
        &["three numbers"],
    );
    check(
        &["--dt", "0.001", "--capsule-radius", "-0.1"],
        &["--capsule-radius"],
    );
    check(&["--dt", "0.001", "--restitution", "2"], &["--restitution"]);
    check(
        &["--dt", "0.001", "--box", "0,0,0,1,-1,1"],
        &["half extents must be positive"],
    );
}

/// Starts `kinetree view` on a free port; returns the child and the port.
fn start_view(args: &[&str]) -> (std::process::Child, u16) {
    use std::io::BufRead;
    let mut child = Command::new(env!("CARGO_BIN_EXE_kinetree"))
        .arg("view")
        .args(args)
        .args(["--port", "0"])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut line = String::new();
    std::io::BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let port = line
        .split("127.0.0.1:")
        .nth(1)
        .and_then(|r| r.split('/').next())
        .and_then(|p| p.parse().ok())
        .unwrap_or_else(|| panic!("no address in {line:?}"));
    (child, port)
}

/// One raw HTTP exchange: the status code and the body.
fn http(port: u16, request: &str) -> (u16, String) {
    use std::io::Read;
    let mut s = std::net::TcpStream::connect(("127.0.0.1", port)).unwrap();
    s.write_all(request.as_bytes()).unwrap();
    let mut out = String::new();
    s.read_to_string(&mut out).unwrap();
    let status = out
        .split_whitespace()
        .nth(1)
        .and_then(|c| c.parse().ok())
        .unwrap_or(0);
    let body = out.split("\r\n\r\n").nth(1).unwrap_or("").to_string();
    (status, body)
}

fn post(port: u16, path: &str, body: &str) -> (u16, String) {
    http(
        port,
        &format!(
            "POST {path} HTTP/1.1\r\nHost: x\r\nContent-Length: {}\r\n\r\n{body}",
            body.len()
        ),
    )
}

#[test]
fn the_view_server_answers_bad_requests_and_keeps_serving() {
    let (mut child, port) = start_view(&["builtin:planar2"]);
    let (status, page) = http(port, "GET / HTTP/1.1\r\nHost: x\r\n\r\n");
    assert_eq!(status, 200);
    assert!(page.contains("<canvas"), "{page}");
    let (status, model) = http(port, "GET /api/model HTTP/1.1\r\n\r\n");
    assert_eq!(status, 200);
    let model: Value = serde_json::from_str(&model).unwrap();
    assert_eq!(model["nq"], 2);
    // Malformed and unknown requests: 4xx with a message, then service goes on.
    for (req, code, needle) in [
        (post(port, "/api/fk", "{not json"), 400, "invalid JSON"),
        (post(port, "/api/fk", r#"{"q": [0]}"#), 400, "needs 2"),
        (
            post(
                port,
                "/api/ik",
                r#"{"q": [0, 0], "frame": "tip", "target": [1, "NaN", 0]}"#,
            ),
            400,
            "target[1]: invalid type",
        ),
        (
            post(
                port,
                "/api/ik",
                r#"{"q": [0, 0], "frame": "tip", "target": [1, 0, 0], "solvr": "lm"}"#,
            ),
            400,
            "unknown field `solvr`, expected one of `q`, `frame`, `target`, `solver`, `hold_base`; did you mean `solver`?",
        ),
        (post(port, "/api/load", r#"{"modle": "builtin:arm6"}"#), 400, "did you mean `model`?"),
        (
            post(
                port,
                "/api/ik",
                r#"{"q": [0, 0], "frame": "nose", "target": [1, 0, 0]}"#,
            ),
            404,
            "nose",
        ),
        (
            post(port, "/api/load", r#"{"model": "builtin:nope"}"#),
            404,
            "unknown model",
        ),
        (
            http(port, "GET /api/clip?t=0 HTTP/1.1\r\n\r\n"),
            404,
            "no clip",
        ),
        (
            http(port, "DELETE /api/model HTTP/1.1\r\n\r\n"),
            405,
            "not allowed",
        ),
        (
            http(port, "GET /secret HTTP/1.1\r\n\r\n"),
            404,
            "no such page",
        ),
        (http(port, "garbage\r\n\r\n"), 400, "malformed"),
    ] {
        let (status, body) = req;
        assert_eq!(status, code, "{body}");
        let v: Value = serde_json::from_str(&body).unwrap();
        assert!(v["error"].as_str().unwrap().contains(needle), "{body}");
    }
    // Still serving: FK and IK answer.
    let (status, fk) = post(port, "/api/fk", r#"{"q": [0, 0]}"#);
    assert_eq!(status, 200, "{fk}");
    let fk: Value = serde_json::from_str(&fk).unwrap();
    let tip = fk["points"].as_array().unwrap().last().unwrap().clone();
    assert!((tip[0].as_f64().unwrap() - 2.0).abs() < 1e-12, "{fk}");
    let (status, ik) = post(
        port,
        "/api/ik",
        r#"{"q": [0.1, 0.2], "frame": "tip", "target": [1, 1, 0], "solver": "dls"}"#,
    );
    assert_eq!(status, 200, "{ik}");
    let ik: Value = serde_json::from_str(&ik).unwrap();
    assert_eq!(ik["converged"], true, "{ik}");
    assert!(ik["position_error"].as_f64().unwrap() < 1e-5);
    child.kill().unwrap();
    let _ = child.wait();
}

#[test]
fn urdf_collision_meshes_collide_as_their_bounding_boxes() {
    let dir = std::env::temp_dir().join(format!("kinetree-mesh-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("meshes")).unwrap();
    // Two triangles spanning x ∈ [-0.1, 0.1], y ∈ [-0.05, 0.05], z ∈ [-0.025, 0.025].
    let mut stl = vec![0u8; 80];
    stl.extend_from_slice(&2u32.to_le_bytes());
    for tri in [
        [
            [-0.1f32, -0.05, -0.025],
            [0.1, -0.05, -0.025],
            [0.1, 0.05, 0.025],
        ],
        [
            [-0.1, -0.05, -0.025],
            [0.1, 0.05, 0.025],
            [-0.1, 0.05, 0.025],
        ],
    ] {
        stl.extend_from_slice(&[0u8; 12]);
        for v in tri {
            for x in v {
                stl.extend_from_slice(&x.to_le_bytes());
            }
        }
        stl.extend_from_slice(&[0, 0]);
    }
    std::fs::write(dir.join("meshes/slab.stl"), &stl).unwrap();
    let urdf = dir.join("slab.urdf");
    std::fs::write(
        &urdf,
        r#"<robot name="slab"><link name="slab">
  <inertial><mass value="1"/><inertia ixx="0.001" iyy="0.004" izz="0.004"/></inertial>
  <collision><geometry><mesh filename="package://slab/meshes/slab.stl"/></geometry></collision>
</link></robot>"#,
    )
    .unwrap();
    let o = kinetree(
        &[
            "simulate",
            urdf.to_str().unwrap(),
            "--floating-base",
            "--ground",
            "--q",
            r#"{"root_joint": [0, 0, 0.3, 0, 0, 0, 1]}"#,
            "--duration",
            "1",
            "--dt",
            "0.002",
            "--every",
            "500",
        ],
        None,
    );
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("collides as its bounding box (0.200 × 0.100 × 0.050 m)"),
        "{err}"
    );
    let last: Value = serde_json::from_str(stdout(&o).lines().last().unwrap()).unwrap();
    let z = last["q"]["root_joint"][2].as_f64().unwrap();
    assert!((z - 0.025).abs() < 1e-3, "rests at {z}");
}

#[test]
fn plot_draws_effector_positions_and_names_bad_links() {
    let Some(c) = corpus() else { return };
    let bvh = c.join("bvh/01_01.bvh");
    let out = std::env::temp_dir().join(format!("kinetree-eff-{}.svg", std::process::id()));
    let o = kinetree(
        &[
            "plot",
            bvh.to_str().unwrap(),
            "--effectors",
            "LeftFoot",
            "--size",
            "800x400",
            "-o",
            out.to_str().unwrap(),
        ],
        None,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let svg = std::fs::read_to_string(&out).unwrap();
    assert!(svg.contains(r#"width="800" height="400""#));
    for label in [
        "LeftFoot.x",
        "LeftFoot.y",
        "LeftFoot.z",
        "position (file units)",
        "time (s)",
    ] {
        assert!(svg.contains(label), "{label} missing");
    }
    fails_with(
        &[
            "plot",
            bvh.to_str().unwrap(),
            "--effectors",
            "Nose",
            "-o",
            out.to_str().unwrap(),
        ],
        None,
        &["no link or frame named `Nose`"],
    );
    fails_with(
        &["plot", bvh.to_str().unwrap(), "-o", "/tmp/x.gif"],
        None,
        &["must be a .png or .svg"],
    );
    fails_with(
        &["plot", "builtin:arm6", "-o", "/tmp/x.png"],
        None,
        &["needs a clip"],
    );
}
