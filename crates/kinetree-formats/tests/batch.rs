//! The batch algorithms (`kinetree::batch`) give the scalar algorithms'
//! answers — within `BATCH_TOLERANCE` relative on the fused AVX2 path and the
//! SSE2 path alike — on random trees of every joint kind (mimic joints
//! included), on every URDF and MJCF of the corpus and of the repository,
//! fixed and floating, for batch sizes that are not a multiple of the lanes;
//! and their answers do not depend on the thread count.

#![allow(clippy::unwrap_used)]

mod common;
#[path = "../../kinetree/tests/common/mod.rs"]
mod random_trees;

use kinetree::batch::{self, BatchError, BatchOptions, SimdPath};
use kinetree::dynamics::{aba, crba, gravity_torque, nonlinear_effects, rnea};
use kinetree::kinematics::{
    center_of_mass, forward_kinematics, frame_jacobian, frames_forward_kinematics, Jacobian,
    Reference,
};
use kinetree::model::configuration;
use kinetree::random::Rng;
use kinetree::spatial::Pose;
use kinetree::{Data, Model};

/// Fused products round differently from the scalar code's: the largest
/// difference allowed, relative to the largest magnitude of the answer (at least 1).
const BATCH_TOLERANCE: f64 = 1e-12;

/// Configurations per check: not a multiple of 4 or 2, so every tail runs.
const N: usize = 11;

fn pose_numbers(p: &Pose) -> Vec<f64> {
    p.rotation
        .0
        .iter()
        .flatten()
        .chain(&p.translation.0)
        .copied()
        .collect()
}

/// Fails naming `what` when `got` and `want` differ by more than the tolerance.
fn agree(what: &str, got: &[f64], want: &[f64]) {
    assert_eq!(got.len(), want.len(), "{what}: lengths");
    let scale = want.iter().fold(1.0f64, |m, x| m.max(x.abs()));
    for (k, (g, w)) in got.iter().zip(want).enumerate() {
        assert!(
            (g - w).abs() <= BATCH_TOLERANCE * scale,
            "{what}: entry {k} is {g}, the scalar algorithm gives {w} (scale {scale})"
        );
    }
}

struct Inputs {
    qs: Vec<f64>,
    vs: Vec<f64>,
    accs: Vec<f64>,
}

fn inputs(model: &Model, seed: u64) -> Inputs {
    let mut rng = Rng::new(seed);
    let mut qs = Vec::new();
    for _ in 0..N {
        qs.extend(configuration::random(model, &mut rng));
    }
    let mut uniform = |n: usize| (0..n).map(|_| rng.uniform(-1.0, 1.0)).collect::<Vec<_>>();
    let nv = model.nv();
    let (vs, accs) = (uniform(N * nv), uniform(N * nv));
    Inputs { qs, vs, accs }
}

/// Every batch algorithm against its scalar algorithm on `N` random configurations.
fn check_model(label: &str, model: &Model, seed: u64, options: &BatchOptions) {
    let (nq, nv, nj, nf) = (
        model.nq(),
        model.nv(),
        model.njoints(),
        model.frames().len(),
    );
    let Inputs { qs, vs, accs } = inputs(model, seed);
    let rows = |x: &[f64], w: usize, c: usize| x[c * w..(c + 1) * w].to_vec();
    let mut data = Data::new(model);
    let ee = model.deepest_body_frame().unwrap_or(0);

    let mut joints = vec![Pose::IDENTITY; N * nj];
    let mut frames = vec![Pose::IDENTITY; N * nf];
    let selected = [ee, 0, ee];
    let mut chosen = vec![Pose::IDENTITY; N * selected.len()];
    batch::forward_kinematics(model, &qs, &mut joints, options).unwrap();
    batch::frames_forward_kinematics(model, &qs, &mut frames, options).unwrap();
    batch::frame_placements(model, &qs, &selected, &mut chosen, options).unwrap();
    let mut coms = vec![kinetree::math::Vec3::ZERO; N];
    batch::centers_of_mass(model, &qs, &mut coms, options).unwrap();
    let mut jacobians = vec![0.0; N * 6 * nv];
    let (mut tau, mut gravity, mut nle) = (vec![0.0; N * nv], vec![0.0; N * nv], vec![0.0; N * nv]);
    batch::rnea(model, &qs, &vs, &accs, &mut tau, options).unwrap();
    batch::gravity_torques(model, &qs, &mut gravity, options).unwrap();
    batch::nonlinear_effects(model, &qs, &vs, &mut nle, options).unwrap();
    let mut mass = vec![0.0; N * nv * nv];
    batch::crba(model, &qs, &mut mass, options).unwrap();
    let mut ddq = vec![0.0; N * nv];
    let aba_batch = batch::aba(model, &qs, &vs, &accs, &mut ddq, options);

    for c in 0..N {
        let at = |what: &str| format!("{label} configuration {c}: {what}");
        let (q, v, a) = (rows(&qs, nq, c), rows(&vs, nv, c), rows(&accs, nv, c));
        forward_kinematics(model, &mut data, &q).unwrap();
        for i in 0..nj {
            agree(
                &at(&format!("joint {i}")),
                &pose_numbers(&joints[c * nj + i]),
                &pose_numbers(&data.world_from_joint[i]),
            );
        }
        frames_forward_kinematics(model, &mut data, &q).unwrap();
        for f in 0..nf {
            agree(
                &at(&format!("frame {f}")),
                &pose_numbers(&frames[c * nf + f]),
                &pose_numbers(&data.world_from_frame[f]),
            );
        }
        for (k, &f) in selected.iter().enumerate() {
            agree(
                &at(&format!("selected frame {f}")),
                &pose_numbers(&chosen[c * selected.len() + k]),
                &pose_numbers(&data.world_from_frame[f]),
            );
        }
        let com = center_of_mass(model, &mut data, &q).unwrap();
        agree(&at("centre of mass"), &coms[c].0, &com.0);
        agree(
            &at("rnea"),
            &tau[c * nv..(c + 1) * nv],
            rnea(model, &mut data, &q, &v, &a, None).unwrap(),
        );
        agree(
            &at("gravity"),
            &gravity[c * nv..(c + 1) * nv],
            gravity_torque(model, &mut data, &q).unwrap(),
        );
        agree(
            &at("nonlinear effects"),
            &nle[c * nv..(c + 1) * nv],
            nonlinear_effects(model, &mut data, &q, &v).unwrap(),
        );
        agree(
            &at("crba"),
            &mass[c * nv * nv..(c + 1) * nv * nv],
            crba(model, &mut data, &q).unwrap(),
        );
        match (&aba_batch, aba(model, &mut data, &q, &v, &a, None)) {
            // Compared as the torques they stand for (the backward error):
            // on an ill-conditioned mass matrix (human.urdf's light hands)
            // two correct solves differ along its softest directions by the
            // condition number times rounding. Each must give back the
            // torques to rounding of |τ| + |M| |q̈|, the bound of a stable solve.
            (Ok(()), Ok(want)) => {
                let want = want.to_vec();
                let got = ddq[c * nv..(c + 1) * nv].to_vec();
                let m_max = crba(model, &mut data, &q)
                    .unwrap()
                    .iter()
                    .fold(0.0f64, |m, x| m.max(x.abs()));
                let a_max = a.iter().fold(0.0f64, |m, x| m.max(x.abs()));
                let ddq_max = want.iter().fold(0.0f64, |m, x| m.max(x.abs()));
                let bound = BATCH_TOLERANCE * (1.0 + a_max + nv as f64 * m_max * ddq_max);
                for (label, ddq) in [("batch", &got), ("scalar", &want)] {
                    let tau = rnea(model, &mut data, &q, &v, ddq, None).unwrap();
                    for (k, (t, w)) in tau.iter().zip(&a).enumerate() {
                        assert!(
                            (t - w).abs() <= bound,
                            "{}: rnea of the {label} q̈: entry {k} is {t}, the torque was {w} (bound {bound})",
                            at("aba")
                        );
                    }
                }
            }
            (Err(BatchError::Singular { configuration, .. }), Err(_)) => {
                assert!(
                    *configuration <= c,
                    "{}",
                    at("aba stops at the first singular configuration")
                );
                break;
            }
            (got, want) => panic!("{}: batch {got:?}, scalar {:?}", at("aba"), want.err()),
        }
    }
    for reference in [
        Reference::World,
        Reference::Local,
        Reference::LocalWorldAligned,
    ] {
        batch::frame_jacobians(model, &qs, ee, reference, &mut jacobians, options).unwrap();
        let mut jac = Jacobian::zeros(nv);
        for c in 0..N {
            frame_jacobian(model, &mut data, &rows(&qs, nq, c), ee, reference, &mut jac).unwrap();
            let want: Vec<f64> = (0..6).flat_map(|r| jac.row(r)).collect();
            agree(
                &format!("{label} configuration {c}: jacobian {reference:?}"),
                &jacobians[c * 6 * nv..(c + 1) * 6 * nv],
                &want,
            );
        }
    }
}

/// Both paths, one thread.
fn check_both_paths(label: &str, model: &Model, seed: u64) {
    for simd in [SimdPath::Auto, SimdPath::Sse2] {
        let options = BatchOptions {
            simd,
            ..BatchOptions::single_thread()
        };
        check_model(&format!("{label} ({simd:?})"), model, seed, &options);
    }
}

#[test]
fn batches_agree_with_the_scalar_algorithms_on_random_trees_of_every_joint_kind() {
    for seed in 0..12 {
        for floating in [false, true] {
            let model = random_trees::random_model(seed, 4 + seed as usize, floating);
            check_both_paths(
                &format!("random tree {seed} floating={floating}"),
                &model,
                seed,
            );
        }
    }
}

fn corpus_models() -> Vec<(String, Model)> {
    let mut out = Vec::new();
    let mut urdf_dirs = vec![kinetree_testkit::repository_data().join("urdf")];
    let corpus = common::corpus_dir();
    if let Some(c) = &corpus {
        urdf_dirs.push(c.join("urdf"));
    }
    for dir in urdf_dirs {
        for file in kinetree_testkit::files_ending(&dir, ".urdf") {
            let text = common::read(&dir.join(&file));
            for floating in [false, true] {
                let options = kinetree_formats::UrdfOptions {
                    floating_base: floating,
                };
                let loaded = kinetree_formats::parse_urdf(&text, &options)
                    .unwrap_or_else(|e| panic!("{file}: {e}"));
                out.push((format!("{file} floating={floating}"), loaded.model));
            }
        }
    }
    if let Some(c) = &corpus {
        let dir = c.join("mjcf");
        for file in kinetree_testkit::files_ending(&dir, ".xml") {
            let text = common::read(&dir.join(&file));
            let read = |name: &str| std::fs::read(dir.join(name)).map_err(|e| e.to_string());
            let loaded = kinetree_formats::mjcf::parse_mjcf(&text, &read)
                .unwrap_or_else(|e| panic!("{file}: {e}"));
            out.push((file, loaded.model));
        }
    }
    out
}

#[test]
fn batches_agree_with_the_scalar_algorithms_on_every_robot() {
    let models = corpus_models();
    assert!(models.len() >= 6, "the repository's own URDFs at least");
    for (k, (label, model)) in models.iter().enumerate() {
        check_both_paths(label, model, 100 + k as u64);
    }
}

#[test]
fn answers_do_not_depend_on_the_thread_count() {
    let model = random_trees::random_model(7, 12, true);
    let n = 203;
    let mut rng = Rng::new(3);
    let qs: Vec<f64> = (0..n)
        .flat_map(|_| configuration::random(&model, &mut rng))
        .collect();
    let vs: Vec<f64> = (0..n * model.nv())
        .map(|_| rng.uniform(-1.0, 1.0))
        .collect();
    let run = |threads: usize| {
        let options = BatchOptions {
            threads,
            min_per_thread: 1,
            ..BatchOptions::default()
        };
        let mut tau = vec![0.0; n * model.nv()];
        batch::rnea(&model, &qs, &vs, &vs, &mut tau, &options).unwrap();
        let mut poses = vec![Pose::IDENTITY; n * model.frames().len()];
        batch::frames_forward_kinematics(&model, &qs, &mut poses, &options).unwrap();
        let mut ddq = vec![0.0; n * model.nv()];
        batch::aba(&model, &qs, &vs, &vs, &mut ddq, &options).unwrap();
        let poses: Vec<f64> = poses.iter().flat_map(pose_numbers).collect();
        (tau, poses, ddq)
    };
    let one = run(1);
    for threads in [2, 3, 5] {
        let many = run(threads);
        assert!(one == many, "{threads} threads give other answers than one");
    }
}

/// Workspaces are kept per thread between calls: a call answers the same
/// after other kernels, other terms and another model of the same sizes.
#[test]
fn kept_workspaces_do_not_carry_state_between_calls() {
    let one = BatchOptions::single_thread();
    // Two different trees of the same sizes.
    let a = random_trees::random_model(3, 9, false);
    let b = (0..200)
        .map(|seed| random_trees::random_model(seed, 9, false))
        .find(|m| {
            (m.nq(), m.nv(), m.njoints()) == (a.nq(), a.nv(), a.njoints())
                && m.frames().len() != a.frames().len()
        })
        .unwrap_or_else(|| random_trees::random_model(3, 9, false));
    let (ia, ib) = (inputs(&a, 1), inputs(&b, 2));
    let gravity = |m: &Model, i: &Inputs| {
        let mut tau = vec![0.0; N * m.nv()];
        batch::gravity_torques(m, &i.qs, &mut tau, &one).unwrap();
        tau
    };
    let rnea = |m: &Model, i: &Inputs| {
        let mut tau = vec![0.0; N * m.nv()];
        batch::rnea(m, &i.qs, &i.vs, &i.accs, &mut tau, &one).unwrap();
        tau
    };
    let jacobian = |m: &Model, i: &Inputs| {
        let mut j = vec![0.0; N * 6 * m.nv()];
        let tip = m.frames().len() - 1;
        batch::frame_jacobians(m, &i.qs, tip, Reference::World, &mut j, &one).unwrap();
        j
    };
    // First calls of each on a thread that has not kept these workspaces yet.
    let fresh = std::thread::scope(|s| {
        s.spawn(|| (gravity(&a, &ia), jacobian(&a, &ia), gravity(&b, &ib)))
            .join()
            .unwrap()
    });
    // The same after every other kernel and model has left its workspace behind.
    let _ = (rnea(&a, &ia), rnea(&b, &ib), jacobian(&b, &ib));
    let mut poses = vec![Pose::IDENTITY; N * b.frames().len()];
    batch::frames_forward_kinematics(&b, &ib.qs, &mut poses, &one).unwrap();
    assert_eq!(gravity(&a, &ia), fresh.0, "gravity after a full RNEA");
    assert_eq!(
        jacobian(&a, &ia),
        fresh.1,
        "a Jacobian after another model's"
    );
    assert_eq!(
        gravity(&b, &ib),
        fresh.2,
        "the second model after the first"
    );
}

#[test]
fn sizes_that_do_not_fit_are_errors_that_say_so() {
    let model = random_trees::random_model(1, 5, false);
    let (nq, nv) = (model.nq(), model.nv());
    let options = BatchOptions::default();
    let qs = vec![0.0; 3 * nq + 1];
    let mut out = vec![0.0; 3 * nv];
    let e = batch::gravity_torques(&model, &qs, &mut out, &options).unwrap_err();
    assert_eq!(
        e,
        BatchError::Rows {
            what: "qs",
            len: 3 * nq + 1,
            row: nq
        }
    );
    assert!(e.to_string().contains("not a whole number of rows"), "{e}");
    let qs = vec![0.0; 3 * nq];
    let e = batch::rnea(
        &model,
        &qs,
        &vec![0.0; 2 * nv],
        &vec![0.0; 3 * nv],
        &mut out,
        &options,
    )
    .unwrap_err();
    assert_eq!(
        e,
        BatchError::Count {
            what: "vs",
            expected: 3 * nv,
            got: 2 * nv
        }
    );
    let mut poses = vec![Pose::IDENTITY; 3];
    let e = batch::frame_placements(&model, &qs, &[99], &mut poses, &options).unwrap_err();
    assert!(
        matches!(e, BatchError::NoSuchFrame { frame: 99, .. }),
        "{e:?}"
    );
    // An empty batch is no work, not an error.
    batch::gravity_torques(&model, &[], &mut [], &options).unwrap();
}

#[test]
fn a_massless_subtree_stops_aba_at_its_first_configuration_with_the_joint_named() {
    use kinetree::math::Vec3;
    use kinetree::model::{JointKind, JointSpec, ModelBuilder};
    use kinetree::spatial::Inertia;
    let model = ModelBuilder::new("massless")
        .link("base")
        .link("tip")
        .joint_spec(JointSpec::new(
            "hinge",
            JointKind::Continuous,
            "base",
            "tip",
            Pose::IDENTITY,
            Vec3::Z,
        ))
        .build()
        .unwrap();
    assert_eq!(model.inertias()[1], Inertia::ZERO);
    let qs = vec![0.1; 6];
    let mut ddq = vec![0.0; 6];
    let e = batch::aba(&model, &qs, &qs, &qs, &mut ddq, &BatchOptions::default()).unwrap_err();
    assert_eq!(
        e,
        BatchError::Singular {
            configuration: 0,
            joint: "hinge".into()
        }
    );
}
