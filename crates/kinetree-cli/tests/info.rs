//! `kinetree info`: the tree as text and JSON.

#![allow(clippy::unwrap_used)]

mod common;

use common::{corpus, kinetree, stderr, stdout};
use serde_json::Value;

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
