//! `kinetree workspace` and `manipulability`.

#![allow(clippy::unwrap_used)]

mod common;

use common::{fails_with, kinetree, stderr, stdout};
use serde_json::Value;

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
