//! Meshes in MJCF as MuJoCo's compiler treats them, or a clear error: a
//! missing file names it, an empty or flat mesh says why, a mesh with a
//! hole weighs what MuJoCo weighs it, a mesh with a face turned the wrong
//! way is refused by `exact` and weighs the full cube under `legacy`; defaults of an included file
//! survive a second top-level `<default>` (the 4-line reproducer).

#![allow(clippy::unwrap_used)]

use std::collections::HashMap;

use kinetree::collision::Shape;
use kinetree_formats::mjcf::parse_mjcf;
use kinetree_formats::Loaded;

/// A model of one body carrying mesh `m` (its asset attributes `asset`).
fn model_with(asset: &str, geom: &str) -> String {
    format!(
        r#"<mujoco>
  <asset><mesh name="m" {asset}/></asset>
  <worldbody>
    <body name="b"><joint axis="0 0 1"/><geom type="mesh" mesh="m" {geom}/></body>
  </worldbody>
</mujoco>"#
    )
}

fn load(text: &str, files: &[(&str, Vec<u8>)]) -> Result<Loaded, String> {
    let files: HashMap<String, Vec<u8>> = files
        .iter()
        .map(|(n, b)| (n.to_string(), b.clone()))
        .collect();
    let read = move |name: &str| {
        files
            .get(name)
            .cloned()
            .ok_or_else(|| format!("no such file `{name}`"))
    };
    parse_mjcf(text, &read).map_err(|e| e.to_string())
}

/// An OBJ of the unit cube, without face `skip` (0..12) when given, with
/// face `flip` reversed when given.
fn cube_obj(skip: Option<usize>, flip: Option<usize>) -> Vec<u8> {
    let mut s = String::new();
    for k in 0..8 {
        let b = |bit: usize| if k & bit != 0 { 1 } else { 0 };
        s += &format!("v {} {} {}\n", b(1), b(2), b(4));
    }
    let quads = [
        [1, 3, 4, 2],
        [5, 6, 8, 7],
        [1, 2, 6, 5],
        [3, 7, 8, 4],
        [1, 5, 7, 3],
        [2, 4, 8, 6],
    ];
    let mut faces = Vec::new();
    for q in quads {
        faces.push([q[0], q[1], q[2]]);
        faces.push([q[0], q[2], q[3]]);
    }
    for (i, f) in faces.iter().enumerate() {
        if Some(i) == skip {
            continue;
        }
        let f = if Some(i) == flip {
            [f[0], f[2], f[1]]
        } else {
            *f
        };
        s += &format!("f {} {} {}\n", f[0], f[1], f[2]);
    }
    s.into_bytes()
}

#[test]
fn a_mesh_cube_of_density_500_weighs_500_kg() {
    let text = model_with(r#"file="cube.obj""#, r#"density="500""#);
    let loaded = load(&text, &[("cube.obj", cube_obj(None, None))]).unwrap();
    let mass = loaded.model.total_mass();
    assert!((mass - 500.0).abs() < 1e-9, "{mass}");
    // Its principal moments: m (1 + 1) / 12.
    let i = loaded.model.inertias()[1].inertia_com;
    for k in 0..3 {
        assert!((i.0[k][k] - 500.0 / 6.0).abs() < 1e-9, "{:?}", i);
    }
}

#[test]
fn a_missing_mesh_file_is_named() {
    let text = model_with(r#"file="meshes/arm.stl""#, "");
    let e = load(&text, &[]).unwrap_err();
    assert!(
        e.contains("meshes/arm.stl") && e.contains("cannot read"),
        "{e}"
    );
    // With meshdir the path is the folder's.
    let text = text.replace("<mujoco>", r#"<mujoco><compiler meshdir="parts"/>"#);
    let e = load(&text, &[]).unwrap_err();
    assert!(e.contains("parts/meshes/arm.stl"), "{e}");
}

#[test]
fn empty_flat_and_unknown_meshes_say_why() {
    let e = load(&model_with(r#"file="e.stl""#, ""), &[("e.stl", Vec::new())]).unwrap_err();
    assert!(e.contains("e.stl"), "{e}");
    let e = load(
        &model_with(r#"file="e.obj""#, ""),
        &[("e.obj", b"# nothing\n".to_vec())],
    )
    .unwrap_err();
    assert!(e.contains("e.obj"), "{e}");
    // Four points on a plane, as an inline mesh: no volume.
    let flat = r#"vertex="0 0 0  1 0 0  0 1 0  1 1 0" face="0 1 2  1 3 2""#;
    let e = load(&model_with(flat, ""), &[]).unwrap_err();
    assert!(e.contains("volume") || e.contains("plane"), "{e}");
    // A flat mesh with shell inertia has a mass.
    let shell = flat.replace("vertex", r#"inertia="shell" vertex"#);
    assert!(load(&model_with(&shell, ""), &[]).is_ok());
    let e = load(
        &model_with(r#"file="x.dae""#, ""),
        &[("x.dae", b"<x/>".to_vec())],
    )
    .unwrap_err();
    assert!(e.contains("x.dae"), "{e}");
    // A geom naming no such asset.
    let text = model_with(r#"file="cube.obj""#, "").replace(r#"mesh="m""#, r#"mesh="nope""#);
    let e = load(&text, &[("cube.obj", cube_obj(None, None))]).unwrap_err();
    assert!(e.contains("nope"), "{e}");
}

#[test]
fn a_mesh_with_a_hole_and_a_flipped_face() {
    // The top's first triangle missing: MuJoCo 4.1.0 weighs it 910.606 kg
    // (density 1000) with principal moments 160.998, 147.934, 144.663
    // under both legacy and exact, and so does kinetree.
    let holed = cube_obj(Some(2), None);
    for rule in ["", r#"inertia="exact""#] {
        let asset = format!(r#"file="h.obj" {rule}"#);
        let l = load(&model_with(&asset, ""), &[("h.obj", holed.clone())]).unwrap();
        let mass = l.model.total_mass();
        assert!((mass - 910.6060606060607).abs() < 1e-9, "{rule}: {mass}");
    }
    // A flipped face: exact refuses it, naming the orientation.
    let flipped = cube_obj(None, Some(5));
    let e = load(
        &model_with(r#"file="f.obj" inertia="exact""#, ""),
        &[("f.obj", flipped.clone())],
    )
    .unwrap_err();
    assert!(e.contains("orientation"), "{e}");
    // Legacy takes each tetrahedron's volume as positive: the cube's mass.
    let l = load(&model_with(r#"file="f.obj""#, ""), &[("f.obj", flipped)]).unwrap();
    assert!((l.model.total_mass() - 1000.0).abs() < 1e-9);
}

#[test]
fn a_second_top_level_default_keeps_the_included_files_classes() {
    // The 4-line reproducer: an included robot's defaults, then the
    // including file's own <default>.
    let robot = br#"<mujoco><default><default class="link"><geom type="box" size="0.1 0.1 0.1"/></default></default>
<worldbody><body name="b"><joint axis="0 0 1"/><geom class="link"/></body></worldbody></mujoco>"#;
    let scene = r#"<mujoco><include file="robot.xml"/>
<default><geom density="2000"/></default></mujoco>"#;
    let loaded = load(scene, &[("robot.xml", robot.to_vec())]).unwrap();
    // The class's box (0.2 m cube); the main density set after the class
    // was made does not reach it (MuJoCo copies a class when it is read).
    let mass = loaded.model.total_mass();
    assert!((mass - 8.0).abs() < 1e-9, "{mass}");
}

/// The hulls of colliding mesh geoms are computed together (on every
/// core), once per mesh: two geoms of one mesh share one hull, in geom
/// order among the other colliders; a flat mesh's geoms are dropped with
/// one warning and the other geoms stay.
#[test]
fn colliding_meshes_share_their_hull_and_flat_ones_are_dropped() {
    let text = r#"<mujoco>
  <asset>
    <mesh name="cube" file="cube.obj"/>
    <mesh name="flat" inertia="shell" vertex="0 0 0 1 0 0 0 1 0 1 1 0" face="0 1 2 1 3 2"/>
  </asset>
  <worldbody>
    <body name="a"><joint axis="0 0 1"/>
      <geom name="first" type="mesh" mesh="cube"/>
      <geom name="thin" type="mesh" mesh="flat"/>
      <geom name="ball" type="sphere" size="0.1"/>
      <geom name="second" type="mesh" mesh="cube" pos="2 0 0"/>
      <geom name="thin2" type="mesh" mesh="flat" pos="0 2 0"/>
    </body>
  </worldbody>
</mujoco>"#;
    let loaded = load(text, &[("cube.obj", cube_obj(None, None))]).unwrap();
    let colliders = &loaded.geometry.colliders;
    let names: Vec<&str> = colliders.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["first", "ball", "second"]);
    match (&colliders[0].shape, &colliders[2].shape) {
        (Shape::Hull(a), Shape::Hull(b)) => {
            assert!(std::sync::Arc::ptr_eq(a, b), "one hull for both geoms");
            assert_eq!(a.vertices.len(), 8, "the cube's hull has its 8 corners");
        }
        other => panic!("expected two hulls, got {other:?}"),
    }
    assert!(matches!(colliders[1].shape, Shape::Sphere { radius } if radius == 0.1));
    let flat: Vec<&str> = loaded
        .warnings
        .iter()
        .map(|w| w.message.as_str())
        .filter(|m| m.contains("flat (no convex hull)"))
        .collect();
    assert_eq!(flat.len(), 1, "{:?}", loaded.warnings);
    assert!(flat[0].contains("geom `thin`"), "{flat:?}");
}
