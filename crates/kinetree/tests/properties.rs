//! Seeded property tests on random trees that use every joint kind:
//! Jacobians against finite differences of forward kinematics, and the
//! configuration-space operations against each other.

#![allow(clippy::unwrap_used)]

mod common;

use common::random_model;
use kinetree::kinematics::{
    center_of_mass, compute_joint_jacobians, frame_jacobian, frames_forward_kinematics, Jacobian,
    Reference,
};
use kinetree::math::{Mat3, Vec3};
use kinetree::model::{configuration, JointKind, Model};
use kinetree::random::Rng;
use kinetree::Data;

fn rotation_log_between(a: &Mat3, b: &Mat3) -> Vec3 {
    // The world-frame rotation vector taking b to a: log(a · bᵀ).
    a.mul_mat(&b.transpose()).log()
}

#[test]
fn jacobians_match_finite_differences_of_fk() {
    let eps = 1e-6;
    for seed in 0..40 {
        let model = random_model(seed, 12, seed % 2 == 0);
        let mut data = Data::new(&model);
        let mut rng = Rng::new(1000 + seed);
        let q = configuration::random(&model, &mut rng);
        let mut jac = Jacobian::zeros(model.nv());
        let mut jac_world = Jacobian::zeros(model.nv());
        let mut jac_local = Jacobian::zeros(model.nv());
        let (mut qp, mut qm) = (q.clone(), q.clone());
        for frame in 0..model.frames().len() {
            frame_jacobian(
                &model,
                &mut data,
                &q,
                frame,
                Reference::LocalWorldAligned,
                &mut jac,
            )
            .unwrap();
            frame_jacobian(
                &model,
                &mut data,
                &q,
                frame,
                Reference::World,
                &mut jac_world,
            )
            .unwrap();
            frame_jacobian(
                &model,
                &mut data,
                &q,
                frame,
                Reference::Local,
                &mut jac_local,
            )
            .unwrap();
            frames_forward_kinematics(&model, &mut data, &q).unwrap();
            let pose = data.world_from_frame[frame];
            for k in 0..model.nv() {
                let mut dv = vec![0.0; model.nv()];
                dv[k] = eps;
                configuration::integrate(&model, &q, &dv, &mut qp).unwrap();
                dv[k] = -eps;
                configuration::integrate(&model, &q, &dv, &mut qm).unwrap();
                frames_forward_kinematics(&model, &mut data, &qp).unwrap();
                let plus = data.world_from_frame[frame];
                frames_forward_kinematics(&model, &mut data, &qm).unwrap();
                let minus = data.world_from_frame[frame];
                let lin = (plus.translation - minus.translation).scale(0.5 / eps);
                let ang = rotation_log_between(&plus.rotation, &minus.rotation).scale(0.5 / eps);
                let col = jac.cols[k];
                let (jl, ja) = (
                    Vec3::new(col[0], col[1], col[2]),
                    Vec3::new(col[3], col[4], col[5]),
                );
                assert!(
                    jl.max_abs_diff(lin) < 1e-6 && ja.max_abs_diff(ang) < 1e-6,
                    "seed {seed} frame {} column {k}: jacobian {col:?}, finite differences {lin:?} {ang:?}",
                    model.frames()[frame].name
                );
                // World: the same motion seen at the world origin.
                let w = jac_world.cols[k];
                let v_origin = jl - ja.cross(pose.translation);
                assert!(Vec3::new(w[0], w[1], w[2]).max_abs_diff(v_origin) < 1e-9);
                assert!(Vec3::new(w[3], w[4], w[5]).max_abs_diff(ja) < 1e-12);
                // Local: the same motion in the frame's axes.
                let l = jac_local.cols[k];
                let rt = pose.rotation;
                assert!(Vec3::new(l[0], l[1], l[2]).max_abs_diff(rt.tr_mul_vec(jl)) < 1e-9);
                assert!(Vec3::new(l[3], l[4], l[5]).max_abs_diff(rt.tr_mul_vec(ja)) < 1e-9);
            }
        }
    }
}

#[test]
fn joint_jacobians_agree_with_frame_jacobians() {
    for seed in 0..10 {
        let model = random_model(50 + seed, 10, true);
        let mut data = Data::new(&model);
        let q = configuration::random(&model, &mut Rng::new(seed));
        let mut jac = Jacobian::zeros(model.nv());
        for frame in 0..model.frames().len() {
            frame_jacobian(&model, &mut data, &q, frame, Reference::World, &mut jac).unwrap();
            compute_joint_jacobians(&model, &mut data, &q).unwrap();
            let support = model.support(model.frames()[frame].parent_joint);
            for &j in support {
                let jt = &model.joints()[j];
                for k in jt.idx_v..jt.idx_v + jt.nv {
                    for r in 0..6 {
                        assert!((jac.get(r, k) - data.joint_jacobians.get(r, k)).abs() < 1e-12);
                    }
                }
            }
        }
    }
}

fn assert_same_configuration(model: &Model, a: &[f64], b: &[f64], tol: f64, what: &str) {
    let mut d = vec![0.0; model.nv()];
    configuration::difference(model, a, b, &mut d).unwrap();
    let err = d.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    assert!(err < tol, "{what}: configurations differ by {err}");
}

#[test]
fn integrate_and_difference_round_trip() {
    for seed in 0..50 {
        let model = random_model(200 + seed, 14, seed % 3 == 0);
        let mut rng = Rng::new(seed);
        let q0 = configuration::random(&model, &mut rng);
        let q1 = configuration::random(&model, &mut rng);
        let mut v = vec![0.0; model.nv()];
        configuration::difference(&model, &q0, &q1, &mut v).unwrap();
        let mut q = vec![0.0; model.nq()];
        configuration::integrate(&model, &q0, &v, &mut q).unwrap();
        assert_same_configuration(&model, &q, &q1, 1e-9, "integrate(q0, q1 ⊖ q0) = q1");
        // FK agrees too (the stricter check: it sees the rotation, not the chart).
        let mut d1 = Data::new(&model);
        let mut d2 = Data::new(&model);
        frames_forward_kinematics(&model, &mut d1, &q).unwrap();
        frames_forward_kinematics(&model, &mut d2, &q1).unwrap();
        for (a, b) in d1.world_from_frame.iter().zip(&d2.world_from_frame) {
            assert!(a.translation.max_abs_diff(b.translation) < 1e-9);
            assert!(a.rotation.max_abs_diff(&b.rotation) < 1e-9);
        }
        // difference(q, integrate(q, v)) = v for small enough v.
        let small: Vec<f64> = (0..model.nv()).map(|_| rng.uniform(-0.5, 0.5)).collect();
        configuration::integrate(&model, &q0, &small, &mut q).unwrap();
        configuration::difference(&model, &q0, &q, &mut v).unwrap();
        for (a, b) in v.iter().zip(&small) {
            assert!((a - b).abs() < 1e-9, "seed {seed}: {a} vs {b}");
        }
        // interpolate ends.
        let start = configuration::interpolate(&model, &q0, &q1, 0.0).unwrap();
        let end = configuration::interpolate(&model, &q0, &q1, 1.0).unwrap();
        assert_same_configuration(&model, &start, &q0, 1e-12, "interpolate at 0");
        assert_same_configuration(&model, &end, &q1, 1e-9, "interpolate at 1");
        // Quaternions stay unit.
        for j in &model.joints()[1..] {
            let at = match j.kind {
                JointKind::Spherical => j.idx_q,
                JointKind::Floating => j.idx_q + 3,
                _ => continue,
            };
            let n: f64 = q[at..at + 4].iter().map(|x| x * x).sum::<f64>().sqrt();
            assert!((n - 1.0).abs() < 1e-12);
        }
    }
}

#[test]
fn random_configurations_are_within_limits_and_reproducible() {
    let model = random_model(7, 12, true);
    let a = configuration::random(&model, &mut Rng::new(3));
    let b = configuration::random(&model, &mut Rng::new(3));
    assert_eq!(a, b);
    for seed in 0..200 {
        let q = configuration::random(&model, &mut Rng::new(seed));
        assert!(configuration::within_limits(&model, &q, 0.0));
    }
}

#[test]
fn mimic_joints_follow_their_source() {
    let model = random_model(11, 9, false);
    let (id, m) = model
        .joints()
        .iter()
        .enumerate()
        .find_map(|(i, j)| j.mimic.map(|m| (i, m)))
        .expect("the random model has a mimic joint");
    assert_eq!(model.dof(), model.nv() - 1);
    let q = configuration::random(&model, &mut Rng::new(5));
    let src = q[model.joints()[m.source].idx_q];
    assert!((q[model.joints()[id].idx_q] - (-1.5 * src + 0.2)).abs() < 1e-15);
}

#[test]
fn normalize_fixes_quaternions() {
    let model = random_model(3, 8, true);
    let mut q = configuration::neutral(&model);
    q[3..7].copy_from_slice(&[0.0, 0.0, 2.0, 0.0]);
    configuration::normalize(&model, &mut q).unwrap();
    assert_eq!(&q[3..7], &[0.0, 0.0, 1.0, 0.0]);
    q[3..7].copy_from_slice(&[0.0; 4]);
    configuration::normalize(&model, &mut q).unwrap();
    assert_eq!(&q[3..7], &[0.0, 0.0, 0.0, 1.0]);
}

#[test]
fn center_of_mass_is_the_mass_weighted_mean() {
    let model = random_model(21, 10, true);
    let mut data = Data::new(&model);
    let q = configuration::random(&model, &mut Rng::new(2));
    let c = center_of_mass(&model, &mut data, &q).unwrap();
    // Recompute link by link from the frames: each link's own inertia is not
    // kept, so check against the joint bodies, which the links were merged into.
    let mut sum = Vec3::ZERO;
    for (i, inertia) in model.inertias().iter().enumerate().skip(1) {
        sum += data.world_from_joint[i]
            .transform_point(inertia.com)
            .scale(inertia.mass);
    }
    assert!(c.max_abs_diff(sum.scale(1.0 / model.total_mass())) < 1e-12);
    assert!(model.total_mass() > 0.0);
}

#[test]
fn planar_two_link_arm_matches_the_textbook() {
    let model = kinetree::model::builtin::planar2();
    let mut data = Data::new(&model);
    let tip = model.frame_id("tip").unwrap();
    let mut jac = Jacobian::zeros(2);
    let mut rng = Rng::new(9);
    for _ in 0..100 {
        let (t1, t2) = (rng.uniform(-3.0, 3.0), rng.uniform(-3.0, 3.0));
        frames_forward_kinematics(&model, &mut data, &[t1, t2]).unwrap();
        let p = data.world_from_frame[tip].translation;
        let (x, y) = (t1.cos() + (t1 + t2).cos(), t1.sin() + (t1 + t2).sin());
        assert!((p.x() - x).abs() < 1e-12 && (p.y() - y).abs() < 1e-12);
        frame_jacobian(
            &model,
            &mut data,
            &[t1, t2],
            tip,
            Reference::LocalWorldAligned,
            &mut jac,
        )
        .unwrap();
        assert!((jac.get(0, 0) + y).abs() < 1e-12);
        assert!((jac.get(1, 0) - x).abs() < 1e-12);
        assert!((jac.get(0, 1) + (t1 + t2).sin()).abs() < 1e-12);
        assert!((jac.get(1, 1) - (t1 + t2).cos()).abs() < 1e-12);
    }
}

#[test]
fn sizes_are_checked() {
    let model = kinetree::model::builtin::arm6();
    let mut data = Data::new(&model);
    let e = frames_forward_kinematics(&model, &mut data, &[0.0; 5]).unwrap_err();
    assert_eq!((e.what, e.expected, e.got), ("q", 6, 5));
    let mut jac = Jacobian::zeros(5);
    assert!(frame_jacobian(&model, &mut data, &[0.0; 6], 0, Reference::World, &mut jac).is_err());
    let mut jac = Jacobian::zeros(6);
    assert!(frame_jacobian(
        &model,
        &mut data,
        &[0.0; 6],
        999,
        Reference::World,
        &mut jac
    )
    .is_err());
}
