//! Criterion benchmarks of closed-form IK: every solution of one pose on
//! published arms (UR5e, PUMA 560, a KUKA KR-type offset shoulder) and the
//! nearest one through the IK solver's `auto`, beside Levenberg–Marquardt on
//! the same targets. Before them, a pass over random members of each family
//! prints the mean and the largest time of one call (`kinetree ik-bench
//! META.json --all-solutions` runs the corpus's TRAC-IK targets).

use std::f64::consts::{FRAC_PI_2, PI, TAU};
use std::hint::black_box;
use std::time::Instant;

use criterion::{criterion_group, criterion_main, Criterion};
use kinetree::ik::closed_form::{ArmChain, ArmOptions, ArmSolutions};
use kinetree::ik::{default_seed, Goal, GoalKind, IkOptions, IkSolver, Solver};
use kinetree::kinematics::frames_forward_kinematics;
use kinetree::math::Real;
use kinetree::model::configuration;
use kinetree::model::dh::{dh_arm, DhRow};
use kinetree::random::Rng;
use kinetree::spatial::Pose;
use kinetree::{Data, Model};

fn arm(name: &str, rows: &[(Real, Real, Real)], limit: Real) -> Model {
    let rows: Vec<DhRow> = rows
        .iter()
        .map(|&(d, a, alpha)| DhRow::new(d, a, alpha, limit))
        .collect();
    dh_arm(name, &rows).expect("a DH table builds")
}

fn ur5e() -> Model {
    arm(
        "ur5e",
        &[
            (0.1625, 0.0, FRAC_PI_2),
            (0.0, -0.425, 0.0),
            (0.0, -0.3922, 0.0),
            (0.1333, 0.0, FRAC_PI_2),
            (0.0997, 0.0, -FRAC_PI_2),
            (0.0996, 0.0, 0.0),
        ],
        TAU,
    )
}

fn puma560() -> Model {
    arm(
        "puma560",
        &[
            (0.0, 0.0, FRAC_PI_2),
            (0.0, 0.4318, 0.0),
            (0.15005, 0.0203, -FRAC_PI_2),
            (0.4318, 0.0, FRAC_PI_2),
            (0.0, 0.0, -FRAC_PI_2),
            (0.0, 0.0, 0.0),
        ],
        PI,
    )
}

fn kr_offset() -> Model {
    arm(
        "kr_offset",
        &[
            (0.675, 0.26, -FRAC_PI_2),
            (0.0, 0.68, 0.0),
            (0.0, 0.035, -FRAC_PI_2),
            (0.67, 0.0, FRAC_PI_2),
            (0.0, 0.0, -FRAC_PI_2),
            (0.158, 0.0, 0.0),
        ],
        PI,
    )
}

/// A random member of family `f` (0: spherical wrist, axes 2 ∥ 3; 1:
/// spherical wrist, axes 1 and 2 meeting; 2: UR type; 3: spherical shoulder).
fn random_member(rng: &mut Rng, f: usize) -> Model {
    let mut l = [0.0; 12];
    for x in l.iter_mut() {
        *x = rng.uniform(0.05, 0.6);
    }
    let twist = |x: Real| if x > 0.3 { 1.0 } else { -1.0 } * (0.4 + x * 2.0).min(2.7);
    let rows: Vec<(Real, Real, Real)> = match f {
        0 => vec![
            (l[0], l[1], twist(l[2])),
            (l[3], l[4], 0.0),
            (l[5], l[6], twist(l[7])),
            (l[8], 0.0, twist(l[9])),
            (0.0, 0.0, twist(l[10])),
            (l[11], 0.0, 0.0),
        ],
        1 => vec![
            (l[0], 0.0, twist(l[2])),
            (l[3], l[4], twist(l[1])),
            (l[5], l[6], twist(l[7])),
            (l[8], 0.0, twist(l[9])),
            (0.0, 0.0, twist(l[10])),
            (l[11], 0.0, 0.0),
        ],
        2 => vec![
            (l[0], l[1], twist(l[2])),
            (l[3], l[4], 0.0),
            (l[5], l[6], 0.0),
            (l[8], l[7], twist(l[9])),
            (l[10], 0.0, twist(l[2] + 0.1)),
            (l[11], 0.0, 0.0),
        ],
        _ => vec![
            (l[0], 0.0, twist(l[1])),
            (0.0, 0.0, twist(l[2])),
            (l[3], l[4], twist(l[5])),
            (l[6], l[7], twist(l[8])),
            (l[9], 0.0, twist(l[10])),
            (l[11], 0.0, 0.0),
        ],
    };
    arm("member", &rows, PI)
}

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
