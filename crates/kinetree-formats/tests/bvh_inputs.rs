//! Bad and sloppy BVH inputs, enumerated: each bad one is refused with the
//! line it is about; each sloppy one is read, with a warning where data was left out.

#![allow(clippy::unwrap_used)]

use kinetree_formats::bvh::parse_bvh;

const GOOD: &str = "HIERARCHY
ROOT Hips
{
\tOFFSET 0 0 0
\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
\tJOINT Left Leg
\t{
\t\tOFFSET 1 -2 0
\t\tCHANNELS 3 Zrotation Xrotation Yrotation
\t\tEnd Site
\t\t{
\t\t\tOFFSET 0 -3 0
\t\t}
\t}
}
MOTION
Frames: 2
Frame Time: 0.04
0 1 0 0 0 0 10 20 30
0 1 0 5 0 0 10 20 30
";

/// The error's line and message.
fn error(text: &str) -> (u32, String) {
    let e = parse_bvh(text).expect_err("should be refused");
    (e.position.map_or(0, |p| p.line), e.message)
}

#[test]
fn a_good_file_reads() {
    let b = parse_bvh(GOOD).unwrap();
    assert!(b.warnings.is_empty());
    assert_eq!(b.bvh.joints[1].name, "Left Leg");
    assert_eq!(b.bvh.frame_count, 2);
    assert_eq!(b.bvh.motion.len(), 18);
}

#[test]
fn bad_inputs_name_their_line() {
    let cases: Vec<(String, u32, &str)> = vec![
        (String::new(), 1, "empty"),
        ("   \n\n".into(), 1, "empty"),
        (GOOD.replace("HIERARCHY", "HIERARCHIE"), 1, "HIERARCHY"),
        // Truncated in the hierarchy.
        (
            GOOD.lines().take(8).collect::<Vec<_>>().join("\n"),
            8,
            "unbalanced",
        ),
        // Unbalanced braces: one `}` too many, one missing.
        (
            GOOD.replacen("\t}\n}\n", "\t}\n}\n}\n", 1),
            16,
            "closes nothing",
        ),
        (
            GOOD.replacen("\t}\n}\nMOTION", "\t}\nMOTION", 1),
            15,
            "unbalanced",
        ),
        (
            GOOD.replace(
                "CHANNELS 3 Zrotation Xrotation Yrotation",
                "CHANNELS 3 Zrotation Xrotation Wrotation",
            ),
            9,
            "unknown channel `Wrotation`",
        ),
        (
            GOOD.replace("CHANNELS 3", "CHANNELS 4"),
            9,
            "declares 4 channels",
        ),
        (
            GOOD.replace("OFFSET 1 -2 0", "OFFSET 1 -2"),
            8,
            "OFFSET needs 3",
        ),
        (
            GOOD.replace("OFFSET 1 -2 0", "OFFSET 1 abc 0"),
            8,
            "expected a number",
        ),
        (
            GOOD.replace("0 1 0 5 0 0", "0 1 0 x 0 0"),
            20,
            "frame 1: expected a number, found `x`",
        ),
        (
            GOOD.replace("0 1 0 5 0 0", "0 1 0 nan 0 0"),
            20,
            "not a finite number",
        ),
        (
            GOOD.replace("0 1 0 5 0 0", "0 1 0 1e999 0 0"),
            20,
            "not a finite number",
        ),
        // Missing MOTION.
        (
            GOOD[..GOOD.find("MOTION").unwrap()].to_string(),
            15,
            "missing `MOTION`",
        ),
        // Too few rows.
        (
            GOOD.replace("Frames: 2", "Frames: 3"),
            20,
            "ends after 2 of the 3 frames",
        ),
        // A short row.
        (
            GOOD.replace("0 1 0 5 0 0 10 20 30", "0 1 0 5 0 0 10 20"),
            20,
            "has 8 values; the hierarchy has 9",
        ),
        (
            GOOD.replace("Frames: 2", "Frames: -2"),
            17,
            "negative frame count",
        ),
        (GOOD.replace("Frames: 2", "Frames: two"), 17, "whole number"),
        (
            GOOD.replace("Frame Time: 0.04", "Frame Time: -1"),
            18,
            "negative Frame Time",
        ),
        (
            GOOD.replace("Frame Time: 0.04", "Frame Time: nan"),
            18,
            "not a finite number",
        ),
        (
            GOOD.replace("Frame Time: 0.04", "Time: 0.04"),
            18,
            "Frame Time",
        ),
        // Binary data.
        ("HIERARCHY\nROOT a\n{\u{0}\u{1}\u{2}".into(), 3, "binary"),
        (GOOD.replace("JOINT Left Leg", "JOINT"), 6, "without a name"),
        (
            GOOD.replace("\tJOINT Left Leg", "ROOT Left Leg"),
            6,
            "ROOT inside",
        ),
        (
            GOOD.replace("\t\tOFFSET 0 -3 0\n", "\t\tOFFSET 0 -3 0\n\t\tJOINT x\n"),
            13,
            "inside an End Site",
        ),
    ];
    for (text, line, expected) in cases {
        let (got_line, message) = error(&text);
        assert!(
            message.contains(expected),
            "expected `{expected}`, got `{message}`"
        );
        assert_eq!(got_line, line, "{message}");
    }
}

#[test]
fn sloppy_files_read_with_warnings() {
    // CR, LF and CRLF mixed; no final newline; trailing rows.
    let mixed = GOOD.replacen('\n', "\r\n", 5).replacen('\n', "\r", 3);
    let a = parse_bvh(&mixed).unwrap();
    let b = parse_bvh(GOOD).unwrap();
    assert_eq!(a.bvh.motion, b.bvh.motion);
    assert_eq!(a.bvh.joints.len(), b.bvh.joints.len());
    let no_newline = GOOD.trim_end();
    assert_eq!(parse_bvh(no_newline).unwrap().bvh.motion, b.bvh.motion);
    let extra = format!("{GOOD}1 2 3\n4 5 6\n");
    let c = parse_bvh(&extra).unwrap();
    assert_eq!(c.bvh.frame_count, 2);
    assert_eq!(c.warnings.len(), 1);
    assert_eq!(c.warnings[0].position.unwrap().line, 21);
    assert!(c.warnings[0]
        .message
        .contains("2 rows after the 2 declared frames"));
    // Two joints of one name: the second is renamed, with a warning.
    let dup = GOOD.replace("JOINT Left Leg", "JOINT Hips");
    let d = parse_bvh(&dup).unwrap();
    assert_eq!(d.bvh.joints[1].name, "Hips (2)");
    assert_eq!(d.warnings.len(), 1);
    // A brace on the keyword's line.
    let inline = GOOD.replace("ROOT Hips\n{", "ROOT Hips {");
    assert_eq!(parse_bvh(&inline).unwrap().bvh.joints.len(), 2);
}

#[test]
fn a_skeleton_is_a_model() {
    let b = parse_bvh(GOOD).unwrap().bvh;
    let skel = b.skeleton(0.01).unwrap();
    // Hips floating (7), Left Leg spherical (4).
    assert_eq!(skel.model.nq(), 11);
    assert_eq!(skel.model.nv(), 9);
    let mut q = vec![0.0; 11];
    b.frame_q(&skel, 1, &mut q);
    let mut data = kinetree::Data::new(&skel.model);
    kinetree::kinematics::frames_forward_kinematics(&skel.model, &mut data, &q).unwrap();
    // Root at (0, 1, 0) cm turned 5° about z; the leg's offset (1, -2, 0) cm turns with it.
    let (s, c) = 5f64.to_radians().sin_cos();
    let leg = data.world_from_frame[skel.frames[1]].translation;
    let expected = [0.01 * (c - 2.0 * -s), 0.01 + 0.01 * (s - 2.0 * c), 0.0];
    for k in 0..3 {
        assert!(
            (leg.0[k] - expected[k]).abs() < 1e-12,
            "{leg:?} {expected:?}"
        );
    }
}
