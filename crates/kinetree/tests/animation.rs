//! Animation: interpolation hits the keys, is C1 (C2 where promised) at
//! interior keys, slerp stays unit on the short path; blends, layers and
//! time warps do what they say; goal motion keeps planted feet still; and
//! example-based IK stays nearer its examples than plain IK.

#![allow(clippy::unwrap_used)]

use kinetree::animation::blend::{add_layer, blend, crossfade_weight, TimeWarp};
use kinetree::animation::examples::ExamplePoses;
use kinetree::animation::keyframe::{
    clip_from_joint_keys, minimum_jerk, solve_goal_motion, ContactKey, GoalKeys, JointKeys,
    MotionOptions, Smoothness, Timing,
};
use kinetree::animation::{Clip, Interpolation, Wrap};
use kinetree::ik::{Goal, GoalKind, IkOptions, IkSolver};
use kinetree::kinematics::frames_forward_kinematics;
use kinetree::math::slerp;
use kinetree::math::{Quat, Vec3};
use kinetree::model::{builtin, configuration};
use kinetree::random::Rng;
use kinetree::spatial::Pose;
use kinetree::Data;

/// Keys on the humanoid: the left elbow (revolute) and the left shoulder
/// (spherical) at uneven times.
fn keyed_clip(smoothness: Smoothness) -> (kinetree::Model, Clip, Vec<f64>) {
    let model = builtin::humanoid();
    let elbow = model.joint_id("left_elbow").unwrap();
    let shoulder = model.joint_id("left_shoulder").unwrap();
    let times = vec![0.0, 0.3, 1.0, 1.2, 2.0];
    let elbow_keys = vec![-0.1, -1.2, -0.4, -2.0, -0.8];
    let mut rng = Rng::new(5);
    let mut shoulder_keys = Vec::new();
    for _ in 0..times.len() {
        shoulder_keys.extend_from_slice(&rng.unit_quaternion().0);
    }
    let clip = clip_from_joint_keys(
        &model,
        "keys",
        configuration::neutral(&model),
        vec![
            JointKeys {
                joint: elbow,
                times: times.clone(),
                values: elbow_keys,
            },
            JointKeys {
                joint: shoulder,
                times: times.clone(),
                values: shoulder_keys,
            },
        ],
        smoothness,
    )
    .unwrap();
    (model, clip, times)
}

fn sample(model: &kinetree::Model, clip: &Clip, t: f64, interp: Interpolation) -> Vec<f64> {
    let mut q = vec![0.0; model.nq()];
    clip.sample(model, t, interp, Wrap::Clamp, &mut q).unwrap();
    q
}

#[test]
fn interpolation_hits_the_keys() {
    let (model, clip, times) = keyed_clip(Smoothness::C1);
    let track = &clip.tracks()[0];
    let elbow = model.joints()[model.joint_id("left_elbow").unwrap()].idx_q;
    for interp in [
        Interpolation::Step,
        Interpolation::Linear,
        Interpolation::Cubic,
    ] {
        for (k, &t) in times.iter().enumerate() {
            let q = sample(&model, &clip, t, interp);
            assert_eq!(q[elbow], track.values[k], "{interp:?} key {k}");
        }
    }
    // Step holds the previous key; clamped outside the keys; looping wraps.
    assert_eq!(
        sample(&model, &clip, 0.29, Interpolation::Step)[elbow],
        -0.1
    );
    assert_eq!(
        sample(&model, &clip, -5.0, Interpolation::Cubic)[elbow],
        -0.1
    );
    assert_eq!(
        sample(&model, &clip, 9.0, Interpolation::Cubic)[elbow],
        -0.8
    );
    let mut q = vec![0.0; model.nq()];
    clip.sample(&model, 2.3, Interpolation::Linear, Wrap::Loop, &mut q)
        .unwrap();
    assert!((q[elbow] - (-0.1 + (-1.1) * 1.0)).abs() < 1e-12);
}

/// Left and right derivatives of joint values (numbers) and angular velocity
/// (the shoulder's quaternion) at time `t`, by one-sided differences.
fn one_sided(clip: &Clip, model: &kinetree::Model, t: f64, h: f64, order: u32) -> [[f64; 4]; 2] {
    let elbow = model.joints()[model.joint_id("left_elbow").unwrap()].idx_q;
    let sh = model.joints()[model.joint_id("left_shoulder").unwrap()].idx_q;
    let at = |t: f64| sample(model, clip, t, Interpolation::Cubic);
    let rot = |a: &[f64], b: &[f64]| {
        let qa = Quat([a[sh], a[sh + 1], a[sh + 2], a[sh + 3]]);
        let qb = Quat([b[sh], b[sh + 1], b[sh + 2], b[sh + 3]]);
        (qa.conjugate() * qb).log()
    };
    let (q0, qm, qp) = (at(t), at(t - h), at(t + h));
    if order == 1 {
        let wl = rot(&qm, &q0).scale(1.0 / h);
        let wr = rot(&q0, &qp).scale(1.0 / h);
        [
            [(q0[elbow] - qm[elbow]) / h, wl.0[0], wl.0[1], wl.0[2]],
            [(qp[elbow] - q0[elbow]) / h, wr.0[0], wr.0[1], wr.0[2]],
        ]
    } else {
        let (qmm, qpp) = (at(t - 2.0 * h), at(t + 2.0 * h));
        let second = |a: f64, b: f64, c: f64| (a - 2.0 * b + c) / (h * h);
        [
            [second(q0[elbow], qm[elbow], qmm[elbow]), 0.0, 0.0, 0.0],
            [second(qpp[elbow], qp[elbow], q0[elbow]), 0.0, 0.0, 0.0],
        ]
    }
}

#[test]
fn cubic_curves_are_c1_at_interior_keys() {
    let (model, clip, times) = keyed_clip(Smoothness::C1);
    for &t in &times[1..times.len() - 1] {
        let [l, r] = one_sided(&clip, &model, t, 1e-6, 1);
        for k in 0..4 {
            assert!(
                (l[k] - r[k]).abs() < 1e-4 * (1.0 + l[k].abs()),
                "t {t} component {k}: {l:?} {r:?}"
            );
        }
    }
    // Linear interpolation is not: the same measurement sees its corner.
    let elbow = model.joints()[model.joint_id("left_elbow").unwrap()].idx_q;
    let h = 1e-6;
    let at = |t: f64| sample(&model, &clip, t, Interpolation::Linear)[elbow];
    let (l, r) = ((at(0.3) - at(0.3 - h)) / h, (at(0.3 + h) - at(0.3)) / h);
    assert!((l - r).abs() > 1.0, "{l} {r}");
}

#[test]
fn natural_splines_are_c2_for_numbers() {
    let (model, c2, times) = keyed_clip(Smoothness::C2);
    let (_, c1, _) = keyed_clip(Smoothness::C1);
    let mut c1_jump: f64 = 0.0;
    for &t in &times[1..times.len() - 1] {
        let [l, r] = one_sided(&c2, &model, t, 1e-4, 2);
        assert!(
            (l[0] - r[0]).abs() < 1e-2 * (1.0 + l[0].abs()),
            "t {t}: {} {}",
            l[0],
            r[0]
        );
        let [l1, r1] = one_sided(&c2, &model, t, 1e-6, 1);
        assert!((l1[0] - r1[0]).abs() < 1e-4, "C2 is also C1");
        let [a, b] = one_sided(&c1, &model, t, 1e-4, 2);
        c1_jump = c1_jump.max((a[0] - b[0]).abs());
    }
    // The C1 scheme's acceleration does jump: the test can tell them apart.
    assert!(c1_jump > 0.5, "{c1_jump}");
}

#[test]
fn slerp_is_unit_on_the_short_path() {
    let mut rng = Rng::new(9);
    for i in 0..2000 {
        let a = rng.unit_quaternion();
        // Near and far pairs, to exercise both branches.
        let b = if i % 2 == 0 {
            a * Quat::exp(Vec3::new(
                rng.uniform(-0.1, 0.1),
                rng.uniform(-0.1, 0.1),
                0.05,
            ))
        } else {
            rng.unit_quaternion()
        };
        let angle = (a.conjugate() * b).log().norm();
        for u in [0.0, 0.1, 0.5, 0.77, 1.0] {
            let s = slerp(a, b, u);
            assert!((s.norm() - 1.0).abs() < 1e-12);
            // Along the geodesic: the angle from a grows as u·angle.
            let from_a = (a.conjugate() * s).log().norm();
            assert!(
                (from_a - u * angle).abs() < 1e-9,
                "u {u}: {from_a} vs {}",
                u * angle
            );
            // -b is the same rotation: the same result.
            let s2 = slerp(a, Quat(b.0.map(|x| -x)), u);
            assert!((s.conjugate() * s2).log().norm() < 1e-9);
        }
    }
}

#[test]
fn blends_layers_and_warps() {
    let model = builtin::humanoid();
    let mut rng = Rng::new(3);
    let a = configuration::random(&model, &mut rng);
    let b = configuration::random(&model, &mut rng);
    let mut out = vec![0.0; model.nq()];
    blend(&model, &a, &b, 0.0, None, &mut out).unwrap();
    assert!(out.iter().zip(&a).all(|(x, y)| (x - y).abs() < 1e-12));
    blend(&model, &a, &b, 1.0, None, &mut out).unwrap();
    let mut v = vec![0.0; model.nv()];
    configuration::difference(&model, &b, &out, &mut v).unwrap();
    assert!(v.iter().all(|x| x.abs() < 1e-9));
    // A mask of zero on one joint keeps it as in `a`.
    let elbow = model.joint_id("left_elbow").unwrap();
    let mut mask = vec![1.0; model.njoints()];
    mask[elbow] = 0.0;
    blend(&model, &a, &b, 0.6, Some(&mask), &mut out).unwrap();
    let e = model.joints()[elbow].idx_q;
    assert_eq!(out[e], a[e]);
    // Half way between: equal distances to both ends.
    blend(&model, &a, &b, 0.5, None, &mut out).unwrap();
    let (mut da, mut db) = (vec![0.0; model.nv()], vec![0.0; model.nv()]);
    configuration::difference(&model, &a, &out, &mut da).unwrap();
    configuration::difference(&model, &out, &b, &mut db).unwrap();
    let shoulder = model.joints()[model.joint_id("left_shoulder").unwrap()].idx_v;
    for k in shoulder..shoulder + 3 {
        assert!((da[k] - db[k]).abs() < 1e-9);
    }
    // An additive layer equal to its reference changes nothing; weight 1 adds the difference.
    add_layer(&model, &a, &b, &b, 1.0, None, &mut out).unwrap();
    configuration::difference(&model, &a, &out, &mut v).unwrap();
    assert!(v.iter().all(|x| x.abs() < 1e-9));
    let neutral = configuration::neutral(&model);
    add_layer(&model, &neutral, &b, &neutral, 1.0, None, &mut out).unwrap();
    configuration::difference(&model, &b, &out, &mut v).unwrap();
    assert!(v.iter().all(|x| x.abs() < 1e-9));
    // Crossfade: 0 before, 1 after, smooth and rising between.
    assert_eq!(crossfade_weight(0.9, 1.0, 0.5), 0.0);
    assert_eq!(crossfade_weight(1.6, 1.0, 0.5), 1.0);
    assert!((crossfade_weight(1.25, 1.0, 0.5) - 0.5).abs() < 1e-12);
    // Time warp: half speed, then a hold.
    let w = TimeWarp::new(vec![(0.0, 0.0), (2.0, 1.0), (3.0, 1.0)]).unwrap();
    assert_eq!(w.apply(1.0), 0.5);
    assert_eq!(w.apply(2.5), 1.0);
    assert!(TimeWarp::new(vec![(1.0, 0.0), (0.5, 1.0)]).is_none());
    assert_eq!(TimeWarp::speed(2.0, 1.0).unwrap().apply(0.25), 1.5);
}

#[test]
fn minimum_jerk_starts_and_stops_at_rest() {
    assert_eq!(minimum_jerk(0.0), 0.0);
    assert_eq!(minimum_jerk(1.0), 1.0);
    assert!((minimum_jerk(0.5) - 0.5).abs() < 1e-15);
    let h = 1e-6;
    assert!((minimum_jerk(h) - minimum_jerk(0.0)) / h < 1e-9);
    assert!((minimum_jerk(1.0) - minimum_jerk(1.0 - h)) / h < 1e-9);
    // Its peak speed is 15/8 of the average.
    let peak = (minimum_jerk(0.5 + h) - minimum_jerk(0.5 - h)) / (2.0 * h);
    assert!((peak - 1.875).abs() < 1e-6);
}

#[test]
fn a_planted_foot_stays_put_while_the_body_moves() {
    let model = builtin::humanoid();
    let pelvis = model.frame_id("pelvis").unwrap();
    let left_foot = model.frame_id("left_foot").unwrap();
    let right_foot = model.frame_id("right_foot").unwrap();
    let mut data = Data::new(&model);
    let seed = configuration::neutral(&model);
    frames_forward_kinematics(&model, &mut data, &seed).unwrap();
    let p0 = data.world_from_frame[pelvis];
    let r0 = data.world_from_frame[right_foot];
    // The pelvis sways forward and down; the right foot steps forward; the left foot is planted.
    let pelvis_keys = [
        p0,
        Pose::new(p0.rotation, p0.translation + Vec3::new(0.1, 0.03, -0.06)),
        Pose::new(p0.rotation, p0.translation + Vec3::new(0.15, 0.0, -0.08)),
    ];
    let step = [
        r0,
        Pose::new(r0.rotation, r0.translation + Vec3::new(0.15, 0.0, 0.08)),
        Pose::new(r0.rotation, r0.translation + Vec3::new(0.3, 0.0, 0.0)),
    ];
    let goals = vec![
        GoalKeys::new(
            pelvis,
            GoalKind::Pose,
            Timing::MinimumJerk,
            vec![0.0, 0.5, 1.0],
            &pelvis_keys,
        )
        .unwrap(),
        GoalKeys::new(
            right_foot,
            GoalKind::Pose,
            Timing::Spline,
            vec![0.0, 0.5, 1.0],
            &step,
        )
        .unwrap(),
    ];
    let contacts = [ContactKey {
        frame: left_foot,
        kind: GoalKind::Pose,
        start: 0.0,
        end: 1.0,
    }];
    let options = MotionOptions {
        fps: 30.0,
        start: 0.0,
        end: 1.0,
        ik: IkOptions {
            max_restarts: 0,
            max_iterations: 100,
            // An iteration budget; time enough for it on a loaded machine.
            max_time: std::time::Duration::from_secs(60),
            ..IkOptions::default()
        },
    };
    let solved = solve_goal_motion(&model, &goals, &contacts, None, &seed, &options).unwrap();
    assert_eq!(solved.reports.len(), 31);
    let size = 1.7; // the humanoid's height (m)
    let planted = data.world_from_frame[left_foot].translation;
    let mut q = vec![0.0; model.nq()];
    let mut moved: f64 = 0.0;
    for (t, report) in solved.times.iter().zip(&solved.reports) {
        assert!(report.converged, "t {t}: {:?}", report.status);
        solved
            .clip
            .sample(&model, *t, Interpolation::Linear, Wrap::Clamp, &mut q)
            .unwrap();
        frames_forward_kinematics(&model, &mut data, &q).unwrap();
        let foot = data.world_from_frame[left_foot].translation;
        assert!(
            (foot - planted).norm() < 1e-4 * size,
            "t {t}: foot moved {}",
            (foot - planted).norm()
        );
        moved = moved.max((data.world_from_frame[pelvis].translation - p0.translation).norm());
    }
    assert!(moved > 0.15, "the pelvis moved {moved}");
}

#[test]
fn example_based_ik_looks_like_its_examples() {
    let model = builtin::humanoid();
    let hand = model.frame_id("left_hand").unwrap();
    let mut rng = Rng::new(11);
    // Examples: a style (arm raised sideways, elbow bent) with small variations.
    let style = {
        let mut q = configuration::neutral(&model);
        let s = model.joints()[model.joint_id("left_shoulder").unwrap()].idx_q;
        let r = Quat::exp(Vec3::new(0.9, 0.2, 0.0));
        q[s..s + 4].copy_from_slice(&r.0);
        let e = model.joints()[model.joint_id("left_elbow").unwrap()].idx_q;
        q[e] = -1.2;
        q
    };
    let mut poses = Vec::new();
    for _ in 0..60 {
        let v: Vec<f64> = (0..model.nv())
            .map(|k| if k < 6 { 0.0 } else { rng.uniform(-0.25, 0.25) })
            .collect();
        let mut q = vec![0.0; model.nq()];
        configuration::integrate(&model, &style, &v, &mut q).unwrap();
        configuration::normalize(&model, &mut q).unwrap();
        let e = model.joints()[model.joint_id("left_elbow").unwrap()].idx_q;
        q[e] = q[e].clamp(model.lower()[e], model.upper()[e]);
        poses.extend_from_slice(&q);
    }
    let examples = ExamplePoses::new(&model, vec![hand], poses).unwrap();
    let mut solver = IkSolver::new(&model);
    solver.set_base(model.frame_id("chest"));
    let mut data = Data::new(&model);
    let options = IkOptions {
        // A budget of restarts; time enough for it on a loaded machine.
        max_restarts: 200,
        max_time: std::time::Duration::from_secs(60),
        ..IkOptions::default()
    };
    let (mut plain_sum, mut example_sum) = (0.0, 0.0);
    for k in 0..10 {
        // A target near (not at) an example's hand.
        let mut q = examples.pose(k * 5).to_vec();
        let s = model.joints()[model.joint_id("left_wrist").unwrap()].idx_q;
        q[s..s + 4].copy_from_slice(&rng.unit_quaternion().0);
        frames_forward_kinematics(&model, &mut data, &q).unwrap();
        let target = data.world_from_frame[hand].translation + Vec3::new(0.02, -0.01, 0.015);
        let goal = [Goal::new(
            hand,
            Pose::from_translation(target),
            GoalKind::Position,
        )];
        let plain = solver.solve(&goal, &configuration::neutral(&model), &options);
        let guided = examples.solve(&mut solver, &goal, &options);
        assert!(
            plain.converged && guided.converged,
            "{:?} {:?}",
            plain.status,
            guided.status
        );
        assert!(plain.position_error <= 1e-5 && guided.position_error <= 1e-5);
        plain_sum += examples.distance(&model, &plain.q);
        example_sum += examples.distance(&model, &guided.q);
    }
    assert!(
        example_sum < 0.5 * plain_sum,
        "example-based {example_sum} vs plain {plain_sum}"
    );
}

#[test]
fn bad_clips_are_refused() {
    let model = builtin::planar2();
    let rest = configuration::neutral(&model);
    let keys = |times: Vec<f64>, values: Vec<f64>| {
        clip_from_joint_keys(
            &model,
            "bad",
            rest.clone(),
            vec![JointKeys {
                joint: 1,
                times,
                values,
            }],
            Smoothness::C1,
        )
    };
    assert!(keys(vec![], vec![]).is_err());
    assert!(keys(vec![0.0, 0.0], vec![1.0, 2.0]).is_err());
    assert!(keys(vec![0.0, f64::NAN], vec![1.0, 2.0]).is_err());
    assert!(keys(vec![0.0, 1.0], vec![1.0]).is_err());
    assert!(keys(vec![0.0, 1.0], vec![1.0, f64::INFINITY]).is_err());
    assert!(clip_from_joint_keys(
        &model,
        "bad",
        rest.clone(),
        vec![JointKeys {
            joint: 99,
            times: vec![0.0],
            values: vec![0.0]
        }],
        Smoothness::C1
    )
    .is_err());
    let clip = keys(vec![0.0, 1.0], vec![0.0, 1.0]).unwrap();
    let mut short = vec![0.0; 1];
    assert!(clip
        .sample(&model, 0.5, Interpolation::Linear, Wrap::Clamp, &mut short)
        .is_err());
}

#[test]
fn frame_rows_play_like_tracks() {
    // from_frames keeps whole rows for fast playback; tracks of the same keys agree.
    let model = builtin::humanoid();
    let mut rng = Rng::new(21);
    let mut frames = Vec::new();
    let mut q = configuration::neutral(&model);
    let mut next = q.clone();
    for _ in 0..50 {
        let v: Vec<f64> = (0..model.nv()).map(|_| rng.uniform(-0.3, 0.3)).collect();
        configuration::integrate(&model, &q, &v, &mut next).unwrap();
        q.copy_from_slice(&next);
        frames.extend_from_slice(&q);
    }
    let rows = Clip::from_frames(&model, "rows", 0.5, 0.04, &frames).unwrap();
    let tracks = Clip::new(
        &model,
        "tracks",
        rows.rest().to_vec(),
        rows.tracks().to_vec(),
    )
    .unwrap();
    let (mut a, mut b) = (vec![0.0; model.nq()], vec![0.0; model.nq()]);
    for _ in 0..500 {
        let t = rng.uniform(0.0, 3.0);
        for interp in [Interpolation::Step, Interpolation::Linear] {
            for wrap in [Wrap::Clamp, Wrap::Loop] {
                rows.sample(&model, t, interp, wrap, &mut a).unwrap();
                tracks.sample(&model, t, interp, wrap, &mut b).unwrap();
                for (x, y) in a.iter().zip(&b) {
                    assert!(
                        (x - y).abs() < 1e-12,
                        "t {t} {interp:?} {wrap:?}: {x} vs {y}"
                    );
                }
            }
        }
    }
}

/// Skinning is the core's, for any model: a mesh bound to planar2's two
/// links, posed by FK, moves with its bones (linear and dual-quaternion
/// agree where a vertex has one bone, and on a vertex both bones move alike).
#[test]
fn a_mesh_bound_to_a_models_links_follows_its_pose() {
    use kinetree::animation::skinning::{
        bone_matrices, pose_matrix, SkinBinding, SkinMethod, Skinner,
    };
    use kinetree::math::Mat4;
    let model = builtin::planar2();
    let bones = [
        model.frame_id("link1").unwrap(),
        model.frame_id("link2").unwrap(),
    ];
    let mut data = Data::new(&model);
    frames_forward_kinematics(&model, &mut data, &[0.0, 0.0]).unwrap();
    let inverse_bind: Vec<Mat4> = bones
        .iter()
        .map(|&b| pose_matrix(&data.world_from_frame[b].inverse()))
        .collect();
    let positions = [[0.5, 0.0, 0.0], [1.25, 0.1, 0.0], [1.0, 0.0, 0.0]];
    let binding = SkinBinding {
        positions: &positions,
        normals: &[],
        joints: &[[0, 0, 0, 0], [1, 0, 0, 0], [0, 1, 0, 0]],
        weights: &[
            [1.0, 0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0, 0.0],
            [0.5, 0.5, 0.0, 0.0],
        ],
    };
    // The shoulder turned a quarter turn, the elbow straight: every vertex
    // turns about the origin.
    let q = [std::f64::consts::FRAC_PI_2, 0.0];
    frames_forward_kinematics(&model, &mut data, &q).unwrap();
    let mut joints = Vec::new();
    bone_matrices(&model, &data, &bones, &inverse_bind, &mut joints).unwrap();
    let expected = [[0.0, 0.5, 0.0], [-0.1, 1.25, 0.0], [0.0, 1.0, 0.0]];
    let mut skinner = Skinner::default();
    for method in [SkinMethod::Linear, SkinMethod::DualQuaternion] {
        let mut out = [[0.0; 3]; 3];
        skinner.skin(&binding, &joints, method, &mut out).unwrap();
        for (got, want) in out.iter().zip(&expected) {
            let d = Vec3(*got) - Vec3(*want);
            assert!(d.norm() < 1e-12, "{method:?}: {got:?}, expected {want:?}");
        }
    }
    // A vertex bound past the joint matrices is an error, not a panic.
    let bad = SkinBinding {
        joints: &[[0, 0, 0, 0], [7, 0, 0, 0], [0, 1, 0, 0]],
        ..binding
    };
    let mut out = [[0.0; 3]; 3];
    let e = skinner
        .skin(&bad, &joints, SkinMethod::Linear, &mut out)
        .unwrap_err();
    assert!(
        e.to_string().contains("vertex 1 is bound to joint 7"),
        "{e}"
    );
}
