//! Retargeting: a motion onto its own skeleton comes back, onto a scaled
//! copy comes back scaled, onto a robot stays within limits and speeds and
//! stands on its hips, not on its pelvis link;
//! contacts found on a standing foot are held; bad inputs are refused.

#![allow(clippy::unwrap_used)]

use kinetree::kinematics::forward_kinematics;
use kinetree::math::{Quat, Real, Vec3};
use kinetree::model::configuration::{neutral, within_limits};
use kinetree::model::{builtin, JointKind, JointSpec, Model, ModelBuilder};
use kinetree::random::Rng;
use kinetree::retarget::{
    auto_mapping, find_parts, retarget, Body, Mode, Part, RetargetError, RetargetOptions, Side,
};
use kinetree::spatial::Pose;
use kinetree::Data;

/// A y-up skeleton named as CMU's files name theirs, lengths times `s` (cm).
fn skeleton(s: Real) -> Model {
    skeleton_with_toes(s, [0.0, -6.0, 12.0])
}

/// [`skeleton`] with each foot's toe joint at `toe` from the ankle (cm,
/// before scaling): another ankle height and foot bone direction.
fn skeleton_with_toes(s: Real, toe: [Real; 3]) -> Model {
    let bones: &[(&str, &str, [Real; 3])] = &[
        ("Spine", "Hips", [0.0, 12.0, 0.0]),
        ("Spine1", "Spine", [0.0, 20.0, 0.0]),
        ("Neck", "Spine1", [0.0, 20.0, 0.0]),
        ("Head", "Neck", [0.0, 10.0, 2.0]),
        ("LeftShoulder", "Spine1", [6.0, 16.0, 0.0]),
        ("LeftArm", "LeftShoulder", [12.0, 0.0, 0.0]),
        ("LeftForeArm", "LeftArm", [28.0, 0.0, 0.0]),
        ("LeftHand", "LeftForeArm", [25.0, 0.0, 0.0]),
        ("RightShoulder", "Spine1", [-6.0, 16.0, 0.0]),
        ("RightArm", "RightShoulder", [-12.0, 0.0, 0.0]),
        ("RightForeArm", "RightArm", [-28.0, 0.0, 0.0]),
        ("RightHand", "RightForeArm", [-25.0, 0.0, 0.0]),
        ("LeftUpLeg", "Hips", [9.0, -5.0, 0.0]),
        ("LeftLeg", "LeftUpLeg", [0.0, -43.0, 0.0]),
        ("LeftFoot", "LeftLeg", [0.0, -42.0, 0.0]),
        ("LeftToeBase", "LeftFoot", toe),
        ("RightUpLeg", "Hips", [-9.0, -5.0, 0.0]),
        ("RightLeg", "RightUpLeg", [0.0, -43.0, 0.0]),
        ("RightFoot", "RightLeg", [0.0, -42.0, 0.0]),
        ("RightToeBase", "RightFoot", toe),
    ];
    let mut b = ModelBuilder::new("cmu").link("world").link("Hips").joint(
        "Hips",
        JointKind::Floating,
        "world",
        "Hips",
        Pose::from_translation(Vec3::new(0.0, 96.0 * s, 0.0)),
        Vec3::Z,
    );
    for (name, parent, at) in bones {
        let at = Vec3(*at) * s;
        b = b.link(name).joint(
            name,
            JointKind::Spherical,
            parent,
            name,
            Pose::from_translation(at),
            Vec3::Z,
        );
    }
    b.build().unwrap()
}

/// `n` frames of smooth random motion: every ball joint swinging, the root
/// walking forward (+z) and bobbing.
fn motion(model: &Model, n: usize, dt: Real, seed: u64, s: Real) -> Vec<Real> {
    let mut rng = Rng::new(seed);
    let nq = model.nq();
    let joints: Vec<([Real; 3], [Real; 3])> = model
        .joints()
        .iter()
        .map(|_| {
            let a = [
                rng.uniform(-0.5, 0.5),
                rng.uniform(-0.5, 0.5),
                rng.uniform(-0.5, 0.5),
            ];
            let p = [
                rng.uniform(0.0, 6.0),
                rng.uniform(0.0, 6.0),
                rng.uniform(0.0, 6.0),
            ];
            (a, p)
        })
        .collect();
    let mut out = vec![0.0; n * nq];
    for f in 0..n {
        let t = f as Real * dt;
        let q = &mut out[f * nq..(f + 1) * nq];
        for (i, j) in model.joints().iter().enumerate().skip(1) {
            let (a, p) = joints[i];
            let w = Vec3::new(
                a[0] * (3.0 * t + p[0]).sin(),
                a[1] * (2.0 * t + p[1]).sin(),
                a[2] * (2.5 * t + p[2]).sin(),
            );
            let r = Quat::exp(w * 0.5);
            match j.kind {
                JointKind::Floating => {
                    q[j.idx_q..j.idx_q + 3].copy_from_slice(&[
                        0.0,
                        3.0 * s * (4.0 * t).sin(),
                        100.0 * s * t,
                    ]);
                    q[j.idx_q + 3..j.idx_q + 7].copy_from_slice(&Quat::exp(w * 0.2).0);
                }
                _ => q[j.idx_q..j.idx_q + 4].copy_from_slice(&r.0),
            }
        }
    }
    out
}

/// World positions of every joint, frame after frame.
fn joint_positions(model: &Model, frames: &[Real]) -> Vec<Vec3> {
    let mut data = Data::new(model);
    let mut out = Vec::new();
    for q in frames.chunks_exact(model.nq()) {
        forward_kinematics(model, &mut data, q).unwrap();
        out.extend(data.world_from_joint[1..].iter().map(|p| p.translation));
    }
    out
}

fn body<'a>(model: &'a Model, rest: &'a [Real], up: Vec3) -> Body<'a> {
    Body {
        model,
        rest,
        up,
        geometry: None,
    }
}

#[test]
fn names_and_the_tree_find_the_key_bodies() {
    let m = skeleton(1.0);
    let rest = vec![Vec3::ZERO; m.njoints()];
    let parts = find_parts(&m, &rest);
    let name = |p: Part| parts.get(p).map(|f| m.frames()[f].name.clone());
    assert_eq!(name(Part::Pelvis).as_deref(), Some("Hips"));
    assert_eq!(name(Part::Torso).as_deref(), Some("Spine1"));
    assert_eq!(name(Part::Hip(Side::Left)).as_deref(), Some("LeftUpLeg"));
    assert_eq!(name(Part::Knee(Side::Right)).as_deref(), Some("RightLeg"));
    assert_eq!(
        name(Part::Clavicle(Side::Left)).as_deref(),
        Some("LeftShoulder")
    );
    assert_eq!(name(Part::Shoulder(Side::Left)).as_deref(), Some("LeftArm"));
    assert_eq!(
        name(Part::Toe(Side::Right)).as_deref(),
        Some("RightToeBase")
    );
    let h = builtin::humanoid();
    let mut data = Data::new(&h);
    forward_kinematics(&h, &mut data, &neutral(&h)).unwrap();
    let rest: Vec<Vec3> = data
        .world_from_joint
        .iter()
        .map(|p| p.translation)
        .collect();
    let parts = find_parts(&h, &rest);
    let name = |p: Part| parts.get(p).map(|f| h.frames()[f].name.clone());
    assert_eq!(name(Part::Hip(Side::Left)).as_deref(), Some("left_thigh"));
    assert_eq!(name(Part::Knee(Side::Left)).as_deref(), Some("left_shin"));
    assert_eq!(
        name(Part::Elbow(Side::Right)).as_deref(),
        Some("right_forearm")
    );
    assert_eq!(name(Part::Torso).as_deref(), Some("chest"));
    for (name, words) in [
        ("mixamorig:LeftUpLeg", vec!["left", "up", "leg"]),
        ("LHipJoint", vec!["l", "hip", "joint"]),
        ("thigh_l", vec!["thigh", "l"]),
        ("left_hip_roll_link", vec!["left", "hip", "roll", "link"]),
        ("AL1", vec!["al", "1"]),
    ] {
        assert_eq!(kinetree::retarget::parts::words(name), words, "{name}");
    }
}

/// A link named for one part whose joint names another sits where its
/// joint is: Booster T1's `left_hand_link` hangs from `Left_Elbow_Yaw`, so
/// it is the elbow; links that say nothing (`AL1`) are read by their joint.
#[test]
fn a_joint_name_places_a_link_its_own_name_misplaces() {
    let y = |d: Real| Pose::from_translation(Vec3::new(0.0, d, 0.0));
    let m = ModelBuilder::new("t1-arm")
        .link("world")
        .link("Trunk")
        .joint(
            "root",
            JointKind::Floating,
            "world",
            "Trunk",
            Pose::IDENTITY,
            Vec3::Z,
        )
        .link("AL1")
        .joint(
            "Left_Shoulder_Pitch",
            JointKind::Revolute,
            "Trunk",
            "AL1",
            y(0.1),
            Vec3::Y,
        )
        .link("AL2")
        .joint(
            "Left_Shoulder_Roll",
            JointKind::Revolute,
            "AL1",
            "AL2",
            y(0.05),
            Vec3::X,
        )
        .link("AL3")
        .joint(
            "Left_Elbow_Pitch",
            JointKind::Revolute,
            "AL2",
            "AL3",
            y(0.06),
            Vec3::Y,
        )
        .link("left_hand_link")
        .joint(
            "Left_Elbow_Yaw",
            JointKind::Revolute,
            "AL3",
            "left_hand_link",
            y(0.15),
            Vec3::Z,
        )
        .link("left_finger_link")
        .joint(
            "left_hand_finger",
            JointKind::Revolute,
            "left_hand_link",
            "left_finger_link",
            y(0.1),
            Vec3::Z,
        )
        .build()
        .unwrap();
    let rest = vec![Vec3::ZERO; m.njoints()];
    let parts = find_parts(&m, &rest);
    let name = |p: Part| parts.get(p).map(|f| m.frames()[f].name.clone());
    assert_eq!(name(Part::Shoulder(Side::Left)).as_deref(), Some("AL1"));
    assert_eq!(
        name(Part::Elbow(Side::Left)).as_deref(),
        Some("left_hand_link")
    );
    // A finger is never a key body, whatever its joint says.
    assert_eq!(name(Part::Hand(Side::Left)), None);
}

#[test]
fn a_motion_onto_its_own_skeleton_comes_back() {
    let m = skeleton(1.0);
    let rest = neutral(&m);
    let frames = motion(&m, 90, 1.0 / 30.0, 3, 1.0);
    let (s, t) = (body(&m, &rest, Vec3::Y), body(&m, &rest, Vec3::Y));
    let map = auto_mapping(&s, &t, Mode::Auto).unwrap();
    assert_eq!(map.bodies.len(), m.njoints() - 1, "every bone is paired");
    let options = RetargetOptions {
        contacts: false,
        ..RetargetOptions::default()
    };
    let out = retarget(&s, &t, &map, &frames, 1.0 / 30.0, &options).unwrap();
    assert_eq!(out.report.mode, "character");
    let (a, b) = (
        joint_positions(&m, &frames),
        joint_positions(&m, &out.frames),
    );
    let size = 190.0;
    let worst = a
        .iter()
        .zip(&b)
        .map(|(x, y)| (*x - *y).norm())
        .fold(0.0, Real::max);
    assert!(worst < 1e-6 * size, "joints moved by {worst}");
    assert!(out.report.mean_segment_direction_error < 1e-4);
}

#[test]
fn onto_a_scaled_copy_positions_come_back_scaled() {
    let (m, big) = (skeleton(1.0), skeleton(2.0));
    let (rest, rest_big) = (neutral(&m), neutral(&big));
    let frames = motion(&m, 60, 1.0 / 30.0, 5, 1.0);
    let (s, t) = (body(&m, &rest, Vec3::Y), body(&big, &rest_big, Vec3::Y));
    let map = auto_mapping(&s, &t, Mode::Auto).unwrap();
    let options = RetargetOptions {
        contacts: false,
        ..RetargetOptions::default()
    };
    let out = retarget(&s, &t, &map, &frames, 1.0 / 30.0, &options).unwrap();
    assert!((out.report.root_scale - 2.0).abs() < 1e-12);
    let (a, b) = (
        joint_positions(&m, &frames),
        joint_positions(&big, &out.frames),
    );
    let worst = a
        .iter()
        .zip(&b)
        .map(|(x, y)| (*x * 2.0 - *y).norm())
        .fold(0.0, Real::max);
    assert!(worst < 1e-6 * 380.0, "joints off by {worst}");
}

/// Stands still for a second, then lifts the left leg: the right foot is
/// in contact throughout, the left until it lifts.
fn stand_then_lift(model: &Model, dt: Real) -> Vec<Real> {
    let nq = model.nq();
    let n = 60;
    let mut out = Vec::new();
    let hip = model.joint_id("LeftUpLeg").unwrap();
    let knee = model.joint_id("LeftLeg").unwrap();
    for f in 0..n {
        let mut q = neutral(model);
        let lift = ((f as Real * 2.0 * dt - 1.0) / 0.5).clamp(0.0, 1.0);
        let j = &model.joints()[hip];
        q[j.idx_q..j.idx_q + 4].copy_from_slice(&Quat::exp(Vec3::new(-lift, 0.0, 0.0)).0);
        let j = &model.joints()[knee];
        q[j.idx_q..j.idx_q + 4].copy_from_slice(&Quat::exp(Vec3::new(1.2 * lift, 0.0, 0.0)).0);
        out.extend_from_slice(&q);
        assert_eq!(q.len(), nq);
    }
    // Two seconds at 30 frames a second.
    let mut slow = Vec::new();
    for f in 0..2 * n {
        slow.extend_from_slice(&out[(f / 2) * nq..(f / 2 + 1) * nq]);
    }
    slow
}

#[test]
fn a_standing_foot_is_found_and_held_and_a_lifted_one_let_go() {
    let m = skeleton(1.0);
    let rest = neutral(&m);
    let dt = 1.0 / 60.0;
    let frames = stand_then_lift(&m, dt);
    let h = builtin::humanoid();
    let h_rest = neutral(&h);
    let (s, t) = (body(&m, &rest, Vec3::Y), body(&h, &h_rest, Vec3::Z));
    let map = auto_mapping(&s, &t, Mode::Auto).unwrap();
    let out = retarget(&s, &t, &map, &frames, dt, &RetargetOptions::default()).unwrap();
    let r = &out.report;
    assert_eq!(r.mode, "robot", "the humanoid's knees are hinges");
    let right: Vec<_> = r.phases.iter().filter(|p| p.body == "right_foot").collect();
    let left: Vec<_> = r.phases.iter().filter(|p| p.body == "left_foot").collect();
    assert_eq!(right.len(), 1);
    assert_eq!((right[0].start, right[0].end), (0, 119));
    assert_eq!(left.len(), 1);
    assert_eq!(left[0].start, 0);
    assert!(
        (55..75).contains(&left[0].end),
        "left foot lifts at 1 s: {}",
        left[0].end
    );
    for p in &r.phases {
        assert!(p.flat);
        assert!(p.slip < 1e-3, "{} slid {} m", p.body, p.slip);
    }
    assert_eq!(r.limit_violations, 0);
    assert!(r.max_penetration < 1e-9, "{}", r.max_penetration);
    for q in out.frames.chunks_exact(h.nq()) {
        assert!(within_limits(&h, q, 1e-9));
    }
}

/// Onto a character whose ankles stand higher above the sole and whose
/// foot bones point lower: flat feet are held as the source's are copied
/// (not turned back to the target's own rest) and the whole motion is
/// raised to the ground, so the legs keep the source's directions.
#[test]
fn feet_of_other_proportions_stand_on_the_ground_with_the_legs_as_the_source() {
    let (m, tall_feet) = (skeleton(1.0), skeleton_with_toes(1.0, [0.0, -12.0, 8.0]));
    let (rest, rest_t) = (neutral(&m), neutral(&tall_feet));
    let dt = 1.0 / 60.0;
    let frames = stand_then_lift(&m, dt);
    let (s, t) = (body(&m, &rest, Vec3::Y), body(&tall_feet, &rest_t, Vec3::Y));
    let map = auto_mapping(&s, &t, Mode::Auto).unwrap();
    let out = retarget(&s, &t, &map, &frames, dt, &RetargetOptions::default()).unwrap();
    let r = &out.report;
    assert_eq!(r.mode, "character");
    assert_eq!(r.phases.len(), 2);
    for p in &r.phases {
        assert!(p.flat);
        assert!(p.slip < 1e-9, "{} slid {} m", p.body, p.slip);
    }
    assert!(r.max_penetration < 1e-9, "{}", r.max_penetration);
    assert!(
        r.mean_segment_direction_error < 0.5,
        "{}°",
        r.mean_segment_direction_error
    );
    // The right foot, in contact throughout, is where it is held.
    let foot = r.bodies.iter().find(|b| b.name == "right_foot").unwrap();
    assert!(
        foot.mean_position_error < 1e-9,
        "{}",
        foot.mean_position_error
    );
}

/// Legs held straight at rest have no bend plane of their own: where a
/// held foot comes nearer the hip than the leg's length, the knee bends
/// forward (about the body's right axis), never sideways or backward.
#[test]
fn a_straight_leg_bends_its_knee_forward() {
    let m = skeleton(1.0);
    let rest = neutral(&m);
    let (dt, n) = (1.0 / 30.0, 60);
    let nq = m.nq();
    // Standing still on straight legs while the hips bob 4 cm: the held
    // feet stay on the ground, so the knees must take the bob.
    let root = &m.joints()[m.joint_id("Hips").unwrap()];
    let mut frames = Vec::with_capacity(n * nq);
    for f in 0..n {
        let mut q = rest.clone();
        let t = f as Real * dt;
        q[root.idx_q + 1] = -2.0 * (1.0 - (std::f64::consts::TAU * t).cos());
        frames.extend_from_slice(&q);
    }
    let (s, t) = (body(&m, &rest, Vec3::Y), body(&m, &rest, Vec3::Y));
    let map = auto_mapping(&s, &t, Mode::Auto).unwrap();
    let out = retarget(&s, &t, &map, &frames, dt, &RetargetOptions::default()).unwrap();
    let r = &out.report;
    assert_eq!(r.phases.len(), 2, "both feet stand throughout");
    for p in &r.phases {
        assert!(p.slip < 1e-9, "{} slid {} m", p.body, p.slip);
    }
    let (hip, knee, foot) = (
        m.joint_id("LeftUpLeg").unwrap(),
        m.joint_id("LeftLeg").unwrap(),
        m.joint_id("LeftFoot").unwrap(),
    );
    let mut data = Data::new(&m);
    let mut deepest: Real = 0.0;
    for q in out.frames.chunks_exact(nq) {
        forward_kinematics(&m, &mut data, q).unwrap();
        let at = |j: usize| data.world_from_joint[j].translation;
        let (a, b, c) = (at(hip), at(knee), at(foot));
        // The knee's offset from the hip–ankle line: forward is +z (the toes').
        let line = (c - a).normalized().unwrap();
        let off = (b - a) - line * (b - a).dot(line);
        assert!(off.0[2] > -1e-9, "the knee went backward: {off:?}");
        assert!(
            off.0[0].abs() < 1e-6 * (1.0 + off.0[2]),
            "the knee went sideways: {off:?}"
        );
        deepest = deepest.max(off.0[2]);
    }
    assert!(deepest > 1.0, "the knees bent {deepest} cm at most");
}

#[test]
fn a_robot_keeps_its_limits_and_joint_speeds() {
    let m = skeleton(0.01);
    let rest = neutral(&m);
    let dt = 1.0 / 30.0;
    let frames = motion(&m, 90, dt, 11, 0.01);
    let h = builtin::humanoid();
    let h_rest = neutral(&h);
    let (s, t) = (body(&m, &rest, Vec3::Y), body(&h, &h_rest, Vec3::Z));
    let map = auto_mapping(&s, &t, Mode::Robot).unwrap();
    let options = RetargetOptions {
        mode: Mode::Robot,
        max_joint_speed: 6.0,
        ..RetargetOptions::default()
    };
    let out = retarget(&s, &t, &map, &frames, dt, &options).unwrap();
    let nq = h.nq();
    for (f, q) in out.frames.chunks_exact(nq).enumerate() {
        assert!(q.iter().all(|x| x.is_finite()));
        assert!(within_limits(&h, q, 1e-9), "frame {f}");
    }
    assert!(
        out.report.max_joint_jump <= 6.0 * dt + 1e-9,
        "{}",
        out.report.max_joint_jump
    );
    assert!(
        out.report.mean_segment_direction_error < 20.0,
        "{}",
        out.report.mean_segment_direction_error
    );
    // Every foot follows the source's within a centimetre on average.
    for b in out
        .report
        .bodies
        .iter()
        .filter(|b| b.name.ends_with("_foot"))
    {
        assert!(
            b.mean_position_error < 0.02,
            "{}: {}",
            b.name,
            b.mean_position_error
        );
    }
}

/// A z-up biped whose pelvis link stands `above` (m) over its hip joints,
/// legs of 0.4 + 0.4 m, as robots name theirs; a floating base.
fn tall_pelvis_biped(above: Real) -> Model {
    let mut b = ModelBuilder::new("biped").link("pelvis");
    for (side, y) in [("left", 0.1), ("right", -0.1)] {
        let l = |part: &str| format!("{side}_{part}_link");
        let j = |part: &str| format!("{side}_{part}");
        let limb = [
            (
                "hip_roll",
                "pelvis".to_string(),
                l("hip_roll"),
                Vec3::new(0.0, y, -above),
                Vec3::X,
            ),
            ("hip_pitch", l("hip_roll"), l("hip"), Vec3::ZERO, Vec3::Y),
            (
                "knee",
                l("hip"),
                l("knee"),
                Vec3::new(0.0, 0.0, -0.4),
                Vec3::Y,
            ),
            (
                "ankle",
                l("knee"),
                l("ankle"),
                Vec3::new(0.0, 0.0, -0.4),
                Vec3::Y,
            ),
        ];
        for (joint, parent, child, at, axis) in limb {
            let (lo, hi) = if joint == "knee" {
                (0.0, 2.5)
            } else {
                (-1.5, 1.5)
            };
            b = b.link(&child).joint_spec(
                JointSpec::new(
                    &j(joint),
                    JointKind::Revolute,
                    &parent,
                    &child,
                    Pose::from_translation(at),
                    axis,
                )
                .with_limits(lo, hi),
            );
        }
    }
    b.floating_base().build().unwrap()
}

#[test]
fn a_robot_whose_pelvis_stands_above_its_hips_does_not_crouch() {
    // The source stands still on straight legs. The robot's root is placed
    // by the point between its hips, so the pelvis stands its 0.3 m above
    // hips that stand on straight legs: about 1.1 m. (Placed as the
    // source's pelvis, it stood at about 0.9 m, its knees bent 1.4 rad.)
    let m = skeleton(0.01);
    let rest = neutral(&m);
    let frames: Vec<Real> = (0..30).flat_map(|_| rest.iter().copied()).collect();
    let robot = tall_pelvis_biped(0.3);
    let robot_rest = neutral(&robot);
    let (s, t) = (body(&m, &rest, Vec3::Y), body(&robot, &robot_rest, Vec3::Z));
    let map = auto_mapping(&s, &t, Mode::Robot).unwrap();
    let out = retarget(
        &s,
        &t,
        &map,
        &frames,
        1.0 / 30.0,
        &RetargetOptions::default(),
    )
    .unwrap();
    let nq = robot.nq();
    let root = robot.joints()[robot.joint_id("root_joint").unwrap()].idx_q;
    for (f, q) in out.frames.chunks_exact(nq).enumerate() {
        assert!(
            q[root + 2] > 1.05 && q[root + 2] < 1.1 + 1e-9,
            "frame {f}: pelvis at {} m",
            q[root + 2]
        );
    }
    // The key targets keep each held foot within 97 % of its leg (0.8 m)
    // of its hip: a straight knee is singular for the solve.
    let pairs = &out.pairs;
    let at = |name: &str| pairs.iter().position(|p| p.name == name).unwrap();
    for side in ["left", "right"] {
        let (h, f) = (at(&format!("{side}_hip")), at(&format!("{side}_foot")));
        for k in 0..30 {
            let (ph, pf) = (
                out.target_positions[k * pairs.len() + h],
                out.target_positions[k * pairs.len() + f],
            );
            let reach = (ph - pf).norm();
            assert!(
                (reach - 0.97 * 0.8).abs() < 1e-9,
                "{side}, frame {k}: {reach} m"
            );
        }
    }
}

#[test]
fn bad_inputs_are_refused_with_what_is_wrong() {
    let m = skeleton(1.0);
    let rest = neutral(&m);
    let s = body(&m, &rest, Vec3::Y);
    let map = auto_mapping(&s, &s, Mode::Auto).unwrap();
    let o = RetargetOptions::default();
    assert_eq!(
        retarget(&s, &s, &map, &[], 0.1, &o).unwrap_err(),
        RetargetError::NoFrames
    );
    let mut frames = motion(&m, 3, 0.1, 1, 1.0);
    assert!(matches!(
        retarget(&s, &s, &map, &frames[1..], 0.1, &o),
        Err(RetargetError::FrameSize { .. })
    ));
    assert_eq!(
        retarget(&s, &s, &map, &frames, 0.0, &o).unwrap_err(),
        RetargetError::BadFrameTime(0.0)
    );
    frames[m.nq() + 5] = Real::NAN;
    assert_eq!(
        retarget(&s, &s, &map, &frames, 0.1, &o).unwrap_err(),
        RetargetError::NonFinite { frame: 1, index: 5 }
    );
    // An arm has no legs to walk with.
    let arm = builtin::arm6();
    let arm_rest = neutral(&arm);
    let err = auto_mapping(&s, &body(&arm, &arm_rest, Vec3::Z), Mode::Auto).unwrap_err();
    assert!(err.to_string().contains("on the target"), "{err}");
    // Hinged knees cannot take rotations.
    let h = builtin::humanoid();
    let h_rest = neutral(&h);
    let t = body(&h, &h_rest, Vec3::Z);
    let hmap = auto_mapping(&s, &t, Mode::Robot).unwrap();
    let character = RetargetOptions {
        mode: Mode::Character,
        ..o.clone()
    };
    let frames = motion(&m, 3, 0.1, 1, 1.0);
    assert!(matches!(
        retarget(&s, &t, &hmap, &frames, 0.1, &character),
        Err(RetargetError::NotCharacter { .. })
    ));
    let mut empty = hmap.clone();
    empty.bodies.clear();
    assert!(matches!(
        retarget(&s, &t, &empty, &frames, 0.1, &o),
        Err(RetargetError::BadMapping(_))
    ));
    let bad_rest = vec![Real::NAN; m.nq()];
    assert!(matches!(
        retarget(&body(&m, &bad_rest, Vec3::Y), &t, &hmap, &frames, 0.1, &o),
        Err(RetargetError::BadRest { which: "source" })
    ));
    let bad = RetargetOptions {
        contact_height: -1.0,
        ..o
    };
    assert!(matches!(
        retarget(&s, &t, &hmap, &frames, 0.1, &bad),
        Err(RetargetError::BadOption { .. })
    ));
}
