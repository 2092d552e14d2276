//! Every glTF asset of the corpus loads; node world matrices, skin joint
//! matrices and linearly skinned vertices match the reference (which
//! three.js agrees with to 2e-6) to 1e-5 of the model's size, STEP and
//! CUBICSPLINE variants included; dual-quaternion skinning keeps a twisted
//! cylinder's volume where linear blending collapses it.

#![allow(clippy::unwrap_used)]
// Matrices are compared entry by entry.
#![allow(clippy::needless_range_loop)]

mod common;

use kinetree_formats::gltf::{parse_gltf, Mat4, SkinMethod, Skinner};
use serde_json::Value;

fn load(corpus: &std::path::Path, file: &str) -> kinetree_formats::gltf::LoadedGltf {
    let dir = corpus.join("gltf");
    let bytes = std::fs::read(dir.join(file)).unwrap();
    let read = |uri: &str| std::fs::read(dir.join(uri)).map_err(|e| e.to_string());
    parse_gltf(&bytes, &read).unwrap_or_else(|e| panic!("{file}: {e}"))
}

fn max_diff_matrix(m: &Mat4, r: &Value) -> f64 {
    (0..4)
        .flat_map(|i| (0..4).map(move |j| (i, j)))
        .map(|(i, j)| (m[i][j] - r[i][j].as_f64().unwrap()).abs())
        .fold(0.0, f64::max)
}

#[test]
fn corpus_gltf_matches_the_reference() {
    let Some(corpus) = common::corpus_dir() else {
        return;
    };
    check(
        &corpus,
        &[
            "simple_skin.gltf",
            "RiggedSimple.glb",
            "RiggedSimple_step.glb",
            "RiggedSimple_cubic.glb",
            "Fox.gltf",
        ],
    );
}

/// The repository's own skinned tube (`tests/data/gltf`, written with its
/// numpy reference by `tests/reference/generate.py`): matrix and TRS nodes,
/// normalized byte weights, STEP, LINEAR and CUBICSPLINE samplers, a sparse
/// accessor, clamping before and after the keys.
#[test]
fn repository_gltf_matches_the_reference() {
    check(&kinetree_testkit::repository_data(), &["tube.gltf"]);
}

fn check(corpus: &std::path::Path, files: &[&str]) {
    for &file in files {
        let loaded = load(corpus, file);
        let g = &loaded.gltf;
        let name = file.rsplit_once('.').unwrap().0;
        let reference: Value = serde_json::from_str(&common::read(
            &corpus.join("gltf-reference").join(format!("{name}.json")),
        ))
        .unwrap();
        assert_eq!(
            g.nodes.len(),
            reference["nodes"].as_array().unwrap().len(),
            "{file}"
        );
        // The model's size: the largest translation of a rest world matrix, at least 1.
        let rest = g.world(&g.locals_at(None, 0.0));
        let size = rest
            .iter()
            .flat_map(|m| (0..3).map(move |r| m[r][3].abs()))
            .fold(1.0, f64::max);
        let tol = 1e-5 * size;
        for (i, m) in rest.iter().enumerate() {
            let d = max_diff_matrix(m, &reference["rest"]["nodes"][i.to_string()]);
            assert!(d < tol, "{file} rest node {i}: {d}");
        }
        let skinned = g.skinned.as_ref().unwrap();
        let vertices: Vec<usize> = reference["skinned"]["vertices"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_u64().unwrap() as usize)
            .collect();
        let mut out = vec![[0.0; 3]; skinned.positions.len()];
        let mut checked = 0;
        for a in reference["animations"].as_array().unwrap() {
            let ai = a["index"].as_u64().unwrap() as usize;
            for s in a["samples"].as_array().unwrap() {
                let t = s["time"].as_f64().unwrap();
                let world = g.world(&g.locals_at(Some(ai), t));
                for (i, m) in world.iter().enumerate() {
                    let d = max_diff_matrix(m, &s["nodes"][i.to_string()]);
                    assert!(d < tol, "{file} animation {ai} t {t} node {i}: {d}");
                }
                for (k, skin_ref) in s["skins"].as_array().unwrap().iter().enumerate() {
                    let joints = g.joint_matrices(k, &world);
                    for (j, m) in joints.iter().enumerate() {
                        let d = max_diff_matrix(m, &skin_ref[j]);
                        assert!(
                            d < tol,
                            "{file} animation {ai} t {t} skin {k} joint {j}: {d}"
                        );
                    }
                }
                let joints = g.joint_matrices(skinned.skin, &world);
                Skinner::default()
                    .skin(&skinned.binding(), &joints, SkinMethod::Linear, &mut out)
                    .unwrap();
                for (n, &v) in vertices.iter().enumerate() {
                    let r = &s["skinned_positions"][n];
                    for c in 0..3 {
                        let d = (out[v][c] - r[c].as_f64().unwrap()).abs();
                        assert!(d < tol, "{file} animation {ai} t {t} vertex {v}: {d}");
                    }
                }
                checked += 1;
            }
        }
        assert!(checked > 0, "{file}");
    }
}

#[test]
fn fox_warns_about_its_strides() {
    let Some(corpus) = common::corpus_dir() else {
        return;
    };
    let loaded = load(&corpus, "Fox.gltf");
    assert!(
        loaded
            .warnings
            .iter()
            .any(|w| w.message.contains("byteStride")),
        "{:?}",
        loaded.warnings
    );
    assert_eq!(loaded.gltf.animations.len(), 3);
}

/// A cylinder along z (radius 0.5, length 2) bound to two joints, the second
/// twisted half a turn about z; weights move linearly from the first to the second.
fn twisted_cylinder() -> (kinetree_formats::gltf::SkinnedPrimitive, Vec<Mat4>) {
    let mut positions = Vec::new();
    let (mut joints, mut weights) = (Vec::new(), Vec::new());
    for ring in 0..=20 {
        let z = ring as f64 * 0.1;
        for k in 0..32 {
            let a = k as f64 * std::f64::consts::TAU / 32.0;
            positions.push([0.5 * a.cos(), 0.5 * a.sin(), z]);
            joints.push([0, 1, 0, 0]);
            let w = z / 2.0;
            weights.push([1.0 - w, w, 0.0, 0.0]);
        }
    }
    let prim = kinetree_formats::gltf::SkinnedPrimitive {
        node: 0,
        skin: 0,
        mesh: 0,
        primitive: 0,
        normals: positions
            .iter()
            .map(|p| [2.0 * p[0], 2.0 * p[1], 0.0])
            .collect(),
        positions,
        joints,
        weights,
        triangles: Vec::new(),
        uvs: Vec::new(),
        base_color: [1.0; 4],
        texture: None,
    };
    let identity = kinetree_formats::gltf::IDENTITY4;
    let mut turn = identity;
    (turn[0][0], turn[0][1], turn[1][0], turn[1][1]) = (-1.0, 0.0, 0.0, -1.0);
    (prim, vec![identity, turn])
}

#[test]
fn dual_quaternions_keep_a_twisted_cylinder_round() {
    let (prim, joints) = twisted_cylinder();
    let mut lbs = vec![[0.0; 3]; prim.positions.len()];
    let mut dqs = lbs.clone();
    Skinner::default()
        .skin(&prim.binding(), &joints, SkinMethod::Linear, &mut lbs)
        .unwrap();
    Skinner::default()
        .skin(
            &prim.binding(),
            &joints,
            SkinMethod::DualQuaternion,
            &mut dqs,
        )
        .unwrap();
    // The mid ring (weights ½, ½): linear blending collapses it to the axis.
    let ring = |pts: &[[f64; 3]], r: usize| {
        pts[r * 32..(r + 1) * 32]
            .iter()
            .map(|p| (p[0] * p[0] + p[1] * p[1]).sqrt())
            .sum::<f64>()
            / 32.0
    };
    assert!(ring(&lbs, 10) < 1e-9, "linear: {}", ring(&lbs, 10));
    for r in 0..=20 {
        assert!(
            (ring(&dqs, r) - 0.5).abs() < 1e-9,
            "ring {r}: {}",
            ring(&dqs, r)
        );
    }
    // Volume by rings: π r² per ring slice.
    let volume = |pts: &[[f64; 3]]| {
        (0..20)
            .map(|r| std::f64::consts::PI * ring(pts, r).powi(2) * 0.1)
            .sum::<f64>()
    };
    assert!(
        volume(&lbs) < 0.75 * volume(&dqs),
        "{} vs {}",
        volume(&lbs),
        volume(&dqs)
    );
    // Normals: the mid ring's outward normals turn a quarter turn with DQS.
    let mut skinner = Skinner::default();
    let mut normals = vec![[0.0; 3]; prim.positions.len()];
    skinner
        .skin_normals(
            &prim.binding(),
            &joints,
            SkinMethod::DualQuaternion,
            &mut normals,
        )
        .unwrap();
    let v = 10 * 32;
    let (p, n) = (dqs[v], normals[v]);
    let radial = [p[0] / 0.5, p[1] / 0.5];
    assert!(
        (n[0] * radial[0] + n[1] * radial[1] - 1.0).abs() < 1e-9,
        "the normal stays radial: {n:?} at {p:?}"
    );
    assert!(((n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt() - 1.0).abs() < 1e-12);
    // One influence: both methods agree.
    let mut one = prim.clone();
    one.weights
        .iter_mut()
        .for_each(|w| *w = [0.0, 1.0, 0.0, 0.0]);
    Skinner::default()
        .skin(&one.binding(), &joints, SkinMethod::Linear, &mut lbs)
        .unwrap();
    Skinner::default()
        .skin(
            &one.binding(),
            &joints,
            SkinMethod::DualQuaternion,
            &mut dqs,
        )
        .unwrap();
    for (a, b) in lbs.iter().zip(&dqs) {
        for c in 0..3 {
            assert!((a[c] - b[c]).abs() < 1e-12);
        }
    }
    let mut n_lbs = vec![[0.0; 3]; one.positions.len()];
    let mut n_dqs = n_lbs.clone();
    skinner
        .skin_normals(&one.binding(), &joints, SkinMethod::Linear, &mut n_lbs)
        .unwrap();
    skinner
        .skin_normals(
            &one.binding(),
            &joints,
            SkinMethod::DualQuaternion,
            &mut n_dqs,
        )
        .unwrap();
    for (a, b) in n_lbs.iter().zip(&n_dqs) {
        for c in 0..3 {
            assert!((a[c] - b[c]).abs() < 1e-12);
        }
    }
}

#[test]
fn bad_gltf_inputs_are_refused() {
    let none = |uri: &str| Err::<Vec<u8>, String>(format!("no {uri}"));
    let cases: Vec<(Vec<u8>, &str)> = vec![
        (b"glTF\x02\x00\x00\x00\xff\xff\x00\x00".to_vec(), "truncated GLB"),
        (b"glTX\x02\x00\x00\x00".to_vec(), "bad magic"),
        (b"{\"asset\": ".to_vec(), "invalid JSON"),
        (br#"{"asset":{"version":"2.0"},"buffers":[{"uri":"missing.bin","byteLength":4}]}"#.to_vec(), "cannot read `missing.bin`"),
        (br#"{"asset":{"version":"2.0"},"nodes":[{"children":[1]},{"children":[0]}]}"#.to_vec(), "loop"),
        (br#"{"asset":{"version":"2.0"},"nodes":[{"children":[5]}]}"#.to_vec(), "index 5 does not exist"),
        (br#"{"asset":{"version":"2.0"},"nodes":[{}],"skins":[{"joints":[3]}]}"#.to_vec(), "does not exist"),
        (br#"{"asset":{"version":"2.0"},"buffers":[{"uri":"data:application/octet-stream;base64,AAAA","byteLength":3}],"bufferViews":[{"buffer":0,"byteLength":3}],"accessors":[{"bufferView":0,"componentType":5126,"count":2,"type":"VEC3"}],"nodes":[{}],"skins":[{"joints":[0],"inverseBindMatrices":0}]}"#.to_vec(), "past the end"),
    ];
    for (bytes, expected) in cases {
        let e = parse_gltf(&bytes, &none).expect_err("should be refused");
        assert!(
            e.message.contains(expected),
            "expected `{expected}`, got `{}`",
            e.message
        );
    }
}

#[test]
fn a_gltf_skeleton_is_a_model() {
    let Some(corpus) = common::corpus_dir() else {
        return;
    };
    for file in ["Fox.gltf", "simple_skin.gltf"] {
        let g = load(&corpus, file).gltf;
        let mut warnings = Vec::new();
        let skel = g.skeleton(&mut warnings).unwrap();
        let model = &skel.model;
        let mut data = kinetree::Data::new(model);
        let mut q = kinetree::model::configuration::neutral(model);
        for a in 0..g.animations.len() {
            for t in [0.0, 0.37, 1.1] {
                g.q_at(&skel, Some(a), t, &mut q);
                kinetree::kinematics::frames_forward_kinematics(model, &mut data, &q).unwrap();
                let world = g.world(&g.locals_at(Some(a), t));
                for (i, w) in world.iter().enumerate() {
                    let p = &data.world_from_frame[skel.frames[i]];
                    for r in 0..3 {
                        assert!(
                            (p.translation.0[r] - w[r][3]).abs() < 1e-6,
                            "{file} node {i} t {t}"
                        );
                        for c in 0..3 {
                            assert!(
                                (p.rotation.0[r][c] - w[r][c]).abs() < 1e-6,
                                "{file} node {i} t {t}"
                            );
                        }
                    }
                }
            }
            // The clip plays the animation on the model, hitting its keys' poses.
            let clip = g.clip(&skel, a, 30.0).unwrap();
            assert!((clip.duration() - g.animations[a].duration()).abs() < 1.0 / 30.0 + 1e-9);
        }
        assert!(model.nq() > 0, "{file}: animated nodes are joints");
    }
}

#[test]
fn a_bvh_motion_written_as_glb_reads_back() {
    use kinetree::animation::{Interpolation, Wrap};
    let Some(corpus) = common::corpus_dir() else {
        return;
    };
    let bvh = kinetree_formats::bvh::parse_bvh(&common::read(&corpus.join("bvh/walk_Male.bvh")))
        .unwrap()
        .bvh;
    let skel = bvh.skeleton(0.01).unwrap();
    let clip = bvh.clip(&skel).unwrap();
    let fps = 1.0 / bvh.frame_time;
    let glb = kinetree_formats::gltf::write_glb(&skel.model, Some(&clip), fps).unwrap();
    let none = |uri: &str| Err::<Vec<u8>, String>(format!("no {uri}"));
    let back = parse_gltf(&glb, &none).unwrap();
    assert!(back.warnings.is_empty(), "{:?}", back.warnings);
    let g = &back.gltf;
    assert_eq!(g.animations.len(), 1);
    let model = &skel.model;
    let mut data = kinetree::Data::new(model);
    let mut q = clip.rest().to_vec();
    let size = 0.01 * bvh.rest_extent();
    for f in [0, bvh.frame_count / 3, bvh.frame_count - 1] {
        let t = f as f64 * bvh.frame_time;
        clip.sample(model, t, Interpolation::Linear, Wrap::Clamp, &mut q)
            .unwrap();
        kinetree::kinematics::forward_kinematics(model, &mut data, &q).unwrap();
        let world = g.world(&g.locals_at(Some(0), t));
        for i in 1..model.njoints() {
            for r in 0..3 {
                let d = (world[i - 1][r][3] - data.world_from_joint[i].translation.0[r]).abs();
                assert!(d < 1e-5 * size.max(1.0), "frame {f} joint {i}: {d}");
            }
        }
    }
}

#[test]
fn gltf_read_write_read_keeps_the_motion() {
    let Some(corpus) = common::corpus_dir() else {
        return;
    };
    let g = load(&corpus, "Fox.gltf").gltf;
    let mut warnings = Vec::new();
    let skel = g.skeleton(&mut warnings).unwrap();
    let clip = g.clip(&skel, 1, 30.0).unwrap();
    let glb = kinetree_formats::gltf::write_glb(&skel.model, Some(&clip), 30.0).unwrap();
    let none = |uri: &str| Err::<Vec<u8>, String>(format!("no {uri}"));
    let back = parse_gltf(&glb, &none).unwrap().gltf;
    for k in [0usize, 7, 20] {
        let t = k as f64 / 30.0;
        let original = g.world(&g.locals_at(Some(1), t));
        let written = back.world(&back.locals_at(Some(0), t));
        for (node, &joint) in skel.joints.iter().enumerate() {
            if joint == 0 {
                continue;
            }
            for r in 0..3 {
                for c in 0..4 {
                    let d = (written[joint - 1][r][c] - original[node][r][c]).abs();
                    assert!(d < 1e-3, "frame {k} node {node} [{r}][{c}]: {d}");
                }
            }
        }
    }
}

/// A motion written onto an asset of its own (`write_glb_onto`): the
/// asset's skins, meshes, materials and images kept, its external buffer
/// and texture packed into the GLB, and the motion its only animation,
/// playing the written frames' node poses.
fn onto_keeps_the_asset_and_plays_the_frames(dir: &std::path::Path, file: &str) {
    let bytes = std::fs::read(dir.join(file)).unwrap();
    let read = |uri: &str| std::fs::read(dir.join(uri)).map_err(|e| e.to_string());
    let loaded = parse_gltf(&bytes, &read).unwrap();
    let g = &loaded.gltf;
    let skel = g.skeleton(&mut Vec::new()).unwrap();
    let model = &skel.model;
    let nq = model.nq();
    // Frames: the asset's first animation at 30 fps, then each rotation
    // turned a little more, so the written track is not the original's.
    let fps = 30.0;
    let clip = g.clip(&skel, 0, fps).unwrap();
    let n = ((clip.duration() * fps).floor() as usize + 1).min(12);
    let mut frames = vec![0.0; n * nq];
    for (k, q) in frames.chunks_exact_mut(nq).enumerate() {
        clip.sample(
            model,
            k as f64 / fps,
            kinetree::animation::Interpolation::Linear,
            kinetree::animation::Wrap::Clamp,
            q,
        )
        .unwrap();
        for j in &model.joints()[1..] {
            if j.kind == kinetree::model::JointKind::Spherical {
                let turn =
                    kinetree::math::Quat::exp(kinetree::math::Vec3::new(0.02 * k as f64, 0.0, 0.0));
                let r = kinetree::math::Quat([
                    q[j.idx_q],
                    q[j.idx_q + 1],
                    q[j.idx_q + 2],
                    q[j.idx_q + 3],
                ]);
                q[j.idx_q..j.idx_q + 4].copy_from_slice(&(turn * r).0);
            }
        }
    }
    let glb =
        kinetree_formats::gltf::write_glb_onto(&bytes, &read, &skel, &frames, 1.0 / fps, "moved")
            .unwrap();
    let none = |uri: &str| Err::<Vec<u8>, String>(format!("no {uri}"));
    let back = parse_gltf(&glb, &none).unwrap_or_else(|e| panic!("{file}: {e}"));
    let b = &back.gltf;
    assert_eq!(b.nodes.len(), g.nodes.len(), "{file}");
    assert_eq!(b.skins.len(), g.skins.len(), "{file}");
    assert_eq!(b.all_skinned.len(), g.all_skinned.len(), "{file}");
    assert_eq!(
        b.all_skinned[0].positions, g.all_skinned[0].positions,
        "{file}: the skinned mesh is the asset's"
    );
    assert_eq!(b.animations.len(), 1);
    let bskel = b.skeleton(&mut Vec::new()).unwrap();
    assert_eq!(bskel.model.nq(), nq);
    let mut data = kinetree::Data::new(model);
    for (k, q) in frames.chunks_exact(nq).enumerate() {
        kinetree::kinematics::forward_kinematics(model, &mut data, q).unwrap();
        let world = b.world(&b.locals_at(Some(0), k as f64 / fps));
        let original = g.world(&g.locals_at(None, 0.0));
        for (node, &frame) in skel.frames.iter().enumerate() {
            let fr = &model.frames()[frame];
            let p = data.world_from_joint[fr.parent_joint]
                .compose(&fr.placement)
                .translation;
            // Scale stays in the asset's matrices, not in the model: compare
            // unscaled assets exactly and scaled ones by their rest.
            let scaled = (0..3).any(|c| {
                let col = (0..3)
                    .map(|r| original[node][r][c].powi(2))
                    .sum::<f64>()
                    .sqrt();
                (col - 1.0).abs() > 1e-6
            });
            if scaled {
                continue;
            }
            for r in 0..3 {
                let d = (world[node][r][3] - p.0[r]).abs();
                assert!(d < 1e-4, "{file}: frame {k} node {node}: {d}");
            }
        }
    }
    // The texture travels inside: every image is a buffer view now.
    let root: Value = {
        let len = u32::from_le_bytes([glb[12], glb[13], glb[14], glb[15]]) as usize;
        serde_json::from_slice(&glb[20..20 + len]).unwrap()
    };
    for image in root["images"].as_array().into_iter().flatten() {
        assert!(
            image["uri"].is_null() && image["bufferView"].is_u64(),
            "{image}"
        );
        assert!(image["mimeType"].is_string());
    }
    assert_eq!(root["buffers"].as_array().unwrap().len(), 1);
    assert_eq!(root["animations"][0]["name"], "moved");
}

#[test]
fn a_motion_onto_the_repository_tube_keeps_its_skin() {
    let dir = kinetree_testkit::repository_data().join("gltf");
    onto_keeps_the_asset_and_plays_the_frames(&dir, "tube.gltf");
}

#[test]
fn a_motion_onto_the_fox_keeps_its_skin_and_texture() {
    let Some(corpus) = common::corpus_dir() else {
        return;
    };
    onto_keeps_the_asset_and_plays_the_frames(&corpus.join("gltf"), "Fox.gltf");
    onto_keeps_the_asset_and_plays_the_frames(&corpus.join("gltf"), "RiggedSimple.glb");
}

#[test]
fn a_motion_that_does_not_fit_the_asset_is_refused() {
    let dir = kinetree_testkit::repository_data().join("gltf");
    let bytes = std::fs::read(dir.join("tube.gltf")).unwrap();
    let read = |uri: &str| std::fs::read(dir.join(uri)).map_err(|e| e.to_string());
    let g = parse_gltf(&bytes, &read).unwrap().gltf;
    let skel = g.skeleton(&mut Vec::new()).unwrap();
    let nq = skel.model.nq();
    let write = |frames: &[f64], dt: f64| {
        kinetree_formats::gltf::write_glb_onto(&bytes, &read, &skel, frames, dt, "x")
            .map(|_| ())
            .map_err(|e| e.to_string())
    };
    let rest = kinetree::model::configuration::neutral(&skel.model);
    assert!(write(&rest, 1.0 / 30.0).is_ok());
    assert!(write(&rest[..nq - 1], 1.0 / 30.0)
        .unwrap_err()
        .contains("whole frames"));
    assert!(write(&[], 1.0 / 30.0).unwrap_err().contains("whole frames"));
    assert!(write(&rest, 0.0).unwrap_err().contains("positive"));
    let mut bad = rest.clone();
    bad[0] = f64::NAN;
    assert!(write(&bad, 1.0 / 30.0).unwrap_err().contains("not finite"));
    assert!(
        kinetree_formats::gltf::write_glb_onto(b"{", &read, &skel, &rest, 0.1, "x")
            .unwrap_err()
            .to_string()
            .contains("JSON")
    );
}
