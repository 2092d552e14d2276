//! `kinetree retarget`: a BVH or glTF motion put onto another skeleton
//! (character mode) or a robot (whole-body IK within limits).

use std::io::Write;
use std::process::ExitCode;

use anyhow::{anyhow, bail, Context};
use clap::{Arg, ArgAction, ArgMatches, Command};
use kinetree::animation::{Clip, Interpolation, Wrap};
use kinetree::math::{Real, Vec3};
use kinetree::model::{JointKind, Model};
use kinetree::retarget::{retarget, Body, Mode, RetargetOptions, Scale};
use kinetree_formats::bvh::{write_bvh, Bvh, BvhFromModelOptions};
use kinetree_formats::json::q_to_json;
use kinetree_formats::retarget_map::{report_json, MapFile, ScaleInput, Up};
use serde_json::{json, Value};

use crate::args::{given, MODEL_HELP};
use crate::source::{self, Source};

/// The `retarget` subcommand and its arguments.
pub fn command() -> Command {
    Command::new("retarget")
        .about("Put a BVH or glTF motion onto another skeleton or a robot (feet locked in contact, limits held)")
        .arg(Arg::new("source").value_name("SOURCE").required(true).help("the motion: a .bvh, or an animated .gltf/.glb"))
        .arg(Arg::new("to").long("to").value_name("TARGET").required(true).help(MODEL_HELP))
        .arg(Arg::new("map").long("map").value_name("MAP.json").help("key bodies (README: the retarget map); completes the automatic map"))
        .arg(Arg::new("fps").long("fps").value_name("N").value_parser(clap::value_parser!(f64)).help("frames per second of the output (default: the source's)"))
        .arg(Arg::new("scale").long("scale").value_name("auto|S").help("lengths: measured on the two rest poses (auto, the default) or times S"))
        .arg(Arg::new("frames").long("frames").value_name("A:B").help("only frames A to B-1 of the source (at the output rate)"))
        .arg(Arg::new("mode").long("mode").value_name("MODE").value_parser(["auto", "character", "robot"]).default_value("auto").help("character: rotations copied (free bones); robot: whole-body IK within limits; auto: by the target's joints"))
        .arg(Arg::new("source-rest").long("source-rest").value_name("FRAME|FILE[:FRAME]").help("the source's rest pose: a frame of SOURCE (CMU's frame 0 is its T pose), or of another file of the same skeleton (default: the skeleton as its file states it)"))
        .arg(Arg::new("target-rest").long("target-rest").value_name("FRAME|FILE[:FRAME]|Q").help("the target's rest pose: a frame of the target's motion or of a file of the same skeleton, or q as JSON by joint name (default: neutral, or the file's own start)"))
        .arg(Arg::new("max-joint-speed").long("max-joint-speed").value_name("RAD_PER_S").value_parser(clap::value_parser!(f64)).help("robot mode: the joint speed bound between frames where the file states none (default 40)"))
        .arg(Arg::new("no-contacts").long("no-contacts").action(ArgAction::SetTrue).help("do not detect and hold foot contacts"))
        .arg(Arg::new("out").long("out").value_name("OUT").required(true).help("the motion: .jsonl ({\"t\", \"q\"} per frame), .csv, .bvh, .glb, or .qpos.jsonl (MuJoCo's qpos per frame, MJCF targets)"))
        .arg(Arg::new("targets").long("targets").value_name("TARGETS.jsonl").help("write each frame's key-body targets (world poses of the target's frames, contacts held): what the solve was asked for, for other solvers to be compared on"))
        .arg(Arg::new("report").long("report").value_name("REPORT.json").help("write the report: errors per key body, contact phases and slip, limits, joint jumps, frames per second"))
}

/// The source: its model, rest pose, motion sampled at the output rate, up axis.
struct Motion {
    src: Source,
    frames: Vec<Real>,
    frame_time: Real,
    start: Real,
}

fn source_motion(m: &ArgMatches, spec: &str) -> anyhow::Result<Motion> {
    let lower = spec.to_ascii_lowercase();
    if !(lower.ends_with(".bvh") || source::is_gltf(spec)) {
        bail!("{spec}: the source must be a motion: a .bvh, .gltf or .glb file");
    }
    let mut src = source::load(spec, false)?;
    src.print_warnings();
    let (clip, native_dt): (Clip, Real) = match src.bvh.as_deref() {
        Some((bvh, skel)) => {
            if bvh.frame_count == 0 {
                bail!("{spec}: the motion has no frames");
            }
            (
                bvh.clip(skel).map_err(|e| anyhow!("{spec}: {e}"))?,
                bvh.frame_time,
            )
        }
        None => match src.clip.take() {
            Some(c) => (c, 1.0 / 60.0),
            None => bail!("{spec}: the file has no animation to retarget"),
        },
    };
    let dt = match m.get_one::<f64>("fps") {
        Some(&fps) if fps.is_finite() && fps > 0.0 => 1.0 / fps,
        Some(fps) => bail!("--fps: expected a positive frame rate, got {fps}"),
        None => native_dt,
    };
    let model = &src.model;
    let count = ((clip.duration() / dt) + 1e-9).floor() as usize + 1;
    let (a, b) = match m.get_one::<String>("frames") {
        Some(r) => {
            let (a, b) = r
                .split_once(':')
                .ok_or_else(|| anyhow!("--frames: expected A:B, got {r}"))?;
            let a: usize = if a.is_empty() {
                0
            } else {
                a.parse()
                    .map_err(|_| anyhow!("--frames: `{a}` is not a frame number"))?
            };
            let b: usize = if b.is_empty() {
                count
            } else {
                b.parse()
                    .map_err(|_| anyhow!("--frames: `{b}` is not a frame number"))?
            };
            if a >= b || a >= count {
                bail!("--frames {r}: the motion has frames 0 to {}", count - 1);
            }
            (a, b.min(count))
        }
        None => (0, count),
    };
    let nq = model.nq();
    let mut frames = vec![0.0; (b - a) * nq];
    for (k, q) in frames.chunks_exact_mut(nq).enumerate() {
        let t = clip.start() + (a + k) as Real * dt;
        clip.sample(model, t, Interpolation::Linear, Wrap::Clamp, q)
            .map_err(|e| anyhow!("{spec}: {e}"))?;
    }
    Ok(Motion {
        src,
        frames,
        frame_time: dt,
        start: a as Real * dt,
    })
}

/// A rest pose from `FRAME` (of `own`'s motion), `FILE[:FRAME]` (a file of
/// the same skeleton) or a JSON q.
fn rest_pose(value: &str, own: &str, model: &Model, flag: &str) -> anyhow::Result<Vec<Real>> {
    if value.trim_start().starts_with('{') {
        let v: Value = serde_json::from_str(value).map_err(|e| anyhow!("{flag}: {e}"))?;
        return kinetree_formats::json::q_from_json(model, &v).map_err(|e| anyhow!("{flag}: {e}"));
    }
    let (file, frame) = match value.rsplit_once(':') {
        Some((f, k)) if k.parse::<usize>().is_ok() => (f, k),
        _ if value.parse::<usize>().is_ok() => ("", value),
        _ => (value, "0"),
    };
    let file = if file.is_empty() { own } else { file };
    let frame: usize = frame
        .parse()
        .map_err(|_| anyhow!("{flag}: `{frame}` is not a frame number"))?;
    let src = source::load(file, false)?;
    let same = src.model.nq() == model.nq()
        && src
            .model
            .joints()
            .iter()
            .zip(model.joints())
            .all(|(a, b)| a.name == b.name && a.kind == b.kind);
    if !same {
        bail!("{flag}: {file} is not the same skeleton (its joints differ from the model's)");
    }
    let clip = match src.bvh.as_deref() {
        Some((bvh, skel)) => Some((
            bvh.clip(skel).map_err(|e| anyhow!("{file}: {e}"))?,
            bvh.frame_time,
            bvh.frame_count,
        )),
        None => src.clip.clone().map(|c| {
            let n = (c.duration() * 60.0).round() as usize + 1;
            (c, 1.0 / 60.0, n)
        }),
    };
    let Some((clip, dt, count)) = clip else {
        bail!("{flag}: {file} has no motion to take frame {frame} from");
    };
    if frame >= count {
        bail!("{flag}: {file} has frames 0 to {}", count.saturating_sub(1));
    }
    let mut q = vec![0.0; model.nq()];
    clip.sample(
        model,
        clip.start() + frame as Real * dt,
        Interpolation::Linear,
        Wrap::Clamp,
        &mut q,
    )
    .map_err(|e| anyhow!("{file}: {e}"))?;
    Ok(q)
}

/// The target: a robot gets a floating base when its file has none.
fn load_target(spec: &str) -> anyhow::Result<Source> {
    let lower = spec.to_ascii_lowercase();
    let floating = lower.ends_with(".urdf") || lower.ends_with(".xacro");
    let t = source::load(spec, floating)?;
    t.print_warnings();
    Ok(t)
}

fn up_of(src: &Source, said: Option<Up>) -> Vec3 {
    match said {
        Some(u) => u.axis(),
        None if src.y_up(None) => Vec3::Y,
        None => Vec3::Z,
    }
}

pub fn run(m: &ArgMatches) -> anyhow::Result<ExitCode> {
    let spec = m
        .get_one::<String>("source")
        .map(String::as_str)
        .unwrap_or("");
    let target_spec = m.get_one::<String>("to").map(String::as_str).unwrap_or("");
    let out = m.get_one::<String>("out").map(String::as_str).unwrap_or("");
    let kind = OutKind::of(out)?;
    let motion = source_motion(m, spec)?;
    let target = load_target(target_spec)?;
    if kind == OutKind::Qpos && !target.is_mjcf() {
        bail!("--out {out}: MuJoCo qpos needs an MJCF target");
    }
    let map = match m.get_one::<String>("map") {
        Some(path) => {
            let text = source::read_text(path)?;
            Some(
                kinetree_formats::input::from_str::<MapFile>(&text)
                    .map_err(|e| anyhow!("{path}: {e}"))?,
            )
        }
        None => None,
    };
    let source_rest = match m.get_one::<String>("source-rest") {
        Some(r) => rest_pose(r, spec, &motion.src.model, "--source-rest")?,
        None => kinetree::model::configuration::neutral(&motion.src.model),
    };
    let target_rest = match m.get_one::<String>("target-rest") {
        Some(r) => rest_pose(r, target_spec, &target.model, "--target-rest")?,
        None => target.start_q(None),
    };
    let source_body = Body {
        model: &motion.src.model,
        rest: &source_rest,
        up: up_of(&motion.src, map.as_ref().and_then(|f| f.source_up)),
        geometry: None,
    };
    let target_body = Body {
        model: &target.model,
        rest: &target_rest,
        up: up_of(&target, map.as_ref().and_then(|f| f.target_up)),
        geometry: Some(&target.geometry),
    };
    let mode = match m.get_one::<String>("mode").map(String::as_str) {
        Some("character") => Mode::Character,
        Some("robot") => Mode::Robot,
        _ => Mode::Auto,
    };
    let mut options = RetargetOptions {
        mode,
        contacts: !m.get_flag("no-contacts"),
        ..RetargetOptions::default()
    };
    if let Some(&v) = m.get_one::<f64>("max-joint-speed") {
        if !(v.is_finite() && v > 0.0) {
            bail!("--max-joint-speed: expected a positive speed, got {v}");
        }
        options.max_joint_speed = v;
    }
    let scale_flag = m.get_one::<String>("scale");
    options.scale = match (scale_flag, map.as_ref().and_then(|f| f.scale.clone())) {
        (Some(s), _) => {
            let input = match s.parse::<f64>() {
                Ok(x) => ScaleInput::Number(x),
                Err(_) => ScaleInput::Word(s.clone()),
            };
            input
                .scale()
                .map_err(|_| anyhow!("--scale: expected auto or a positive number, got {s}"))?
        }
        (None, Some(s)) => s
            .scale()
            .map_err(|e| anyhow!("{}: {e}", m.get_one::<String>("map").map_or("", |s| s)))?,
        (None, None) => Scale::Auto,
    };
    let map_path = m.get_one::<String>("map").map_or("", |s| s);
    let mapping =
        kinetree_formats::retarget_map::mapping(map.as_ref(), &source_body, &target_body, mode)
            .map_err(|e| match &map {
                Some(_) => anyhow!("{map_path}: {e}"),
                None => anyhow!("{spec} onto {target_spec}: {e}"),
            })?;
    let done = retarget(
        &source_body,
        &target_body,
        &mapping,
        &motion.frames,
        motion.frame_time,
        &options,
    )
    .map_err(|e| anyhow!("{spec} onto {target_spec}: {e}"))?;
    write_motion(
        &target,
        &done.frames,
        done.frame_time,
        motion.start,
        kind,
        out,
    )?;
    let report = report_json(&done.report, &motion.src.model, &target.model, &mapping);
    if let Some(path) = m.get_one::<String>("targets") {
        write_targets(&target.model, &done, motion.start, path)?;
    }
    if let Some(path) = m.get_one::<String>("report") {
        std::fs::write(path, serde_json::to_string_pretty(&report)? + "\n")
            .with_context(|| format!("{path}: cannot write"))?;
    }
    let r = &done.report;
    let summary = json!({
        "mode": r.mode, "frames": r.frames, "frames_per_second": r.frames_per_second,
        "contact_phases": r.phases.len(), "max_slip": r.max_slip,
        "mean_segment_direction_error_deg": r.mean_segment_direction_error,
        "limit_violations": r.limit_violations, "unconverged_frames": r.unconverged_frames.len(),
        "max_joint_jump": r.max_joint_jump, "max_penetration": r.max_penetration, "out": out,
    });
    println!("{summary}");
    if given(m, "report") {
        eprintln!(
            "{}: report written",
            m.get_one::<String>("report").map_or("", |s| s)
        );
    }
    Ok(ExitCode::SUCCESS)
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum OutKind {
    Lines,
    Csv,
    Bvh,
    Glb,
    Qpos,
}

impl OutKind {
    fn of(out: &str) -> anyhow::Result<OutKind> {
        let l = out.to_ascii_lowercase();
        Ok(if l.ends_with(".qpos.jsonl") {
            OutKind::Qpos
        } else if l.ends_with(".jsonl") {
            OutKind::Lines
        } else if l.ends_with(".csv") {
            OutKind::Csv
        } else if l.ends_with(".bvh") {
            OutKind::Bvh
        } else if l.ends_with(".glb") {
            OutKind::Glb
        } else {
            bail!("--out {out}: expected .jsonl, .csv, .bvh, .glb or .qpos.jsonl")
        })
    }
}

/// Per frame: `{"t", "bodies": {frame: {"position", "quaternion", "position_weight", "orientation_weight"}}}`.
fn write_targets(
    model: &Model,
    done: &kinetree::retarget::Retargeted,
    start: Real,
    path: &str,
) -> anyhow::Result<()> {
    let np = done.pairs.len();
    let mut s = Vec::new();
    for f in 0..done.target_positions.len() / np.max(1) {
        let mut bodies = serde_json::Map::new();
        for (k, pair) in done.pairs.iter().enumerate() {
            let (p, r) = (
                done.target_positions[f * np + k],
                done.target_rotations[f * np + k],
            );
            let q = kinetree::math::Quat::from_rotation(&r);
            bodies.insert(
                model.frames()[pair.target].name.clone(),
                json!({"position": p.0, "quaternion": q.0,
                       "position_weight": pair.position_weight, "orientation_weight": pair.orientation_weight}),
            );
        }
        writeln!(
            s,
            "{}",
            json!({"t": start + f as Real * done.frame_time, "bodies": bodies})
        )?;
    }
    std::fs::write(path, s).with_context(|| format!("{path}: cannot write"))
}

/// The floating root's name in outputs: `root_joint`, whatever the file called it.
fn output_names(model: &Model) -> Vec<String> {
    model
        .joints()
        .iter()
        .enumerate()
        .map(|(i, j)| {
            if i > 0 && j.parent == 0 && j.kind == JointKind::Floating {
                "root_joint".to_string()
            } else {
                j.name.clone()
            }
        })
        .collect()
}

fn write_motion(
    target: &Source,
    frames: &[Real],
    dt: Real,
    start: Real,
    kind: OutKind,
    out: &str,
) -> anyhow::Result<()> {
    let model = &target.model;
    let nq = model.nq();
    let names = output_names(model);
    let rows = frames.chunks_exact(nq.max(1));
    let bytes: Vec<u8> = match kind {
        OutKind::Lines => {
            let mut s = Vec::new();
            for (f, q) in rows.enumerate() {
                let mut obj = serde_json::Map::new();
                if let Value::Object(named) = q_to_json(model, q) {
                    for (j, (_, v)) in named.into_iter().enumerate() {
                        obj.insert(names[j + 1].clone(), v);
                    }
                }
                writeln!(s, "{}", json!({"t": start + f as Real * dt, "q": obj}))?;
            }
            s
        }
        OutKind::Csv => {
            let mut s = Vec::new();
            let mut header = vec!["t".to_string()];
            for (i, j) in model.joints().iter().enumerate().skip(1) {
                let parts: &[&str] = match j.kind {
                    JointKind::Floating => &["x", "y", "z", "qx", "qy", "qz", "qw"],
                    JointKind::Spherical => &["qx", "qy", "qz", "qw"],
                    JointKind::Planar => &["x", "y", "theta"],
                    _ => &[""],
                };
                for p in parts {
                    header.push(if p.is_empty() {
                        names[i].clone()
                    } else {
                        format!("{}.{p}", names[i])
                    });
                }
            }
            writeln!(s, "{}", header.join(","))?;
            for (f, q) in rows.enumerate() {
                let mut line = format!("{}", start + f as Real * dt);
                for x in q {
                    line.push_str(&format!(",{x}"));
                }
                writeln!(s, "{line}")?;
            }
            s
        }
        OutKind::Qpos => {
            let mut s = Vec::new();
            for q in rows {
                writeln!(s, "{}", json!(mujoco_qpos(model, q)))?;
            }
            s
        }
        OutKind::Bvh | OutKind::Glb => {
            let clip = Clip::from_frames(model, "retarget", 0.0, dt, frames)
                .map_err(|e| anyhow!("{e}"))?;
            if kind == OutKind::Glb {
                match target.gltf.as_deref() {
                    // A glTF target keeps its own meshes, skin and textures.
                    Some(gltf) => {
                        let bytes = std::fs::read(&target.label)
                            .with_context(|| format!("{}: cannot read the file", target.label))?;
                        let skel = gltf
                            .skeleton(&mut Vec::new())
                            .map_err(|e| anyhow!("{}: {e}", target.label))?;
                        kinetree_formats::gltf::write_glb_onto(
                            &bytes,
                            &source::beside(&target.label),
                            &skel,
                            frames,
                            dt,
                            "retarget",
                        )
                        .map_err(|e| anyhow!("{}: {e}", target.label))?
                    }
                    None => kinetree_formats::gltf::write_glb(model, Some(&clip), 1.0 / dt)
                        .map_err(|e| anyhow!("{e}"))?,
                }
            } else {
                let bvh = match target.bvh.as_deref() {
                    Some((bvh, skel)) => {
                        let mut notes = Vec::new();
                        let b = bvh
                            .resampled(skel, &clip, dt, Interpolation::Linear, &mut notes)
                            .map_err(|e| anyhow!("{e}"))?;
                        for w in notes {
                            eprintln!("warning: {}: {w}", target.label);
                        }
                        b
                    }
                    None => {
                        let options = BvhFromModelOptions {
                            frame_time: dt,
                            interpolation: Interpolation::Linear,
                            scale: 1.0,
                        };
                        Bvh::from_model(model, &clip, &options).map_err(|e| anyhow!("{e}"))?
                    }
                };
                write_bvh(&bvh).into_bytes()
            }
        }
    };
    std::fs::write(out, bytes).with_context(|| format!("{out}: cannot write"))
}

/// MuJoCo's `qpos`: kinetree's order, quaternions scalar first.
fn mujoco_qpos(model: &Model, q: &[Real]) -> Vec<Real> {
    let mut out = Vec::with_capacity(q.len());
    for j in &model.joints()[1..] {
        let s = &q[j.idx_q..j.idx_q + j.nq];
        match j.kind {
            JointKind::Floating => out.extend([s[0], s[1], s[2], s[6], s[3], s[4], s[5]]),
            JointKind::Spherical => out.extend([s[3], s[0], s[1], s[2]]),
            _ => out.extend_from_slice(s),
        }
    }
    out
}
