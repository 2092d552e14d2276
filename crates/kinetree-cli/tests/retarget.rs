//! `kinetree retarget`: the project's walk onto itself, a robot and the
//! built-in humanoid; the corpus's CMU capture onto a Mixamo skeleton and
//! onto humanoid robots, with the report's figures asserted; bad maps and
//! motions refused with what is wrong.

#![allow(clippy::unwrap_used)]

mod common;

use common::{corpus, fails_with, kinetree, scratch, stderr};
use serde_json::Value;

const WALK: &str = "../../tests/data/bvh/walk.bvh";

fn run(args: &[&str]) -> Value {
    let o = kinetree(args, None);
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    let report = args
        .iter()
        .position(|a| *a == "--report")
        .map(|i| args[i + 1])
        .unwrap();
    serde_json::from_str(&std::fs::read_to_string(report).unwrap()).unwrap()
}

fn num(v: &Value) -> f64 {
    v.as_f64().unwrap()
}

#[test]
fn the_walk_onto_itself_bvh_and_glb_and_onto_the_humanoid() {
    let dir = scratch("retarget-walk");
    let (bvh, glb, rep) = (dir.join("w.bvh"), dir.join("w.glb"), dir.join("r.json"));
    let (bvh, glb, rep) = (
        bvh.to_str().unwrap(),
        glb.to_str().unwrap(),
        rep.to_str().unwrap(),
    );
    let r = run(&[
        "retarget", WALK, "--to", WALK, "--out", bvh, "--report", rep,
    ]);
    assert_eq!(r["mode"], "character");
    assert_eq!(r["frames"], 61);
    assert!(r["contact_phases"].as_array().unwrap().len() >= 4);
    for p in r["contact_phases"].as_array().unwrap() {
        assert!(num(&p["slip"]) < 1e-6, "{p}");
    }
    // Both rest poses taken from a frame of the walk: still the walk.
    let r = run(&[
        "retarget",
        WALK,
        "--to",
        WALK,
        "--source-rest",
        "5",
        "--target-rest",
        &format!("{WALK}:5"),
        "--no-contacts",
        "--out",
        bvh,
        "--report",
        rep,
    ]);
    for b in r["bodies"].as_array().unwrap() {
        assert!(num(&b["max_position_error"]) < 1e-6, "{b}");
    }
    // The BVH written reads back with the walk's joints and frame count.
    let o = kinetree(&["info", bvh, "--json"], None);
    assert!(o.status.success(), "{}", stderr(&o));
    let info: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(info["bvh"]["frames"], 61);
    let o = kinetree(&["retarget", WALK, "--to", WALK, "--out", glb], None);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = kinetree(&["info", glb], None);
    assert!(o.status.success(), "{}", stderr(&o));
    // Onto the built-in humanoid (hinged knees: robot mode), JSON lines by joint name.
    let lines = dir.join("h.jsonl");
    let lines = lines.to_str().unwrap();
    let r = run(&[
        "retarget",
        WALK,
        "--to",
        "builtin:humanoid",
        "--out",
        lines,
        "--report",
        rep,
    ]);
    assert_eq!(r["mode"], "robot");
    assert_eq!(r["limit_violations"], 0);
    assert!(num(&r["mean_segment_direction_error_deg"]) < 10.0, "{r}");
    assert!(num(&r["max_slip"]) < 0.005, "{r}");
    let text = std::fs::read_to_string(lines).unwrap();
    let first: Value = serde_json::from_str(text.lines().next().unwrap()).unwrap();
    assert_eq!(first["t"], 0.0);
    assert_eq!(first["q"]["root_joint"].as_array().unwrap().len(), 7);
    assert!(first["q"]["left_knee"].is_number());
    assert_eq!(text.lines().count(), 61);
    // A glTF source: the walk written as glb, played back at 60 frames a second.
    let r = run(&[
        "retarget",
        glb,
        "--to",
        "builtin:humanoid",
        "--out",
        lines,
        "--report",
        rep,
    ]);
    assert_eq!(r["mode"], "robot");
    assert_eq!(r["frames"], 121);
    assert!(r["contact_phases"].as_array().unwrap().len() >= 4, "{r}");
    assert!(num(&r["max_slip"]) < 0.005, "{r}");
    // CSV: a header of q's columns.
    let csv = dir.join("h.csv");
    let o = kinetree(
        &[
            "retarget",
            WALK,
            "--to",
            "builtin:humanoid",
            "--frames",
            "10:20",
            "--out",
            csv.to_str().unwrap(),
        ],
        None,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = std::fs::read_to_string(csv).unwrap();
    assert!(csv.starts_with("t,root_joint.x,root_joint.y"), "{csv}");
    assert_eq!(csv.lines().count(), 11);
}

#[test]
fn maps_and_motions_that_cannot_work_are_refused() {
    let dir = scratch("retarget-bad");
    let out = dir.join("o.jsonl");
    let out = out.to_str().unwrap();
    let map = |name: &str, text: &str| {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p.to_str().unwrap().to_string()
    };
    // Each map file refused, with what its error must name.
    for (name, text, needles) in [
        (
            "typo.json",
            r#"{"bodies": [{"source": "LeftFot", "target": "left_foot"}]}"#,
            &["bodies[0].source", "LeftFot", "did you mean `LeftFoot`"][..],
        ),
        (
            "link.json",
            r#"{"bodies": [{"source": "LeftFoot", "target": "left_fot"}]}"#,
            &["bodies[0].target", "left_fot"][..],
        ),
        (
            "field.json",
            r#"{"bodis": []}"#,
            &["unknown field `bodis`", "did you mean `bodies`"][..],
        ),
        (
            "weight.json",
            r#"{"bodies": [{"source": "LeftFoot", "target": "left_foot", "position_weight": -1}]}"#,
            &["position_weight"][..],
        ),
    ] {
        let m = map(name, text);
        let args = [
            "retarget",
            WALK,
            "--to",
            "builtin:humanoid",
            "--map",
            &m,
            "--out",
            out,
        ];
        fails_with(&args, None, needles);
    }
    // An arm has no legs.
    fails_with(
        &["retarget", WALK, "--to", "builtin:arm6", "--out", out],
        None,
        &["no left_foot found on the target"],
    );
    // A source without frames, or with a value that is not a number.
    let text = std::fs::read_to_string(WALK).unwrap();
    let head = &text[..text.find("MOTION").unwrap()];
    let empty = map(
        "empty.bvh",
        &format!("{head}MOTION\nFrames: 0\nFrame Time: 0.033\n"),
    );
    fails_with(
        &["retarget", &empty, "--to", "builtin:humanoid", "--out", out],
        None,
        &["no frames"],
    );
    fails_with(
        &["retarget", "builtin:humanoid", "--to", WALK, "--out", out],
        None,
        &["the source must be a motion"],
    );
    fails_with(
        &[
            "retarget",
            WALK,
            "--to",
            "builtin:humanoid",
            "--out",
            "o.txt",
        ],
        None,
        &["expected .jsonl, .csv, .bvh, .glb or .qpos.jsonl"],
    );
    fails_with(
        &[
            "retarget",
            WALK,
            "--to",
            "builtin:humanoid",
            "--out",
            out,
            "--scale=-2",
        ],
        None,
        &["--scale"],
    );
    fails_with(
        &[
            "retarget",
            WALK,
            "--to",
            "builtin:humanoid",
            "--out",
            out,
            "--frames",
            "70:80",
        ],
        None,
        &["--frames"],
    );
    fails_with(
        &[
            "retarget",
            WALK,
            "--to",
            "builtin:humanoid",
            "--out",
            "x.qpos.jsonl",
        ],
        None,
        &["MJCF target"],
    );
    fails_with(
        &[
            "retarget",
            WALK,
            "--to",
            "builtin:humanoid",
            "--mode",
            "character",
            "--out",
            out,
        ],
        None,
        &["turns about one axis"],
    );
    let human = |extra: &[&str]| -> Vec<String> {
        let mut a: Vec<String> = ["retarget", WALK, "--to", "builtin:humanoid", "--out", out]
            .iter()
            .map(|s| s.to_string())
            .collect();
        a.extend(extra.iter().map(|s| s.to_string()));
        a
    };
    let quirks = "../../tests/data/bvh/quirks.bvh";
    for (extra, needles) in [
        (vec!["--max-joint-speed=0"], vec!["--max-joint-speed"]),
        (
            vec!["--source-rest", quirks],
            vec!["--source-rest", "not the same skeleton"],
        ),
        (
            vec!["--source-rest", "500"],
            vec!["--source-rest", "has frames 0 to 60"],
        ),
        (
            vec!["--target-rest", "{\"left_kne\": 0.1}"],
            vec!["--target-rest", "left_kne"],
        ),
    ] {
        let args = human(&extra);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        fails_with(&args, None, &needles);
    }
}

/// The corpus's CMU capture (2752 frames at 120 fps) onto robots: limits
/// hold, feet stay put in contact, nothing goes below the ground.
#[test]
fn cmu_onto_humanoid_robots() {
    let Some(c) = corpus() else { return };
    let dir = scratch("retarget-robots");
    let source = c.join("bvh/01_01.bvh");
    let rep = dir.join("r.json");
    let rep = rep.to_str().unwrap();
    // Robot, largest slip (m), mean limb direction error (deg), share of
    // phases held within 5 mm (%): Talos's legs reach less of the capture.
    // No foot goes below the ground on any (the root is raised where the
    // legs cannot reach: before, H1 sank 13 mm and Talos 50 mm). The root
    // is placed by the point between the hips (Talos's pelvis link stands
    // 0.27 m above its hip joints: placed as the source's pelvis, its legs
    // crouched, 24°, 55 % of phases held), and no foot stands farther from
    // its hip than 97 % of the leg (human.urdf: largest slip 111 mm before).
    for (robot, slip, segment, share) in [
        ("mjcf-menagerie/unitree_h1/h1.xml", 0.005, 6.0, 100),
        // T1's hand link hangs from its elbow joint: mapped as the elbow
        // (by the joint's name), 6.8°; as the hand, it was 23°.
        ("mjcf-menagerie/booster_t1/t1.xml", 0.005, 8.0, 100),
        ("urdf/talos_reduced.urdf", 0.1, 16.0, 90),
        ("urdf/human.urdf", 0.05, 6.0, 85),
    ] {
        let target = c.join(robot);
        let out = dir.join("o.jsonl");
        let r = run(&[
            "retarget",
            source.to_str().unwrap(),
            "--to",
            target.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--report",
            rep,
        ]);
        assert_eq!(r["mode"], "robot", "{robot}");
        assert_eq!(r["frames"], 2752, "{robot}");
        assert_eq!(r["limit_violations"], 0, "{robot}");
        let phases = r["contact_phases"].as_array().unwrap();
        assert!(phases.len() >= 20, "{robot}: {} phases", phases.len());
        // Most phases hold within 5 mm; the worst within the robot's bound.
        let held = phases.iter().filter(|p| num(&p["slip"]) <= 0.005).count();
        assert!(
            held * 100 >= phases.len() * share,
            "{robot}: {held} of {} phases held",
            phases.len()
        );
        assert!(num(&r["max_slip"]) <= slip, "{robot}: {}", r["max_slip"]);
        assert!(
            num(&r["max_penetration"]) < 1e-9,
            "{robot}: {}",
            r["max_penetration"]
        );
        assert!(
            num(&r["mean_segment_direction_error_deg"]) < segment,
            "{robot}: {}",
            r["mean_segment_direction_error_deg"]
        );
        // No joint moves faster than the speed bound (40 rad/s at 120 fps).
        assert!(
            num(&r["max_joint_jump"]["value"]) <= 40.0 / 120.0 + 1e-6,
            "{robot}"
        );
    }
    // MuJoCo's qpos order for the MJCF robot: 7 + 19 numbers, w first.
    let out = dir.join("h1.qpos.jsonl");
    let target = c.join("mjcf-menagerie/unitree_h1/h1.xml");
    let o = kinetree(
        &[
            "retarget",
            source.to_str().unwrap(),
            "--to",
            target.to_str().unwrap(),
            "--frames",
            "100:110",
            "--out",
            out.to_str().unwrap(),
        ],
        None,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(out).unwrap();
    let row: Vec<f64> = serde_json::from_str(text.lines().next().unwrap()).unwrap();
    assert_eq!(row.len(), 26);
    let norm = (row[3] * row[3] + row[4] * row[4] + row[5] * row[5] + row[6] * row[6]).sqrt();
    assert!((norm - 1.0).abs() < 1e-9);
    assert_eq!(text.lines().count(), 10);
}

/// CMU's skeleton onto the Mixamo-named one: bones point as the source's,
/// feet stay put in contact, and the BVH written keeps Mixamo's hierarchy.
#[test]
fn cmu_onto_a_mixamo_skeleton() {
    let Some(c) = corpus() else { return };
    let dir = scratch("retarget-mixamo");
    let (out, rep) = (dir.join("m.bvh"), dir.join("r.json"));
    let r = run(&[
        "retarget",
        c.join("bvh/01_01.bvh").to_str().unwrap(),
        "--to",
        c.join("bvh/test_freebvh.bvh").to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--report",
        rep.to_str().unwrap(),
    ]);
    assert_eq!(r["mode"], "character");
    // Flat feet are held as copied (the bind correction kept) and the
    // motion is lowered to the ground, so the legs keep the source's
    // directions: 2.0° measured, 4.8° before.
    assert!(
        num(&r["mean_segment_direction_error_deg"]) < 3.0,
        "{}",
        r["mean_segment_direction_error_deg"]
    );
    let phases = r["contact_phases"].as_array().unwrap();
    assert!(phases.len() >= 20);
    for p in phases {
        assert!(num(&p["slip"]) <= 0.005 * 100.0 / 2.54, "{p}");
    }
    let text = std::fs::read_to_string(out).unwrap();
    assert!(text.contains("ROOT mixamorig:Hips") && text.contains("Frames: 2752"));
    // And back: the Mixamo take (69 frames) onto CMU's skeleton: 1.6°
    // measured, 6.2° when flat feet were turned back to CMU's own rest.
    let back = dir.join("c.bvh");
    let r = run(&[
        "retarget",
        c.join("bvh/test_freebvh.bvh").to_str().unwrap(),
        "--to",
        c.join("bvh/01_01.bvh").to_str().unwrap(),
        "--out",
        back.to_str().unwrap(),
        "--report",
        rep.to_str().unwrap(),
    ]);
    assert!(num(&r["mean_segment_direction_error_deg"]) < 3.0, "{r}");
    assert!(num(&r["max_penetration"]) < 1e-9, "{r}");
    assert!(num(&r["max_slip"]) < 1e-6);
    let text = std::fs::read_to_string(back).unwrap();
    assert!(text.contains("ROOT Hips") && text.contains("Frames: 69"));
}

/// Onto a glTF character, `.glb` is the character itself (its skinned
/// mesh, material and texture) playing the motion.
#[test]
fn onto_a_gltf_character_the_glb_keeps_its_skin_and_texture() {
    let Some(c) = corpus() else { return };
    let dir = scratch("retarget-gltf");
    let fox = c.join("gltf/Fox.gltf");
    let fox = fox.to_str().unwrap();
    let out = dir.join("fox.glb");
    let r = run(&[
        "retarget",
        fox,
        "--to",
        fox,
        "--out",
        out.to_str().unwrap(),
        "--report",
        dir.join("r.json").to_str().unwrap(),
    ]);
    assert_eq!(r["mode"], "character");
    let frames = r["frames"].as_u64().unwrap();
    let glb = std::fs::read(&out).unwrap();
    let len = u32::from_le_bytes([glb[12], glb[13], glb[14], glb[15]]) as usize;
    let doc: Value = serde_json::from_slice(&glb[20..20 + len]).unwrap();
    assert_eq!(doc["skins"].as_array().unwrap().len(), 1);
    assert_eq!(doc["meshes"].as_array().unwrap().len(), 1);
    assert_eq!(doc["materials"].as_array().unwrap().len(), 1);
    assert_eq!(doc["images"][0]["mimeType"], "image/png");
    assert!(doc["images"][0]["uri"].is_null(), "the texture is inside");
    assert_eq!(doc["animations"].as_array().unwrap().len(), 1);
    let input = doc["animations"][0]["samplers"][0]["input"]
        .as_u64()
        .unwrap() as usize;
    assert_eq!(doc["accessors"][input]["count"].as_u64(), Some(frames));
    // And it reads back as a model with the same joints.
    let o = kinetree(&["info", out.to_str().unwrap(), "--json"], None);
    assert!(o.status.success(), "{}", stderr(&o));
    let a: Value = serde_json::from_slice(&o.stdout).unwrap();
    let o = kinetree(&["info", fox, "--json"], None);
    let b: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(a["nq"], b["nq"]);
}
