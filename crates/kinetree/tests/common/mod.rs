//! Random models for the property tests; arms for the closed-form ones.
#![allow(dead_code, clippy::unwrap_used)]

pub mod arms;

use kinetree::math::{Mat3, Vec3};
use kinetree::model::{JointKind, JointSpec, MimicSpec, Model, ModelBuilder};
use kinetree::random::Rng;
use kinetree::spatial::{Inertia, Pose};

pub const KINDS: [JointKind; 7] = [
    JointKind::Revolute,
    JointKind::Continuous,
    JointKind::Prismatic,
    JointKind::Spherical,
    JointKind::Planar,
    JointKind::Floating,
    JointKind::Fixed,
];

pub fn random_vec(rng: &mut Rng, scale: f64) -> Vec3 {
    Vec3::new(
        rng.uniform(-scale, scale),
        rng.uniform(-scale, scale),
        rng.uniform(-scale, scale),
    )
}

/// A random tree of `n` joints over `n + 1` links, every kind present, axes
/// aligned or not, with masses; the last joint mimics a revolute one.
pub fn random_model(seed: u64, n: usize, floating_base: bool) -> Model {
    let mut rng = Rng::new(seed);
    let mut b = ModelBuilder::new("random");
    for l in 0..=n {
        let inertia = Inertia::new(
            rng.uniform(0.1, 2.0),
            random_vec(&mut rng, 0.2),
            Mat3::IDENTITY.scale(rng.uniform(0.01, 0.1)),
        );
        b = b.link_with_inertia(&format!("link{l}"), inertia);
    }
    let mut first_revolute = None;
    for j in 0..n {
        let parent = (rng.next_u64() as usize) % (j + 1);
        let kind = KINDS[if j < KINDS.len() {
            j
        } else {
            (rng.next_u64() as usize) % KINDS.len()
        }];
        let axis = match rng.next_u64() % 4 {
            0 => Vec3::X,
            1 => Vec3::Y,
            2 => Vec3::Z,
            _ => random_vec(&mut rng, 1.0),
        };
        let origin = Pose::from_xyz_rpy(random_vec(&mut rng, 0.5), random_vec(&mut rng, 3.0));
        let mut spec = JointSpec::new(
            &format!("joint{j}"),
            kind,
            &format!("link{parent}"),
            &format!("link{}", j + 1),
            origin,
            axis,
        );
        if kind == JointKind::Revolute {
            spec = spec.with_limits(-2.0, 2.5);
            first_revolute.get_or_insert(j);
        }
        if j == n - 1 {
            spec.kind = JointKind::Revolute;
            spec = spec.with_limits(-10.0, 10.0);
            spec.mimic = first_revolute.map(|r| MimicSpec {
                joint: format!("joint{r}"),
                multiplier: -1.5,
                offset: 0.2,
            });
        }
        b = b.joint_spec(spec);
    }
    if floating_base {
        b = b.floating_base();
    }
    b.build().expect("random model builds")
}
