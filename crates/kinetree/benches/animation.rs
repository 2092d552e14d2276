//! Criterion benchmarks of animation playback: slerp, clip sampling, and
//! sampling followed by forward kinematics on the built-in humanoid.
//! (`kinetree bench FILE.bvh` times the same on any motion file.)

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use kinetree::animation::{Clip, Interpolation, Wrap};
use kinetree::kinematics::forward_kinematics;
use kinetree::math::slerp;
use kinetree::math::Quat;
use kinetree::model::{builtin, configuration};
use kinetree::random::Rng;
use kinetree::Data;

fn animation(c: &mut Criterion) {
    let mut rng = Rng::new(1);
    let a = rng.unit_quaternion();
    let b = a * Quat::exp(kinetree::math::Vec3::new(0.01, 0.02, -0.01));
    let mut u = 0.0;
    c.bench_function("slerp_near", |bch| {
        bch.iter(|| {
            u += 0.137;
            if u > 1.0 {
                u -= 1.0;
            }
            slerp(black_box(a), black_box(b), u)
        })
    });
    let model = builtin::humanoid();
    // A smooth motion: 2000 frames at 120 fps wandering around the neutral pose.
    let mut frames = Vec::new();
    let mut q = configuration::neutral(&model);
    let mut v = vec![0.0; model.nv()];
    let mut next = q.clone();
    for _ in 0..2000 {
        for x in v.iter_mut() {
            *x = rng.uniform(-0.02, 0.02);
        }
        configuration::integrate(&model, &q, &v, &mut next).expect("sizes");
        q.copy_from_slice(&next);
        frames.extend_from_slice(&q);
    }
    let clip = Clip::from_frames(&model, "bench", 0.0, 1.0 / 120.0, &frames).expect("clip");
    let mut data = Data::new(&model);
    let mut out = configuration::neutral(&model);
    let mut t = 0.0;
    let joints = model.njoints() - 1;
    let mut group = c.benchmark_group(format!("humanoid_{joints}_joints"));
    for (name, interp) in [
        ("sample_step", Interpolation::Step),
        ("sample_linear", Interpolation::Linear),
        ("sample_cubic", Interpolation::Cubic),
    ] {
        group.bench_function(name, |bch| {
            bch.iter(|| {
                t += 1.0 / 90.0;
                if t > clip.duration() {
                    t = 0.0;
                }
                clip.sample(&model, t, interp, Wrap::Clamp, &mut out)
            })
        });
    }
    group.bench_function("sample_linear_fk", |bch| {
        bch.iter(|| {
            t += 1.0 / 90.0;
            if t > clip.duration() {
                t = 0.0;
            }
            let _ = clip.sample(&model, t, Interpolation::Linear, Wrap::Clamp, &mut out);
            forward_kinematics(&model, &mut data, black_box(&out))
        })
    });
    group.finish();
}

criterion_group!(benches, animation);
criterion_main!(benches);
