//! Every MJCF model of the corpus loads; body poses match MuJoCo 4.0.1 to
//! 1e-9, and for models without a free joint the mass matrix (armature
//! included), rnea = M a + c and the nonlinear effects do too (relative).

#![allow(clippy::unwrap_used)]

mod common;

use kinetree::dynamics::{crba, nonlinear_effects, rnea};
use kinetree::kinematics::frames_forward_kinematics;
use kinetree::model::FrameKind;
use kinetree::Data;
use kinetree_formats::json::{q_from_json, v_from_json};
use kinetree_formats::mjcf::parse_mjcf;
use serde_json::Value;

fn load(corpus: &std::path::Path, file: &str) -> kinetree_formats::Loaded {
    let dir = corpus.join("mjcf");
    let text = common::read(&dir.join(file));
    let read = |name: &str| std::fs::read_to_string(dir.join(name)).map_err(|e| e.to_string());
    parse_mjcf(&text, &read).unwrap_or_else(|e| panic!("{file}: {e}"))
}

/// Largest difference relative to the largest magnitude (at least 1).
fn rel(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().fold(1.0f64, |m, x| m.max(x.abs()));
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
        / scale
}

fn by_labels(model: &kinetree::Model, v: &Value) -> Vec<f64> {
    v_from_json(model, "reference", v).unwrap()
}

#[test]
fn corpus_mjcf_matches_mujoco() {
    let Some(corpus) = common::corpus_dir() else {
        return;
    };
    check(
        &corpus,
        &[
            "humanoid.xml",
            "cheetah.xml",
            "ant.xml",
            "model_with_ball_joints.xml",
        ],
    );
}

/// The repository's own MJCF models (`tests/data/mjcf`, references by
/// `tests/reference/generate.py`).
#[test]
fn repository_mjcf_matches_mujoco() {
    let root = kinetree_testkit::repository_data();
    // Files starting with `_` are included by the others.
    let mut files = kinetree_testkit::files_ending(&root.join("mjcf"), ".xml");
    files.retain(|n| !n.starts_with('_'));
    assert_eq!(files.len(), 2, "{files:?}");
    check(&root, &files.iter().map(String::as_str).collect::<Vec<_>>());
}

/// Each file of `root/mjcf` against `root/mjcf-reference`.
fn check(root: &std::path::Path, files: &[&str]) {
    let corpus = root;
    for &file in files {
        let loaded = load(corpus, file);
        let model = &loaded.model;
        let reference: Value = serde_json::from_str(&common::read(
            &corpus
                .join("mjcf-reference")
                .join(file.replace(".xml", ".json")),
        ))
        .unwrap();
        assert_eq!(
            model.nq() as u64,
            reference["nq"].as_u64().unwrap(),
            "{file} nq"
        );
        assert_eq!(
            model.nv() as u64,
            reference["nv"].as_u64().unwrap(),
            "{file} nv"
        );
        let labels: Vec<String> = reference["v_labels"]
            .as_array()
            .unwrap()
            .iter()
            .map(|l| l.as_str().unwrap().to_string())
            .collect();
        assert_eq!(model.v_labels(), labels, "{file} velocity order");
        let mut data = Data::new(model);
        let (mut poses, mut dynamics) = (0, 0);
        for (k, sample) in reference["samples"].as_array().unwrap().iter().enumerate() {
            let q = q_from_json(model, &sample["q"]).unwrap();
            frames_forward_kinematics(model, &mut data, &q).unwrap();
            for (body, pose) in sample["frames"].as_object().unwrap() {
                let f = model
                    .frame_id(body)
                    .filter(|&f| model.frames()[f].kind == FrameKind::Body)
                    .unwrap_or_else(|| panic!("{file}: no body `{body}`"));
                poses += 1;
                let got = &data.world_from_frame[f];
                let t: Vec<f64> = pose["translation"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|x| x.as_f64().unwrap())
                    .collect();
                let d = rel(&got.translation.0, &t);
                assert!(
                    d < 1e-9,
                    "{file} sample {k} body {body}: position off by {d}"
                );
                for r in 0..3 {
                    let row: Vec<f64> = pose["rotation"][r]
                        .as_array()
                        .unwrap()
                        .iter()
                        .map(|x| x.as_f64().unwrap())
                        .collect();
                    let d = rel(&got.rotation.0[r], &row);
                    assert!(
                        d < 1e-9,
                        "{file} sample {k} body {body}: rotation off by {d}"
                    );
                }
            }
            if sample.get("mass_matrix").is_none() {
                continue;
            }
            dynamics += 1;
            let v = by_labels(model, &sample["v"]);
            let a = by_labels(model, &sample["a"]);
            let m = crba(model, &mut data, &q).unwrap().to_vec();
            let expected: Vec<f64> = sample["mass_matrix"]
                .as_array()
                .unwrap()
                .iter()
                .flat_map(|r| r.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()))
                .collect();
            let d = rel(&m, &expected);
            assert!(d < 1e-9, "{file} sample {k}: mass matrix off by {d}");
            let tau = rnea(model, &mut data, &q, &v, &a, None).unwrap().to_vec();
            let d = rel(&tau, &by_labels(model, &sample["rnea"]));
            assert!(d < 1e-9, "{file} sample {k}: rnea off by {d}");
            let c = nonlinear_effects(model, &mut data, &q, &v)
                .unwrap()
                .to_vec();
            let d = rel(&c, &by_labels(model, &sample["nonlinear_effects"]));
            assert!(d < 1e-9, "{file} sample {k}: nonlinear effects off by {d}");
        }
        eprintln!("{file}: {poses} body poses, {dynamics} dynamics samples checked");
        assert!(poses + dynamics > 0, "{file}: nothing checked");
        assert_eq!(
            dynamics > 0,
            !reference["has_free_joint"].as_bool().unwrap(),
            "{file}"
        );
    }
}
