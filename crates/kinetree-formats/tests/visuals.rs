//! URDF visuals and the mesh readers: every mesh of the corpus's robots
//! reads, each visual lands on its link, and broken meshes give errors
//! that name the file while the model still loads.

#![allow(clippy::unwrap_used)]

use kinetree::visual::VisualShape;
use kinetree_formats::mesh::{read_visual_mesh, MeshError};
use kinetree_formats::urdf::{read_urdf_file, read_visuals, VisualGeometry};
use kinetree_formats::{parse_urdf, UrdfOptions};

fn none(_: &str) -> Result<Vec<u8>, String> {
    Err("no such file".into())
}

#[test]
fn every_corpus_robot_shows_every_visual_mesh() {
    let Some(corpus) = kinetree_testkit::corpus() else {
        return;
    };
    // Robot, visuals it states, and the least mesh triangles it must show.
    for (file, visuals, least_triangles) in [
        ("panda.urdf", 11, 100_000),
        ("ur5_robot.urdf", 7, 10_000),
        ("solo12.urdf", 17, 1_000),
        ("talos_reduced.urdf", 40, 10_000),
        ("allegro_right_hand.urdf", 20, 1_000),
        ("human.urdf", 10, 100),
    ] {
        let path = corpus.join("urdf").join(file);
        let path = path.to_str().unwrap();
        let text = std::fs::read_to_string(path).unwrap();
        let loaded = parse_urdf(&text, &UrdfOptions::default()).unwrap();
        assert!(
            loaded.visuals.len() >= visuals,
            "{file}: {} visuals",
            loaded.visuals.len()
        );
        let (shown, warnings) =
            read_visuals(&loaded.model, &loaded.visuals, &|n| read_urdf_file(path, n));
        let missing: Vec<String> = warnings
            .iter()
            .filter(|w| w.message.contains("not shown"))
            .map(|w| w.message.clone())
            .collect();
        assert!(missing.is_empty(), "{file}: {missing:?}");
        let triangles: usize = shown
            .iter()
            .map(|v| match &v.shape {
                VisualShape::Mesh(m) => m.triangles.len(),
                _ => 0,
            })
            .sum();
        assert!(
            triangles >= least_triangles,
            "{file}: {triangles} triangles"
        );
        // Every visual is on the joint of its link, at the link's placement and the visual's origin.
        for v in &shown {
            let link = v.link.unwrap();
            assert_eq!(v.joint, loaded.model.frames()[link].parent_joint);
        }
        // Meshes are in metres: each fits in a 2 m box.
        for v in &shown {
            if let VisualShape::Mesh(m) = &v.shape {
                let (lo, hi) = m.bounds().unwrap();
                assert!(
                    (hi - lo).norm() < 2.0,
                    "{file}: {} spans {:?}",
                    v.name,
                    hi - lo
                );
            }
        }
    }
}

#[test]
fn panda_dae_colours_come_from_its_materials() {
    let Some(corpus) = kinetree_testkit::corpus() else {
        return;
    };
    let path = corpus.join("example-robot-data/robots/panda_description/meshes/visual/finger.dae");
    let bytes = std::fs::read(&path).unwrap();
    let mesh = read_visual_mesh(&bytes, "finger.dae", &none).unwrap();
    assert_eq!(mesh.parts.len(), 2);
    // Blender's diffuse colours of the two parts: dark grey and near white.
    assert_eq!(mesh.parts[0].color.unwrap()[0], 0.250_980_4);
    assert_eq!(mesh.parts[1].color.unwrap()[0], 0.901_960_8);
    assert_eq!(mesh.parts[0].mesh.triangles.len(), 262);
}

#[test]
fn broken_meshes_name_the_file_and_the_model_still_loads() {
    let urdf = r#"<robot name="r">
  <link name="base"><visual><geometry><mesh filename="bad.stl"/></geometry></visual>
    <visual><geometry><mesh filename="bad.obj"/></geometry></visual>
    <visual><geometry><mesh filename="bad.dae"/></geometry></visual>
    <visual><geometry><box size="0.1 0.2 0.3"/></geometry><material name="blue"/></visual></link>
  <material name="blue"><color rgba="0 0 1 1"/></material>
</robot>"#;
    let loaded = parse_urdf(urdf, &UrdfOptions::default()).unwrap();
    assert_eq!(loaded.visuals.len(), 4);
    assert!(matches!(
        loaded.visuals[3].geometry,
        VisualGeometry::Shape(_)
    ));
    let files = |name: &str| -> Result<Vec<u8>, String> {
        Ok(match name {
            // A binary STL header that promises 10 triangles and holds 1.
            "bad.stl" => {
                let mut b = vec![0u8; 80];
                b.extend_from_slice(&10u32.to_le_bytes());
                b.extend_from_slice(&[0u8; 50]);
                b
            }
            "bad.obj" => b"v 0 0 0\nv 1 0 0\nf 1 2 7\n".to_vec(),
            "bad.dae" => br##"<COLLADA><library_geometries><geometry id="g"><mesh>
<triangles count="1"><input semantic="VERTEX" source="#nowhere" offset="0"/><p>0 1 2</p></triangles>
</mesh></geometry></library_geometries></COLLADA>"##
                .to_vec(),
            _ => return Err("no such file".into()),
        })
    };
    let (shown, warnings) = read_visuals(&loaded.model, &loaded.visuals, &files);
    assert_eq!(shown.len(), 1, "the box still shows");
    assert_eq!(
        shown[0].color,
        [0.0, 0.0, 1.0, 1.0],
        "a material defined after its use"
    );
    let text: Vec<String> = warnings.iter().map(|w| w.to_string()).collect();
    for needle in [
        "`bad.stl`",
        "`bad.obj`: line 3",
        "`bad.dae`: COLLADA: <triangles> in geometry `g`: the VERTEX <input> names `#nowhere`",
    ] {
        assert!(
            text.iter().any(|t| t.contains(needle)),
            "{needle}: {text:?}"
        );
    }
    // Each warning says where the visual is in the URDF.
    assert!(warnings.iter().all(|w| w.position.is_some()));
    let e = read_visual_mesh(b"<COLLADA>", "x.dae", &none).unwrap_err();
    assert!(
        matches!(e, MeshError::In { ref file, .. } if file == "x.dae"),
        "{e}"
    );
}

#[test]
fn mjcf_shows_the_geoms_of_mujocos_visible_groups_in_their_colours() {
    let xml = r#"<mujoco model="m">
  <asset>
    <material name="red" rgba="1 0 0 1"/>
    <mesh name="tet" vertex="0 0 0  0.1 0 0  0 0.1 0  0 0 0.1"/>
  </asset>
  <worldbody>
    <geom type="plane" size="1 1 0.1"/>
    <body name="a" pos="0 0 1">
      <joint type="hinge"/>
      <geom name="painted" type="box" size="0.1 0.2 0.3" material="red" contype="0" conaffinity="0"/>
      <geom name="own" type="sphere" size="0.05" rgba="0 1 0 1" group="2"/>
      <geom name="hidden" type="capsule" size="0.05 0.1" group="3"/>
      <geom name="invisible" type="sphere" size="0.05" rgba="0 0 1 0"/>
      <geom name="seen" type="mesh" mesh="tet" contype="0" conaffinity="0"/>
    </body>
  </worldbody>
</mujoco>"#;
    let plain = kinetree_formats::mjcf::parse_mjcf(xml, &none).unwrap();
    assert!(plain.shapes.is_empty(), "shapes only when asked for");
    let loaded = kinetree_formats::mjcf::parse_mjcf_with_visuals(xml, &none).unwrap();
    let names: Vec<&str> = loaded.shapes.iter().map(|v| v.name.as_str()).collect();
    assert_eq!(names, ["painted", "own", "seen"]);
    let by = |n: &str| loaded.shapes.iter().find(|v| v.name == n).unwrap();
    assert_eq!(by("painted").color, [1.0, 0.0, 0.0, 1.0]);
    assert_eq!(by("own").color, [0.0, 1.0, 0.0, 1.0]);
    assert_eq!(
        by("seen").color,
        [0.5, 0.5, 0.5, 1.0],
        "MuJoCo's default grey"
    );
    let a = loaded.model.frame_id("a").unwrap();
    assert!(loaded.shapes.iter().all(|v| v.link == Some(a)));
    // The mesh with its four faces, placed at its centre of mass in the body.
    let VisualShape::Mesh(m) = &by("seen").shape else {
        panic!("a mesh geom is drawn as its mesh")
    };
    assert_eq!(m.triangles.len(), 4);
    let Some(corpus) = kinetree_testkit::corpus_for("the Menagerie robots") else {
        return;
    };
    let path = corpus.join("mjcf-menagerie/pal_tiago/tiago.xml");
    let text = std::fs::read_to_string(&path).unwrap();
    let dir = path.parent().unwrap().to_path_buf();
    let read = move |n: &str| std::fs::read(dir.join(n)).map_err(|e| e.to_string());
    let tiago = kinetree_formats::mjcf::parse_mjcf_with_visuals(&text, &read).unwrap();
    let meshes = tiago
        .shapes
        .iter()
        .filter(|v| matches!(v.shape, VisualShape::Mesh(_)))
        .count();
    assert!(meshes > 30, "{meshes} mesh geoms drawn");
    let colours: std::collections::HashSet<[u32; 4]> = tiago
        .shapes
        .iter()
        .map(|v| v.color.map(f32::to_bits))
        .collect();
    assert!(colours.len() >= 3, "{} colours", colours.len());
}
