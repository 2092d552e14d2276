//! `kinetree dynamics`: batches against the reference values.

#![allow(clippy::unwrap_used)]

mod common;

use common::{corpus, kinetree, stderr, stdout};
use serde_json::Value;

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
