//! `kinetree ik` and `kinetree ik-bench` (the TRAC-IK protocol).

use std::io::{BufRead, Write};
use std::process::ExitCode;
use std::time::{Duration, Instant};

use anyhow::{anyhow, bail, Context};
use clap::{Arg, ArgAction, ArgMatches, Command};
use kinetree::ik::{default_seed, Goal, GoalKind, IkOptions, IkReport, IkSolver, Solver};
use kinetree::math::Mat3;
use kinetree::model::configuration;
use kinetree::spatial::Pose;
use kinetree::Model;
use kinetree_formats::input::PoseInput;
use kinetree_formats::json::{pose_from_json, pose_from_parts, q_from_json, q_to_json};
use kinetree_formats::{parse_urdf, UrdfOptions};
use serde_json::{json, Value};

use crate::args::{batch_arg, floating_arg, ik_options, model_arg};
use crate::batch::for_each_input;
use crate::source;
use crate::source::model_spec;

/// The character solvers, by name (position goals only).
#[derive(Clone, Copy, PartialEq)]
enum Character {
    Ccd,
    Fabrik,
}

fn character_solver(m: &ArgMatches) -> Option<Character> {
    match m.get_one::<String>("solver").map(String::as_str) {
        Some("ccd") => Some(Character::Ccd),
        Some("fabrik") => Some(Character::Fabrik),
        _ => None,
    }
}

fn options_from(m: &ArgMatches) -> anyhow::Result<IkOptions> {
    let solver = m
        .get_one::<String>("solver")
        .filter(|s| !matches!(s.as_str(), "ccd" | "fabrik"))
        .map(|s| {
            Solver::from_name(s).ok_or_else(|| {
                anyhow!(
                    "unknown solver `{s}`; expected one of {}",
                    Solver::NAMES.join(", ")
                )
            })
        })
        .transpose()?
        .unwrap_or(Solver::Auto);
    let tolerance = *m.get_one::<f64>("tolerance").unwrap_or(&1e-5);
    let ms = *m.get_one::<f64>("max-time-ms").unwrap_or(&5.0);
    if !(tolerance.is_finite() && tolerance > 0.0) {
        bail!("--tolerance must be a positive number, got {tolerance}");
    }
    if !(ms.is_finite() && ms > 0.0 && ms < 3.6e6) {
        bail!("--max-time-ms must be a positive number of milliseconds, got {ms}");
    }
    Ok(IkOptions {
        solver,
        tolerance,
        max_time: Duration::from_secs_f64(ms / 1000.0),
        seed: *m.get_one::<u64>("random-seed").unwrap_or(&1),
        max_iterations: (*m.get_one::<usize>("max-iterations").unwrap_or(&6)).max(1),
        max_step: m
            .get_one::<f64>("max-step")
            .copied()
            .filter(|s| s.is_finite() && *s > 0.0)
            .unwrap_or(1.0),
        max_restarts: m
            .get_one::<usize>("max-restarts")
            .copied()
            .unwrap_or(usize::MAX),
        ..Default::default()
    })
}

fn report_json(model: &Model, r: &IkReport) -> Value {
    let mut v = json!({
        "converged": r.converged,
        "status": r.status.name(),
        "q": q_to_json(model, &r.q),
        "position_error": r.position_error,
        "rotation_error": r.rotation_error,
        "iterations": r.iterations,
        "restarts": r.restarts,
        "time_us": r.time.as_secs_f64() * 1e6,
    });
    if let kinetree::ik::IkStatus::InvalidInput(msg) = &r.status {
        v["message"] = json!(msg.to_string());
    }
    if let Some((p, a)) = r.secondary_errors {
        v["secondary_position_error"] = json!(p);
        v["secondary_rotation_error"] = json!(a);
    }
    v
}

/// The answer of `ik --all-solutions`: the solutions (the joints outside the
/// chain at the seed's values, or neutral), the family, the singularities.
fn all_solutions_json(
    model: &Model,
    arm: &kinetree::ik::closed_form::ArmChain,
    out: &kinetree::ik::closed_form::ArmSolutions,
    seed: Option<&[f64]>,
    time: Duration,
) -> Value {
    let base_q = seed.map_or_else(|| configuration::neutral(model), <[f64]>::to_vec);
    let solution = |s: &kinetree::ik::closed_form::ArmSolution| {
        let mut q = base_q.clone();
        arm.set_q(s, &mut q);
        configuration::apply_mimic(model, &mut q);
        json!({
            "q": q_to_json(model, &q),
            "position_error": s.position_error,
            "rotation_error": s.rotation_error,
        })
    };
    let mut v = json!({
        "solutions": out.solutions.iter().map(solution).collect::<Vec<_>>(),
        "family": arm.family().name(),
        "singular": out.singular.any(),
        "singularities": out.singular.names(),
        "continuum": out.singular.continuum,
        "reachable": out.reachable,
        "outside_limits": out.outside_limits,
        "time_us": time.as_secs_f64() * 1e6,
    });
    if let Some(c) = &out.closest {
        v["closest"] = solution(c);
    }
    v
}

/// The `ik` subcommand and its arguments.
pub fn ik_command() -> Command {
    ik_options(
    Command::new("ik")
        .about("Inverse kinematics: joint values that put a frame at a target pose (JSON)")
        .arg(model_arg())
        .arg(floating_arg())
        .arg(Arg::new("frame").long("frame").value_name("LINK").required(true).help("the link (or frame) to place"))
        .arg(Arg::new("target").long("target").value_name("POSE").help("{\"translation\": [x, y, z], \"rotation\": [[…], […], […]]}; batch lines may give their own"))
        .arg(Arg::new("base").long("base").value_name("LINK").help("solve the chain base→frame only; targets are in the base link's frame"))
        .arg(Arg::new("position-only").long("position-only").action(ArgAction::SetTrue).help("only the position counts"))
        .arg(Arg::new("seed").long("seed").value_name("Q").help("starting joint values (default: the middle of the limits)"))
        .arg(Arg::new("secondary").long("secondary").value_name("LINK").help("a second link to place, in the null space of the first goal (numerical solvers)"))
        .arg(Arg::new("secondary-target").long("secondary-target").value_name("POSE").requires("secondary").help("its target, in the same frame as --target (position only without \"rotation\"); batch lines may give \"secondary_target\""))
        .arg(Arg::new("all-solutions").long("all-solutions").action(ArgAction::SetTrue).help("every solution in closed form (6-axis arms whose axes allow it, 7-axis with one joint swept): {\"solutions\": [{\"q\", \"position_error\", \"rotation_error\"}], \"family\", \"singular\", \"time_us\"}, nearest the seed first when one is given"))
        .arg(Arg::new("all-turns").long("all-turns").action(ArgAction::SetTrue).requires("all-solutions").help("with --all-solutions: every copy ±2π of joints whose range exceeds a turn, not just the one nearest the seed"))
        .arg(Arg::new("free-samples").long("free-samples").value_name("N").value_parser(clap::value_parser!(usize)).requires("all-solutions").help("with --all-solutions on a 7-axis arm: values of the free joint swept over its range (default 32)"))
        .arg(batch_arg("one JSON object per line: {\"id\", \"target\", \"seed\", \"secondary_target\"}, each optional beside the flags; - for stdin")),
)
}

pub fn run_ik(m: &ArgMatches) -> anyhow::Result<ExitCode> {
    let src = source::load(model_spec(m), m.get_flag("floating-base"))?;
    src.print_warnings();
    let model = &src.model;
    let frame = source::frame_named(
        model,
        &src.label,
        m.get_one::<String>("frame")
            .map(String::as_str)
            .unwrap_or(""),
    )?;
    let base = m
        .get_one::<String>("base")
        .map(|b| source::frame_named(model, &src.label, b))
        .transpose()?;
    let character = character_solver(m);
    let kind = if m.get_flag("position-only") || character.is_some() {
        GoalKind::Position
    } else {
        GoalKind::Pose
    };
    let options = options_from(m)?;
    let character_options = kinetree::ik::ccd::CharacterOptions {
        tolerance: options.tolerance,
        base,
        max_iterations: 200,
        ..Default::default()
    };
    let mut data = kinetree::Data::new(model);
    // Flags are read (and their errors named) before any line is.
    let default_target = crate::batch::json_flag(m, "target")?
        .map(|t| target_from_json(&t, kind).map_err(|e| anyhow!("--{e}")))
        .transpose()?;
    let default_seed_q = match crate::batch::json_flag(m, "seed")? {
        Some(v) => seed_within_limits(model, &v).map_err(|e| anyhow!("--seed: {e}"))?,
        None => default_seed(model),
    };
    if m.get_one::<String>("batch").is_none() && default_target.is_none() {
        bail!("give --target POSE (or --batch FILE.jsonl)");
    }
    let secondary = m
        .get_one::<String>("secondary")
        .map(|s| source::frame_named(model, &src.label, s))
        .transpose()?;
    let default_secondary_target = crate::batch::json_flag(m, "secondary-target")?
        .map(|t| secondary_target(&t).map_err(|e| anyhow!("--secondary-{e}")))
        .transpose()?;
    if secondary.is_some() && character.is_some() {
        bail!("--secondary needs a numerical solver (not ccd or fabrik)");
    }
    if m.get_flag("all-solutions") {
        if character.is_some() || kind != GoalKind::Pose || secondary.is_some() {
            bail!("--all-solutions solves one pose goal in closed form (not with --position-only, --secondary, ccd or fabrik)");
        }
        let arm = kinetree::ik::closed_form::ArmChain::new(model, base, frame)
            .map_err(|e| anyhow!("--all-solutions: {e}"))?;
        let options = kinetree::ik::closed_form::ArmOptions {
            all_turns: m.get_flag("all-turns"),
            free_samples: m
                .get_one::<usize>("free-samples")
                .copied()
                .unwrap_or(32)
                .max(1),
            ..Default::default()
        };
        let flag_seed = crate::batch::json_flag(m, "seed")?.is_some();
        let mut out = kinetree::ik::closed_form::ArmSolutions::default();
        return for_each_input(m, IkLine::default(), None, |input: IkLine| {
            let target = match &input.target {
                Some(t) => target_from_json(t, kind)?,
                None => default_target.ok_or("no \"target\"")?,
            };
            if input.secondary_target.is_some() {
                return Err(
                    "\"secondary_target\" needs --secondary LINK (not --all-solutions)".into(),
                );
            }
            let seed = match &input.seed {
                Some(s) if !s.is_null() => {
                    Some(seed_within_limits(model, s).map_err(|e| format!("seed: {e}"))?)
                }
                _ => flag_seed.then(|| default_seed_q.clone()),
            };
            let t0 = Instant::now();
            arm.solve(&target, seed.as_deref(), &options, &mut out);
            let dt = t0.elapsed();
            Ok(all_solutions_json(model, &arm, &out, seed.as_deref(), dt))
        });
    }
    let mut solver = IkSolver::new(model);
    solver.set_base(base);
    for_each_input(m, IkLine::default(), None, |input: IkLine| {
        let target = match &input.target {
            Some(t) => target_from_json(t, kind)?,
            None => default_target.ok_or("no \"target\"")?,
        };
        let seed = match &input.seed {
            Some(s) if !s.is_null() => {
                seed_within_limits(model, s).map_err(|e| format!("seed: {e}"))?
            }
            _ => default_seed_q.clone(),
        };
        let world_from_base = solver.world_from_base(&seed);
        let goal = Goal::new(frame, world_from_base.compose(&target), kind);
        let mut second = Vec::new();
        if let Some(frame2) = secondary {
            let (t, kind2) = match &input.secondary_target {
                Some(t) => secondary_target(t).map_err(|e| format!("secondary_{e}"))?,
                None => default_secondary_target
                    .ok_or("--secondary needs --secondary-target (or \"secondary_target\")")?,
            };
            second.push(Goal::new(frame2, world_from_base.compose(&t), kind2));
        } else if input.secondary_target.is_some() {
            return Err("\"secondary_target\" needs --secondary LINK".into());
        }
        let report = match character {
            Some(Character::Ccd) => {
                kinetree::ik::ccd::ccd(model, &mut data, &seed, &[goal], &character_options)
            }
            Some(Character::Fabrik) => {
                kinetree::ik::fabrik::fabrik(model, &mut data, &seed, &[goal], &character_options)
            }
            None => solver.solve_prioritized(&[goal], &second, &seed, &options),
        };
        if let kinetree::ik::IkStatus::InvalidInput(msg) = &report.status {
            return Err(msg.to_string());
        }
        Ok(report_json(model, &report))
    })
}

/// A batch line of `ik`: `{"id", "target", "seed", "secondary_target"}`.
#[derive(Debug, Default, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct IkLine {
    #[allow(dead_code)]
    id: Option<Value>,
    target: Option<Value>,
    seed: Option<Value>,
    secondary_target: Option<Value>,
}

/// A seed is where the solver starts: it must lie within the joint limits.
fn seed_within_limits(model: &Model, v: &Value) -> Result<Vec<f64>, String> {
    let q = q_from_json(model, v).map_err(|e| e.to_string())?;
    match kinetree_formats::json::outside_limits(model, &q).first() {
        Some(out) => Err(format!("{out}: a seed must lie within the limits")),
        None => Ok(q),
    }
}

/// A secondary target: a position, or a pose when it has a rotation.
fn secondary_target(v: &Value) -> Result<(Pose, GoalKind), String> {
    let kind = if v.get("rotation").is_none() {
        GoalKind::Position
    } else {
        GoalKind::Pose
    };
    Ok((target_from_json(v, kind)?, kind))
}

/// A target pose; for a position-only goal the rotation may be left out.
fn target_from_json(v: &Value, kind: GoalKind) -> Result<Pose, String> {
    let input: PoseInput =
        kinetree_formats::input::from_value(v).map_err(|e| format!("target: {e}"))?;
    let rotation = match input.rotation {
        Some(r) => r,
        None if kind == GoalKind::Position => Mat3::IDENTITY.0,
        None => return Err("target: missing field `rotation` (3 rows of 3 numbers; leave it out only with --position-only)".into()),
    };
    let pose = pose_from_parts(input.translation, rotation);
    if kind != GoalKind::Position {
        let r = pose.rotation;
        let rtr = r.transpose().mul_mat(&r);
        let det = r.col(0).dot(r.col(1).cross(r.col(2)));
        if rtr.max_abs_diff(&Mat3::IDENTITY) > ROTATION_TOLERANCE
            || (det - 1.0).abs() > ROTATION_TOLERANCE
        {
            return Err(
                "target: `rotation` is not a rotation matrix (orthonormal with determinant 1)"
                    .into(),
            );
        }
    }
    Ok(pose)
}

/// How far from orthonormal (entry by entry) a target's rotation may be.
const ROTATION_TOLERANCE: f64 = 1e-6;

/// The `ik-bench` subcommand and its arguments.
pub fn ik_bench_command() -> Command {
    ik_options(
        Command::new("ik-bench")
            .about("The TRAC-IK protocol on a corpus target file: success rate, mean and median µs")
            .arg(
                Arg::new("meta")
                    .value_name("META.json")
                    .required_unless_present("model")
                    .help("e.g. ../shared/corpus/ik/panda.meta.json"),
            )
            .arg(
                Arg::new("model")
                    .long("model")
                    .value_name("MODEL")
                    .help("instead of META.json: a model, with --base, --tip and --random N"),
            )
            .arg(Arg::new("base").long("base").value_name("LINK"))
            .arg(Arg::new("tip").long("tip").value_name("LINK"))
            .arg(
                Arg::new("position-only")
                    .long("position-only")
                    .action(ArgAction::SetTrue)
                    .help("only the tip's position counts"),
            )
            .arg(
                Arg::new("random")
                    .long("random")
                    .value_name("N")
                    .value_parser(clap::value_parser!(usize))
                    .help("number of random reachable targets"),
            )
            .arg(
                Arg::new("all-solutions")
                    .long("all-solutions")
                    .action(ArgAction::SetTrue)
                    .help("every solution in closed form per target: success when one passes the check; also the mean count and how often the target's own q is among them"),
            )
            .arg(
                Arg::new("free-samples")
                    .long("free-samples")
                    .value_name("N")
                    .value_parser(clap::value_parser!(usize))
                    .help("with --all-solutions on a 7-axis arm: values of the free joint swept (default 32)"),
            )
            .arg(
                Arg::new("limit")
                    .long("limit")
                    .value_name("N")
                    .value_parser(clap::value_parser!(usize))
                    .help("solve only the first N targets"),
            ),
    )
}

/// `kinetree ik-bench META.json` (the corpus's IK targets) or `kinetree
/// ik-bench --model MODEL --base LINK --tip LINK --random N` (targets from
/// random joint values within limits, seeded at the middle of the limits):
/// solved one at a time on one thread, each answer checked by FK (norms
/// ≤ 1e-5 m and rad, within limits). Failures count their full time.
pub fn run_ik_bench(m: &ArgMatches) -> anyhow::Result<ExitCode> {
    let (model, base_name, tip_name, cases) = match m.get_one::<String>("meta") {
        Some(meta_path) => corpus_cases(
            meta_path,
            m.get_one::<usize>("limit").copied().unwrap_or(usize::MAX),
        )?,
        None => random_cases(m)?,
    };
    let base = source::frame_named(&model, "ik-bench", &base_name)?;
    let tip = source::frame_named(&model, "ik-bench", &tip_name)?;
    let options = options_from(m)?;
    if m.get_flag("all-solutions") {
        return bench_all_solutions(
            m, &model, base, tip, &base_name, &tip_name, &cases, &options,
        );
    }
    let character = character_solver(m);
    let character_options = kinetree::ik::ccd::CharacterOptions {
        tolerance: options.tolerance,
        base: Some(base),
        max_iterations: 500,
        ..Default::default()
    };
    let mut solver = IkSolver::new(&model);
    solver.set_base(Some(base));
    let mut times = Vec::with_capacity(cases.len());
    let (mut ok, mut iterations) = (0usize, 0usize);
    let mut data = kinetree::Data::new(&model);
    let kind = if character.is_some() || m.get_flag("position-only") {
        GoalKind::Position
    } else {
        GoalKind::Pose
    };
    for (target, seed, _) in &cases {
        let t0 = Instant::now();
        let world_target = solver.world_from_base(seed).compose(target);
        let goal = Goal::new(tip, world_target, kind);
        let report = match character {
            Some(Character::Ccd) => {
                kinetree::ik::ccd::ccd(&model, &mut data, seed, &[goal], &character_options)
            }
            Some(Character::Fabrik) => {
                kinetree::ik::fabrik::fabrik(&model, &mut data, seed, &[goal], &character_options)
            }
            None => solver.solve(&[goal], seed, &options),
        };
        let dt = t0.elapsed();
        // Check independently by FK, in the base frame.
        let (ep, er) = base_frame_errors(&model, &mut data, &report.q, base, tip, target)?;
        let tol = options.tolerance;
        let success = ep <= tol
            && (kind == GoalKind::Position || er <= tol)
            && configuration::within_limits(&model, &report.q, 0.0);
        ok += success as usize;
        iterations += report.iterations;
        times.push(dt.as_secs_f64() * 1e6);
    }
    let total = times.len();
    if total == 0 {
        bail!("ik-bench: no targets");
    }
    let mean = times.iter().sum::<f64>() / total as f64;
    times.sort_by(f64::total_cmp);
    let median = times[total / 2];
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "{}",
        json!({
            "chain": format!("{base_name} → {tip_name}"),
            "solver": m.get_one::<String>("solver").map(String::as_str).unwrap_or("auto"),
            "goal": if kind == GoalKind::Position { "position" } else { "pose" },
            "targets": total,
            "success_rate": ok as f64 / total as f64,
            "mean_us": mean,
            "median_us": median,
            "mean_iterations": iterations as f64 / total as f64,
        })
    )?;
    Ok(ExitCode::SUCCESS)
}

/// The position and rotation errors of `q` for `target`, `tip` seen from
/// `base`, by the model's FK.
fn base_frame_errors(
    model: &Model,
    data: &mut kinetree::Data,
    q: &[f64],
    base: usize,
    tip: usize,
    target: &Pose,
) -> anyhow::Result<(f64, f64)> {
    kinetree::kinematics::frames_forward_kinematics(model, data, q).map_err(|e| anyhow!("{e}"))?;
    let got = data.world_from_frame[base].inverse_compose(&data.world_from_frame[tip]);
    let ep = (got.translation - target.translation).norm();
    let er = target
        .rotation
        .mul_mat(&got.rotation.transpose())
        .log()
        .norm();
    Ok((ep, er))
}

/// A target, its seed, and the configuration that made it (where known).
type Case = (Pose, Vec<f64>, Option<Vec<f64>>);
type Cases = (Model, String, String, Vec<Case>);

/// `ik-bench --all-solutions`: every solution of each target in closed form,
/// timed alone; a target succeeds when some solution passes the FK check.
#[allow(clippy::too_many_arguments)]
fn bench_all_solutions(
    m: &ArgMatches,
    model: &Model,
    base: usize,
    tip: usize,
    base_name: &str,
    tip_name: &str,
    cases: &[Case],
    options: &IkOptions,
) -> anyhow::Result<ExitCode> {
    use kinetree::ik::closed_form::{ArmChain, ArmOptions, ArmSolutions};
    let arm = ArmChain::new(model, Some(base), tip).map_err(|e| anyhow!("--all-solutions: {e}"))?;
    let arm_options = ArmOptions {
        free_samples: m
            .get_one::<usize>("free-samples")
            .copied()
            .unwrap_or(32)
            .max(1),
        ..Default::default()
    };
    let mut out = ArmSolutions::default();
    let mut data = kinetree::Data::new(model);
    let (mut ok, mut with_true, mut known, mut count) = (0usize, 0usize, 0usize, 0usize);
    // A 7-axis arm: the target's own q is looked for among the solutions at
    // its own value of the free joint (untimed).
    let free = match arm.family() {
        kinetree::ik::closed_form::Family::OneFreeJoint { joint, .. } => Some(*joint),
        _ => None,
    };
    let mut at_own_value = ArmSolutions::default();
    let mut times = Vec::with_capacity(cases.len());
    let mut q = vec![0.0; model.nq()];
    for (target, seed, q_true) in cases {
        let t0 = Instant::now();
        arm.solve(target, None, &arm_options, &mut out);
        times.push(t0.elapsed().as_secs_f64() * 1e6);
        if let (Some(j), Some(t)) = (free, q_true) {
            let own = ArmOptions {
                free_value: Some(t[model.joints()[arm.joints()[j]].idx_q]),
                ..arm_options.clone()
            };
            arm.solve(target, None, &own, &mut at_own_value);
        }
        count += out.solutions.len();
        let mut success = false;
        let mut found_true = false;
        let searched = if free.is_some() { &at_own_value } else { &out };
        let mut passes = |s: &kinetree::ik::closed_form::ArmSolution| -> anyhow::Result<bool> {
            q.copy_from_slice(seed);
            arm.set_q(s, &mut q);
            let (ep, er) = base_frame_errors(model, &mut data, &q, base, tip, target)?;
            Ok(ep <= options.tolerance
                && er <= options.tolerance
                && configuration::within_limits(model, &q, 0.0))
        };
        for s in &searched.solutions {
            let good = passes(s)?;
            if free.is_none() {
                success |= good;
            } else if !good {
                bail!("a solution at the target's own free value fails the check");
            }
            if let Some(t) = q_true {
                let mut qs = seed.clone();
                arm.set_q(s, &mut qs);
                found_true |= arm.joints().iter().all(|&j| {
                    let i = model.joints()[j].idx_q;
                    kinetree::model::wrap_angle(qs[i] - t[i]).abs() < 1e-6
                });
            }
        }
        if free.is_some() {
            for s in &out.solutions {
                if passes(s)? {
                    success = true;
                    break;
                }
            }
        }
        ok += success as usize;
        if q_true.is_some() {
            known += 1;
            with_true += found_true as usize;
        }
    }
    let total = times.len();
    if total == 0 {
        bail!("ik-bench: no targets");
    }
    let mean = times.iter().sum::<f64>() / total as f64;
    let max = times.iter().copied().fold(0.0, f64::max);
    times.sort_by(f64::total_cmp);
    let mut v = json!({
        "chain": format!("{base_name} → {tip_name}"),
        "solver": "closed-form (all solutions)",
        "family": arm.family().name(),
        "targets": total,
        "success_rate": ok as f64 / total as f64,
        "mean_us": mean,
        "median_us": times[total / 2],
        "max_us": max,
        "mean_solutions": count as f64 / total as f64,
    });
    if known > 0 {
        v["own_q_found_rate"] = json!(with_true as f64 / known as f64);
    }
    writeln!(std::io::stdout().lock(), "{v}")?;
    Ok(ExitCode::SUCCESS)
}

fn corpus_cases(meta_path: &str, limit: usize) -> anyhow::Result<Cases> {
    let meta: Value = serde_json::from_str(
        &std::fs::read_to_string(meta_path).with_context(|| format!("{meta_path}: cannot read"))?,
    )
    .with_context(|| format!("{meta_path}: not JSON"))?;
    let dir = std::path::Path::new(meta_path)
        .parent()
        .unwrap_or(std::path::Path::new("."));
    let field = |k: &str| {
        meta[k]
            .as_str()
            .map(str::to_string)
            .ok_or_else(|| anyhow!("{meta_path}: no \"{k}\""))
    };
    // The URDF path is relative to the corpus folder (the meta file's parent's parent).
    let urdf_path = dir.join("..").join(field("urdf")?);
    let text = std::fs::read_to_string(&urdf_path)
        .with_context(|| format!("{}: cannot read", urdf_path.display()))?;
    let model = parse_urdf(&text, &UrdfOptions::default())
        .map_err(|e| anyhow!("{}: {e}", urdf_path.display()))?
        .model;
    let targets_path = format!("{}.jsonl", meta_path.trim_end_matches(".meta.json"));
    let file = std::fs::File::open(&targets_path)
        .with_context(|| format!("{targets_path}: cannot open"))?;
    let mut cases = Vec::new();
    for (n, line) in std::io::BufReader::new(file)
        .lines()
        .enumerate()
        .take(limit)
    {
        let line = line?;
        let at = |e: String| anyhow!("{targets_path}: line {}: {e}", n + 1);
        let v: Value = serde_json::from_str(&line).map_err(|e| at(e.to_string()))?;
        let target = pose_from_json(&v["target"]).map_err(|e| at(e.to_string()))?;
        let seed = q_from_json(&model, &v["seed"]).map_err(|e| at(e.to_string()))?;
        let q_true = match v.get("q_true") {
            Some(t) => Some(q_from_json(&model, t).map_err(|e| at(e.to_string()))?),
            None => None,
        };
        cases.push((target, seed, q_true));
    }
    Ok((model, field("base")?, field("tip")?, cases))
}

fn random_cases(m: &ArgMatches) -> anyhow::Result<Cases> {
    let spec = m
        .get_one::<String>("model")
        .ok_or_else(|| anyhow!("give META.json or --model"))?;
    let src = source::load(spec, false)?;
    let model = src.model;
    let base = m
        .get_one::<String>("base")
        .cloned()
        .ok_or_else(|| anyhow!("--model needs --base LINK"))?;
    let tip = m
        .get_one::<String>("tip")
        .cloned()
        .ok_or_else(|| anyhow!("--model needs --tip LINK"))?;
    let (b, t) = (
        source::frame_named(&model, &src.label, &base)?,
        source::frame_named(&model, &src.label, &tip)?,
    );
    let n = m.get_one::<usize>("random").copied().unwrap_or(1000);
    let mut rng = kinetree::random::Rng::new(1);
    let mut data = kinetree::Data::new(&model);
    let seed = default_seed(&model);
    let mut cases = Vec::with_capacity(n);
    for _ in 0..n {
        let q = configuration::random(&model, &mut rng);
        kinetree::kinematics::frames_forward_kinematics(&model, &mut data, &q)
            .map_err(|e| anyhow!("{e}"))?;
        cases.push((
            data.world_from_frame[b].inverse_compose(&data.world_from_frame[t]),
            seed.clone(),
            Some(q),
        ));
    }
    Ok((model, base, tip, cases))
}
