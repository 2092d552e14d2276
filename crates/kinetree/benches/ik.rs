//! Criterion benchmarks of the IK solvers on the built-in models: one solve
//! per iteration, cycling through 256 random reachable targets.
//! (`kinetree ik-bench META.json` runs the TRAC-IK protocol on the corpus arms.)

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use kinetree::ik::ccd::{ccd, CharacterOptions};
use kinetree::ik::closed_form::{two_bone, TwoBone, TwoBoneOptions};
use kinetree::ik::fabrik::fabrik;
use kinetree::ik::{default_seed, Goal, GoalKind, IkOptions, IkSolver};
use kinetree::kinematics::frames_forward_kinematics;
use kinetree::math::Vec3;
use kinetree::model::{builtin, configuration};
use kinetree::random::Rng;
use kinetree::spatial::Pose;
use kinetree::{Data, Model};

/// Poses of `frame` at random configurations within limits.
fn targets(model: &Model, frame: usize) -> Vec<Pose> {
    let mut rng = Rng::new(1);
    let mut data = Data::new(model);
    (0..256)
        .map(|_| {
            let q = configuration::random(model, &mut rng);
            frames_forward_kinematics(model, &mut data, &q).expect("q fits the model");
            data.world_from_frame[frame]
        })
        .collect()
}

fn ik(c: &mut Criterion) {
    let mut group = c.benchmark_group("ik");

    // The default solver (Levenberg–Marquardt with restarts) on a 6-DOF arm, full pose.
    let arm = builtin::arm6();
    let tool = arm.frame_id("tool0").expect("arm6 has tool0");
    let poses = targets(&arm, tool);
    let seed = default_seed(&arm);
    // (LM named: auto takes arm6's closed form; see benches/closed_form.rs.)
    let options = IkOptions {
        solver: kinetree::ik::Solver::LevenbergMarquardt,
        ..Default::default()
    };
    let mut solver = IkSolver::new(&arm);
    let mut i = 0;
    group.bench_function("arm6_pose_lm", |b| {
        b.iter(|| {
            i = (i + 1) % poses.len();
            let goal = [Goal::new(tool, poses[i], GoalKind::Pose)];
            black_box(solver.solve(&goal, &seed, &options).converged)
        })
    });

    // The character solvers and LM on ten ball joints, tip position.
    let chain = builtin::by_name("chain10_ball").expect("built-in chain10_ball");
    let tip = chain.frame_id("tip").expect("chain10_ball has tip");
    let poses = targets(&chain, tip);
    let neutral = configuration::neutral(&chain);
    let mut data = Data::new(&chain);
    let character = CharacterOptions {
        tolerance: 1e-4,
        max_iterations: 500,
        ..Default::default()
    };
    let position = IkOptions {
        tolerance: 1e-4,
        ..Default::default()
    };
    let mut solver = IkSolver::new(&chain);
    for name in ["ccd", "fabrik", "lm"] {
        let mut i = 0;
        group.bench_function(format!("chain10_ball_position_{name}"), |b| {
            b.iter(|| {
                i = (i + 1) % poses.len();
                let goal = [Goal::new(tip, poses[i], GoalKind::Position)];
                let report = match name {
                    "ccd" => ccd(&chain, &mut data, &neutral, &goal, &character),
                    "fabrik" => fabrik(&chain, &mut data, &neutral, &goal, &character),
                    _ => solver.solve(&goal, &neutral, &position),
                };
                black_box(report.converged)
            })
        });
    }

    // Closed form: the humanoid's left leg (0.88 m) with a pole in front of the knee.
    let humanoid = builtin::humanoid();
    let joint = |name: &str| humanoid.joint_id(name).expect("humanoid joint");
    let limb = TwoBone {
        root: joint("left_hip"),
        mid: joint("left_knee"),
        tip: humanoid.frame_id("left_ankle").expect("humanoid ankle"),
    };
    let q = configuration::neutral(&humanoid);
    let mut data = Data::new(&humanoid);
    frames_forward_kinematics(&humanoid, &mut data, &q).expect("neutral q fits");
    let hip = data.world_from_joint[limb.root].translation;
    let mut rng = Rng::new(2);
    let points: Vec<Vec3> = (0..256)
        .map(|_| {
            let d = Vec3::new(
                rng.uniform(-0.4, 0.4),
                rng.uniform(-0.3, 0.3),
                rng.uniform(-0.8, -0.3),
            );
            hip + d
        })
        .collect();
    let limb_options = TwoBoneOptions {
        pole: hip + Vec3::new(1.0, 0.0, -0.4),
        twist: 0.0,
        soften: 0.0,
    };
    let mut i = 0;
    group.bench_function("humanoid_leg_two_bone", |b| {
        b.iter(|| {
            i = (i + 1) % points.len();
            black_box(two_bone(&humanoid, &mut data, &q, &limb, points[i], &limb_options).is_ok())
        })
    });
    group.finish();
}

criterion_group!(benches, ik);
criterion_main!(benches);
