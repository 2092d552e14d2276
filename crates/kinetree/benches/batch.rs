//! Criterion benchmarks of the batch algorithms (`kinetree::batch`): 1024
//! configurations of the built-in 6-DOF arm and humanoid on one thread, on
//! the best SIMD path and on SSE2, and on every core.
//! (`kinetree bench MODEL --batch N` times the same on any model.)

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use kinetree::batch::{self, BatchOptions, SimdPath};
use kinetree::kinematics::Reference;
use kinetree::model::{builtin, configuration, Model};
use kinetree::random::Rng;
use kinetree::spatial::Pose;

/// Configurations per batch.
const N: usize = 1024;

/// Random configurations, velocities and torques/accelerations as rows.
fn inputs(model: &Model) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let mut rng = Rng::new(7);
    let mut qs = Vec::with_capacity(N * model.nq());
    let mut vs = Vec::with_capacity(N * model.nv());
    for _ in 0..N {
        qs.extend(configuration::random(model, &mut rng));
        vs.extend((0..model.nv()).map(|_| rng.uniform(-1.0, 1.0)));
    }
    let us = vs.iter().map(|x| 2.0 * x).collect();
    (qs, vs, us)
}

fn batch_algorithms(c: &mut Criterion) {
    for (name, model) in [("arm6", builtin::arm6()), ("humanoid", builtin::humanoid())] {
        let (nq, nv) = (model.nq(), model.nv());
        let (qs, vs, us) = inputs(&model);
        let frame = model.frames().len() - 1;
        let mut poses = vec![Pose::IDENTITY; N * model.frames().len()];
        let mut jac = vec![0.0; N * 6 * nv];
        let mut com = vec![kinetree::math::Vec3::ZERO; N];
        let mut tau = vec![0.0; N * nv];
        let mut mass = vec![0.0; N * nv * nv];
        let mut group = c.benchmark_group(format!("batch_{name}_nq{nq}"));
        group.throughput(Throughput::Elements(N as u64));
        let paths = [
            ("auto", BatchOptions::single_thread()),
            (
                "sse2",
                BatchOptions {
                    simd: SimdPath::Sse2,
                    ..BatchOptions::single_thread()
                },
            ),
            ("all_cores", BatchOptions::default()),
        ];
        for (path, o) in &paths {
            let id = |algorithm: &str| BenchmarkId::new(algorithm, path);
            group.bench_function(id("fk_frames"), |b| {
                b.iter(|| batch::frames_forward_kinematics(&model, black_box(&qs), &mut poses, o))
            });
            group.bench_function(id("frame_jacobian"), |b| {
                b.iter(|| {
                    let r = Reference::LocalWorldAligned;
                    batch::frame_jacobians(&model, black_box(&qs), frame, r, &mut jac, o)
                })
            });
            group.bench_function(id("com"), |b| {
                b.iter(|| batch::centers_of_mass(&model, black_box(&qs), &mut com, o))
            });
            group.bench_function(id("rnea"), |b| {
                b.iter(|| batch::rnea(&model, black_box(&qs), &vs, &us, &mut tau, o))
            });
            group.bench_function(id("aba"), |b| {
                b.iter(|| batch::aba(&model, black_box(&qs), &vs, &us, &mut tau, o))
            });
            group.bench_function(id("crba"), |b| {
                b.iter(|| batch::crba(&model, black_box(&qs), &mut mass, o))
            });
        }
        group.finish();
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = batch_algorithms
}
criterion_main!(benches);
