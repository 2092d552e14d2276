//! Built-in models for demos and tests, usable wherever a model path is as
//! `builtin:NAME`.

use super::builder::{JointSpec, ModelBuilder};
use super::compiled::Model;
use super::joint::JointKind;
use crate::math::{Mat3, Real, Vec3};
use crate::spatial::{Inertia, Pose};

/// The names accepted by [`by_name`].
pub const NAMES: [&str; 5] = ["planar2", "arm6", "humanoid", "chain10", "chain10_ball"];

/// The built-in model called `name`.
pub fn by_name(name: &str) -> Option<Model> {
    builder(name).map(checked)
}

/// The builder of the built-in model called `name`, to adjust before building
/// (for instance to add a floating base).
pub fn builder(name: &str) -> Option<ModelBuilder> {
    match name {
        "planar2" => Some(planar2_builder()),
        "arm6" => Some(arm6_builder()),
        "humanoid" => Some(humanoid_builder()),
        "chain10" => Some(chain10_builder(JointKind::Revolute)),
        "chain10_ball" => Some(chain10_builder(JointKind::Spherical)),
        _ => None,
    }
}

/// A solid cylinder of `mass`, `length` and radius 4 cm along `dir` from the link origin.
fn rod(mass: Real, length: Real, dir: Vec3) -> Inertia {
    let r2 = 0.04 * 0.04;
    let about_axis = 0.5 * mass * r2;
    let across = mass * (3.0 * r2 + length * length) / 12.0;
    let d = dir.normalized().unwrap_or(Vec3::X);
    let outer = Mat3::from_cols(d.scale(d.x()), d.scale(d.y()), d.scale(d.z()));
    // across · (1 - d dᵀ) + about_axis · d dᵀ
    let inertia = (Mat3::IDENTITY - outer).scale(across) + outer.scale(about_axis);
    Inertia::new(mass, d.scale(0.5 * length), inertia)
}

fn checked(b: ModelBuilder) -> Model {
    match b.build() {
        Ok(m) => m,
        // The built-in models are fixed data checked by tests; this cannot fail.
        Err(e) => unreachable!("built-in model is invalid: {e}"),
    }
}

/// The textbook planar two-link arm: links of 1 m and 1 kg each, both joints
/// revolute about z, limits ±π; frame `tip` at the end of the second link.
pub fn planar2() -> Model {
    checked(planar2_builder())
}

fn planar2_builder() -> ModelBuilder {
    let pi = std::f64::consts::PI;
    ModelBuilder::new("planar2")
        .link("base")
        .link_with_inertia("link1", rod(1.0, 1.0, Vec3::X))
        .link_with_inertia("link2", rod(1.0, 1.0, Vec3::X))
        .link("tip")
        .joint_spec(
            JointSpec::new(
                "joint1",
                JointKind::Revolute,
                "base",
                "link1",
                Pose::IDENTITY,
                Vec3::Z,
            )
            .with_limits(-pi, pi),
        )
        .joint_spec(
            JointSpec::new(
                "joint2",
                JointKind::Revolute,
                "link1",
                "link2",
                Pose::from_translation(Vec3::X),
                Vec3::Z,
            )
            .with_limits(-pi, pi),
        )
        .joint(
            "tip_joint",
            JointKind::Fixed,
            "link2",
            "tip",
            Pose::from_translation(Vec3::X),
            Vec3::Z,
        )
}

/// A 6-DOF industrial arm with the geometry of a UR5 (shoulder, upper arm
/// 0.425 m, forearm 0.392 m, three wrist joints); frame `tool0` at the flange.
pub fn arm6() -> Model {
    checked(arm6_builder())
}

fn arm6_builder() -> ModelBuilder {
    let pi = std::f64::consts::PI;
    let lim = |s: JointSpec| s.with_limits(-2.0 * pi, 2.0 * pi);
    let rpy = |x, y, z, r, p, yaw| Pose::from_xyz_rpy(Vec3::new(x, y, z), Vec3::new(r, p, yaw));
    ModelBuilder::new("arm6")
        .link_with_inertia("base_link", rod(4.0, 0.1, Vec3::Z))
        .link_with_inertia("shoulder_link", rod(3.7, 0.1, Vec3::Z))
        .link_with_inertia("upper_arm_link", rod(8.4, 0.425, Vec3::Z))
        .link_with_inertia("forearm_link", rod(2.3, 0.392, Vec3::Z))
        .link_with_inertia("wrist_1_link", rod(1.2, 0.09, Vec3::Y))
        .link_with_inertia("wrist_2_link", rod(1.2, 0.09, Vec3::Z))
        .link_with_inertia("wrist_3_link", rod(0.19, 0.08, Vec3::Y))
        .link("tool0")
        .joint_spec(lim(JointSpec::new(
            "shoulder_pan_joint",
            JointKind::Revolute,
            "base_link",
            "shoulder_link",
            rpy(0.0, 0.0, 0.089159, 0.0, 0.0, 0.0),
            Vec3::Z,
        )))
        .joint_spec(lim(JointSpec::new(
            "shoulder_lift_joint",
            JointKind::Revolute,
            "shoulder_link",
            "upper_arm_link",
            rpy(0.0, 0.13585, 0.0, 0.0, pi / 2.0, 0.0),
            Vec3::Y,
        )))
        .joint_spec(lim(JointSpec::new(
            "elbow_joint",
            JointKind::Revolute,
            "upper_arm_link",
            "forearm_link",
            rpy(0.0, -0.1197, 0.425, 0.0, 0.0, 0.0),
            Vec3::Y,
        )))
        .joint_spec(lim(JointSpec::new(
            "wrist_1_joint",
            JointKind::Revolute,
            "forearm_link",
            "wrist_1_link",
            rpy(0.0, 0.0, 0.39225, 0.0, pi / 2.0, 0.0),
            Vec3::Y,
        )))
        .joint_spec(lim(JointSpec::new(
            "wrist_2_joint",
            JointKind::Revolute,
            "wrist_1_link",
            "wrist_2_link",
            rpy(0.0, 0.093, 0.0, 0.0, 0.0, 0.0),
            Vec3::Z,
        )))
        .joint_spec(lim(JointSpec::new(
            "wrist_3_joint",
            JointKind::Revolute,
            "wrist_2_link",
            "wrist_3_link",
            rpy(0.0, 0.0, 0.09465, 0.0, 0.0, 0.0),
            Vec3::Y,
        )))
        .joint(
            "tool0_joint",
            JointKind::Fixed,
            "wrist_3_link",
            "tool0",
            rpy(0.0, 0.0823, 0.0, -pi / 2.0, 0.0, 0.0),
            Vec3::Z,
        )
}

/// A 1.75 m, 73.4 kg humanoid character on a floating base (`root_joint` at the
/// pelvis): spherical hips, shoulders, spine and neck; hinge knees and elbows
/// (with limits); spherical ankles and wrists. Z up, facing +x, in meters.
pub fn humanoid() -> Model {
    checked(humanoid_builder())
}

fn humanoid_builder() -> ModelBuilder {
    let pi = std::f64::consts::PI;
    let t = |x, y, z| Pose::from_translation(Vec3::new(x, y, z));
    let down = Vec3::new(0.0, 0.0, -1.0);
    let mut b = ModelBuilder::new("humanoid")
        .link_with_inertia("pelvis", rod(10.0, 0.2, Vec3::Z))
        .link_with_inertia("spine", rod(15.0, 0.25, Vec3::Z))
        .link_with_inertia("chest", rod(12.0, 0.25, Vec3::Z))
        .link_with_inertia("neck", rod(1.0, 0.1, Vec3::Z))
        .link_with_inertia("head", rod(5.0, 0.2, Vec3::Z))
        .link("head_top")
        .floating_base()
        .joint(
            "spine_joint",
            JointKind::Spherical,
            "pelvis",
            "spine",
            t(0.0, 0.0, 0.1),
            Vec3::Z,
        )
        .joint(
            "chest_joint",
            JointKind::Spherical,
            "spine",
            "chest",
            t(0.0, 0.0, 0.25),
            Vec3::Z,
        )
        .joint(
            "neck_joint",
            JointKind::Spherical,
            "chest",
            "neck",
            t(0.0, 0.0, 0.25),
            Vec3::Z,
        )
        .joint(
            "head_joint",
            JointKind::Spherical,
            "neck",
            "head",
            t(0.0, 0.0, 0.1),
            Vec3::Z,
        )
        .joint(
            "head_top_joint",
            JointKind::Fixed,
            "head",
            "head_top",
            t(0.0, 0.0, 0.2),
            Vec3::Z,
        );
    for (side, y) in [("left", 1.0), ("right", -1.0)] {
        let n = |s: &str| format!("{side}_{s}");
        b = b
            .link_with_inertia(&n("thigh"), rod(7.0, 0.45, down))
            .link_with_inertia(&n("shin"), rod(3.5, 0.43, down))
            .link_with_inertia(&n("foot"), rod(1.0, 0.18, Vec3::X))
            .link(&n("toe"))
            .link_with_inertia(&n("upper_arm"), rod(2.0, 0.3, down))
            .link_with_inertia(&n("forearm"), rod(1.2, 0.26, down))
            .link_with_inertia(&n("hand"), rod(0.5, 0.18, down))
            .link(&n("fingertip"))
            .joint(
                &n("hip"),
                JointKind::Spherical,
                "pelvis",
                &n("thigh"),
                t(0.0, 0.1 * y, -0.05),
                Vec3::Z,
            )
            .joint_spec(
                JointSpec::new(
                    &n("knee"),
                    JointKind::Revolute,
                    &n("thigh"),
                    &n("shin"),
                    t(0.0, 0.0, -0.45),
                    Vec3::Y,
                )
                .with_limits(0.0, 0.8 * pi),
            )
            .joint(
                &n("ankle"),
                JointKind::Spherical,
                &n("shin"),
                &n("foot"),
                t(0.0, 0.0, -0.43),
                Vec3::Z,
            )
            .joint(
                &n("toe_joint"),
                JointKind::Fixed,
                &n("foot"),
                &n("toe"),
                t(0.18, 0.0, -0.05),
                Vec3::Z,
            )
            .joint(
                &n("shoulder"),
                JointKind::Spherical,
                "chest",
                &n("upper_arm"),
                t(0.0, 0.2 * y, 0.2),
                Vec3::Z,
            )
            .joint_spec(
                JointSpec::new(
                    &n("elbow"),
                    JointKind::Revolute,
                    &n("upper_arm"),
                    &n("forearm"),
                    t(0.0, 0.0, -0.3),
                    Vec3::Y,
                )
                .with_limits(-0.8 * pi, 0.0),
            )
            .joint(
                &n("wrist"),
                JointKind::Spherical,
                &n("forearm"),
                &n("hand"),
                t(0.0, 0.0, -0.26),
                Vec3::Z,
            )
            .joint(
                &n("fingertip_joint"),
                JointKind::Fixed,
                &n("hand"),
                &n("fingertip"),
                t(0.0, 0.0, -0.18),
                Vec3::Z,
            );
    }
    b
}

/// Ten 0.1 m links on hinges alternating about z and y (limits ±1.5 rad),
/// frame `tip` at the end: the character solvers' benchmark chain.
/// (`chain10_ball`: the same on ball joints.)
pub fn chain10() -> Model {
    checked(chain10_builder(JointKind::Revolute))
}

fn chain10_builder(kind: JointKind) -> ModelBuilder {
    let mut b = ModelBuilder::new("chain10").link("l0");
    for i in 0..10 {
        let axis = if i % 2 == 0 { Vec3::Z } else { Vec3::Y };
        let origin = Pose::from_translation(Vec3::new(if i == 0 { 0.0 } else { 0.1 }, 0.0, 0.0));
        b = b
            .link_with_inertia(&format!("l{}", i + 1), rod(0.1, 0.1, Vec3::X))
            .joint_spec(
                JointSpec::new(
                    &format!("j{i}"),
                    kind,
                    &format!("l{i}"),
                    &format!("l{}", i + 1),
                    origin,
                    axis,
                )
                .with_limits(-1.5, 1.5),
            );
    }
    b.link("tip").joint(
        "tip_joint",
        JointKind::Fixed,
        "l10",
        "tip",
        Pose::from_translation(Vec3::new(0.1, 0.0, 0.0)),
        Vec3::Z,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtins_have_the_stated_sizes() {
        let p = planar2();
        assert_eq!((p.nq, p.nv, p.dof()), (2, 2, 2));
        assert!((p.total_mass() - 2.0).abs() < 1e-12);
        assert_eq!(p.base_mass(), 0.0);
        let a = arm6();
        assert_eq!((a.nq, a.nv), (6, 6));
        let h = humanoid();
        // floating (7/6) + 4 spine/neck + 2×(hip, ankle, shoulder, wrist) spherical + 4 hinges
        assert_eq!(h.nq, 7 + 12 * 4 + 4);
        assert_eq!(h.nv, 6 + 12 * 3 + 4);
        assert!((h.total_mass() - 73.4).abs() < 1e-9, "{}", h.total_mass());
        for name in NAMES {
            assert!(by_name(name).is_some());
        }
    }
}
