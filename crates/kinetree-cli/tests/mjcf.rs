//! MJCF models in every command.

#![allow(clippy::unwrap_used)]

mod common;

use common::{corpus, fails_with, kinetree, stderr, stdout};
use serde_json::Value;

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
