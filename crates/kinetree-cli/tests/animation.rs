//! `kinetree sample`, `convert`, `animate` and `skin` on BVH and glTF.

#![allow(clippy::unwrap_used)]

mod common;

use common::{corpus, fails_with, kinetree, stderr, stdout};
use serde_json::Value;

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
