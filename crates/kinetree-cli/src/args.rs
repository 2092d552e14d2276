//! Argument helpers shared by the commands: the arguments several commands
//! declare, whether a flag was given, numbers checked, and the refusal of
//! flags that would do nothing in the mode a command runs in.

use anyhow::{anyhow, bail};
use clap::parser::ValueSource;
use clap::{Arg, ArgAction, ArgMatches, Command};

/// Whether `name` was given on the command line (not merely defaulted).
pub fn given(m: &ArgMatches, name: &str) -> bool {
    m.try_get_raw(name).ok().flatten().is_some()
        && m.value_source(name) == Some(ValueSource::CommandLine)
}

/// An error naming the first of `flags` given on the command line, with
/// `why` (what the flag needs), so that no flag is silently ignored.
pub fn refuse(m: &ArgMatches, flags: &[&str], why: &str) -> anyhow::Result<()> {
    if let Some(flag) = flags.iter().find(|f| given(m, f)) {
        bail!("--{flag} does nothing here: {why}");
    }
    Ok(())
}

/// A required positive, finite number flag.
pub fn positive(m: &ArgMatches, name: &str) -> anyhow::Result<f64> {
    let x = *m
        .get_one::<f64>(name)
        .ok_or_else(|| anyhow!("--{name} is required"))?;
    if !(x.is_finite() && x > 0.0) {
        bail!("--{name} must be a positive number, got {x}");
    }
    Ok(x)
}

/// What a MODEL argument may be, said once for every command.
pub const MODEL_HELP: &str = "a model file: URDF (.urdf), MuJoCo MJCF (.xml), BVH (.bvh), glTF (.gltf, .glb); or builtin:NAME (planar2, arm6, humanoid, chain10, chain10_ball)";

pub fn model_arg() -> Arg {
    Arg::new("model")
        .value_name("MODEL")
        .required(true)
        .help(MODEL_HELP)
}

pub fn floating_arg() -> Arg {
    Arg::new("floating-base")
        .long("floating-base")
        .action(ArgAction::SetTrue)
        .help("put a 6-DOF floating joint named root_joint at the root")
}

pub fn inputs(cmd: Command) -> Command {
    cmd.arg(Arg::new("q").long("q").value_name("JSON").help(
        "joint values keyed by joint name, e.g. '{\"joint1\": 0.5}'; omitted joints are neutral; values outside the limits are a warning",
    ))
    .arg(batch_arg("one JSON object per line with \"q\" (and an \"id\", echoed back); - for stdin").conflicts_with("q"))
}

pub fn batch_arg(help: &'static str) -> Arg {
    Arg::new("batch")
        .long("batch")
        .value_name("FILE.jsonl")
        .help(help)
}

pub fn ik_options(cmd: Command) -> Command {
    // The library's defaults, stated once there.
    let d = kinetree::ik::IkOptions::default();
    cmd.arg(
        Arg::new("solver")
            .long("solver")
            .value_name("NAME")
            .help("auto, closed-form, transpose, pinv, dls, adaptive-dls, sdls, lm, ccd, fabrik (default auto: the closed form where the chain has one, else lm; ccd and fabrik place positions only)"),
    )
    .arg(
        Arg::new("tolerance")
            .long("tolerance")
            .value_name("TOL")
            .default_value(format!("{:e}", d.tolerance))
            .value_parser(clap::value_parser!(f64))
            .help("position (m) and rotation (rad) error norms to reach"),
    )
    .arg(
        Arg::new("max-time-ms")
            .long("max-time-ms")
            .value_name("MS")
            .default_value((d.max_time.as_secs_f64() * 1e3).to_string())
            .value_parser(clap::value_parser!(f64))
            .help("time budget per solve, restarts included"),
    )
    .arg(
        Arg::new("max-iterations")
            .long("max-iterations")
            .value_name("N")
            .default_value(d.max_iterations.to_string())
            .value_parser(clap::value_parser!(usize))
            .help("iterations of one attempt before a restart (more while it is still closing in)"),
    )
    .arg(
        Arg::new("max-restarts")
            .long("max-restarts")
            .value_name("N")
            .value_parser(clap::value_parser!(usize))
            .help("attempts after the first (default: as many as the time budget allows); with a large --max-time-ms, a budget that does not depend on the clock"),
    )
    .arg(
        Arg::new("max-step")
            .long("max-step")
            .value_name("RAD")
            .default_value(d.max_step.to_string())
            .value_parser(clap::value_parser!(f64))
            .help("largest change of one joint in one iteration"),
    )
    .arg(
        Arg::new("random-seed")
            .long("random-seed")
            .value_name("N")
            .default_value(d.seed.to_string())
            .value_parser(clap::value_parser!(u64))
            .help("seed of the random restarts"),
    )
}

/// `0,5,10-12` → [0, 5, 10, 11, 12].
pub fn parse_frames(s: &str) -> anyhow::Result<Vec<usize>> {
    let mut out = Vec::new();
    for part in s.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        let bad = || anyhow!("--frames: `{part}` is not a frame number or a range a-b");
        if let Some((a, b)) = part.split_once('-') {
            let (a, b): (usize, usize) = (
                a.trim().parse().map_err(|_| bad())?,
                b.trim().parse().map_err(|_| bad())?,
            );
            if b < a || b - a > 1_000_000 {
                return Err(bad());
            }
            out.extend(a..=b);
        } else {
            out.push(part.parse().map_err(|_| bad())?);
        }
    }
    Ok(out)
}

/// `0.5,1.25` → [0.5, 1.25]: finite times in seconds.
pub fn parse_times(s: &str) -> anyhow::Result<Vec<f64>> {
    s.split(',')
        .map(str::trim)
        .filter(|p| !p.is_empty())
        .map(|p| match p.parse::<f64>() {
            Ok(t) if t.is_finite() => Ok(t),
            _ => Err(anyhow!("--times: `{p}` is not a finite time in seconds")),
        })
        .collect()
}
