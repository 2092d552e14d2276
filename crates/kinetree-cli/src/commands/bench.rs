//! `kinetree bench`: median nanoseconds per call, measured the way
//! ../shared/peers/pinocchio/bench.cpp measures, so the two can be compared
//! line by line: 1000 random configurations within limits, cycled; 9 rounds
//! of `iters` calls; the median round.

use std::hint::black_box;
use std::process::ExitCode;
use std::time::Instant;

use anyhow::anyhow;
use clap::{Arg, ArgMatches, Command};
use kinetree::dynamics::{aba, crba, rnea};
use kinetree::kinematics::{
    center_of_mass, compute_joint_jacobians, forward_kinematics, frame_jacobian,
    frames_forward_kinematics, Jacobian, Reference,
};
use kinetree::model::configuration;
use kinetree::random::Rng;
use kinetree::Data;

use crate::args::{floating_arg, model_arg};
use crate::source;
use crate::source::model_spec;

fn median_ns(iters: usize, mut f: impl FnMut(usize)) -> f64 {
    if iters == 0 {
        return 0.0;
    }
    let mut rounds = Vec::with_capacity(9);
    for _ in 0..9 {
        let t0 = Instant::now();
        for i in 0..iters {
            f(i);
        }
        rounds.push(t0.elapsed().as_nanos() as f64 / iters as f64);
    }
    rounds.sort_by(f64::total_cmp);
    rounds[4]
}

/// The `bench` subcommand and its arguments.
pub fn command() -> Command {
    Command::new("bench")
        .about("Median time per call (ns) of each algorithm over 1000 random configurations")
        .arg(model_arg())
        .arg(floating_arg())
        .arg(
            Arg::new("iters")
                .long("iters")
                .value_name("N")
                .default_value("20000")
                .value_parser(clap::value_parser!(u32).range(1..))
                .help("calls per timing round (9 rounds)"),
        )
        .arg(
            Arg::new("batch")
                .long("batch")
                .value_name("N")
                .value_parser(clap::value_parser!(u32).range(1..))
                .help("also time the batch algorithms on N configurations per call (ns per configuration)"),
        )
        .arg(
            Arg::new("threads")
                .long("threads")
                .value_name("T")
                .requires("batch")
                .default_value("1")
                .value_parser(clap::value_parser!(u32).range(1..))
                .help("threads for the batch algorithms"),
        )
        .arg(
            Arg::new("only")
                .long("only")
                .value_name("NAME")
                .value_parser([
                    "fk_joints",
                    "fk_frames",
                    "jacobian_all",
                    "frame_jacobian",
                    "rnea",
                    "aba",
                    "crba",
                    "com",
                ])
                .help("time only this algorithm"),
        )
}

pub fn run(m: &ArgMatches) -> anyhow::Result<ExitCode> {
    if model_spec(m).to_ascii_lowercase().ends_with(".bvh") {
        return run_bvh(m);
    }
    if crate::source::is_gltf(model_spec(m)) {
        return super::gltf::run_bench(model_spec(m));
    }
    let src = source::load(model_spec(m), m.get_flag("floating-base"))?;
    let model = &src.model;
    let iters = *m.get_one::<u32>("iters").unwrap_or(&20000) as usize;
    let only = m.get_one::<String>("only").cloned();
    // Zero calls (and no line) for the algorithms left out by --only.
    let iters_for = |name: &str| {
        if only.as_deref().is_none_or(|o| o == name) {
            iters
        } else {
            0
        }
    };
    let mut rng = Rng::new(42);
    const N: usize = 1000;
    let qs: Vec<Vec<f64>> = (0..N)
        .map(|_| configuration::random(model, &mut rng))
        .collect();
    let mut random_v = || -> Vec<Vec<f64>> {
        (0..N)
            .map(|_| (0..model.nv()).map(|_| rng.uniform(-1.0, 1.0)).collect())
            .collect()
    };
    let (vs, accs, taus) = (random_v(), random_v(), random_v());
    let ee = model
        .deepest_body_frame()
        .ok_or_else(|| anyhow!("{}: the model has no link", src.label))?;
    let mut data = Data::new(model);
    let mut jac = Jacobian::zeros(model.nv());
    outln!(
        "model {} nq={} nv={} frames={} ee={} depth={} iters={iters}",
        src.label,
        model.nq(),
        model.nv(),
        model.frames().len(),
        model.frames()[ee].name,
        model.frame_depth(ee)
    )?;
    // Sizes were checked when the configurations were drawn; errors cannot occur.
    let t = median_ns(iters_for("fk_joints"), |i| {
        let _ = forward_kinematics(model, &mut data, black_box(&qs[i % N]));
    });
    let show = |name: &str, t: f64| -> std::io::Result<()> {
        if only.as_deref().is_none_or(|o| o == name) {
            outln!("{name} {t:.1}")?;
        }
        Ok(())
    };
    show("fk_joints", t)?;
    let t = median_ns(iters_for("fk_frames"), |i| {
        let _ = frames_forward_kinematics(model, &mut data, black_box(&qs[i % N]));
    });
    show("fk_frames", t)?;
    let t = median_ns(iters_for("jacobian_all"), |i| {
        let _ = compute_joint_jacobians(model, &mut data, black_box(&qs[i % N]));
    });
    show("jacobian_all", t)?;
    let t = median_ns(iters_for("frame_jacobian"), |i| {
        let _ = frame_jacobian(
            model,
            &mut data,
            black_box(&qs[i % N]),
            ee,
            Reference::LocalWorldAligned,
            &mut jac,
        );
    });
    show("frame_jacobian", t)?;
    let t = median_ns(iters_for("rnea"), |i| {
        let k = i % N;
        let _ = rnea(model, &mut data, black_box(&qs[k]), &vs[k], &accs[k], None);
    });
    show("rnea", t)?;
    let mut singular = false;
    let t = median_ns(iters_for("aba"), |i| {
        let k = i % N;
        singular |= aba(model, &mut data, black_box(&qs[k]), &vs[k], &taus[k], None).is_err();
    });
    if singular {
        outln!("aba singular")?;
    } else {
        show("aba", t)?;
    }
    let t = median_ns(iters_for("crba"), |i| {
        let _ = crba(model, &mut data, black_box(&qs[i % N]));
    });
    show("crba", t)?;
    let t = median_ns(iters_for("com"), |i| {
        let _ = black_box(center_of_mass(model, &mut data, black_box(&qs[i % N])));
    });
    show("com", t)?;
    black_box(&data);
    if let Some(&n) = m.get_one::<u32>("batch") {
        let threads = *m.get_one::<u32>("threads").unwrap_or(&1) as usize;
        let batch = BatchInputs::cycled(&qs, &vs, &taus, n as usize);
        run_batches(model, &batch, ee, iters, threads)?;
    }
    Ok(ExitCode::SUCCESS)
}

/// `n` configurations (with velocities and torques) as the batch functions take them: rows.
struct BatchInputs {
    n: usize,
    qs: Vec<f64>,
    vs: Vec<f64>,
    taus: Vec<f64>,
}

impl BatchInputs {
    fn cycled(qs: &[Vec<f64>], vs: &[Vec<f64>], taus: &[Vec<f64>], n: usize) -> BatchInputs {
        let rows = |x: &[Vec<f64>]| (0..n).flat_map(|i| x[i % x.len()].clone()).collect();
        BatchInputs {
            n,
            qs: rows(qs),
            vs: rows(vs),
            taus: rows(taus),
        }
    }
}

/// The `batch_*` lines: median nanoseconds per configuration, batches of
/// `batch.n` on `threads` threads, about `iters` configurations a round.
fn run_batches(
    model: &kinetree::Model,
    batch: &BatchInputs,
    ee: usize,
    iters: usize,
    threads: usize,
) -> anyhow::Result<()> {
    use kinetree::batch::{self, BatchOptions};
    let options = BatchOptions {
        threads,
        min_per_thread: 1,
        ..BatchOptions::default()
    };
    let (n, nv) = (batch.n, model.nv());
    let calls = iters.div_ceil(n).max(1);
    let per_configuration = |f: &mut dyn FnMut()| median_ns(calls, |_| f()) / n as f64;
    let mut poses = vec![kinetree::spatial::Pose::IDENTITY; n * model.frames().len()];
    let mut jacobians = vec![0.0; n * 6 * nv];
    let mut coms = vec![kinetree::math::Vec3::ZERO; n];
    let mut out = vec![0.0; n * nv];
    let mut mass = vec![0.0; n * nv * nv];
    let (qs, vs, taus) = (&batch.qs, &batch.vs, &batch.taus);
    // Sizes are the model's by construction; a singular ABA is said instead of a time.
    let lines: [(&str, f64); 6] = [
        (
            "batch_fk_frames",
            per_configuration(&mut || {
                let _ =
                    batch::frames_forward_kinematics(model, black_box(qs), &mut poses, &options);
            }),
        ),
        (
            "batch_frame_jacobian",
            per_configuration(&mut || {
                let _ = batch::frame_jacobians(
                    model,
                    black_box(qs),
                    ee,
                    Reference::LocalWorldAligned,
                    &mut jacobians,
                    &options,
                );
            }),
        ),
        (
            "batch_com",
            per_configuration(&mut || {
                let _ = batch::centers_of_mass(model, black_box(qs), &mut coms, &options);
            }),
        ),
        (
            "batch_rnea",
            per_configuration(&mut || {
                let _ = batch::rnea(model, black_box(qs), vs, taus, &mut out, &options);
            }),
        ),
        ("batch_aba", {
            if batch::aba(model, qs, vs, taus, &mut out, &options).is_err() {
                f64::NAN
            } else {
                per_configuration(&mut || {
                    let _ = batch::aba(model, black_box(qs), vs, taus, &mut out, &options);
                })
            }
        }),
        (
            "batch_crba",
            per_configuration(&mut || {
                let _ = batch::crba(model, black_box(qs), &mut mass, &options);
            }),
        ),
    ];
    outln!("batch n={n} threads={threads}")?;
    for (name, ns) in lines {
        if ns.is_nan() {
            outln!("{name} singular")?;
        } else {
            outln!("{name} {ns:.1}")?;
        }
    }
    // The work each configuration takes, for GFLOP/s (flops / ns).
    if let Ok(c) = batch::flop_counts(model, ee) {
        outln!(
            "batch flops per configuration: fk_frames={} frame_jacobian={} com={} rnea={} aba={} crba={}",
            c.fk_frames,
            c.frame_jacobian,
            c.com,
            c.rnea,
            c.aba,
            c.crba
        )?;
    }
    black_box((&poses, &jacobians, &coms, &out, &mass));
    Ok(())
}

/// `kinetree bench FILE.bvh`: parse throughput (MB/s), and sampling + FK
/// throughput (BVH joints placed per second, one core) at random times with
/// linear interpolation and at exact frames.
fn run_bvh(m: &ArgMatches) -> anyhow::Result<ExitCode> {
    use kinetree::animation::{Interpolation, Wrap};
    let path = model_spec(m);
    let text = source::read_text(path)?;
    let rounds = 9;
    let mut parse = Vec::with_capacity(rounds);
    let mut bvh = None;
    for _ in 0..rounds {
        let t0 = Instant::now();
        let loaded = kinetree_formats::bvh::parse_bvh(black_box(&text))
            .map_err(|e| anyhow!("{path}: {e}"))?;
        parse.push(t0.elapsed().as_secs_f64());
        bvh = Some(loaded.bvh);
    }
    parse.sort_by(f64::total_cmp);
    let bvh = bvh.ok_or_else(|| anyhow!("no rounds"))?;
    let mb = text.len() as f64 / 1e6;
    outln!(
        "parse {:.1} MB/s ({:.3} MB in {:.2} ms, median of {rounds})",
        mb / parse[rounds / 2],
        mb,
        parse[rounds / 2] * 1e3
    )?;
    let skel = bvh.skeleton(1.0).map_err(|e| anyhow!("{path}: {e}"))?;
    let clip = bvh.clip(&skel).map_err(|e| anyhow!("{path}: {e}"))?;
    let model = &skel.model;
    let mut data = Data::new(model);
    let mut q = vec![0.0; model.nq()];
    let iters = *m.get_one::<u32>("iters").unwrap_or(&20000) as usize;
    let mut rng = Rng::new(3);
    // Playback: times advancing at 90 Hz (between the file's frames), wrapping at the end.
    let playback: Vec<f64> = (0..100_000)
        .map(|i| (i as f64 / 90.0) % clip.duration().max(1e-9))
        .collect();
    let times: Vec<f64> = (0..1000)
        .map(|_| rng.uniform(0.0, clip.duration()))
        .collect();
    let frames: Vec<f64> = (0..1000)
        .map(|i| (i % bvh.frame_count.max(1)) as f64 * bvh.frame_time)
        .collect();
    let joints = bvh.joints.len() as f64;
    for (label, ts, interp) in [
        (
            "sample+fk playback linear",
            &playback,
            Interpolation::Linear,
        ),
        (
            "sample+fk random-time linear",
            &times,
            Interpolation::Linear,
        ),
        ("sample+fk frames", &frames, Interpolation::Step),
    ] {
        let ns = median_ns(iters, |i| {
            let _ = clip.sample(model, ts[i % ts.len()], interp, Wrap::Clamp, &mut q);
            let _ = forward_kinematics(model, &mut data, black_box(&q));
            black_box(&data.world_from_joint);
        });
        outln!(
            "{label} {:.1} M joints/s ({:.0} ns per pose of {} joints)",
            joints / ns * 1e3,
            ns,
            bvh.joints.len()
        )?;
    }
    let sample_ns = median_ns(iters, |i| {
        let _ = clip.sample(
            model,
            times[i % times.len()],
            Interpolation::Linear,
            Wrap::Clamp,
            &mut q,
        );
        black_box(&q);
    });
    let fk_ns = median_ns(iters, |_| {
        let _ = forward_kinematics(model, &mut data, black_box(&q));
        black_box(&data.world_from_joint);
    });
    outln!("of which: sample linear {sample_ns:.0} ns, fk {fk_ns:.0} ns")?;
    Ok(ExitCode::SUCCESS)
}
