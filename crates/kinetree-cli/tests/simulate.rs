//! `kinetree simulate` and `inverse-dynamics`: trajectories, controllers,
//! contacts, collision meshes, bad inputs.

#![allow(clippy::unwrap_used)]

mod common;

use common::{fails_with, kinetree, stderr, stdout};
use serde_json::Value;

#[test]
fn simulate_and_inverse_dynamics_commands() {
    let dir = std::env::temp_dir().join(format!("kinetree-cli-sim-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("traj.jsonl");
    let o = kinetree(
        &[
            "simulate",
            "builtin:arm6",
            "--duration",
            "0.5",
            "--dt",
            "0.001",
            "--every",
            "100",
            "--out",
            out.to_str().unwrap(),
        ],
        None,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let lines: Vec<Value> = std::fs::read_to_string(&out)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 6);
    assert_eq!(lines[5]["t"], 0.5);
    // The passive arm falls: its potential energy drops.
    assert!(
        lines[5]["potential_energy"].as_f64().unwrap()
            < lines[0]["potential_energy"].as_f64().unwrap() - 1.0
    );
    // Gravity compensation holds it.
    let o = kinetree(
        &[
            "simulate",
            "builtin:arm6",
            "--duration",
            "0.2",
            "--dt",
            "0.001",
            "--controller",
            "gravity-compensation",
            "--every",
            "200",
        ],
        None,
    );
    let last: Value = serde_json::from_str(stdout(&o).lines().last().unwrap()).unwrap();
    assert!(last["q"]["elbow_joint"].as_f64().unwrap().abs() < 1e-9);
    // A torque schedule.
    let sched = dir.join("tau.jsonl");
    std::fs::write(
        &sched,
        "{\"t\": 0, \"tau\": {\"joint1\": 1.0}}\n{\"t\": 1, \"tau\": {\"joint1\": 1.0}}\n",
    )
    .unwrap();
    let o = kinetree(
        &[
            "simulate",
            "builtin:planar2",
            "--duration",
            "1",
            "--dt",
            "0.001",
            "--controller",
            "torques",
            "--torques",
            sched.to_str().unwrap(),
            "--every",
            "1000",
        ],
        None,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let last: Value = serde_json::from_str(stdout(&o).lines().last().unwrap()).unwrap();
    assert!(last["v"]["joint1"].as_f64().unwrap() > 0.1);
    // Inverse dynamics along the simulated motion gives back the torque.
    let traj = kinetree(
        &[
            "simulate",
            "builtin:planar2",
            "--duration",
            "0.2",
            "--dt",
            "0.001",
            "--controller",
            "torques",
            "--torques",
            sched.to_str().unwrap(),
            "--no-damping",
            "--no-friction",
        ],
        None,
    );
    let o = kinetree(
        &["inverse-dynamics", "builtin:planar2"],
        Some(&stdout(&traj)),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let mid: Value = serde_json::from_str(stdout(&o).lines().nth(100).unwrap()).unwrap();
    assert!(
        (mid["tau"]["joint1"].as_f64().unwrap() - 1.0).abs() < 1e-3,
        "{mid}"
    );
    assert!(mid["tau"]["joint2"].as_f64().unwrap().abs() < 1e-3, "{mid}");
    // Errors.
    let massless = dir.join("massless.urdf");
    std::fs::write(&massless, "<robot name=\"m\"><link name=\"a\"/><link name=\"b\"/><joint name=\"j\" type=\"continuous\"><parent link=\"a\"/><child link=\"b\"/></joint></robot>").unwrap();
    fails_with(
        &[
            "simulate",
            massless.to_str().unwrap(),
            "--duration",
            "1",
            "--dt",
            "0.01",
        ],
        None,
        &["singular", "no mass"],
    );
    let o = kinetree(&["dynamics", massless.to_str().unwrap()], None);
    assert!(!o.status.success() && stderr(&o).contains("no mass"));
    fails_with(
        &[
            "simulate",
            "builtin:planar2",
            "--duration",
            "1",
            "--dt",
            "0",
        ],
        None,
        &["--dt"],
    );
    fails_with(
        &[
            "simulate",
            "builtin:planar2",
            "--duration",
            "-1",
            "--dt",
            "0.1",
        ],
        None,
        &["--duration"],
    );
    fails_with(
        &[
            "simulate",
            "builtin:planar2",
            "--duration",
            "1",
            "--dt",
            "0.1",
            "--controller",
            "pd",
        ],
        None,
        &["--target"],
    );
    fails_with(
        &[
            "simulate",
            "builtin:planar2",
            "--duration",
            "1",
            "--dt",
            "0.1",
            "--controller",
            "torques",
        ],
        None,
        &["--torques"],
    );
    fails_with(
        &["inverse-dynamics", "builtin:planar2"],
        Some("{\"t\": 0, \"q\": {}}\n"),
        &["at least 3"],
    );
    fails_with(
        &["inverse-dynamics", "builtin:planar2"],
        Some("{\"q\": {}}\n"),
        &["line 1", "missing field `t`"],
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_model_starting_below_the_floor_is_warned_with_the_drop_that_clears_it() {
    // The built-in humanoid's root is at the origin: its feet start 1 m under the floor.
    let run = |drop: &str| {
        let args = [
            "simulate",
            "builtin:humanoid",
            "--floating-base",
            "--ground",
            "--drop",
            drop,
            "--duration",
            "0.01",
            "--dt",
            "0.002",
        ];
        kinetree(&args, None)
    };
    let o = run("0");
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("m inside an obstacle"), "{err}");
    let suggested = err
        .split("--drop ")
        .nth(1)
        .and_then(|s| s.split_whitespace().next())
        .unwrap_or_else(|| panic!("no --drop suggested: {err}"));
    let h: f64 = suggested.parse().unwrap();
    assert!((1.0..1.2).contains(&h), "{h}");
    let o = run(suggested);
    assert!(o.status.success());
    assert!(!stderr(&o).contains("inside an obstacle"), "{}", stderr(&o));
}

#[test]
fn simulate_with_contacts_writes_contacts_and_refuses_bad_input() {
    // A floating humanoid (built in, bone capsules) dropped onto the ground.
    let o = kinetree(
        &[
            "simulate",
            "builtin:humanoid",
            "--floating-base",
            "--ground",
            "--self-collision",
            "--drop",
            "1.2",
            "--duration",
            "1.5",
            "--dt",
            "0.002",
            "--every",
            "250",
            "--push",
            "chest:0,40,0@0.2-0.3",
        ],
        None,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let lines: Vec<Value> = stdout(&o)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 4, "t = 0, 0.5, 1, 1.5");
    let last = lines.last().unwrap();
    assert!((last["t"].as_f64().unwrap() - 1.5).abs() < 1e-9);
    let contacts = last["contacts"].as_array().unwrap();
    assert!(!contacts.is_empty(), "lying on the ground: {last}");
    for c in contacts {
        for key in ["link", "shape", "point", "normal", "depth", "force"] {
            assert!(c.get(key).is_some(), "{key} missing in {c}");
        }
        assert!(c["depth"].as_f64().unwrap() < 2e-3, "{c}");
    }
    let err = stderr(&o);
    assert!(
        err.contains("µs/step") && err.contains("pushes did"),
        "{err}"
    );
    // A sphere-less BVH skeleton becomes a ragdoll written back as BVH.
    if let Some(c) = kinetree_testkit::corpus_for("the BVH ragdoll") {
        let bvh = c.join("bvh/01_01.bvh");
        let out = std::env::temp_dir().join("kinetree-ragdoll.bvh");
        let o = kinetree(
            &[
                "simulate",
                bvh.to_str().unwrap(),
                "--ground",
                "--from-clip",
                "0.5",
                "--duration",
                "0.5",
                "--dt",
                "0.002",
                "--every",
                "5",
                "-o",
                out.to_str().unwrap(),
            ],
            None,
        );
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(stderr(&o).contains("capsules along the bones"));
        let info = kinetree(&["info", out.to_str().unwrap()], None);
        assert!(stdout(&info).contains("51 frames"), "{}", stdout(&info));
    }
    let sim = |extra: &[&str]| {
        let mut a = vec![
            "simulate",
            "builtin:humanoid",
            "--floating-base",
            "--ground",
            "--duration",
            "0.1",
        ];
        a.extend_from_slice(extra);
        a.iter().map(|s| s.to_string()).collect::<Vec<_>>()
    };
    let check = |extra: &[&str], needles: &[&str]| {
        let a = sim(extra);
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        fails_with(&a, None, needles);
    };
    check(&["--dt", "0"], &["--dt", "positive"]);
    check(&["--dt", "-0.001"], &["--dt"]);
    check(
        &["--dt", "0.001", "--push", "chest:nan,0,0@0-1"],
        &["--push", "finite"],
    );
    check(
        &["--dt", "0.001", "--push", "nose:1,0,0@0-1"],
        &["no link or frame named `nose`"],
    );
    check(
        &["--dt", "0.001", "--push", "chest:1,0,0@1-0"],
        &["ends before it starts"],
    );
    check(
        &["--dt", "0.001", "--push", "chest:1,0@0-1"],
        &["three numbers"],
    );
    check(
        &["--dt", "0.001", "--capsule-radius", "-0.1"],
        &["--capsule-radius"],
    );
    check(&["--dt", "0.001", "--restitution", "2"], &["--restitution"]);
    check(
        &["--dt", "0.001", "--box", "0,0,0,1,-1,1"],
        &["half extents must be positive"],
    );
}

/// A binary STL of `triangles`.
fn binary_stl(triangles: &[[[f32; 3]; 3]]) -> Vec<u8> {
    let mut stl = vec![0u8; 80];
    stl.extend_from_slice(&(triangles.len() as u32).to_le_bytes());
    for tri in triangles {
        stl.extend_from_slice(&[0u8; 12]);
        for v in tri {
            for x in v {
                stl.extend_from_slice(&x.to_le_bytes());
            }
        }
        stl.extend_from_slice(&[0, 0]);
    }
    stl
}

/// `kinetree simulate` of a one-link URDF on a floating base dropped from
/// `z` onto the ground: its warnings and its last root pose.
fn drop_on_ground(urdf: &std::path::Path, z: f64, duration: &str) -> (String, Value) {
    let q = format!(r#"{{"root_joint": [0, 0, {z}, 0, 0, 0, 1]}}"#);
    let o = kinetree(
        &[
            "simulate",
            urdf.to_str().unwrap(),
            "--floating-base",
            "--ground",
            "--q",
            &q,
            "--duration",
            duration,
            "--dt",
            "0.002",
            "--every",
            "100000",
        ],
        None,
    );
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    let last: Value = serde_json::from_str(stdout(&o).lines().last().unwrap()).unwrap();
    (err, last["q"]["root_joint"].clone())
}

#[test]
fn urdf_collision_meshes_collide_as_their_hulls_or_flat_boxes() {
    let dir = std::env::temp_dir().join(format!("kinetree-mesh-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("meshes")).unwrap();
    // Two triangles spanning x ∈ [-0.1, 0.1], y ∈ [-0.05, 0.05], z ∈ [-0.025, 0.025]:
    // flat, so no hull; it collides as its bounding box.
    let (a, b, c, d) = (
        [-0.1f32, -0.05, -0.025],
        [0.1, -0.05, -0.025],
        [0.1, 0.05, 0.025],
        [-0.1, 0.05, 0.025],
    );
    std::fs::write(
        dir.join("meshes/slab.stl"),
        binary_stl(&[[a, b, c], [a, c, d]]),
    )
    .unwrap();
    let urdf = dir.join("slab.urdf");
    std::fs::write(
        &urdf,
        r#"<robot name="slab"><link name="slab">
  <inertial><mass value="1"/><inertia ixx="0.001" iyy="0.004" izz="0.004"/></inertial>
  <collision><geometry><mesh filename="package://slab/meshes/slab.stl"/></geometry></collision>
</link></robot>"#,
    )
    .unwrap();
    let (err, root) = drop_on_ground(&urdf, 0.3, "1");
    assert!(
        err.contains("collides as its bounding box (0.200 × 0.100 × 0.050 m)"),
        "{err}"
    );
    let z = root[2].as_f64().unwrap();
    assert!((z - 0.025).abs() < 1e-3, "rests at {z}");

    // A tetrahedron (corner at the link origin, edges 0.2 m along the axes)
    // collides as its hull and rests on its face z = 0.
    let (o, x, y, zc) = (
        [0.0f32, 0.0, 0.0],
        [0.2, 0.0, 0.0],
        [0.0, 0.2, 0.0],
        [0.0, 0.0, 0.2],
    );
    let stl = binary_stl(&[[o, y, x], [o, x, zc], [o, zc, y], [x, y, zc]]);
    std::fs::write(dir.join("meshes/tetra.stl"), stl).unwrap();
    let urdf = dir.join("tetra.urdf");
    std::fs::write(
        &urdf,
        r#"<robot name="tetra"><link name="tetra">
  <inertial><origin xyz="0.05 0.05 0.05"/><mass value="1"/><inertia ixx="0.002" iyy="0.002" izz="0.002"/></inertial>
  <collision><geometry><mesh filename="package://tetra/meshes/tetra.stl"/></geometry></collision>
</link></robot>"#,
    )
    .unwrap();
    let (err, root) = drop_on_ground(&urdf, 0.2, "1.5");
    assert!(
        err.contains("collides as its convex hull (4 corners)"),
        "{err}"
    );
    let z = root[2].as_f64().unwrap();
    assert!(z.abs() < 1e-3, "rests at {z}");
    // Still upright: the quaternion's x and y parts stay small.
    assert!(
        root[3].as_f64().unwrap().abs() < 1e-2 && root[4].as_f64().unwrap().abs() < 1e-2,
        "{root}"
    );
}
