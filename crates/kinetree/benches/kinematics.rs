//! Criterion benchmarks of the kinematic hot paths on the built-in models.
//! (`kinetree bench MODEL` times the same calls on any URDF, beside Pinocchio.)

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use kinetree::kinematics::{
    center_of_mass, compute_joint_jacobians, forward_kinematics, frame_jacobian,
    frames_forward_kinematics, Jacobian, Reference,
};
use kinetree::model::{builtin, configuration};
use kinetree::random::Rng;
use kinetree::Data;

fn kinematics(c: &mut Criterion) {
    for name in builtin::NAMES {
        let model = builtin::by_name(name).expect("built-in model");
        let mut rng = Rng::new(1);
        let qs: Vec<Vec<f64>> = (0..256)
            .map(|_| configuration::random(&model, &mut rng))
            .collect();
        let mut data = Data::new(&model);
        let ee = model.deepest_body_frame().expect("a body frame");
        let mut jac = Jacobian::zeros(model.nv());
        let mut group = c.benchmark_group(name);
        let mut i = 0;
        let mut next = || {
            i = (i + 1) % qs.len();
            black_box(&qs[i])
        };
        group.bench_function("fk_joints", |b| {
            b.iter(|| forward_kinematics(&model, &mut data, next()))
        });
        group.bench_function("fk_frames", |b| {
            b.iter(|| frames_forward_kinematics(&model, &mut data, next()))
        });
        group.bench_function("jacobian_all", |b| {
            b.iter(|| compute_joint_jacobians(&model, &mut data, next()))
        });
        group.bench_function("frame_jacobian", |b| {
            b.iter(|| {
                frame_jacobian(
                    &model,
                    &mut data,
                    next(),
                    ee,
                    Reference::LocalWorldAligned,
                    &mut jac,
                )
            })
        });
        group.bench_function("com", |b| {
            b.iter(|| center_of_mass(&model, &mut data, next()))
        });
        group.finish();
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).warm_up_time(std::time::Duration::from_millis(300)).measurement_time(std::time::Duration::from_secs(1));
    targets = kinematics
}
criterion_main!(benches);
