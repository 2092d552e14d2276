//! `kinetree ik` and `ik-bench`: single targets, batches, bases, secondary
//! goals, the corpus arms.

#![allow(clippy::unwrap_used)]

mod common;

use common::{corpus, fails_with, kinetree, stderr, stdout, GENEROUS_MS};
use serde_json::Value;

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
fn all_solutions_in_closed_form() {
    let q = r#"{"shoulder_pan_joint": 0.4, "shoulder_lift_joint": -1.0, "elbow_joint": 1.2, "wrist_1_joint": -0.5, "wrist_2_joint": 0.8, "wrist_3_joint": 0.3}"#;
    let target = fk_pose("builtin:arm6", "tool0", q).to_string();
    let args = [
        "ik",
        "builtin:arm6",
        "--frame",
        "tool0",
        "--base",
        "base_link",
        "--target",
        &target,
        "--all-solutions",
        "--seed",
        q,
    ];
    let o = kinetree(&args, None);
    assert!(o.status.success(), "{}", stderr(&o));
    let r: Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(r["family"], "three_parallel");
    assert_eq!(r["singular"], false);
    assert!(r["time_us"].as_f64().unwrap() > 0.0);
    let solutions = r["solutions"].as_array().unwrap();
    assert!(
        solutions.len() >= 2 && solutions.len() <= 8,
        "{}",
        solutions.len()
    );
    // Nearest the seed first: the seed made the pose.
    let first = &solutions[0]["q"];
    let seed: Value = serde_json::from_str(q).unwrap();
    for (name, v) in seed.as_object().unwrap() {
        assert!(
            (first[name].as_f64().unwrap() - v.as_f64().unwrap()).abs() < 1e-9,
            "{name}"
        );
    }
    // Each one checks out by FK.
    for s in solutions {
        assert!(s["position_error"].as_f64().unwrap() < 1e-10);
        let back = fk_pose("builtin:arm6", "tool0", &s["q"].to_string());
        for k in 0..3 {
            let d = back["translation"][k].as_f64().unwrap()
                - serde_json::from_str::<Value>(&target).unwrap()["translation"][k]
                    .as_f64()
                    .unwrap();
            assert!(d.abs() < 1e-9);
        }
    }
    // Every turn of joints whose range is two turns: 2⁶ copies of each.
    let mut all = args.to_vec();
    all.push("--all-turns");
    let o = kinetree(&all, None);
    let r: Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(
        r["solutions"].as_array().unwrap().len(),
        64 * solutions.len()
    );
    // Batch lines keep their ids; one beyond reach says so.
    let far = r#"{"translation": [5, 0, 0], "rotation": [[1,0,0],[0,1,0],[0,0,1]]}"#;
    let lines =
        format!("{{\"id\": 7, \"target\": {target}}}\n{{\"id\": \"far\", \"target\": {far}}}\n");
    let o = kinetree(
        &[
            "ik",
            "builtin:arm6",
            "--frame",
            "tool0",
            "--all-solutions",
            "--batch",
            "-",
        ],
        Some(&lines),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let answers: Vec<Value> = stdout(&o)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(answers[0]["id"], 7);
    assert_eq!(
        answers[0]["solutions"].as_array().unwrap().len(),
        solutions.len()
    );
    assert_eq!(answers[1]["id"], "far");
    assert_eq!(answers[1]["reachable"], false);
    assert!(answers[1]["solutions"].as_array().unwrap().is_empty());
    assert!(answers[1]["closest"]["position_error"].as_f64().unwrap() > 1.0);
}

#[test]
fn closed_form_is_refused_where_the_chain_has_none() {
    // Ten joints: no closed form, said with the reason.
    fails_with(
        &[
            "ik",
            "builtin:chain10",
            "--frame",
            "tip",
            "--target",
            r#"{"translation": [0.5, 0, 0.5], "rotation": [[1,0,0],[0,1,0],[0,0,1]]}"#,
            "--all-solutions",
        ],
        None,
        &["not closed-form", "10 joints"],
    );
    let o = kinetree(
        &[
            "ik",
            "builtin:chain10",
            "--frame",
            "tip",
            "--target",
            r#"{"translation": [0.5, 0, 0.5], "rotation": [[1,0,0],[0,1,0],[0,0,1]]}"#,
            "--solver",
            "closed-form",
        ],
        None,
    );
    assert!(!o.status.success());
    assert!(stderr(&o).contains("not closed-form"), "{}", stderr(&o));
    // --all-solutions takes pose goals only.
    fails_with(
        &[
            "ik",
            "builtin:arm6",
            "--frame",
            "tool0",
            "--target",
            r#"{"translation": [0.3, 0.1, 0.4]}"#,
            "--position-only",
            "--all-solutions",
        ],
        None,
        &["--all-solutions"],
    );
}

#[test]
fn info_reports_the_chain_structure() {
    let o = kinetree(
        &[
            "info",
            "builtin:arm6",
            "--chain",
            "base_link:tool0",
            "--json",
        ],
        None,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let r: Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(r["closed_form"], true);
    assert_eq!(r["family"], "three_parallel");
    assert_eq!(r["joints"].as_array().unwrap().len(), 6);
    let o = kinetree(&["info", "builtin:chain10", "--chain", "l0:tip"], None);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("not closed-form"), "{}", stdout(&o));
    fails_with(
        &["info", "builtin:arm6", "--chain", "base_link"],
        None,
        &["BASE:TIP"],
    );
    fails_with(
        &["info", "builtin:arm6", "--chain", "base_link:nope"],
        None,
        &["nope"],
    );
}
