//! Closed-form IK of whole arms built in code from published geometry (PUMA
//! 560, a KUKA KR-type offset shoulder, a UR5e) and random members of each
//! family: every solution reproduces the pose, the configuration that made
//! the pose is among them, no two are the same, and the count is the
//! family's. Chains that are not closed-form are refused with the reason.

#![allow(clippy::unwrap_used)]

mod common;

use common::arms::{arm, kr_offset, puma560, random_member, ur5e};
use kinetree::ik::closed_form::{
    analyse_chain, ArmChain, ArmOptions, ArmSolutions, Family, Positioning, StructureTolerance,
};
use kinetree::kinematics::frames_forward_kinematics;
use kinetree::math::{Real, Vec3};
use kinetree::model::{JointKind, ModelBuilder};
use kinetree::random::Rng;
use kinetree::spatial::Pose;
use kinetree::{Data, Model};
use std::f64::consts::{FRAC_PI_2, PI, TAU};

fn tip_pose(model: &Model, data: &mut Data, q: &[Real]) -> Pose {
    frames_forward_kinematics(model, data, q).unwrap();
    let base = model.frame_id("base").unwrap();
    let tip = model.frame_id("tool").unwrap();
    data.world_from_frame[base].inverse_compose(&data.world_from_frame[tip])
}

fn angle_gap(a: Real, b: Real) -> Real {
    let d = (a - b).rem_euclid(TAU);
    d.min(TAU - d)
}

/// The checks of one arm over `draws` random configurations within limits:
/// returns (draws where the drawn q was found, singular draws, counts seen).
fn check_arm(model: &Model, draws: usize, seed: u64, counts_allowed: &[usize]) -> (usize, usize) {
    let chain = ArmChain::new(
        model,
        model.frame_id("base"),
        model.frame_id("tool").unwrap(),
    )
    .unwrap_or_else(|e| panic!("{}: {e}", model.name()));
    let mut data = Data::new(model);
    let mut rng = Rng::new(seed);
    let mut out = ArmSolutions::default();
    let (mut found, mut singular) = (0, 0);
    for draw in 0..draws {
        let q = kinetree::model::configuration::random(model, &mut rng);
        let target = tip_pose(model, &mut data, &q);
        chain.solve(&target, None, &ArmOptions::default(), &mut out);
        assert!(out.reachable, "{} draw {draw}: unreachable", model.name());
        let mut qs = Vec::new();
        for s in &out.solutions {
            let mut qq = q.clone();
            chain.set_q(s, &mut qq);
            let got = tip_pose(model, &mut data, &qq);
            let ep = (got.translation - target.translation).norm();
            let er = target
                .rotation
                .mul_mat(&got.rotation.transpose())
                .log()
                .norm();
            assert!(
                ep < 1e-10 && er < 1e-10,
                "{} draw {draw}: {ep} {er} at {q:?}",
                model.name()
            );
            assert!(kinetree::model::configuration::within_limits(
                model, &qq, 0.0
            ));
            qs.push(s.angles().to_vec());
        }
        for (i, a) in qs.iter().enumerate() {
            for b in &qs[i + 1..] {
                let same = a.iter().zip(b).all(|(x, y)| angle_gap(*x, *y) < 1e-7);
                assert!(!same, "{} draw {draw}: a duplicate {a:?}", model.name());
            }
        }
        if out.singular.any() {
            singular += 1;
            continue;
        }
        assert!(
            counts_allowed.contains(&qs.len()),
            "{} draw {draw}: {} solutions",
            model.name(),
            qs.len()
        );
        let made = qs
            .iter()
            .any(|s| s.iter().zip(&q).all(|(x, y)| angle_gap(*x, *y) < 1e-6));
        found += made as usize;
    }
    (found, singular)
}

#[test]
fn published_arms_are_found_and_every_solution_holds() {
    for (model, family, counts) in [
        (
            puma560(),
            Family::SphericalWrist(Positioning::NearPairParallel),
            &[4usize, 8][..],
        ),
        (
            kr_offset(),
            Family::SphericalWrist(Positioning::NearPairParallel),
            &[4, 8],
        ),
        (
            ur5e(),
            Family::ThreeParallel { reversed: false },
            &[2, 4, 6, 8],
        ),
    ] {
        let chain = ArmChain::new(
            &model,
            model.frame_id("base"),
            model.frame_id("tool").unwrap(),
        )
        .unwrap();
        assert_eq!(chain.family(), &family, "{}", model.name());
        let draws = 2000;
        let (found, singular) = check_arm(&model, draws, 11, counts);
        let regular = draws - singular;
        assert!(
            found as f64 >= 0.999 * regular as f64,
            "{}: the drawn q found in {found} of {regular}",
            model.name()
        );
    }
}

#[test]
fn random_members_of_each_family_solve_every_pose() {
    let mut rng = Rng::new(5);
    for family in 0..4 {
        for member in 0..6 {
            let model = random_member(&mut rng, family);
            let chain = ArmChain::new(
                &model,
                model.frame_id("base"),
                model.frame_id("tool").unwrap(),
            )
            .unwrap_or_else(|e| panic!("family {family} member {member}: {e}"));
            let expected = match family {
                0 | 1 => "spherical_wrist",
                2 => "three_parallel",
                _ => "spherical_shoulder",
            };
            assert_eq!(
                chain.family().name(),
                expected,
                "family {family} member {member}"
            );
            // Non-orthogonal wrists do not reach every orientation, so a
            // pose has 2, 4, 6 or 8 solutions in every family here.
            let counts: &[usize] = &[2, 4, 6, 8];
            let draws = 300;
            let (found, singular) = check_arm(&model, draws, 100 + member as u64, counts);
            let regular = draws - singular;
            assert!(
                found as f64 >= 0.999 * regular as f64,
                "family {family} member {member}: found {found} of {regular}"
            );
        }
    }
}

#[test]
fn chains_without_a_closed_form_are_refused_with_the_reason() {
    // A wrist whose last axes are offset: axes 4, 5, 6 do not meet.
    let offset_wrist = arm(
        "offset_wrist",
        &[
            (0.4, 0.0, FRAC_PI_2),
            (0.0, 0.4, 0.0),
            (0.0, 0.05, FRAC_PI_2),
            (0.4, 0.08, 60f64.to_radians()),
            (0.1, 0.07, 60f64.to_radians()),
            (0.1, 0.0, 0.0),
        ],
        PI,
    );
    let err = ArmChain::new(
        &offset_wrist,
        offset_wrist.frame_id("base"),
        offset_wrist.frame_id("tool").unwrap(),
    )
    .unwrap_err();
    assert!(err.0.contains("no three consecutive axes meet"), "{err}");
    let report = analyse_chain(
        &offset_wrist,
        offset_wrist.frame_id("base"),
        offset_wrist.frame_id("tool").unwrap(),
        &StructureTolerance::default(),
    )
    .unwrap();
    assert_eq!(report.joints.len(), 6);
    assert!(report.family.is_err());
    // A prismatic joint is named.
    let slider = ModelBuilder::new("slider")
        .link("base")
        .link("tool")
        .joint(
            "slide",
            JointKind::Prismatic,
            "base",
            "tool",
            Pose::IDENTITY,
            Vec3::X,
        )
        .build()
        .unwrap();
    let err = ArmChain::new(
        &slider,
        slider.frame_id("base"),
        slider.frame_id("tool").unwrap(),
    )
    .unwrap_err();
    assert!(err.0.contains("`slide` is prismatic"), "{err}");
}

#[test]
fn singular_poses_answer_finite_and_flagged() {
    let mut data;
    for (model, cases) in [
        // PUMA: wrist axes aligned (θ5 = 0); elbow stretched (θ3 at the
        // straight angle); wrist centre on the first axis.
        (puma560(), vec![([0.3, -0.4, 0.5, 0.2, 0.0, 0.7], "wrist")]),
        // UR5e: θ5 = 0 aligns axis 6 with the parallel axes; θ3 = 0 stretches the elbow.
        (
            ur5e(),
            vec![
                ([0.3, -1.0, 0.8, 0.2, 0.0, 0.7], "wrist"),
                ([0.3, -1.0, 0.0, 0.2, 1.0, 0.7], "elbow"),
            ],
        ),
    ] {
        data = Data::new(&model);
        let chain = ArmChain::new(
            &model,
            model.frame_id("base"),
            model.frame_id("tool").unwrap(),
        )
        .unwrap();
        for (q, kind) in cases {
            let target = tip_pose(&model, &mut data, &q);
            let mut out = ArmSolutions::default();
            chain.solve(&target, Some(&q), &ArmOptions::default(), &mut out);
            assert!(out.reachable, "{} {kind}", model.name());
            assert!(
                out.singular.names().contains(&kind),
                "{} {kind}: {:?}",
                model.name(),
                out.singular
            );
            assert!(!out.solutions.is_empty());
            for s in &out.solutions {
                assert!(s.angles().iter().all(|a| a.is_finite()));
                assert!(s.position_error < 1e-10 && s.rotation_error < 1e-10);
            }
        }
    }
}

#[test]
fn a_wrist_centre_on_the_first_axis_is_a_shoulder_singularity() {
    // PUMA without its shoulder offset: the wrist centre can reach axis 1.
    let model = arm(
        "puma_no_offset",
        &[
            (0.0, 0.0, FRAC_PI_2),
            (0.0, 0.4318, 0.0),
            (0.0, 0.0, -FRAC_PI_2),
            (0.4318, 0.0, FRAC_PI_2),
            (0.0, 0.0, -FRAC_PI_2),
            (0.0, 0.0, 0.0),
        ],
        PI,
    );
    let mut data = Data::new(&model);
    let wrist = model.frame_id("link5").unwrap();
    // The elbow angle that puts the wrist centre (link 5's origin) on z0,
    // by bisection on its x (θ1 = 0, so y is 0).
    let centre_x = |data: &mut Data, t3: Real| {
        let q = [0.0, 0.3, t3, 0.4, 0.7, -0.2];
        frames_forward_kinematics(&model, data, &q).unwrap();
        data.world_from_frame[wrist].translation[0]
    };
    // A bracket from a scan of the elbow's range.
    let grid: Vec<Real> = (0..64)
        .map(|k| -PI + 0.05 + k as Real * (2.0 * PI - 0.1) / 63.0)
        .collect();
    let k = (0..63)
        .find(|&k| {
            centre_x(&mut data, grid[k]).signum() != centre_x(&mut data, grid[k + 1]).signum()
        })
        .expect("the wrist centre crosses axis 1");
    let (mut lo, mut hi) = (grid[k], grid[k + 1]);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if centre_x(&mut data, mid).signum() == centre_x(&mut data, lo).signum() {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let q = [0.0, 0.3, 0.5 * (lo + hi), 0.4, 0.7, -0.2];
    let target = tip_pose(&model, &mut data, &q);
    let chain = ArmChain::new(
        &model,
        model.frame_id("base"),
        model.frame_id("tool").unwrap(),
    )
    .unwrap();
    let mut out = ArmSolutions::default();
    chain.solve(&target, Some(&q), &ArmOptions::default(), &mut out);
    assert!(out.singular.shoulder, "{:?}", out.singular);
    assert!(out.reachable && !out.solutions.is_empty());
    for s in &out.solutions {
        assert!(s.angles().iter().all(|a| a.is_finite()));
        assert!(s.position_error < 1e-9 && s.rotation_error < 1e-9);
    }
}

#[test]
fn poses_out_of_all_reach_answer_unreachable_without_nan() {
    let model = ur5e();
    let chain = ArmChain::new(
        &model,
        model.frame_id("base"),
        model.frame_id("tool").unwrap(),
    )
    .unwrap();
    let mut out = ArmSolutions::default();
    for far in [5.0, 1e150, 1e300] {
        let target = Pose::from_translation(Vec3::new(far, 0.0, 0.0));
        chain.solve(&target, None, &ArmOptions::default(), &mut out);
        assert!(!out.reachable && out.solutions.is_empty(), "{far}");
        if let Some(c) = out.closest {
            assert!(c.angles().iter().all(|a| a.is_finite()));
            assert!(c.position_error.is_finite() && c.position_error > 1.0);
        }
    }
    let nan = Pose::from_translation(Vec3::new(Real::NAN, 0.0, 0.0));
    chain.solve(&nan, None, &ArmOptions::default(), &mut out);
    assert!(!out.reachable && out.solutions.is_empty() && out.closest.is_none());
}
