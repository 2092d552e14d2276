//! Dynamics checked against itself and against physics: RNEA, CRBA and ABA
//! agree with each other on random trees of every joint kind; energy is
//! conserved or dissipated as it must be; a falling body accelerates at g.

#![allow(clippy::unwrap_used)]

mod common;

use common::random_model;
use kinetree::dynamics::simulation::{
    GravityCompensation, Integrator, Passive, Pd, Simulation, SimulationOptions, TorqueSchedule,
};
use kinetree::dynamics::trajectory::inverse_dynamics_along;
use kinetree::dynamics::{
    aba, center_of_mass_jacobian, crba, kinetic_energy, mass_matrix_factor, mass_matrix_solve,
    momentum, nonlinear_effects, potential_energy, rnea, DynamicsError,
};
use kinetree::kinematics::center_of_mass;
use kinetree::math::{Real, Vec3};
use kinetree::model::{builtin, configuration, JointKind, JointSpec, ModelBuilder};
use kinetree::random::Rng;
use kinetree::spatial::{Force, Inertia, Pose};
use kinetree::Data;

fn random_vector(rng: &mut Rng, n: usize) -> Vec<f64> {
    (0..n).map(|_| rng.uniform(-1.0, 1.0)).collect()
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).fold(0.0, |m, (x, y)| m.max((x - y).abs()))
}

#[test]
fn rnea_crba_and_aba_agree() {
    for seed in 0..40 {
        let model = random_model(300 + seed, 12, seed % 2 == 1);
        let nv = model.nv();
        let mut data = Data::new(&model);
        let mut rng = Rng::new(seed);
        let q = configuration::random(&model, &mut rng);
        let v = random_vector(&mut rng, nv);
        let a = random_vector(&mut rng, nv);
        let tau = rnea(&model, &mut data, &q, &v, &a, None).unwrap().to_vec();
        let zero = vec![0.0; nv];
        let nle = nonlinear_effects(&model, &mut data, &q, &v)
            .unwrap()
            .to_vec();
        let nle2 = rnea(&model, &mut data, &q, &v, &zero, None)
            .unwrap()
            .to_vec();
        assert!(max_diff(&nle, &nle2) < 1e-12, "rnea(q, v, 0) = nle");
        let m = crba(&model, &mut data, &q).unwrap().to_vec();
        // Symmetric.
        for r in 0..nv {
            for c in 0..nv {
                assert!((m[r * nv + c] - m[c * nv + r]).abs() < 1e-12);
            }
        }
        // M a + nle = rnea(q, v, a).
        let ma: Vec<f64> = (0..nv)
            .map(|r| (0..nv).map(|c| m[r * nv + c] * a[c]).sum::<f64>() + nle[r])
            .collect();
        assert!(
            max_diff(&ma, &tau) < 1e-9 * (1.0 + tau.iter().fold(0.0f64, |x, y| x.max(y.abs()))),
            "seed {seed}: M a + nle"
        );
        // aba(rnea(a)) = a.
        let back = aba(&model, &mut data, &q, &v, &tau, None).unwrap().to_vec();
        assert!(
            max_diff(&back, &a) < 1e-8,
            "seed {seed}: aba(rnea(a)) = a, error {}",
            max_diff(&back, &a)
        );
        // Positive definite: the factorization succeeds and solves M x = M a.
        mass_matrix_factor(&model, &mut data).unwrap();
        let mut x: Vec<f64> = (0..nv)
            .map(|r| (0..nv).map(|c| m[r * nv + c] * a[c]).sum())
            .collect();
        mass_matrix_solve(&model, &data, &mut x).unwrap();
        assert!(max_diff(&x, &a) < 1e-8, "seed {seed}: M⁻¹ M a = a");
        let vmv: f64 = (0..nv)
            .map(|r| (0..nv).map(|c| v[r] * m[r * nv + c] * v[c]).sum::<f64>())
            .sum();
        assert!(vmv > 0.0);
        // Kinetic energy = ½ vᵀ M v.
        let ke = kinetic_energy(&model, &mut data, &q, &v).unwrap();
        assert!((ke - 0.5 * vmv).abs() < 1e-10 * (1.0 + ke));
    }
}

#[test]
fn external_forces_enter_rnea_and_aba_alike() {
    let model = random_model(77, 10, true);
    let mut data = Data::new(&model);
    let mut rng = Rng::new(4);
    let q = configuration::random(&model, &mut rng);
    let v = random_vector(&mut rng, model.nv());
    let a = random_vector(&mut rng, model.nv());
    let ext: Vec<Force> = (0..model.njoints())
        .map(|_| {
            Force::new(
                common::random_vec(&mut rng, 5.0),
                common::random_vec(&mut rng, 2.0),
            )
        })
        .collect();
    let tau = rnea(&model, &mut data, &q, &v, &a, Some(&ext))
        .unwrap()
        .to_vec();
    let free = rnea(&model, &mut data, &q, &v, &a, None).unwrap().to_vec();
    assert!(
        max_diff(&tau, &free) > 1e-3,
        "external forces change the torques"
    );
    let back = aba(&model, &mut data, &q, &v, &tau, Some(&ext))
        .unwrap()
        .to_vec();
    assert!(max_diff(&back, &a) < 1e-8);
    assert!(rnea(&model, &mut data, &q, &v, &a, Some(&ext[1..])).is_err());
}

#[test]
fn center_of_mass_jacobian_matches_finite_differences_and_momentum() {
    let model = random_model(91, 12, true);
    let mut data = Data::new(&model);
    let mut rng = Rng::new(8);
    let q = configuration::random(&model, &mut rng);
    let v = random_vector(&mut rng, model.nv());
    let mut jc = vec![Vec3::ZERO; model.nv()];
    center_of_mass_jacobian(&model, &mut data, &q, &mut jc).unwrap();
    let eps = 1e-6;
    let (mut qp, mut qm) = (q.clone(), q.clone());
    let step: Vec<f64> = v.iter().map(|x| x * eps).collect();
    configuration::integrate(&model, &q, &step, &mut qp).unwrap();
    let back: Vec<f64> = step.iter().map(|x| -x).collect();
    configuration::integrate(&model, &q, &back, &mut qm).unwrap();
    let cp = center_of_mass(&model, &mut data, &qp).unwrap();
    let cm = center_of_mass(&model, &mut data, &qm).unwrap();
    let fd = (cp - cm).scale(0.5 / eps);
    let mut jv = Vec3::ZERO;
    for (col, x) in jc.iter().zip(&v) {
        jv += col.scale(*x);
    }
    assert!(jv.max_abs_diff(fd) < 1e-7, "{jv:?} vs {fd:?}");
    // Linear momentum = total mass × CoM velocity.
    let (p, _) = momentum(&model, &mut data, &q, &v).unwrap();
    assert!(p.max_abs_diff(jv.scale(model.total_mass())) < 1e-9);
}

fn double_pendulum(damping: f64) -> kinetree::Model {
    let rod = |m: f64| {
        Inertia::new(
            m,
            Vec3::new(0.0, 0.0, -0.5),
            kinetree::math::Mat3::IDENTITY.scale(m / 12.0 * 0.25),
        )
    };
    let mut j1 = JointSpec::new(
        "j1",
        JointKind::Continuous,
        "base",
        "l1",
        Pose::IDENTITY,
        Vec3::Y,
    );
    let mut j2 = JointSpec::new(
        "j2",
        JointKind::Continuous,
        "l1",
        "l2",
        Pose::from_translation(Vec3::new(0.0, 0.0, -1.0)),
        Vec3::Y,
    );
    j1.damping = damping;
    j2.damping = damping;
    ModelBuilder::new("double_pendulum")
        .link("base")
        .link_with_inertia("l1", rod(1.0))
        .link_with_inertia("l2", rod(1.0))
        .joint_spec(j1)
        .joint_spec(j2)
        .build()
        .unwrap()
}

#[test]
fn a_passive_double_pendulum_keeps_its_energy_with_rk4() {
    let model = double_pendulum(0.0);
    let options = SimulationOptions {
        dt: 1e-3,
        integrator: Integrator::Rk4,
        ..Default::default()
    };
    let mut sim = Simulation::new(&model, options, vec![1.2, -0.7], vec![0.0, 0.5]).unwrap();
    let e0 = sim.energy().unwrap();
    let mut worst: f64 = 0.0;
    for _ in 0..10_000 {
        sim.step(&mut Passive).unwrap();
        worst = worst.max(((sim.energy().unwrap() - e0) / e0.abs()).abs());
    }
    assert!((sim.t() - 10.0).abs() < 1e-9);
    assert!(worst < 1e-6, "relative energy drift {worst:e}");
    // It did move: the state is far from the start.
    assert!((sim.q()[0] - 1.2).abs() + (sim.q()[1] + 0.7).abs() > 0.1);
}

#[test]
fn damping_dissipates_energy_monotonically() {
    let model = double_pendulum(0.2);
    for integrator in [Integrator::Rk4, Integrator::SemiImplicitEuler] {
        let options = SimulationOptions {
            dt: 1e-3,
            integrator,
            ..Default::default()
        };
        let mut sim = Simulation::new(&model, options, vec![1.0, 0.5], vec![0.0, 0.0]).unwrap();
        let mut last = sim.energy().unwrap();
        let first = last;
        for k in 0..5_000 {
            sim.step(&mut Passive).unwrap();
            let e = sim.energy().unwrap();
            // Semi-implicit Euler's energy oscillates by O(dt) about the true one; allow that.
            let slack = if integrator == Integrator::Rk4 {
                1e-9
            } else {
                2e-3 * first.abs()
            };
            assert!(
                e <= last + slack,
                "{integrator:?} step {k}: energy rose from {last} to {e}"
            );
            if integrator == Integrator::Rk4 {
                last = e;
            } else {
                last = last.min(e);
            }
        }
        assert!(
            last < first - 0.1,
            "{integrator:?}: energy fell from {first} to {last}"
        );
    }
}

#[test]
fn a_falling_humanoid_accelerates_its_center_of_mass_at_g() {
    let model = builtin::humanoid();
    let mut rng = Rng::new(12);
    let mut q = configuration::random(&model, &mut rng);
    q[2] = 10.0;
    let mut data = Data::new(&model);
    let c0 = center_of_mass(&model, &mut data, &q).unwrap();
    let options = SimulationOptions {
        dt: 1e-3,
        integrator: Integrator::Rk4,
        joint_damping: false,
        joint_friction: false,
        joint_limits: false,
    };
    let mut sim = Simulation::new(&model, options, q, vec![0.0; model.nv()]).unwrap();
    for _ in 0..500 {
        sim.step(&mut Passive).unwrap();
    }
    let c = center_of_mass(&model, &mut data, sim.q()).unwrap();
    let t = sim.t();
    let expected = c0 + Vec3::new(0.0, 0.0, -0.5 * 9.81 * t * t);
    assert!(c.max_abs_diff(expected) < 1e-6, "{c:?} vs {expected:?}");
    // Quaternions stayed unit.
    for j in &model.joints()[1..] {
        let at = match j.kind {
            JointKind::Floating => j.idx_q + 3,
            JointKind::Spherical => j.idx_q,
            _ => continue,
        };
        let n: f64 = sim.q()[at..at + 4]
            .iter()
            .map(|x| x * x)
            .sum::<f64>()
            .sqrt();
        assert!((n - 1.0).abs() < 1e-12);
    }
}

#[test]
fn controllers_hold_and_track() {
    let model = builtin::arm6();
    let q0 = configuration::random(&model, &mut Rng::new(3));
    // Gravity compensation holds the arm still.
    let mut sim = Simulation::new(
        &model,
        SimulationOptions::default(),
        q0.clone(),
        vec![0.0; 6],
    )
    .unwrap();
    for k in 0..200 {
        if let Err(e) = sim.step(&mut GravityCompensation) {
            panic!("step {k}: {e} at q {:?} v {:?}", sim.q(), sim.v());
        }
    }
    assert!(
        max_diff(sim.q(), &q0) < 1e-9,
        "drift {}",
        max_diff(sim.q(), &q0)
    );
    // A PD controller with gravity compensation reaches its target.
    let target = configuration::random(&model, &mut Rng::new(4));
    let mut pd = Pd::critically_damped(&model, &q0, target.clone(), 20.0, true).unwrap();
    let mut sim = Simulation::new(
        &model,
        SimulationOptions::default(),
        q0.clone(),
        vec![0.0; 6],
    )
    .unwrap();
    for k in 0..3_000 {
        if let Err(e) = sim.step(&mut pd) {
            panic!("step {k}: {e} at q {:?} v {:?}", sim.q(), sim.v());
        }
    }
    let mut err = vec![0.0; 6];
    configuration::difference(&model, sim.q(), &target, &mut err).unwrap();
    assert!(err.iter().all(|e| e.abs() < 1e-3), "{err:?}");
    // A torque schedule interpolates.
    let mut schedule = TorqueSchedule {
        times: vec![0.0, 1.0],
        torques: vec![vec![0.0; 6], vec![2.0; 6]],
    };
    let mut tau = vec![0.0; 6];
    let mut data = Data::new(&model);
    use kinetree::dynamics::simulation::Controller;
    schedule.torque(&model, &mut data, 0.25, &q0, &[0.0; 6], &mut tau);
    assert!((tau[0] - 0.5).abs() < 1e-15);
    schedule.torque(&model, &mut data, 7.0, &q0, &[0.0; 6], &mut tau);
    assert!((tau[5] - 2.0).abs() < 1e-15);
}

#[test]
fn a_too_stiff_controller_diverges_with_a_clear_error() {
    let model = builtin::arm6();
    let q0 = configuration::neutral(&model);
    let target = configuration::random(&model, &mut Rng::new(4));
    let mut pd = Pd::new(&model, target, 1e6, 1e4, false);
    let mut sim = Simulation::new(&model, SimulationOptions::default(), q0, vec![0.0; 6]).unwrap();
    let e = (0..1000)
        .find_map(|_| sim.step(&mut pd).err())
        .expect("diverges");
    assert!(matches!(e, DynamicsError::Diverged { .. }), "{e}");
    assert!(e.to_string().contains("smaller time step"));
}

#[test]
fn joint_limits_push_back() {
    let model = builtin::planar2();
    // Start past the upper limit of joint2 (π), moving further.
    let options = SimulationOptions {
        dt: 5e-4,
        ..Default::default()
    };
    let mut sim = Simulation::new(&model, options, vec![0.0, 3.0], vec![0.0, 3.0]).unwrap();
    let mut peak: f64 = 0.0;
    for _ in 0..4000 {
        sim.step(&mut Passive).unwrap();
        peak = peak.max(sim.q()[1]);
    }
    assert!(peak < std::f64::consts::PI + 0.1, "overshoot to {peak}");
}

#[test]
fn a_massless_chain_is_a_clear_error() {
    let model = ModelBuilder::new("massless")
        .link("a")
        .link("b")
        .joint("j", JointKind::Revolute, "a", "b", Pose::IDENTITY, Vec3::Z)
        .build()
        .unwrap();
    let mut data = Data::new(&model);
    let e = aba(&model, &mut data, &[0.0], &[0.0], &[1.0], None).unwrap_err();
    assert_eq!(e, DynamicsError::Singular { joint: "j".into() });
    assert!(e.to_string().contains("no mass"));
    crba(&model, &mut data, &[0.0]).unwrap();
    assert!(mass_matrix_factor(&model, &mut data).is_err());
}

#[test]
fn inverse_dynamics_along_a_sampled_motion() {
    let model = builtin::planar2();
    let mut data = Data::new(&model);
    let h = 1e-3;
    let times: Vec<f64> = (0..=1000).map(|k| k as f64 * h).collect();
    let motion = |t: f64| {
        (
            [t.sin(), 0.5 * (2.0 * t).cos()],
            [t.cos(), -(2.0 * t).sin()],
            [-t.sin(), -2.0 * (2.0 * t).cos()],
        )
    };
    let qs: Vec<Vec<f64>> = times.iter().map(|&t| motion(t).0.to_vec()).collect();
    let profile = inverse_dynamics_along(&model, &times, &qs).unwrap();
    for (k, &t) in times.iter().enumerate() {
        let (q, v, a) = motion(t);
        let exact = rnea(&model, &mut data, &q, &v, &a, None).unwrap().to_vec();
        assert!(max_diff(&profile.tau[k], &exact) < 2e-2, "t = {t}");
        // The batch torques are the scalar RNEA's of the differentiated motion (FMA rounding aside).
        let (vk, ak) = (&profile.v[k], &profile.a[k]);
        let scalar = rnea(&model, &mut data, &qs[k], vk, ak, None)
            .unwrap()
            .to_vec();
        let scale = 1.0 + scalar.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        assert!(
            max_diff(&profile.tau[k], &scalar) <= 1e-12 * scale,
            "t = {t}"
        );
        if k > 0 && k < times.len() - 1 {
            assert!(max_diff(&profile.tau[k], &exact) < 1e-4, "t = {t}");
        }
    }
    assert!(inverse_dynamics_along(&model, &times[..2], &qs[..2]).is_err());
    let mut bad = times.clone();
    bad[5] = bad[4];
    assert!(inverse_dynamics_along(&model, &bad, &qs).is_err());
}

#[test]
fn potential_energy_matches_the_center_of_mass_height() {
    let model = builtin::humanoid();
    let mut data = Data::new(&model);
    let q = configuration::random(&model, &mut Rng::new(1));
    let pe = potential_energy(&model, &mut data, &q).unwrap();
    let c = center_of_mass(&model, &mut data, &q).unwrap();
    assert!((pe - model.total_mass() * 9.81 * c.z()).abs() < 1e-9);
}

/// A `Data` knows the model it was made for: used with another, every entry
/// point answers an error instead of indexing past its buffers.
#[test]
fn a_data_of_another_model_is_an_error_not_a_panic() {
    use kinetree::kinematics::{
        compute_joint_jacobians, forward_kinematics, frame_jacobian, frames_forward_kinematics,
        Jacobian, Reference,
    };
    let small = builtin::planar2();
    let large = builtin::arm6();
    let mut data = Data::new(&small);
    let q = kinetree::model::configuration::neutral(&large);
    let v = vec![0.0; large.nv()];
    let e = forward_kinematics(&large, &mut data, &q).unwrap_err();
    assert_eq!(
        (e.what, e.expected, e.got),
        ("data: joints", large.njoints(), small.njoints())
    );
    assert!(frames_forward_kinematics(&large, &mut data, &q).is_err());
    assert!(compute_joint_jacobians(&large, &mut data, &q).is_err());
    let mut jac = Jacobian::zeros(large.nv());
    let tool = large.frame_id("tool0").unwrap();
    assert!(frame_jacobian(&large, &mut data, &q, tool, Reference::World, &mut jac).is_err());
    assert!(center_of_mass(&large, &mut data, &q).is_err());
    assert!(rnea(&large, &mut data, &q, &v, &v, None).is_err());
    assert!(kinetree::dynamics::gravity_torque(&large, &mut data, &q).is_err());
    assert!(nonlinear_effects(&large, &mut data, &q, &v).is_err());
    assert!(aba(&large, &mut data, &q, &v, &v, None).is_err());
    assert!(crba(&large, &mut data, &q).is_err());
    assert!(kinetic_energy(&large, &mut data, &q, &v).is_err());
    // The other way round too, and the right Data still works.
    let mut big = Data::new(&large);
    let q_small = kinetree::model::configuration::neutral(&small);
    assert!(forward_kinematics(&small, &mut big, &q_small).is_err());
    assert!(forward_kinematics(&small, &mut data, &q_small).is_ok());
}

/// Changes made through the model's API (an inertia, armature) reach every
/// algorithm: RNEA, CRBA and ABA stay consistent, and the torques change.
/// Bad values are refused and leave the model as it was.
#[test]
fn inertias_changed_through_the_api_keep_rnea_crba_and_aba_consistent() {
    use kinetree::math::Mat3;
    for seed in 0..10 {
        let mut model = random_model(700 + seed, 8, seed % 2 == 1);
        let nv = model.nv();
        let mut data = Data::new(&model);
        let mut rng = Rng::new(seed);
        let q = configuration::random(&model, &mut rng);
        let v = random_vector(&mut rng, nv);
        let a = random_vector(&mut rng, nv);
        let before = rnea(&model, &mut data, &q, &v, &a, None).unwrap().to_vec();
        let joint = 1 + (seed as usize) % (model.njoints() - 1);
        let heavy = Inertia::new(
            3.5,
            Vec3::new(0.1, -0.05, 0.2),
            Mat3([[0.2, 0.01, 0.0], [0.01, 0.3, 0.02], [0.0, 0.02, 0.25]]),
        );
        model.set_inertia(joint, heavy).unwrap();
        let j = &model.joints()[joint];
        let (iv, jnv) = (j.idx_v, j.nv);
        model.set_armature(joint, &vec![0.05; jnv]).unwrap();
        assert_eq!(model.inertias()[joint], heavy);
        assert_eq!(model.armature()[iv], 0.05);
        let tau = rnea(&model, &mut data, &q, &v, &a, None).unwrap().to_vec();
        assert!(
            max_diff(&tau, &before) > 1e-3,
            "seed {seed}: the heavier body changes the torques"
        );
        let nle = nonlinear_effects(&model, &mut data, &q, &v)
            .unwrap()
            .to_vec();
        let m = crba(&model, &mut data, &q).unwrap().to_vec();
        let ma: Vec<f64> = (0..nv)
            .map(|r| (0..nv).map(|c| m[r * nv + c] * a[c]).sum::<f64>() + nle[r])
            .collect();
        let scale = 1.0 + tau.iter().fold(0.0f64, |x, y| x.max(y.abs()));
        assert!(
            max_diff(&ma, &tau) < 1e-9 * scale,
            "seed {seed}: M a + c = rnea"
        );
        let back = aba(&model, &mut data, &q, &v, &tau, None).unwrap().to_vec();
        assert!(max_diff(&back, &a) < 1e-8, "seed {seed}: aba(rnea(a)) = a");
        let ke = kinetic_energy(&model, &mut data, &q, &v).unwrap();
        let vmv: f64 = (0..nv)
            .map(|r| (0..nv).map(|c| v[r] * m[r * nv + c] * v[c]).sum::<f64>())
            .sum();
        // The kinetic energy sees the body, not the rotors' armature.
        let arm: f64 = (iv..iv + jnv).map(|k| 0.05 * v[k] * v[k]).sum();
        assert!((ke - 0.5 * (vmv - arm)).abs() < 1e-9 * (1.0 + ke));
    }
    let mut model = builtin::planar2();
    let unchanged = model.inertias().to_vec();
    let negative = Inertia::new(-1.0, Vec3::ZERO, kinetree::math::Mat3::IDENTITY);
    let e = model.set_inertia(1, negative).unwrap_err();
    assert!(e.to_string().contains("non-negative mass"), "{e}");
    assert!(model.set_inertia(9, negative).is_err());
    assert!(model.set_position_limits(1, &[1.0], &[-1.0]).is_err());
    assert!(model.set_position_limits(1, &[0.0, 1.0], &[1.0]).is_err());
    assert!(model.set_armature(0, &[]).is_err());
    assert!(model.set_damping_friction(1, Real::NAN, 0.0).is_err());
    assert!(model
        .set_gravity(Vec3::new(0.0, 0.0, Real::INFINITY))
        .is_err());
    assert_eq!(model.inertias(), &unchanged[..]);
}
