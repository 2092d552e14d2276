//! Every URDF of the corpus, and of the repository's own test models
//! (`tests/data/urdf`, references by `tests/reference/generate.py`), loads,
//! and FK, Jacobians, dynamics, the center of mass and the total mass match
//! Pinocchio's reference values to 1e-9.

#![allow(clippy::unwrap_used)]

mod common;

use kinetree::kinematics::{
    center_of_mass, frame_jacobian, frames_forward_kinematics, Jacobian, Reference,
};
use kinetree::Data;
use kinetree_formats::json::{pose_from_json, q_from_json};
use kinetree_formats::{parse_urdf, UrdfOptions};
use serde_json::Value;

const TOL: f64 = 1e-9;

fn check_reference(corpus: &std::path::Path, file: &str) -> usize {
    let reference: Value =
        serde_json::from_str(&common::read(&corpus.join("reference").join(file)))
            .expect("reference is JSON");
    let floating = file.ends_with(".free-flyer.json");
    let robot = file
        .trim_end_matches(".json")
        .trim_end_matches(".free-flyer");
    let urdf = common::read(&corpus.join("urdf").join(format!("{robot}.urdf")));
    let loaded = parse_urdf(
        &urdf,
        &UrdfOptions {
            floating_base: floating,
        },
    )
    .unwrap_or_else(|e| panic!("{robot}: {e}"));
    let model = &loaded.model;
    let labels = model.v_labels();
    let ref_labels: Vec<String> = reference["v_labels"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap().to_string())
        .collect();
    assert_eq!(
        labels, ref_labels,
        "{file}: velocity labels and their order"
    );
    let mass = reference["total_mass"].as_f64().unwrap();
    assert!(
        (model.total_mass() - mass).abs() < TOL * (1.0 + mass),
        "{file}: total mass"
    );

    let mut data = Data::new(model);
    let mut jac = Jacobian::zeros(model.nv());
    let mut checked = 0;
    for (s, sample) in reference["samples"].as_array().unwrap().iter().enumerate() {
        let q =
            q_from_json(model, &sample["q"]).unwrap_or_else(|e| panic!("{file} sample {s}: {e}"));
        frames_forward_kinematics(model, &mut data, &q).unwrap();
        for (link, pose) in sample["frames"].as_object().unwrap() {
            let expected = pose_from_json(pose).unwrap();
            let id = model
                .frame_id(link)
                .unwrap_or_else(|| panic!("{file}: no frame {link}"));
            let got = data.world_from_frame[id];
            let err = got
                .translation
                .max_abs_diff(expected.translation)
                .max(got.rotation.max_abs_diff(&expected.rotation));
            assert!(err < TOL, "{file} sample {s} link {link}: error {err}");
            checked += 1;
        }
        if let Some(jacobians) = sample.get("jacobians").and_then(Value::as_object) {
            for (link, rows) in jacobians {
                let id = model.frame_id(link).unwrap();
                frame_jacobian(
                    model,
                    &mut data,
                    &q,
                    id,
                    Reference::LocalWorldAligned,
                    &mut jac,
                )
                .unwrap();
                for (r, row) in rows.as_array().unwrap().iter().enumerate() {
                    for (c, x) in row.as_array().unwrap().iter().enumerate() {
                        let err = (jac.get(r, c) - x.as_f64().unwrap()).abs();
                        assert!(
                            err < TOL,
                            "{file} sample {s} jacobian {link} [{r}][{c}]: error {err}"
                        );
                    }
                }
                checked += 1;
            }
        }
        if sample.get("rnea").is_some() {
            checked += check_dynamics(model, &mut data, &q, sample, &format!("{file} sample {s}"));
        }
        if let Some(com) = sample.get("center_of_mass").and_then(Value::as_array) {
            let c = center_of_mass(model, &mut data, &q).unwrap();
            for (got, want) in c.0.iter().zip(com) {
                let err = (got - want.as_f64().unwrap()).abs();
                assert!(err < TOL, "{file} sample {s} center of mass: error {err}");
            }
        }
    }
    checked
}

/// Agreement to 1e-9, relative for values above 1.
#[track_caller]
fn close(got: f64, want: f64, what: &str) {
    let err = (got - want).abs() / want.abs().max(1.0);
    assert!(
        err < TOL,
        "{what}: got {got}, reference {want} (relative error {err:e})"
    );
}

fn check_dynamics(
    model: &kinetree::Model,
    data: &mut Data,
    q: &[f64],
    sample: &Value,
    what: &str,
) -> usize {
    use kinetree::dynamics;
    use kinetree_formats::json::v_from_json;
    let v = v_from_json(model, "v", &sample["v"]).unwrap();
    let a = v_from_json(model, "a", &sample["a"]).unwrap();
    let tau = v_from_json(model, "tau", &sample["tau"]).unwrap();
    let expect = |key: &str| v_from_json(model, key, &sample[key]).unwrap();
    let compare = |got: &[f64], key: &str| {
        for (k, (g, w)) in got.iter().zip(expect(key)).enumerate() {
            close(*g, w, &format!("{what} {key}[{}]", model.v_labels()[k]));
        }
    };
    compare(
        dynamics::rnea(model, data, q, &v, &a, None).unwrap(),
        "rnea",
    );
    compare(
        dynamics::gravity_torque(model, data, q).unwrap(),
        "gravity_torque",
    );
    compare(
        dynamics::nonlinear_effects(model, data, q, &v).unwrap(),
        "nonlinear_effects",
    );
    compare(
        dynamics::aba(model, data, q, &v, &tau, None).unwrap(),
        "aba",
    );
    let m = dynamics::crba(model, data, q).unwrap().to_vec();
    let rows = sample["mass_matrix"].as_array().unwrap();
    assert_eq!(rows.len(), model.nv());
    for (r, row) in rows.iter().enumerate() {
        for (c, x) in row.as_array().unwrap().iter().enumerate() {
            close(
                m[r * model.nv() + c],
                x.as_f64().unwrap(),
                &format!("{what} mass_matrix[{r}][{c}]"),
            );
        }
    }
    let ke = dynamics::kinetic_energy(model, data, q, &v).unwrap();
    close(
        ke,
        sample["kinetic_energy"].as_f64().unwrap(),
        &format!("{what} kinetic_energy"),
    );
    6
}

/// Every reference of `root/reference` against `root/urdf`; the number of files.
fn check_folder(root: &std::path::Path) -> usize {
    let files = kinetree_testkit::files_ending(&root.join("reference"), ".json");
    let mut failures = Vec::new();
    for f in &files {
        match std::panic::catch_unwind(|| check_reference(root, f)) {
            Ok(n) => eprintln!("{f}: {n} poses and Jacobians match"),
            Err(e) => failures.push(format!(
                "{f}: {}",
                e.downcast_ref::<String>().cloned().unwrap_or_default()
            )),
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    files.len()
}

/// The repository's own models: every joint kind and quirk of URDF that
/// matters, with Pinocchio's values committed beside them.
#[test]
fn repository_references_match_pinocchio() {
    let n = check_folder(&kinetree_testkit::repository_data());
    assert_eq!(n, 4, "the repository's URDF references");
}

#[test]
fn every_reference_matches() {
    let Some(corpus) = common::corpus_dir() else {
        return;
    };
    assert!(
        check_folder(&corpus) >= 17,
        "expected the corpus's reference files"
    );
}

#[test]
fn every_urdf_loads() {
    let Some(corpus) = common::corpus_dir() else {
        return;
    };
    for e in std::fs::read_dir(corpus.join("urdf")).unwrap() {
        let path = e.unwrap().path();
        for floating_base in [false, true] {
            let loaded = parse_urdf(&common::read(&path), &UrdfOptions { floating_base })
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            assert!(loaded.model.nv() > 0, "{}", path.display());
        }
    }
}

/// Every corpus robot, passive from the middle of its limits with the file's
/// damping and friction, integrates at dt = 1 ms without gaining energy
/// (beyond RK4's truncation on undamped chains, 1e-3 of the energy's scale)
/// — except human.urdf: its 3-DOF joints are three hinges through massless
/// links whose middle limits sit at gimbal lock (±90°), where the mass
/// matrix turns singular; it gets there at t ≈ 0.44 s at any step, and that
/// is said as divergence.
#[test]
fn passive_corpus_robots_integrate_stably_at_one_millisecond() {
    use kinetree::dynamics::simulation::{Passive, Simulation, SimulationOptions};
    use kinetree::dynamics::DynamicsError;
    use kinetree::dynamics::{kinetic_energy, potential_energy};
    let Some(corpus) = common::corpus_dir() else {
        return;
    };
    let names = kinetree_testkit::files_ending(&corpus.join("urdf"), ".urdf");
    assert!(names.len() >= 14);
    for name in names {
        let loaded = parse_urdf(
            &common::read(&corpus.join("urdf").join(&name)),
            &UrdfOptions::default(),
        )
        .unwrap();
        let model = &loaded.model;
        let mut q0 = kinetree::model::configuration::neutral(model);
        for j in &model.joints()[1..] {
            let (lo, hi) = (model.lower()[j.idx_q], model.upper()[j.idx_q]);
            if j.nq == 1 && j.mimic.is_none() && lo.is_finite() && hi.is_finite() {
                q0[j.idx_q] = 0.5 * (lo + hi);
            }
        }
        kinetree::model::configuration::apply_mimic(model, &mut q0);
        let options = SimulationOptions {
            dt: 1e-3,
            ..Default::default()
        };
        let mut sim = Simulation::new(model, options, q0, vec![0.0; model.nv()]).unwrap();
        let mut energies = Vec::new();
        let mut outcome = Ok(());
        for k in 0..2000 {
            if let Err(e) = sim.step(&mut Passive) {
                outcome = Err(e);
                break;
            }
            if k % 10 == 0 {
                let (q, v) = (sim.q().to_vec(), sim.v().to_vec());
                let ke = kinetic_energy(model, sim.data(), &q, &v).unwrap();
                let pe = potential_energy(model, sim.data(), &q).unwrap();
                energies.push(ke + pe);
            }
        }
        if name == "human.urdf" {
            assert!(
                matches!(outcome, Err(DynamicsError::Diverged { t }) if t > 0.4),
                "{name}: {outcome:?}"
            );
            continue;
        }
        assert!(outcome.is_ok(), "{name}: {outcome:?}");
        let scale = energies.iter().fold(1e-9_f64, |m, e| m.max(e.abs()));
        let mut lowest = f64::INFINITY;
        for (k, &e) in energies.iter().enumerate() {
            lowest = lowest.min(e);
            assert!(
                e - lowest <= 1e-3 * scale,
                "{name}: energy rose by {} J (of {scale} J) by t = {} s",
                e - lowest,
                k as f64 * 0.01
            );
        }
    }
}
