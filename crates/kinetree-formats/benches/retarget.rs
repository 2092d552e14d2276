//! Criterion benchmarks of retargeting, one thread: the corpus's CMU
//! capture (2752 frames) onto humanoid robots (whole-body IK per frame)
//! and onto a Mixamo skeleton (rotations through the rest poses, legs held
//! by two-bone IK), and the project's walk onto its own skeleton. Each
//! iteration is the whole clip; frames per second = frames / time.

use criterion::{criterion_group, criterion_main, Criterion};
use kinetree::animation::{Interpolation, Wrap};
use kinetree::math::Vec3;
use kinetree::model::configuration::neutral;
use kinetree::retarget::{auto_mapping, retarget, Body, Mode, RetargetOptions};
use kinetree::Model;
use kinetree_formats::bvh::parse_bvh;
use kinetree_formats::{parse_urdf, UrdfOptions};

/// A BVH file's skeleton and its frames.
fn motion(path: &std::path::Path) -> (Model, Vec<f64>, f64) {
    let text = std::fs::read_to_string(path).expect("BVH");
    let bvh = parse_bvh(&text).expect("parses").bvh;
    let skel = bvh.skeleton(1.0).expect("skeleton");
    let clip = bvh.clip(&skel).expect("clip");
    let nq = skel.model.nq();
    let mut frames = vec![0.0; nq * bvh.frame_count];
    for (f, q) in frames.chunks_exact_mut(nq).enumerate() {
        let t = f as f64 * bvh.frame_time;
        clip.sample(&skel.model, t, Interpolation::Linear, Wrap::Clamp, q)
            .expect("sample");
    }
    (skel.model, frames, bvh.frame_time)
}

fn robot(
    corpus: &std::path::Path,
    file: &str,
) -> (Model, Option<kinetree::collision::Geometry>, Vec<f64>) {
    let path = corpus.join(file);
    let text = std::fs::read_to_string(&path).expect("robot");
    let loaded = if file.ends_with(".urdf") {
        parse_urdf(
            &text,
            &UrdfOptions {
                floating_base: true,
            },
        )
        .expect("URDF")
    } else {
        let dir = path.parent().expect("folder").to_path_buf();
        let read = |n: &str| std::fs::read(dir.join(n)).map_err(|e| e.to_string());
        kinetree_formats::mjcf::parse_mjcf(&text, &read).expect("MJCF")
    };
    let rest = loaded
        .initial_q
        .clone()
        .unwrap_or_else(|| neutral(&loaded.model));
    (loaded.model, Some(loaded.geometry), rest)
}

fn bench(c: &mut Criterion) {
    let own =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/bvh/walk.bvh");
    let (walk, walk_frames, walk_dt) = motion(&own);
    let walk_rest = neutral(&walk);
    let w = Body {
        model: &walk,
        rest: &walk_rest,
        up: Vec3::Y,
        geometry: None,
    };
    let map = auto_mapping(&w, &w, Mode::Auto).expect("map");
    let options = RetargetOptions::default();
    let mut g = c.benchmark_group("retarget");
    g.sample_size(10);
    g.bench_function("walk (61 frames) onto itself", |b| {
        b.iter(|| retarget(&w, &w, &map, &walk_frames, walk_dt, &options).expect("runs"))
    });
    let Some(corpus) = kinetree_testkit::corpus_for("the corpus's captures and robots") else {
        return;
    };
    let (cmu, frames, dt) = motion(&corpus.join("bvh/01_01.bvh"));
    let cmu_rest = neutral(&cmu);
    let s = Body {
        model: &cmu,
        rest: &cmu_rest,
        up: Vec3::Y,
        geometry: None,
    };
    let own = auto_mapping(&s, &s, Mode::Auto).expect("map");
    g.bench_function(
        "CMU 01_01 (2752 frames) onto its own skeleton (31 joints)",
        |b| b.iter(|| retarget(&s, &s, &own, &frames, dt, &options).expect("runs")),
    );
    let (mixamo, _, _) = motion(&corpus.join("bvh/test_freebvh.bvh"));
    let mixamo_rest = neutral(&mixamo);
    let t = Body {
        model: &mixamo,
        rest: &mixamo_rest,
        up: Vec3::Y,
        geometry: None,
    };
    let map = auto_mapping(&s, &t, Mode::Auto).expect("map");
    g.bench_function("CMU 01_01 (2752 frames) onto Mixamo's skeleton", |b| {
        b.iter(|| retarget(&s, &t, &map, &frames, dt, &options).expect("runs"))
    });
    for (name, file) in [
        ("Unitree H1", "mjcf-menagerie/unitree_h1/h1.xml"),
        ("Booster T1", "mjcf-menagerie/booster_t1/t1.xml"),
        ("Talos", "urdf/talos_reduced.urdf"),
    ] {
        let (model, geometry, rest) = robot(&corpus, file);
        let t = Body {
            model: &model,
            rest: &rest,
            up: Vec3::Z,
            geometry: geometry.as_ref(),
        };
        let map = auto_mapping(&s, &t, Mode::Auto).expect("map");
        g.bench_function(
            format!(
                "CMU 01_01 (2752 frames) onto {name} ({} DOF)",
                model.nv() - 6
            ),
            |b| b.iter(|| retarget(&s, &t, &map, &frames, dt, &options).expect("runs")),
        );
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
