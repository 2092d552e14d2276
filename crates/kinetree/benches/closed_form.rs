//! Criterion benchmarks of closed-form IK: every solution of one pose on
//! published arms (UR5e, PUMA 560, a KUKA KR-type offset shoulder) and the
//! nearest one through the IK solver's `auto`, beside Levenberg–Marquardt on
//! the same targets. Before them, a pass over random members of each family
//! prints the mean and the largest time of one call (`kinetree ik-bench
//! META.json --all-solutions` runs the corpus's TRAC-IK targets).

use std::hint::black_box;
use std::time::Instant;

use criterion::{criterion_group, criterion_main, Criterion};

#[path = "../tests/common/arms.rs"]
mod arms;
use arms::{kr_offset, puma560, random_member, ur5e};
use kinetree::ik::closed_form::{ArmChain, ArmOptions, ArmSolutions};
use kinetree::ik::{default_seed, Goal, GoalKind, IkOptions, IkSolver, Solver};
use kinetree::kinematics::frames_forward_kinematics;
use kinetree::model::configuration;
use kinetree::random::Rng;
use kinetree::spatial::Pose;
use kinetree::{Data, Model};

/// Tool poses (base frame) at random configurations within limits.
fn targets(model: &Model, n: usize) -> Vec<Pose> {
    let mut rng = Rng::new(1);
    let mut data = Data::new(model);
    let tool = model.frame_id("tool").expect("a DH arm has a tool");
    (0..n)
        .map(|_| {
            let q = configuration::random(model, &mut rng);
            frames_forward_kinematics(model, &mut data, &q).expect("q fits the model");
            data.world_from_frame[tool]
        })
        .collect()
}

fn chain(model: &Model) -> ArmChain {
    ArmChain::new(
        model,
        model.frame_id("base"),
        model.frame_id("tool").expect("tool"),
    )
    .expect("a closed-form arm")
}

/// Mean and largest µs of one all-solutions call over random members.
fn print_family_spread() {
    let names = [
        "spherical wrist, 2 ∥ 3",
        "spherical wrist, 1 ∩ 2",
        "three parallel (UR)",
        "spherical shoulder",
    ];
    let mut rng = Rng::new(5);
    let mut out = ArmSolutions::default();
    for (f, name) in names.iter().enumerate() {
        let (mut total, mut worst, mut calls) = (0.0, 0.0f64, 0usize);
        for _ in 0..6 {
            let model = random_member(&mut rng, f);
            let arm = chain(&model);
            for t in &targets(&model, 2000) {
                let t0 = Instant::now();
                arm.solve(t, None, &ArmOptions::default(), &mut out);
                let us = t0.elapsed().as_secs_f64() * 1e6;
                total += us;
                worst = worst.max(us);
                calls += 1;
            }
        }
        eprintln!(
            "closed form, random members, {name}: mean {:.2} µs, max {:.1} µs over {calls} calls",
            total / calls as f64,
            worst
        );
    }
}

fn closed_form(c: &mut Criterion) {
    print_family_spread();
    let mut group = c.benchmark_group("closed_form");
    let mut out = ArmSolutions::default();
    for model in [ur5e(), puma560(), kr_offset()] {
        let arm = chain(&model);
        let poses = targets(&model, 256);
        let mut i = 0;
        group.bench_function(format!("{}_all_solutions", model.name()), |b| {
            b.iter(|| {
                i = (i + 1) % poses.len();
                arm.solve(&poses[i], None, &ArmOptions::default(), &mut out);
                black_box(out.solutions.len())
            })
        });
    }
    let model = ur5e();
    let tool = model.frame_id("tool").expect("tool");
    let poses = targets(&model, 256);
    let seed = default_seed(&model);
    let mut solver = IkSolver::new(&model);
    for (label, solver_kind) in [("auto", Solver::Auto), ("lm", Solver::LevenbergMarquardt)] {
        let options = IkOptions {
            solver: solver_kind,
            ..Default::default()
        };
        let mut i = 0;
        group.bench_function(format!("ur5e_nearest_{label}"), |b| {
            b.iter(|| {
                i = (i + 1) % poses.len();
                let goal = [Goal::new(tool, poses[i], GoalKind::Pose)];
                black_box(solver.solve(&goal, &seed, &options).converged)
            })
        });
    }
    group.finish();
}

criterion_group!(benches, closed_form);
criterion_main!(benches);
