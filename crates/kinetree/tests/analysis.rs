//! Workspace and conditioning against the formulas that exist: the planar
//! two-link arm's annulus (and its ring under a joint limit), its reach, and
//! Yoshikawa's manipulability l1·l2·|sin θ2|.

#![allow(clippy::unwrap_used)]

use kinetree::analysis::{
    conditioning, find_singularities, sample_workspace, Rows, WorkspaceOptions,
};
use kinetree::math::Vec3;
use kinetree::model::{builtin, JointKind, JointSpec, ModelBuilder};
use kinetree::spatial::Pose;
use kinetree::{Data, Model};

fn two_link(l1: f64, l2: f64, elbow: (f64, f64)) -> Model {
    let pi = std::f64::consts::PI;
    ModelBuilder::new("two_link")
        .link("base")
        .link("upper")
        .link("fore")
        .link("tip")
        .joint_spec(
            JointSpec::new(
                "j1",
                JointKind::Revolute,
                "base",
                "upper",
                Pose::IDENTITY,
                Vec3::Z,
            )
            .with_limits(-pi, pi),
        )
        .joint_spec(
            JointSpec::new(
                "j2",
                JointKind::Revolute,
                "upper",
                "fore",
                Pose::from_translation(Vec3::new(l1, 0.0, 0.0)),
                Vec3::Z,
            )
            .with_limits(elbow.0, elbow.1),
        )
        .joint(
            "t",
            JointKind::Fixed,
            "fore",
            "tip",
            Pose::from_translation(Vec3::new(l2, 0.0, 0.0)),
            Vec3::Z,
        )
        .build()
        .unwrap()
}

#[test]
fn planar_two_link_area_and_reach_match_the_annulus() {
    let pi = std::f64::consts::PI;
    let (l1, l2) = (1.0, 0.6);
    let model = two_link(l1, l2, (-pi, pi));
    let tip = model.frame_id("tip").unwrap();
    let o = WorkspaceOptions {
        samples: 1_000_000,
        ..Default::default()
    };
    let map = sample_workspace(&model, tip, &o).unwrap();
    let planar = map.planar.as_ref().expect("a planar chain");
    let exact = pi * ((l1 + l2).powi(2) - (l1 - l2).powi(2));
    assert!(
        (planar.area - exact).abs() / exact < 0.01,
        "area {} vs {exact}",
        planar.area
    );
    assert!(
        (map.reach - (l1 + l2)).abs() / (l1 + l2) < 0.01,
        "reach {}",
        map.reach
    );
    assert!(planar.normal.z().abs() > 0.999);
    // Under a limit on the elbow, θ2 ∈ [0, π/2]: the ring between √(l1² + l2²) and l1 + l2.
    let limited = two_link(l1, l2, (0.0, pi / 2.0));
    let map = sample_workspace(&limited, tip, &o).unwrap();
    let exact = pi * ((l1 + l2).powi(2) - (l1 * l1 + l2 * l2));
    let area = map.planar.unwrap().area;
    assert!(
        (area - exact).abs() / exact < 0.01,
        "limited area {area} vs {exact}"
    );
}

#[test]
fn volume_converges_and_results_do_not_depend_on_threads() {
    let model = builtin::arm6();
    let tool = model.frame_id("tool0").unwrap();
    let volume = |samples, threads| {
        let o = WorkspaceOptions {
            samples,
            threads,
            voxel: Some(0.05),
            ..Default::default()
        };
        sample_workspace(&model, tool, &o).unwrap()
    };
    let (a, b, c) = (volume(10_000, 2), volume(100_000, 2), volume(1_000_000, 2));
    assert!(
        a.volume < b.volume && b.volume < c.volume,
        "{} {} {}",
        a.volume,
        b.volume,
        c.volume
    );
    assert!(
        (c.volume - b.volume) < (b.volume - a.volume),
        "the increments shrink"
    );
    assert!(c.planar.is_none());
    // The same seed gives the same map, on any number of threads.
    let one = volume(100_000, 1);
    assert_eq!(one.counts, b.counts);
    assert_eq!(one.dexterity, b.dexterity);
    assert_eq!(one.reach, b.reach);
    // Dexterity: voxels near the centre of the reach see more orientations than the rim.
    assert!(b.dexterity.iter().map(|(_, d)| *d).max().unwrap() > 10);
}

#[test]
fn manipulability_matches_yoshikawa_for_two_links() {
    let model = builtin::planar2();
    let tip = model.frame_id("tip").unwrap();
    let mut data = Data::new(&model);
    for t2 in [0.3_f64, 1.0, 2.0, -1.2] {
        let c = conditioning(&model, &mut data, &[0.4, t2], tip, Rows::PlanarXy).unwrap();
        assert!(
            (c.manipulability - t2.sin().abs()).abs() < 1e-12,
            "{t2}: {}",
            c.manipulability
        );
        assert!(c.condition_number >= 1.0);
    }
    // Stretched out: singular, losing the radial direction.
    let c = conditioning(&model, &mut data, &[0.0, 0.0], tip, Rows::PlanarXy).unwrap();
    assert!(c.manipulability < 1e-12 && c.condition_number > 1e10);
    assert!(
        c.weakest_direction[0].abs() > 0.999,
        "{:?}",
        c.weakest_direction
    );
}

#[test]
fn singular_configurations_of_the_arm_are_found() {
    let model = builtin::arm6();
    let tool = model.frame_id("tool0").unwrap();
    let found = find_singularities(&model, tool, 20_000, 5, 3, Rows::All).unwrap();
    assert_eq!(found.len(), 5);
    assert!(
        found[0].conditioning.min_singular_value < 5e-3,
        "{}",
        found[0].conditioning.min_singular_value
    );
    let n: f64 = found[0]
        .conditioning
        .weakest_direction
        .iter()
        .map(|x| x * x)
        .sum::<f64>()
        .sqrt();
    assert!((n - 1.0).abs() < 1e-9);
    assert!(found
        .windows(2)
        .all(|w| w[0].conditioning.min_singular_value <= w[1].conditioning.min_singular_value));
}

/// The volume estimate converges: run to a precision, it lies within 5 % of
/// a run with eight times the samples, and within its stated uncertainty;
/// a run cut short says it has not converged.
#[test]
fn the_volume_estimate_says_how_converged_it_is() {
    use kinetree::analysis::{estimate_volume, VolumeOptions};
    let model = builtin::arm6();
    let tool = model.frame_id("tool0").unwrap();
    let sampling = WorkspaceOptions {
        samples: 50_000,
        threads: 2,
        ..Default::default()
    };
    let adaptive = VolumeOptions {
        precision: 0.03,
        ..Default::default()
    };
    let (_, e) = estimate_volume(&model, tool, &sampling, &adaptive).unwrap();
    assert!(e.converged, "{e:?}");
    assert!(e.samples > sampling.samples, "doubled at least once: {e:?}");
    assert!(e.reached <= e.volume, "the unseen voxels only add: {e:?}");
    let fixed = VolumeOptions {
        adaptive: false,
        ..Default::default()
    };
    let more = WorkspaceOptions {
        samples: 8 * e.samples,
        ..sampling.clone()
    };
    let (_, reference) = estimate_volume(&model, tool, &more, &fixed).unwrap();
    let gap = (reference.volume - e.volume).abs();
    assert!(
        gap < 0.05 * reference.volume,
        "{} vs {}",
        e.volume,
        reference.volume
    );
    assert!(
        gap < e.uncertainty,
        "{gap} beyond the stated ± {}",
        e.uncertainty
    );
    // Too few samples, not allowed to double: not converged, and said.
    let few = WorkspaceOptions {
        samples: 2_000,
        ..sampling
    };
    let (_, rough) = estimate_volume(&model, tool, &few, &fixed).unwrap();
    assert!(!rough.converged && rough.samples == 2_000, "{rough:?}");
    assert!(rough.uncertainty > 0.05 * rough.volume, "{rough:?}");
}
