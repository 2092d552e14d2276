//! URDF inputs, good and bad: each bad one gets an error that names the line
//! and the problem; harmless content is ignored, and meaningful unsupported
//! content is a warning.

#![allow(clippy::unwrap_used)]

use kinetree::math::Vec3;
use kinetree::model::JointKind;
use kinetree_formats::{parse_urdf, UrdfOptions};

/// A two-link robot; `{JOINT}` is replaced by the joint under test.
const TEMPLATE: &str = r#"<?xml version="1.0"?>
<robot name="t">
  <link name="a"/>
  <link name="b">
    <inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1"/></inertial>
  </link>
{JOINT}
</robot>
"#;

fn with_joint(joint: &str) -> String {
    TEMPLATE.replace("{JOINT}", joint)
}

/// Parsing fails; the message contains `needle`; the error is on `line`.
#[track_caller]
fn check_error(input: &str, needle: &str, line: u32) {
    let e = parse_urdf(input, &UrdfOptions::default()).expect_err("input should be rejected");
    assert!(
        e.message.contains(needle),
        "message `{}` lacks `{needle}`",
        e.message
    );
    assert_eq!(
        e.position.map(|p| p.line),
        Some(line),
        "error line for `{}`",
        e.message
    );
}

const GOOD_JOINT: &str = r#"  <joint name="j" type="revolute">
    <parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="5" velocity="2"/>
  </joint>"#;

#[test]
fn a_good_file_loads_with_its_values() {
    let m = parse_urdf(&with_joint(GOOD_JOINT), &UrdfOptions::default())
        .unwrap()
        .model;
    assert_eq!((m.nq(), m.nv()), (1, 1));
    assert_eq!(m.joints()[1].kind, JointKind::Revolute);
    assert_eq!(m.joints()[1].axis, Vec3::Z);
    assert_eq!(
        (
            m.lower()[0],
            m.upper()[0],
            m.velocity_limit()[0],
            m.effort_limit()[0]
        ),
        (-1.0, 1.0, 2.0, 5.0)
    );
    let f = parse_urdf(
        &with_joint(GOOD_JOINT),
        &UrdfOptions {
            floating_base: true,
        },
    )
    .unwrap()
    .model;
    assert_eq!((f.nq(), f.nv()), (8, 7));
    assert_eq!(f.joints()[1].name, "root_joint");
}

#[test]
fn attributes_in_any_order_tags_across_lines_and_comments() {
    let text = r#"<robot name="t"><!-- a comment -->
  <link name="a"/><link
     name="b"/>
  <joint
      type="prismatic"
      name="j"><!-- inside -->
    <child link="b"/>
    <parent
       link="a"/>
    <origin rpy="0 0 1.5707963267948966" xyz="1 2 3"/>
    <limit velocity="1" upper="0.5" effort="1" lower="-0.5"/>
    <axis xyz="0 2 0"/>
    <dynamics friction="0.1" damping="0.7"/>
  </joint>
</robot>"#;
    let m = parse_urdf(text, &UrdfOptions::default()).unwrap().model;
    let j = &m.joints()[1];
    assert_eq!(j.kind, JointKind::Prismatic);
    assert_eq!(j.axis, Vec3::Y);
    assert_eq!((j.damping, j.friction), (0.7, 0.1));
    assert_eq!(j.placement.translation, Vec3::new(1.0, 2.0, 3.0));
    assert!((j.placement.rotation.0[1][0] - 1.0).abs() < 1e-15);
}

#[test]
fn every_joint_type_is_read() {
    for (ty, nq, nv) in [
        ("revolute", 1, 1),
        ("continuous", 1, 1),
        ("prismatic", 1, 1),
        ("planar", 3, 3),
        ("floating", 7, 6),
        ("fixed", 0, 0),
    ] {
        let j = format!(
            r#"<joint name="j" type="{ty}"><parent link="a"/><child link="b"/><limit lower="-1" upper="1"/></joint>"#
        );
        let m = parse_urdf(&with_joint(&j), &UrdfOptions::default())
            .unwrap()
            .model;
        assert_eq!((m.nq(), m.nv()), (nq, nv), "{ty}");
    }
}

#[test]
fn harmless_content_is_quiet_and_meaningful_content_warns() {
    let text = r#"<robot name="t">
  <material name="red"><color rgba="1 0 0 1"/></material>
  <link name="a"><visual><geometry><mesh filename="package://x/y.dae"/></geometry></visual></link>
  <link name="b"><collision><geometry><box size="1 1 1"/></geometry></collision></link>
  <transmission name="t1"><type>x</type></transmission>
  <gazebo reference="a"><material>Gazebo/Red</material></gazebo>
  <joint name="j" type="revolute"><parent link="a"/><child link="b"/><limit lower="0" upper="1"/>
    <calibration rising="0.1"/><safety_controller soft_lower_limit="0"/></joint>
</robot>"#;
    let loaded = parse_urdf(text, &UrdfOptions::default()).unwrap();
    assert!(loaded.warnings.is_empty(), "{:?}", loaded.warnings);

    let text = r#"<robot name="t">
  <link name="a"/><link name="b"/><link name="c"/>
  <joint name="j" type="revolute"><parent link="a"/><child link="b"/></joint>
  <joint name="k" type="fixed"><parent link="b"/><child link="c"/><mimic joint="j"/></joint>
  <sensor name="s"/>
</robot>"#;
    let loaded = parse_urdf(text, &UrdfOptions::default()).unwrap();
    let lines: Vec<(u32, &str)> = loaded
        .warnings
        .iter()
        .map(|w| (w.position.unwrap().line, w.message.as_str()))
        .collect();
    assert_eq!(lines.len(), 3, "{lines:?}");
    assert!(lines[0].0 == 3 && lines[0].1.contains("no <limit>"));
    assert!(lines[1].0 == 4 && lines[1].1.contains("mimic"));
    assert!(lines[2].0 == 5 && lines[2].1.contains("<sensor>"));
}

#[test]
fn bad_inputs_name_line_and_problem() {
    // Truncated and malformed XML.
    check_error(&with_joint(GOOD_JOINT)[..120], "malformed XML", 5);
    check_error(
        "<robot name=\"t\">\n<link name=\"a\">\n</robot>",
        "malformed XML",
        3,
    );
    check_error("", "malformed XML", 1);
    check_error("<robt/>", "expected a <robot>", 1);
    check_error("<robot name=\"t\">\n</robot>", "no <link>", 1);
    // Links that do not exist.
    check_error(
        &with_joint(
            "  <joint name=\"j\" type=\"fixed\"><parent link=\"zz\"/><child link=\"b\"/></joint>",
        ),
        "parent link `zz`",
        7,
    );
    check_error(
        &with_joint(
            "  <joint name=\"j\" type=\"fixed\"><parent link=\"a\"/><child link=\"zz\"/></joint>",
        ),
        "child link `zz`",
        7,
    );
    check_error(
        &with_joint("  <joint name=\"j\" type=\"fixed\"><child link=\"b\"/></joint>"),
        "no <parent",
        7,
    );
    // Two roots.
    check_error(
        "<robot name=\"t\">\n<link name=\"a\"/>\n<link name=\"b\"/>\n</robot>",
        "several roots",
        3,
    );
    // A cycle (and so a link with two parents, or no root).
    check_error(
        "<robot name=\"t\">\n<link name=\"a\"/>\n<link name=\"b\"/>\n<link name=\"c\"/>\n\
         <joint name=\"j1\" type=\"fixed\"><parent link=\"a\"/><child link=\"b\"/></joint>\n\
         <joint name=\"j2\" type=\"fixed\"><parent link=\"c\"/><child link=\"c\"/></joint>\n</robot>",
        "connects a link to itself",
        6,
    );
    check_error(
        "<robot name=\"t\">\n<link name=\"r\"/>\n<link name=\"b\"/>\n<link name=\"c\"/>\n\
         <joint name=\"j1\" type=\"fixed\"><parent link=\"b\"/><child link=\"c\"/></joint>\n\
         <joint name=\"j2\" type=\"fixed\"><parent link=\"c\"/><child link=\"b\"/></joint>\n</robot>",
        "form a cycle",
        6,
    );
    check_error(
        "<robot name=\"t\">\n<link name=\"a\"/>\n<link name=\"b\"/>\n\
         <joint name=\"j1\" type=\"fixed\"><parent link=\"a\"/><child link=\"b\"/></joint>\n\
         <joint name=\"j2\" type=\"fixed\"><parent link=\"b\"/><child link=\"a\"/></joint>\n</robot>",
        "cycle",
        2,
    );
    // A link with two parents.
    check_error(
        "<robot name=\"t\">\n<link name=\"a\"/>\n<link name=\"b\"/>\n<link name=\"c\"/>\n\
         <joint name=\"j1\" type=\"fixed\"><parent link=\"a\"/><child link=\"b\"/></joint>\n\
         <joint name=\"j2\" type=\"fixed\"><parent link=\"c\"/><child link=\"b\"/></joint>\n</robot>",
        "two parents",
        6,
    );
    // Duplicate names.
    check_error(
        "<robot name=\"t\">\n<link name=\"a\"/>\n<link name=\"a\"/>\n</robot>",
        "link name `a` is used twice",
        3,
    );
    check_error(
        "<robot name=\"t\">\n<link name=\"a\"/>\n<link name=\"b\"/>\n<link name=\"c\"/>\n\
         <joint name=\"j\" type=\"fixed\"><parent link=\"a\"/><child link=\"b\"/></joint>\n\
         <joint name=\"j\" type=\"fixed\"><parent link=\"b\"/><child link=\"c\"/></joint>\n</robot>",
        "joint name `j` is used twice",
        6,
    );
    // Unknown type, zero axis.
    check_error(
        &with_joint(
            "  <joint name=\"j\" type=\"hinge\"><parent link=\"a\"/><child link=\"b\"/></joint>",
        ),
        "unknown type `hinge`",
        7,
    );
    check_error(
        &with_joint("  <joint name=\"j\" type=\"continuous\"><parent link=\"a\"/><child link=\"b\"/>\n<axis xyz=\"0 0 0\"/></joint>"),
        "zero axis",
        7,
    );
    // Numbers: not numeric, not finite, wrong count.
    check_error(
        &with_joint("  <joint name=\"j\" type=\"fixed\"><parent link=\"a\"/><child link=\"b\"/>\n<origin xyz=\"1 two 3\"/></joint>"),
        "`two` is not a finite number",
        8,
    );
    check_error(
        &with_joint("  <joint name=\"j\" type=\"fixed\"><parent link=\"a\"/><child link=\"b\"/>\n<origin rpy=\"0 NaN 0\"/></joint>"),
        "`NaN` is not a finite number",
        8,
    );
    check_error(
        &with_joint("  <joint name=\"j\" type=\"revolute\"><parent link=\"a\"/><child link=\"b\"/>\n<limit lower=\"-inf\" upper=\"1\"/></joint>"),
        "not a finite number",
        8,
    );
    check_error(
        &with_joint("  <joint name=\"j\" type=\"fixed\"><parent link=\"a\"/><child link=\"b\"/>\n<origin xyz=\"1 2\"/></joint>"),
        "expected 3 numbers, found 2",
        8,
    );
    check_error(
        &with_joint("  <joint name=\"j\" type=\"fixed\"><parent link=\"a\"/><child link=\"b\"/>\n<origin xyz=\"1e999 0 0\"/></joint>"),
        "not a finite number",
        8,
    );
    // Negative mass.
    check_error(
        "<robot name=\"t\">\n<link name=\"a\">\n<inertial><mass value=\"-2\"/></inertial></link>\n</robot>",
        "negative mass",
        2,
    );
    // Limits the wrong way round.
    check_error(
        &with_joint("  <joint name=\"j\" type=\"revolute\"><parent link=\"a\"/><child link=\"b\"/>\n<limit lower=\"1\" upper=\"-1\"/></joint>"),
        "lower limit 1 above upper limit -1",
        7,
    );
    // A mimic cycle.
    check_error(
        "<robot name=\"t\">\n<link name=\"a\"/>\n<link name=\"b\"/>\n<link name=\"c\"/>\n\
         <joint name=\"j1\" type=\"continuous\"><parent link=\"a\"/><child link=\"b\"/><mimic joint=\"j2\"/></joint>\n\
         <joint name=\"j2\" type=\"continuous\"><parent link=\"b\"/><child link=\"c\"/><mimic joint=\"j1\"/></joint>\n</robot>",
        "cycle",
        5,
    );
    // Missing attributes.
    check_error("<robot name=\"t\">\n<link/>\n</robot>", "no `name`", 2);
    check_error(
        &with_joint("  <joint name=\"j\"><parent link=\"a\"/><child link=\"b\"/></joint>"),
        "no `type`",
        7,
    );
    check_error(
        "<robot name=\"t\">\n<link name=\"a\">\n<inertial><mass/></inertial></link>\n</robot>",
        "no `value`",
        3,
    );
}

/// As urdfdom and Pinocchio read it: a mimic of a joint the file lacks
/// leaves the joint independent, and says so.
#[test]
fn a_mimic_of_a_missing_joint_warns_and_leaves_the_joint_independent() {
    let text = with_joint("  <joint name=\"j\" type=\"revolute\"><parent link=\"a\"/><child link=\"b\"/>\n<limit lower=\"-1\" upper=\"1\"/><mimic joint=\"ghost\"/></joint>");
    let loaded = parse_urdf(&text, &UrdfOptions::default()).unwrap();
    let model = &loaded.model;
    let j = model.joint_id("j").unwrap();
    assert!(model.joints()[j].mimic.is_none());
    assert_eq!(model.nq(), 1, "j has its own value");
    let w: Vec<_> = loaded
        .warnings
        .iter()
        .filter(|w| w.message.contains("mimics joint `ghost`"))
        .collect();
    assert_eq!(w.len(), 1, "{:?}", loaded.warnings);
    assert!(w[0].message.contains("independently"));
    assert_eq!(w[0].position.unwrap().line, 8, "the <mimic> element");
}

#[test]
fn mimic_chains_resolve_to_the_first_source() {
    let text = "<robot name=\"t\">\n<link name=\"a\"/>\n<link name=\"b\"/>\n<link name=\"c\"/>\n<link name=\"d\"/>\n\
         <joint name=\"j1\" type=\"continuous\"><parent link=\"a\"/><child link=\"b\"/></joint>\n\
         <joint name=\"j2\" type=\"continuous\"><parent link=\"b\"/><child link=\"c\"/><mimic joint=\"j1\" multiplier=\"2\" offset=\"1\"/></joint>\n\
         <joint name=\"j3\" type=\"continuous\"><parent link=\"c\"/><child link=\"d\"/><mimic joint=\"j2\" multiplier=\"3\" offset=\"0.5\"/></joint>\n</robot>";
    let m = parse_urdf(text, &UrdfOptions::default()).unwrap().model;
    let mm = m.joints()[3].mimic.unwrap();
    assert_eq!(mm.source, 1);
    // j3 = 3 (2 j1 + 1) + 0.5 = 6 j1 + 3.5
    assert_eq!((mm.multiplier, mm.offset), (6.0, 3.5));
    assert_eq!(m.dof(), 1);
}
