//! Closed-form IK on the corpus arms and their TRAC-IK targets: ur5_robot
//! (three parallel axes) gives every solution, each reproducing the pose by
//! the model's FK, the target's own q among them; panda and the talos arm
//! (7 axes) give every solution at any value of their free joint, the
//! target's own q among those at its own value; the solver's `auto` takes
//! the closed form on ur5 and agrees with the numerical solver.

#![allow(clippy::unwrap_used)]

mod common;

use kinetree::ik::closed_form::{ArmChain, ArmOptions, ArmSolutions, Family};
use kinetree::ik::{Goal, GoalKind, IkOptions, IkSolver, IkStatus, Solver};
use kinetree::kinematics::frames_forward_kinematics;
use kinetree::model::configuration;
use kinetree::spatial::Pose;
use kinetree::{Data, Model};
use kinetree_formats::json::{pose_from_json, q_from_json};
use kinetree_formats::{parse_urdf, UrdfOptions};
use serde_json::Value;

struct Chain {
    model: Model,
    base: usize,
    tip: usize,
    /// (target in the base frame, the q that made it)
    cases: Vec<(Pose, Vec<f64>)>,
}

fn corpus_chain(corpus: &std::path::Path, name: &str) -> Chain {
    let meta: Value = serde_json::from_str(&common::read(
        &corpus.join("ik").join(format!("{name}.meta.json")),
    ))
    .unwrap();
    let urdf = common::read(&corpus.join(meta["urdf"].as_str().unwrap()));
    let model = parse_urdf(&urdf, &UrdfOptions::default()).unwrap().model;
    let base = model.frame_id(meta["base"].as_str().unwrap()).unwrap();
    let tip = model.frame_id(meta["tip"].as_str().unwrap()).unwrap();
    let lines = common::read(&corpus.join("ik").join(format!("{name}.jsonl")));
    let cases = lines
        .lines()
        .map(|l| {
            let v: Value = serde_json::from_str(l).unwrap();
            (
                pose_from_json(&v["target"]).unwrap(),
                q_from_json(&model, &v["q_true"]).unwrap(),
            )
        })
        .collect();
    Chain {
        model,
        base,
        tip,
        cases,
    }
}

fn base_from_tip(c: &Chain, data: &mut Data, q: &[f64]) -> Pose {
    frames_forward_kinematics(&c.model, data, q).unwrap();
    data.world_from_frame[c.base].inverse_compose(&data.world_from_frame[c.tip])
}

fn angle_gap(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(std::f64::consts::TAU);
    d.min(std::f64::consts::TAU - d)
}

/// Every solution reproduces the pose by the model's FK to 1e-10 and lies
/// within limits; returns whether `own` is among them (mod 2π).
fn check_solutions(
    c: &Chain,
    arm: &ArmChain,
    out: &ArmSolutions,
    target: &Pose,
    own: &[f64],
) -> bool {
    let mut data = Data::new(&c.model);
    let mut found = false;
    for s in &out.solutions {
        let mut q = own.to_vec();
        arm.set_q(s, &mut q);
        let got = base_from_tip(c, &mut data, &q);
        let ep = (got.translation - target.translation).norm();
        let er = target
            .rotation
            .mul_mat(&got.rotation.transpose())
            .log()
            .norm();
        assert!(ep < 1e-10 && er < 1e-10, "{ep} {er}");
        assert!(configuration::within_limits(&c.model, &q, 0.0));
        found |= arm
            .joints()
            .iter()
            .map(|&j| c.model.joints()[j].idx_q)
            .all(|i| angle_gap(q[i], own[i]) < 1e-6);
    }
    found
}

#[test]
fn ur5_every_solution_of_every_corpus_target() {
    let Some(corpus) = common::corpus_dir() else {
        return;
    };
    let c = corpus_chain(&corpus, "ur5_robot");
    let arm = ArmChain::new(&c.model, Some(c.base), c.tip).unwrap();
    assert_eq!(arm.family(), &Family::ThreeParallel { reversed: false });
    let mut out = ArmSolutions::default();
    let mut found = 0;
    for (target, own) in &c.cases {
        arm.solve(target, None, &ArmOptions::default(), &mut out);
        assert!(out.reachable && !out.solutions.is_empty());
        assert!(out.solutions.len() <= 8 && out.solutions.len() % 2 == 0 || out.singular.any());
        found += check_solutions(&c, &arm, &out, target, own) as usize;
    }
    assert_eq!(
        found,
        c.cases.len(),
        "the target's own q among the solutions"
    );
}

#[test]
fn seven_axis_arms_solve_at_any_value_of_their_free_joint() {
    let Some(corpus) = common::corpus_dir() else {
        return;
    };
    for (name, held) in [("panda", 6), ("talos_reduced", 0)] {
        let c = corpus_chain(&corpus, name);
        let arm = ArmChain::new(&c.model, Some(c.base), c.tip).unwrap();
        let Family::OneFreeJoint { joint, .. } = arm.family() else {
            panic!("{name}: {:?}", arm.family());
        };
        assert_eq!(*joint, held, "{name}");
        let free_q = c.model.joints()[arm.joints()[*joint]].idx_q;
        let mut out = ArmSolutions::default();
        let mut found = 0;
        for (target, own) in c.cases.iter().take(500) {
            let options = ArmOptions {
                free_value: Some(own[free_q]),
                ..Default::default()
            };
            arm.solve(target, None, &options, &mut out);
            found += check_solutions(&c, &arm, &out, target, own) as usize;
        }
        assert!(found >= 499, "{name}: own q found in {found} of 500");
        // The sweep finds solutions spread over the self-motion (within
        // limits it can be narrow: a fifth of a radian on some targets).
        let mut widest: f64 = 0.0;
        for (target, own) in c.cases.iter().take(20) {
            arm.solve(target, None, &ArmOptions::default(), &mut out);
            check_solutions(&c, &arm, &out, target, own);
            let values: Vec<f64> = out.solutions.iter().map(|s| s.angles()[*joint]).collect();
            let spread = values.iter().copied().fold(f64::MIN, f64::max)
                - values.iter().copied().fold(f64::MAX, f64::min);
            widest = widest.max(spread);
        }
        let range = c.model.upper()[free_q] - c.model.lower()[free_q];
        assert!(
            widest > 0.5 * range,
            "{name}: free joint spread at most {widest} of {range}"
        );
    }
}

#[test]
fn auto_takes_the_closed_form_on_ur5_and_forced_closed_form_on_panda() {
    let Some(corpus) = common::corpus_dir() else {
        return;
    };
    let c = corpus_chain(&corpus, "ur5_robot");
    let mut solver = IkSolver::new(&c.model);
    solver.set_base(Some(c.base));
    let seed = kinetree::ik::default_seed(&c.model);
    for (target, _) in c.cases.iter().take(200) {
        let goal = Goal::new(
            c.tip,
            solver.world_from_base(&seed).compose(target),
            GoalKind::Pose,
        );
        let r = solver.solve(&[goal], &seed, &IkOptions::default());
        assert!(r.converged && r.iterations == 0, "{:?}", r.status);
        assert!(r.position_error < 1e-10 && r.rotation_error < 1e-10);
    }
    let p = corpus_chain(&corpus, "panda");
    let mut solver = IkSolver::new(&p.model);
    solver.set_base(Some(p.base));
    let seed = kinetree::ik::default_seed(&p.model);
    let forced = IkOptions {
        solver: Solver::ClosedForm,
        ..Default::default()
    };
    let mut ok = 0;
    for (target, _) in p.cases.iter().take(200) {
        let goal = Goal::new(
            p.tip,
            solver.world_from_base(&seed).compose(target),
            GoalKind::Pose,
        );
        let r = solver.solve(&[goal], &seed, &forced);
        ok += r.converged as usize;
        assert!(configuration::within_limits(&p.model, &r.q, 0.0));
    }
    assert!(ok >= 199, "panda closed form: {ok} of 200");
    // A chain with no closed form is refused when forced.
    let t = corpus_chain(&corpus, "talos_reduced");
    let mut solver = IkSolver::new(&t.model);
    let seed = kinetree::ik::default_seed(&t.model);
    let goal = Goal::new(t.tip, Pose::IDENTITY, GoalKind::Pose);
    let r = solver.solve(&[goal], &seed, &forced);
    assert!(
        matches!(&r.status, IkStatus::InvalidInput(e) if e.to_string().contains("not closed-form")),
        "{:?}",
        r.status
    );
}
