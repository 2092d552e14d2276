//! Criterion benchmarks of the contact simulation: one step of the built-in
//! humanoid on a floating base, capsules along its bones, lying on the
//! ground after a drop (contacts with the floor and between links; joints
//! damped 0.05 N·m·s/rad), and a
//! box resting on the floor. (`kinetree simulate humanoid.xml …` times
//! MuJoCo's own humanoid beside `mj_step`.)

use criterion::{criterion_group, criterion_main, Criterion};
use kinetree::collision::{bone_capsules, Collider, Geometry, Obstacle, Shape};
use kinetree::dynamics::simulation::{ContactOptions, Passive, Simulation, SimulationOptions};
use kinetree::math::Vec3;
use kinetree::model::{builtin, configuration, ModelBuilder};
use kinetree::spatial::Pose;

fn contact(c: &mut Criterion) {
    let mut model = builtin::builder("humanoid")
        .expect("built-in model")
        .floating_base()
        .build()
        .expect("valid");
    // As `kinetree simulate` does for models without joint damping.
    for j in 2..model.njoints() {
        model
            .set_damping_friction(j, 0.05, 0.0)
            .expect("valid damping");
    }
    let geometry = bone_capsules(&model, 0.15).expect("capsules");
    let mut q = configuration::neutral(&model);
    q[2] += 1.2;
    let mut group = c.benchmark_group("contact");
    for dt in [1e-3, 5e-3] {
        let options = ContactOptions {
            self_collision: true,
            ..Default::default()
        };
        let mut sim = Simulation::new(
            &model,
            SimulationOptions::semi_implicit_euler(dt),
            q.clone(),
            vec![0.0; model.nv()],
        )
        .and_then(|s| s.with_contacts(geometry.clone(), vec![Obstacle::GROUND], options))
        .expect("valid set-up");
        sim.drop_overlapping_pairs().expect("sizes");
        for _ in 0..(3.0 / dt) as usize {
            sim.step(&mut Passive).expect("stable");
        }
        group.bench_function(format!("humanoid_lying_step_dt{}ms", dt * 1e3), |b| {
            b.iter(|| sim.step(&mut Passive).expect("stable"))
        });
    }
    let cube = Shape::Box {
        half_extents: Vec3::new(0.1, 0.1, 0.1),
    };
    let body = ModelBuilder::new("box")
        .link_with_inertia("box", cube.inertia(1000.0))
        .floating_base()
        .build()
        .expect("valid");
    let geometry = Geometry {
        colliders: vec![Collider::new("box", 1, Pose::IDENTITY, cube)],
        excluded: vec![],
    };
    let mut sim = Simulation::new(
        &body,
        SimulationOptions::semi_implicit_euler(1e-3),
        vec![0.0, 0.0, 0.1, 0.0, 0.0, 0.0, 1.0],
        vec![0.0; 6],
    )
    .and_then(|s| s.with_contacts(geometry, vec![Obstacle::GROUND], ContactOptions::default()))
    .expect("valid set-up");
    group.bench_function("box_resting_step", |b| {
        b.iter(|| sim.step(&mut Passive).expect("stable"))
    });
    group.finish();
}

criterion_group!(benches, contact);
criterion_main!(benches);
