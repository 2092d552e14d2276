//! Every BVH file of the corpus parses; world positions and rotations of the
//! joints and End Sites match the independent reference to 1e-6 of the
//! skeleton's size; writing and reading back loses nothing.

#![allow(clippy::unwrap_used)]

mod common;

use kinetree::animation::{Interpolation, Wrap};
use kinetree::kinematics::frames_forward_kinematics;
use kinetree::Data;
use kinetree_formats::bvh::{parse_bvh, write_bvh, Bvh, BvhSkeleton};
use serde_json::Value;

fn bvh_files(corpus: &std::path::Path) -> Vec<String> {
    kinetree_testkit::files_ending(&corpus.join("bvh"), ".bvh")
}

/// World positions of joints and End Sites, by BVH joint, at configuration `q`.
type World = (Vec<[f64; 3]>, Vec<Option<[f64; 3]>>, Data);

fn world(skel: &BvhSkeleton, q: &[f64]) -> World {
    let mut data = Data::new(&skel.model);
    frames_forward_kinematics(&skel.model, &mut data, q).unwrap();
    let joints = skel
        .frames
        .iter()
        .map(|&f| data.world_from_frame[f].translation.0)
        .collect();
    let ends = skel
        .end_sites
        .iter()
        .map(|e| e.map(|f| data.world_from_frame[f].translation.0))
        .collect();
    (joints, ends, data)
}

fn max_diff(a: &[f64], b: &Value) -> f64 {
    a.iter()
        .zip(b.as_array().unwrap())
        .map(|(x, y)| (x - y.as_f64().unwrap()).abs())
        .fold(0.0, f64::max)
}

#[test]
fn corpus_bvh_matches_the_reference() {
    let Some(corpus) = common::corpus_dir() else {
        return;
    };
    let files = bvh_files(&corpus);
    assert!(files.len() >= 12, "{files:?}");
    check(&corpus, &files);
}

/// The repository's own motion files (`tests/data/bvh`: the walk of the
/// README, and a file of quirks), against the numpy reference of
/// `tests/reference/generate.py`.
#[test]
fn repository_bvh_matches_the_reference() {
    let root = kinetree_testkit::repository_data();
    let files = bvh_files(&root);
    assert_eq!(files, ["quirks.bvh", "walk.bvh"]);
    check(&root, &files);
}

fn check(corpus: &std::path::Path, files: &[String]) {
    for name in files {
        let text = common::read(&corpus.join("bvh").join(name));
        let loaded = parse_bvh(&text).unwrap_or_else(|e| panic!("{name}: {e}"));
        let bvh = &loaded.bvh;
        let reference: Value = serde_json::from_str(&common::read(
            &corpus
                .join("bvh-reference")
                .join(name.replace(".bvh", ".json")),
        ))
        .unwrap();
        assert_eq!(
            bvh.frame_count as u64,
            reference["frame_count"].as_u64().unwrap(),
            "{name}"
        );
        assert_eq!(
            bvh.joints.len() as u64,
            reference["joint_count"].as_u64().unwrap(),
            "{name}"
        );
        assert!((bvh.frame_time - reference["frame_time"].as_f64().unwrap()).abs() < 1e-12);
        for (j, r) in bvh
            .joints
            .iter()
            .zip(reference["joints"].as_array().unwrap())
        {
            assert_eq!(j.name, r["name"].as_str().unwrap(), "{name}");
            let channels: Vec<String> = j.channels.iter().map(|c| c.name()).collect();
            let expected: Vec<&str> = r["channels"]
                .as_array()
                .unwrap()
                .iter()
                .map(|c| c.as_str().unwrap())
                .collect();
            assert_eq!(channels, expected, "{name} {}", j.name);
        }
        let size = bvh.rest_extent().max(1e-9);
        let tol = 1e-6 * size;
        let skel = bvh.skeleton(1.0).unwrap();
        let clip = bvh.clip(&skel).unwrap();
        let mut q = vec![0.0; skel.model.nq()];
        for frame in reference["frames"].as_array().unwrap() {
            let f = frame["frame"].as_u64().unwrap() as usize;
            let t = frame["time"].as_f64().unwrap();
            // The sampled clip at the frame's time and the frame's own values agree.
            clip.sample(&skel.model, t, Interpolation::Linear, Wrap::Clamp, &mut q)
                .unwrap();
            let (joints, ends, data) = world(&skel, &q);
            for (i, j) in bvh.joints.iter().enumerate() {
                let d = max_diff(&joints[i], &frame["joints"][&j.name]);
                assert!(
                    d < tol,
                    "{name} frame {f} joint {}: {d} (size {size})",
                    j.name
                );
                let r = &data.world_from_frame[skel.frames[i]].rotation;
                let expected = &frame["rotations"][&j.name];
                for row in 0..3 {
                    let d = max_diff(&r.0[row], &expected[row]);
                    assert!(d < 1e-6, "{name} frame {f} rotation of {}: {d}", j.name);
                }
                if let Some(e) = ends[i] {
                    let d = max_diff(&e, &frame["end_sites"][&j.name]);
                    assert!(d < tol, "{name} frame {f} end site of {}: {d}", j.name);
                }
            }
            let expected_ends = frame["end_sites"].as_object().unwrap().len();
            assert_eq!(ends.iter().flatten().count(), expected_ends, "{name}");
        }
    }
}

#[test]
fn crlf_and_lf_twins_read_the_same() {
    let Some(corpus) = common::corpus_dir() else {
        return;
    };
    let a = parse_bvh(&common::read(&corpus.join("bvh/test_mocapbank_crlf.bvh"))).unwrap();
    let b = parse_bvh(&common::read(&corpus.join("bvh/test_mocapbank_lf.bvh"))).unwrap();
    let strip = |mut x: Bvh| {
        x.joints.iter_mut().for_each(|j| j.line = 0);
        x
    };
    assert_eq!(strip(a.bvh), strip(b.bvh));
}

/// Largest distance between the joint and End Site positions of two files over all frames.
fn position_gap(a: &Bvh, b: &Bvh, frames: &[(usize, usize)]) -> f64 {
    let (sa, sb) = (a.skeleton(1.0).unwrap(), b.skeleton(1.0).unwrap());
    let (mut qa, mut qb) = (vec![0.0; sa.model.nq()], vec![0.0; sb.model.nq()]);
    let mut gap: f64 = 0.0;
    for &(fa, fb) in frames {
        a.frame_q(&sa, fa, &mut qa);
        b.frame_q(&sb, fb, &mut qb);
        let (ja, ea, _) = world(&sa, &qa);
        let (jb, eb, _) = world(&sb, &qb);
        for (x, y) in ja.iter().zip(&jb) {
            gap = gap.max((0..3).map(|k| (x[k] - y[k]).abs()).fold(0.0, f64::max));
        }
        for (x, y) in ea.iter().zip(&eb) {
            assert_eq!(x.is_some(), y.is_some(), "End Sites kept");
            if let (Some(x), Some(y)) = (x, y) {
                gap = gap.max((0..3).map(|k| (x[k] - y[k]).abs()).fold(0.0, f64::max));
            }
        }
    }
    gap
}

#[test]
fn write_then_read_keeps_every_position() {
    let Some(corpus) = common::corpus_dir() else {
        return;
    };
    round_trips(&corpus);
}

#[test]
fn the_repository_motions_write_and_read_back() {
    round_trips(&kinetree_testkit::repository_data());
}

fn round_trips(corpus: &std::path::Path) {
    for name in bvh_files(corpus) {
        let a = parse_bvh(&common::read(&corpus.join("bvh").join(&name)))
            .unwrap()
            .bvh;
        // The file's own values written back: exact.
        let b = parse_bvh(&write_bvh(&a)).unwrap().bvh;
        assert_eq!(a.motion, b.motion, "{name}");
        assert_eq!(a.joints.len(), b.joints.len());
        for (x, y) in a.joints.iter().zip(&b.joints) {
            assert_eq!(
                (&x.name, &x.channels, x.offset, x.end_site),
                (&y.name, &y.channels, y.offset, y.end_site)
            );
        }
        // Through the clip (quaternions) and back to Euler angles: same positions.
        let skel = a.skeleton(1.0).unwrap();
        let clip = a.clip(&skel).unwrap();
        let mut warnings = Vec::new();
        let c = a
            .resampled(
                &skel,
                &clip,
                a.frame_time,
                Interpolation::Linear,
                &mut warnings,
            )
            .unwrap();
        let c = parse_bvh(&write_bvh(&c)).unwrap().bvh;
        assert_eq!(c.frame_count, a.frame_count, "{name}");
        let frames: Vec<(usize, usize)> = (0..a.frame_count)
            .step_by(1 + a.frame_count / 40)
            .map(|f| (f, f))
            .collect();
        let gap = position_gap(&a, &c, &frames);
        assert!(gap < 1e-6 * a.rest_extent(), "{name}: {gap}");
    }
}

#[test]
fn resampling_keeps_the_motion_at_shared_times() {
    let Some(corpus) = common::corpus_dir() else {
        return;
    };
    let a = parse_bvh(&common::read(&corpus.join("bvh/01_01.bvh")))
        .unwrap()
        .bvh;
    let skel = a.skeleton(1.0).unwrap();
    let clip = a.clip(&skel).unwrap();
    let mut warnings = Vec::new();
    // 120 fps → 30 fps: every fourth frame.
    let b = a
        .resampled(
            &skel,
            &clip,
            4.0 * a.frame_time,
            Interpolation::Linear,
            &mut warnings,
        )
        .unwrap();
    assert_eq!(b.frame_count, (a.frame_count - 1) / 4 + 1);
    let frames: Vec<(usize, usize)> = (0..b.frame_count).step_by(17).map(|f| (4 * f, f)).collect();
    let gap = position_gap(&a, &b, &frames);
    assert!(gap < 1e-6 * a.rest_extent(), "{gap}");
    // cm → m: positions scale.
    let mut m = a.clone();
    m.scale(0.01);
    assert!((m.rest_extent() - 0.01 * a.rest_extent()).abs() < 1e-12);
}
