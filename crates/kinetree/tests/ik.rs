//! IK: every report tells the truth about its `q` (checked by FK), `q` stays
//! within limits, unreachable and invalid goals are reported as such, and
//! the closed-form, numerical and character solvers agree where they overlap.

#![allow(clippy::unwrap_used)]

use std::time::Duration;

use kinetree::ik::ccd::{ccd, CharacterOptions};
use kinetree::ik::closed_form::{two_bone, two_link_planar, TwoBone, TwoBoneOptions};
use kinetree::ik::fabrik::fabrik;
use kinetree::ik::{
    default_seed, Goal, GoalKind, IkInputError, IkOptions, IkReport, IkSolver, IkStatus, Solver,
};
use kinetree::kinematics::frames_forward_kinematics;
use kinetree::math::{Mat3, Vec3};
use kinetree::model::{builtin, configuration, JointKind};
use kinetree::random::Rng;
use kinetree::spatial::Pose;
use kinetree::{Data, Model};

/// Asserts that the report's errors are those of its q, measured by FK.
#[track_caller]
fn check_report(model: &Model, goals: &[Goal], r: &IkReport) {
    assert!(r.q.iter().all(|x| x.is_finite()), "q is finite");
    assert!(
        configuration::within_limits(model, &r.q, 1e-12),
        "q within limits"
    );
    let mut data = Data::new(model);
    frames_forward_kinematics(model, &mut data, &r.q).unwrap();
    let (mut p, mut a): (f64, f64) = (0.0, 0.0);
    for g in goals {
        let pose = data.world_from_frame[g.frame];
        if g.constrains_position() {
            p = p.max((pose.translation - g.target.translation).norm());
        }
        if g.constrains_rotation() {
            a = a.max(
                g.target
                    .rotation
                    .mul_mat(&pose.rotation.transpose())
                    .log()
                    .norm(),
            );
        }
    }
    assert!(
        (p - r.position_error).abs() < 1e-12,
        "position error {p} vs reported {}",
        r.position_error
    );
    assert!(
        (a - r.rotation_error).abs() < 1e-12,
        "rotation error {a} vs reported {}",
        r.rotation_error
    );
    if r.converged {
        assert_eq!(r.status, IkStatus::Converged);
    }
}

/// The default options with a budget of restarts instead of time, and time
/// enough for it on a loaded machine: results do not depend on the clock.
fn budgeted() -> IkOptions {
    IkOptions {
        max_time: GENEROUS_TIME,
        max_restarts: 200,
        ..Default::default()
    }
}

/// A time budget that a test's solves never reach.
const GENEROUS_TIME: Duration = Duration::from_secs(60);

fn random_reachable_pose(model: &Model, frame: usize, rng: &mut Rng) -> (Pose, Vec<f64>) {
    let q = configuration::random(model, rng);
    let mut data = Data::new(model);
    frames_forward_kinematics(model, &mut data, &q).unwrap();
    (data.world_from_frame[frame], q)
}

#[test]
fn every_numerical_solver_reports_truthfully_and_lm_solves_the_arm() {
    let model = builtin::arm6();
    let tool = model.frame_id("tool0").unwrap();
    let mut solver = IkSolver::new(&model);
    let seed = default_seed(&model);
    for s in Solver::NAMES {
        let kind = Solver::from_name(s).unwrap();
        let options = IkOptions {
            solver: kind,
            max_restarts: 2000,
            ..budgeted()
        };
        let mut rng = Rng::new(17);
        let mut solved = 0;
        for _ in 0..40 {
            let (target, _) = random_reachable_pose(&model, tool, &mut rng);
            let goals = [Goal::new(tool, target, GoalKind::Pose)];
            let r = solver.solve(&goals, &seed, &options);
            check_report(&model, &goals, &r);
            if r.converged {
                assert!(r.position_error <= 1e-5 && r.rotation_error <= 1e-5);
                solved += 1;
            }
        }
        let needed = match kind {
            Solver::Auto | Solver::LevenbergMarquardt => 40,
            Solver::JacobianTranspose => 0,
            _ => 30,
        };
        assert!(solved >= needed, "{s}: solved {solved} of 40");
    }
}

#[test]
fn solves_are_reproducible_for_a_seed() {
    let model = builtin::arm6();
    let tool = model.frame_id("tool0").unwrap();
    let (target, _) = random_reachable_pose(&model, tool, &mut Rng::new(5));
    let goals = [Goal::new(tool, target, GoalKind::Pose)];
    let options = IkOptions {
        max_restarts: 20,
        max_time: Duration::from_secs(10),
        ..Default::default()
    };
    let a = IkSolver::new(&model).solve(&goals, &default_seed(&model), &options);
    let b = IkSolver::new(&model).solve(&goals, &default_seed(&model), &options);
    assert_eq!(a.q, b.q);
    assert_eq!(a.iterations, b.iterations);
}

#[test]
fn unreachable_targets_return_the_closest_configuration() {
    let model = builtin::arm6();
    let tool = model.frame_id("tool0").unwrap();
    let target = Pose::from_translation(Vec3::new(3.0, 0.0, 0.5));
    let goals = [Goal::new(tool, target, GoalKind::Position)];
    let r = IkSolver::new(&model).solve(&goals, &default_seed(&model), &budgeted());
    check_report(&model, &goals, &r);
    assert!(!r.converged);
    assert_eq!(r.status, IkStatus::Unreachable);
    // The arm stretches towards it: about 3 m minus its reach (~1 m).
    assert!(
        r.position_error > 1.8 && r.position_error < 2.3,
        "{}",
        r.position_error
    );
    // Reachable by distance but excluded by the limits: planar2 cannot fold to its base.
    let planar = builtin::planar2();
    let tip = planar.frame_id("tip").unwrap();
    let goals = [Goal::new(
        tip,
        Pose::from_translation(Vec3::new(0.05, 0.0, 0.0)),
        GoalKind::Position,
    )];
    let mut limited = planar.clone();
    limited.set_position_limits(2, &[-1.0], &[1.0]).unwrap();
    let r = IkSolver::new(&limited).solve(&goals, &[0.0, 0.0], &budgeted());
    check_report(&limited, &goals, &r);
    assert!(!r.converged && r.position_error > 0.1);
}

#[test]
fn invalid_goals_are_reported_not_solved() {
    let model = builtin::arm6();
    let tool = model.frame_id("tool0").unwrap();
    let mut solver = IkSolver::new(&model);
    let seed = default_seed(&model);
    let nan = Pose::from_translation(Vec3::new(f64::NAN, 0.0, 0.0));
    let r = solver.solve(
        &[Goal::new(tool, nan, GoalKind::Position)],
        &seed,
        &budgeted(),
    );
    assert!(matches!(r.status, IkStatus::InvalidInput(_)) && !r.converged);
    let skew = Pose::new(Mat3::IDENTITY.scale(2.0), Vec3::ZERO);
    let r = solver.solve(&[Goal::new(tool, skew, GoalKind::Pose)], &seed, &budgeted());
    assert!(matches!(
        r.status,
        IkStatus::InvalidInput(IkInputError::NotARotation { goal: 0, .. })
    ));
    let r = solver.solve(
        &[Goal::new(tool, Pose::IDENTITY, GoalKind::Pose)],
        &seed[..3],
        &budgeted(),
    );
    assert!(matches!(r.status, IkStatus::InvalidInput(_)));
    assert_eq!(r.q.len(), model.nq());
    let r = solver.solve(
        &[Goal::new(999, Pose::IDENTITY, GoalKind::Pose)],
        &seed,
        &budgeted(),
    );
    assert!(matches!(r.status, IkStatus::InvalidInput(_)));
    // The base frame itself: nothing moves it.
    solver.set_base(Some(tool));
    let r = solver.solve(
        &[Goal::new(tool, Pose::IDENTITY, GoalKind::Pose)],
        &seed,
        &budgeted(),
    );
    assert!(matches!(r.status, IkStatus::InvalidInput(_)));
}

#[test]
fn closed_form_two_link_agrees_with_the_numerical_solver() {
    let model = builtin::planar2();
    let tip = model.frame_id("tip").unwrap();
    let mut rng = Rng::new(3);
    let mut solver = IkSolver::new(&model);
    let mut data = Data::new(&model);
    for _ in 0..100 {
        let (x, y) = (rng.uniform(-1.9, 1.9), rng.uniform(-1.9, 1.9));
        let ([up, down], reachable) = two_link_planar(1.0, 1.0, x, y);
        let d = (x * x + y * y).sqrt();
        assert_eq!(reachable, d <= 2.0);
        for s in [up, down] {
            frames_forward_kinematics(&model, &mut data, &[s.theta1, s.theta2]).unwrap();
            let p = data.world_from_frame[tip].translation;
            let want = if reachable {
                Vec3::new(x, y, 0.0)
            } else {
                Vec3::new(x, y, 0.0).scale(2.0 / d)
            };
            assert!(p.max_abs_diff(want) < 1e-9, "{p:?} vs {want:?}");
        }
        if !reachable {
            continue;
        }
        let goals = [Goal::new(
            tip,
            Pose::from_translation(Vec3::new(x, y, 0.0)),
            GoalKind::Position,
        )];
        let r = solver.solve(&goals, &[0.1, 0.5], &budgeted());
        assert!(r.converged);
        let wrap = kinetree::model::wrap_angle;
        let matches = |s: &kinetree::ik::closed_form::TwoLinkSolution| {
            wrap(s.theta1 - r.q[0]).abs() < 1e-4 && wrap(s.theta2 - r.q[1]).abs() < 1e-4
        };
        assert!(
            matches(&up) || matches(&down),
            "{:?} vs {up:?} / {down:?}",
            r.q
        );
    }
}

/// The humanoid's left leg (a ball hip, a hinge knee, 0.88 m long), the
/// humanoid standing 1 m up, and where its hip is then.
fn humanoid_left_leg() -> (Model, TwoBone, Vec<f64>, Vec3) {
    let model = builtin::humanoid();
    let limb = TwoBone {
        root: model.joint_id("left_hip").unwrap(),
        mid: model.joint_id("left_knee").unwrap(),
        tip: model.frame_id("left_ankle").unwrap(),
    };
    let mut data = Data::new(&model);
    let mut q = configuration::neutral(&model);
    q[2] = 1.0;
    frames_forward_kinematics(&model, &mut data, &q).unwrap();
    let hip_at = data.world_from_joint[limb.root].translation;
    (model, limb, q, hip_at)
}

#[test]
fn two_bone_reaches_with_the_knee_towards_the_pole() {
    let (model, limb, q, hip_at) = humanoid_left_leg();
    let (hip, knee, ankle_frame) = (limb.root, limb.mid, limb.tip);
    let mut data = Data::new(&model);
    // A point 0.7 m below and a bit forward of the hip: reachable (legs 0.88 m).
    let target = hip_at + Vec3::new(0.2, 0.05, -0.65);
    let pole = hip_at + Vec3::new(1.0, 0.0, -0.4);
    let options = TwoBoneOptions {
        pole,
        twist: 0.0,
        soften: 0.0,
    };
    let r = two_bone(&model, &mut data, &q, &limb, target, &options).unwrap();
    assert!(r.reached, "error {}", r.position_error);
    assert!(r.position_error < 1e-9);
    assert!(configuration::within_limits(&model, &r.q, 1e-12));
    // The knee bends towards the pole (forward, +x).
    frames_forward_kinematics(&model, &mut data, &r.q).unwrap();
    let knee_at = data.world_from_joint[knee].translation;
    let axis = (target - hip_at).normalized().unwrap();
    let off = knee_at - hip_at - axis.scale((knee_at - hip_at).dot(axis));
    assert!(off.x() > 0.05, "knee offset {off:?}");
    // Out of reach: not reached, the leg straight towards the target.
    let far = hip_at + Vec3::new(0.0, 0.0, -2.0);
    let r = two_bone(&model, &mut data, &q, &limb, far, &options).unwrap();
    assert!(!r.reached);
    assert!(
        (r.position_error - (2.0 - 0.88)).abs() < 1e-6,
        "{}",
        r.position_error
    );
    // Softened near full extension: the tip stops short, smoothly.
    let near_full = hip_at + Vec3::new(0.0, 0.0, -0.87);
    let soft = TwoBoneOptions {
        soften: 0.05,
        ..options
    };
    let r = two_bone(&model, &mut data, &q, &limb, near_full, &soft).unwrap();
    assert!(r.position_error > 1e-4 && r.position_error < 0.05);
    // Wrong joint kinds are errors.
    let wrong = TwoBone {
        root: knee,
        mid: hip,
        tip: ankle_frame,
    };
    assert!(two_bone(&model, &mut data, &q, &wrong, target, &options).is_err());
}

#[test]
fn ccd_and_fabrik_reach_on_a_ten_link_chain() {
    // builtin:chain10: ten 0.1 m links on hinges alternating about z and y (±1.5 rad); chain10_ball on ball joints.
    for (kind, name) in [
        (JointKind::Revolute, "chain10"),
        (JointKind::Spherical, "chain10_ball"),
    ] {
        let model = builtin::by_name(name).unwrap();
        let tip = model.frame_id("tip").unwrap();
        let mut data = Data::new(&model);
        let mut rng = Rng::new(21);
        let options = CharacterOptions {
            tolerance: 1e-4,
            max_iterations: 500,
            ..Default::default()
        };
        let (mut ok_ccd, mut ok_fabrik, mut close_fabrik) = (0, 0, 0);
        for _ in 0..30 {
            let (target, _) = random_reachable_pose(&model, tip, &mut rng);
            let goals = [Goal::new(tip, target, GoalKind::Position)];
            let seed = configuration::neutral(&model);
            let a = ccd(&model, &mut data, &seed, &goals, &options);
            check_report(&model, &goals, &a);
            let b = fabrik(&model, &mut data, &seed, &goals, &options);
            check_report(&model, &goals, &b);
            ok_ccd += a.converged as usize;
            ok_fabrik += b.converged as usize;
            close_fabrik += (b.position_error < 1e-2) as usize;
        }
        assert!(ok_ccd >= 27, "{kind:?}: CCD reached {ok_ccd} of 30");
        if kind == JointKind::Spherical {
            assert!(
                ok_fabrik >= 27,
                "{kind:?}: FABRIK reached {ok_fabrik} of 30"
            );
        } else {
            // Hinges slow FABRIK down (its proposals ignore the hinge planes): close, not exact.
            assert!(
                close_fabrik >= 24,
                "{kind:?}: FABRIK within 1 cm in {close_fabrik} of 30"
            );
        }
    }
}

#[test]
fn several_effectors_on_a_tree() {
    let model = builtin::humanoid();
    let hands = [
        model.frame_id("left_hand").unwrap(),
        model.frame_id("right_hand").unwrap(),
    ];
    let foot = model.frame_id("left_foot").unwrap();
    let mut data = Data::new(&model);
    let mut q = configuration::neutral(&model);
    q[2] = 1.0;
    // A character's rest pose: knees and elbows slightly bent (CCD cannot
    // unlock a hinge that sits on its limit; see ARCHITECTURE.md).
    for (joint, value) in [
        ("left_knee", 0.3),
        ("right_knee", 0.3),
        ("left_elbow", -0.3),
        ("right_elbow", -0.3),
    ] {
        q[model.joints()[model.joint_id(joint).unwrap()].idx_q] = value;
    }
    frames_forward_kinematics(&model, &mut data, &q).unwrap();
    let at = |f: usize| data.world_from_frame[f].translation;
    let targets = [
        at(hands[0]) + Vec3::new(0.25, 0.0, 0.3),
        at(hands[1]) + Vec3::new(0.2, -0.1, 0.25),
        at(foot) + Vec3::new(0.15, 0.0, 0.1),
    ];
    let goals: Vec<Goal> = [hands[0], hands[1], foot]
        .iter()
        .zip(targets)
        .map(|(&f, t)| Goal::new(f, Pose::from_translation(t), GoalKind::Position))
        .collect();
    // Numerical, with the pelvis held (the base) and a rest pose.
    let mut solver = IkSolver::new(&model);
    solver.set_base(model.frame_id("pelvis"));
    let options = IkOptions {
        rest_pose: Some(q.clone()),
        ..Default::default()
    };
    let r = solver.solve(&goals, &q, &options);
    check_report(&model, &goals, &r);
    assert!(r.converged, "{:?} {}", r.status, r.position_error);
    // The rest pose resolves redundancy: no farther from it than without.
    let plain = solver.solve(&goals, &q, &budgeted());
    let distance = |x: &[f64]| x.iter().zip(&q).map(|(a, b)| (a - b).powi(2)).sum::<f64>();
    assert!(
        distance(&r.q) <= distance(&plain.q) + 1e-12,
        "{} vs {}",
        distance(&r.q),
        distance(&plain.q)
    );
    assert_eq!(&r.q[..7], &q[..7], "the base did not move");
    // The character solvers on the same tree (hands share the chest).
    let char_options = CharacterOptions {
        base: model.frame_id("pelvis"),
        max_iterations: 300,
        ..Default::default()
    };
    for (name, r) in [
        ("ccd", ccd(&model, &mut data, &q, &goals, &char_options)),
        (
            "fabrik",
            fabrik(&model, &mut data, &q, &goals, &char_options),
        ),
    ] {
        check_report(&model, &goals, &r);
        frames_forward_kinematics(&model, &mut data, &r.q).unwrap();
        let each: Vec<f64> = goals
            .iter()
            .map(|g| (data.world_from_frame[g.frame].translation - g.target.translation).norm())
            .collect();
        assert!(
            r.converged,
            "{name}: {} after {} iterations; per goal {each:?}",
            r.position_error, r.iterations
        );
        assert_eq!(&r.q[..7], &q[..7]);
    }
}

#[test]
fn a_secondary_goal_is_met_in_the_null_space_of_the_first() {
    // chain10: ten hinges; the tip's position leaves seven DOF of redundancy,
    // enough to place the middle link too (both targets from one configuration).
    let model = builtin::by_name("chain10").unwrap();
    let (tip, middle) = (
        model.frame_id("tip").unwrap(),
        model.frame_id("l5").unwrap(),
    );
    let mut solver = IkSolver::new(&model);
    let seed = configuration::neutral(&model);
    let options = budgeted();
    let mut rng = Rng::new(5);
    let mut data = Data::new(&model);
    let (mut met, mut closer) = (0, 0);
    for _ in 0..20 {
        let q_true = configuration::random(&model, &mut rng);
        frames_forward_kinematics(&model, &mut data, &q_true).unwrap();
        let primary = [Goal::new(
            tip,
            data.world_from_frame[tip],
            GoalKind::Position,
        )];
        let secondary = [Goal::new(
            middle,
            data.world_from_frame[middle],
            GoalKind::Position,
        )];
        let plain = solver.solve(&primary, &seed, &options);
        let r = solver.solve_prioritized(&primary, &secondary, &seed, &options);
        check_report(&model, &primary, &r);
        assert!(r.converged, "{:?}", r.status);
        assert!(
            r.position_error <= 1e-5,
            "primary kept: {}",
            r.position_error
        );
        // The secondary error is reported truthfully, by FK.
        let (p2, a2) = r.secondary_errors.unwrap();
        frames_forward_kinematics(&model, &mut data, &r.q).unwrap();
        let truth =
            (data.world_from_frame[middle].translation - secondary[0].target.translation).norm();
        assert!((p2 - truth).abs() < 1e-12 && a2 == 0.0, "{p2} vs {truth}");
        frames_forward_kinematics(&model, &mut data, &plain.q).unwrap();
        let before =
            (data.world_from_frame[middle].translation - secondary[0].target.translation).norm();
        met += (p2 < 1e-4) as usize;
        closer += (p2 < before) as usize;
        assert!(p2 <= before + 1e-12, "never worse: {p2} vs {before}");
    }
    // A local method: from the branch the primary solve lands on, the
    // limits (±1.5 rad) do not always let the middle link reach its target
    // (measured: met to < 1e-5 m in 12 of 20, closer in all 20).
    assert!(met >= 10, "secondary met in {met} of 20");
    assert!(closer >= 18, "secondary closer in {closer} of 20");
    // Bad secondary goals are invalid input, like primary ones.
    let bad = [Goal::new(
        middle,
        Pose::from_translation(Vec3::new(f64::NAN, 0.0, 0.0)),
        GoalKind::Position,
    )];
    let primary = [Goal::new(
        tip,
        Pose::from_translation(Vec3::new(0.5, 0.0, 0.0)),
        GoalKind::Position,
    )];
    let r = solver.solve_prioritized(&primary, &bad, &seed, &options);
    assert!(
        matches!(r.status, IkStatus::InvalidInput(ref e) if e.to_string().contains("secondary goal 0")),
        "{:?}",
        r.status
    );
}

#[test]
fn huge_targets_are_unreachable_with_finite_errors() {
    let model = builtin::arm6();
    let tool = model.frame_id("tool0").unwrap();
    let mut solver = IkSolver::new(&model);
    let seed = default_seed(&model);
    for x in [1e6, 1e300, -1e307] {
        let goals = [Goal::new(
            tool,
            Pose::from_translation(Vec3::new(x, x, 0.0)),
            GoalKind::Position,
        )];
        let r = solver.solve(&goals, &seed, &budgeted());
        assert_eq!(r.status, IkStatus::Unreachable, "{x}");
        assert!(
            r.position_error.is_finite() && r.position_error >= x.abs(),
            "{x}: {}",
            r.position_error
        );
        assert!(configuration::within_limits(&model, &r.q, 0.0));
    }
}

#[test]
fn the_time_budget_holds_while_restarting() {
    // planar2 moves its tip in the xy plane only: a point 0.5 m above it is
    // within the reach bound but never reached, so restarts go on until the budget ends.
    let model = builtin::planar2();
    let tip = model.frame_id("tip").unwrap();
    let goals = [Goal::new(
        tip,
        Pose::from_translation(Vec3::new(1.0, 0.0, 0.5)),
        GoalKind::Position,
    )];
    for ms in [0.05, 1.0] {
        let options = IkOptions {
            max_time: Duration::from_secs_f64(ms / 1000.0),
            ..Default::default()
        };
        // A fresh solver: its restart pool is drawn within this solve's budget.
        let mut solver = IkSolver::new(&model);
        let r = solver.solve(&goals, &default_seed(&model), &options);
        check_report(&model, &goals, &r);
        assert_eq!(r.status, IkStatus::TimeBudget, "{ms} ms");
        // The seed (stretched along x, a stationary point) is 1.118 m away, the best 0.5 m.
        assert!(
            r.position_error >= 0.5 - 1e-9 && r.position_error <= 1.1181,
            "{ms} ms: {}",
            r.position_error
        );
        // Restarts are unbounded: that the solve returned at all is the budget holding.
    }
    // With a budget of restarts instead, the closest point (0.5 m away) is found.
    let r = IkSolver::new(&model).solve(&goals, &default_seed(&model), &budgeted());
    check_report(&model, &goals, &r);
    assert_eq!(r.status, IkStatus::IterationCap);
    assert!(
        (r.position_error - 0.5).abs() < 1e-6,
        "{}",
        r.position_error
    );
}

#[test]
fn character_solvers_report_targets_beyond_reach() {
    // chain10: ten 0.1 m links, so 1.5 m along x is 0.5 m beyond the stretched tip.
    let model = builtin::by_name("chain10").unwrap();
    let tip = model.frame_id("tip").unwrap();
    let mut data = Data::new(&model);
    let seed = configuration::neutral(&model);
    let options = CharacterOptions::default();
    for far in [1.5, 1e300] {
        let goals = [Goal::new(
            tip,
            Pose::from_translation(Vec3::new(far, 0.0, 0.0)),
            GoalKind::Position,
        )];
        for r in [
            ccd(&model, &mut data, &seed, &goals, &options),
            fabrik(&model, &mut data, &seed, &goals, &options),
        ] {
            check_report(&model, &goals, &r);
            assert_eq!(r.status, IkStatus::Unreachable, "{far}");
            assert!(r.position_error.is_finite() && r.position_error >= far - 1.0 - 1e-9);
        }
    }
    // Reachable: not called unreachable, whatever the outcome.
    let near = [Goal::new(
        tip,
        Pose::from_translation(Vec3::new(0.5, 0.2, 0.1)),
        GoalKind::Position,
    )];
    let r = ccd(&model, &mut data, &seed, &near, &options);
    assert_ne!(r.status, IkStatus::Unreachable);
}

#[test]
fn two_bone_and_the_numerical_solver_agree_on_a_leg() {
    let (model, limb, q, hip_at) = humanoid_left_leg();
    let (knee, ankle) = (limb.mid, limb.tip);
    let mut data = Data::new(&model);
    let options = TwoBoneOptions {
        pole: hip_at + Vec3::new(1.0, 0.0, -0.4),
        twist: 0.0,
        soften: 0.0,
    };
    let mut solver = IkSolver::new(&model);
    solver.set_base(model.frame_id("pelvis"));
    let mut rng = Rng::new(9);
    let mut both = 0;
    for _ in 0..20 {
        let target = hip_at
            + Vec3::new(
                rng.uniform(-0.3, 0.3),
                rng.uniform(-0.2, 0.2),
                rng.uniform(-0.8, -0.4),
            );
        let closed = two_bone(&model, &mut data, &q, &limb, target, &options).unwrap();
        let goals = [Goal::new(
            ankle,
            Pose::from_translation(target),
            GoalKind::Position,
        )];
        let numeric = solver.solve(&goals, &q, &budgeted());
        check_report(&model, &goals, &numeric);
        // Where the closed form reaches, so does the numerical solver, and the knee
        // bends the same amount (the distance hip–ankle fixes it; the swing is free).
        if closed.reached {
            assert!(numeric.converged, "{:?}", numeric.status);
            let bend = |x: &[f64]| x[model.joints()[knee].idx_q].abs();
            assert!(
                (bend(&closed.q) - bend(&numeric.q)).abs() < 1e-3,
                "{} vs {}",
                bend(&closed.q),
                bend(&numeric.q)
            );
            both += 1;
        }
    }
    assert!(both >= 15, "both reached {both} of 20");
}
