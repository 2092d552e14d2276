//! `kinetree sample`, `kinetree convert` and `kinetree animate`: motion files
//! played back, rewritten, and authored from keys.

use std::process::ExitCode;

use anyhow::{anyhow, bail, Context};
use clap::{Arg, ArgAction, ArgMatches, Command};
use kinetree::animation::keyframe::{
    clip_from_joint_keys, solve_goal_motion, ContactKey, GoalKeys, JointKeys, MotionOptions,
};
use kinetree::animation::{Clip, Interpolation, Wrap};
use kinetree::ik::{GoalKind, IkOptions};
use kinetree::kinematics::frames_forward_kinematics;
use kinetree::math::{Quat, Real, Vec3};
use kinetree::model::{JointKind, Model};
use kinetree::spatial::Pose;
use kinetree::Data;
use kinetree_formats::bvh::{write_bvh, Bvh, BvhFromModelOptions, BvhSkeleton};
use kinetree_formats::json::q_from_json;
use kinetree_formats::keys::{parse_key_file, GoalKeyInput, JointKeyInput, KindInput, DEFAULT_FPS};
use serde_json::{json, Map, Value};

use crate::args::{floating_arg, parse_frames, parse_times, MODEL_HELP};
use crate::source;

fn interp_arg(m: &ArgMatches) -> Interpolation {
    m.get_one::<String>("interp")
        .and_then(|s| Interpolation::from_name(s))
        .unwrap_or(Interpolation::Linear)
}

fn vec_json(v: Vec3) -> Value {
    json!(v.0)
}

/// World positions and rotations of every BVH joint and End Site at `q`.
fn frame_json(bvh: &Bvh, skel: &BvhSkeleton, data: &mut Data, q: &[Real]) -> anyhow::Result<Value> {
    frames_forward_kinematics(&skel.model, data, q).map_err(|e| anyhow!("{e}"))?;
    let (mut joints, mut rotations, mut ends) = (Map::new(), Map::new(), Map::new());
    for (i, j) in bvh.joints.iter().enumerate() {
        let pose = &data.world_from_frame[skel.frames[i]];
        joints.insert(j.name.clone(), vec_json(pose.translation));
        rotations.insert(j.name.clone(), json!(pose.rotation.0));
        if let Some(e) = skel.end_sites[i] {
            ends.insert(
                j.name.clone(),
                vec_json(data.world_from_frame[e].translation),
            );
        }
    }
    Ok(json!({"joints": joints, "rotations": rotations, "end_sites": ends}))
}

/// The `sample` subcommand and its arguments.
pub fn sample_command() -> Command {
    Command::new("sample")
        .about("BVH: world positions and rotations of joints and End Sites at frames or times; glTF: node world matrices and skin joint matrices at times (JSON)")
        .arg(Arg::new("file").value_name("FILE.bvh|FILE.glb|FILE.gltf").required(true))
        .arg(Arg::new("animation").long("animation").value_name("K|NAME").help("glTF: the animation, by index or name (default the first)"))
        .arg(Arg::new("frames").long("frames").value_name("LIST").help("frame numbers from 0, e.g. 0,10,20-25 (default: all)"))
        .arg(Arg::new("times").long("times").value_name("LIST").conflicts_with("frames").help("times in seconds, e.g. 0.5,1.25"))
        .arg(Arg::new("interp").long("interp").default_value("linear").value_parser(["step", "linear", "cubic"]))
        .arg(Arg::new("loop").long("loop").action(ArgAction::SetTrue).help("wrap times past the end (default: clamp)"))
}

pub fn run_sample(m: &ArgMatches) -> anyhow::Result<ExitCode> {
    let path = m
        .get_one::<String>("file")
        .map(String::as_str)
        .unwrap_or("");
    if source::is_gltf(path) {
        // glTF keys carry their own interpolation and are clamped, as the spec says.
        crate::args::refuse(
            m,
            &["interp", "loop", "frames"],
            "a glTF animation is sampled as its samplers say, at --times",
        )?;
        return super::gltf::run_sample(m, path);
    }
    crate::args::refuse(m, &["animation"], "a BVH file has one motion")?;
    let (bvh, warnings) = source::load_bvh(path)?;
    for w in &warnings {
        eprintln!("warning: {path}: {w}");
    }
    let skel = bvh.skeleton(1.0).map_err(|e| anyhow!("{path}: {e}"))?;
    let clip = bvh.clip(&skel).map_err(|e| anyhow!("{path}: {e}"))?;
    let interp = interp_arg(m);
    let wrap = if m.get_flag("loop") {
        Wrap::Loop
    } else {
        Wrap::Clamp
    };
    // (frame number as a JSON value, time)
    let mut at: Vec<(Value, Real)> = Vec::new();
    if let Some(times) = m.get_one::<String>("times") {
        for t in parse_times(times)? {
            at.push((json!(t / bvh.frame_time), t));
        }
    } else {
        let frames = match m.get_one::<String>("frames") {
            Some(s) => parse_frames(s)?,
            None => (0..bvh.frame_count).collect(),
        };
        for f in frames {
            if f >= bvh.frame_count {
                bail!(
                    "{path}: --frames: frame {f} is past the last frame {}",
                    bvh.frame_count.saturating_sub(1)
                );
            }
            at.push((json!(f), f as Real * bvh.frame_time));
        }
    }
    let mut data = Data::new(&skel.model);
    let mut q = vec![0.0; skel.model.nq()];
    let mut frames = Vec::with_capacity(at.len());
    for (frame, t) in at {
        clip.sample(&skel.model, t, interp, wrap, &mut q)
            .map_err(|e| anyhow!("{e}"))?;
        let mut v = frame_json(&bvh, &skel, &mut data, &q)?;
        let obj = v
            .as_object_mut()
            .ok_or_else(|| anyhow!("internal: frame is not an object"))?;
        let mut out = Map::new();
        out.insert("frame".into(), frame);
        out.insert("time".into(), json!(t));
        out.append(obj);
        frames.push(Value::Object(out));
    }
    let mut text = String::new();
    crate::batch::write_readable(&json!({ "frames": frames }), 0, &mut text);
    crate::batch::print_out(&text)?;
    Ok(ExitCode::SUCCESS)
}

/// The `convert` subcommand and its arguments.
pub fn convert_command() -> Command {
    Command::new("convert")
        .about("Rewrites a motion: BVH or glTF in, BVH or GLB out; another frame rate (resampled), another unit (scaled)")
        .arg(Arg::new("input").value_name("IN.bvh|IN.gltf|IN.glb").required(true))
        .arg(Arg::new("output").value_name("OUT.bvh|OUT.glb").required(true))
        .arg(Arg::new("fps").long("fps").value_name("N").value_parser(clap::value_parser!(f64)).help("resample to N frames per second"))
        .arg(Arg::new("scale").long("scale").value_name("S").value_parser(clap::value_parser!(f64)).help("multiply lengths by S (0.01: cm → m)"))
        .arg(Arg::new("interp").long("interp").default_value("linear").value_parser(["step", "linear", "cubic"]).help("interpolation when resampling"))
}

pub fn run_convert(m: &ArgMatches) -> anyhow::Result<ExitCode> {
    let input = m
        .get_one::<String>("input")
        .map(String::as_str)
        .unwrap_or("");
    let output = m
        .get_one::<String>("output")
        .map(String::as_str)
        .unwrap_or("");
    let (in_gltf, out_glb) = (
        source::is_gltf(input),
        output.to_ascii_lowercase().ends_with(".glb"),
    );
    if out_glb {
        crate::args::refuse(
            m,
            &["interp"],
            "a GLB's animation is written with LINEAR samplers at --fps",
        )?;
    } else if !crate::args::given(m, "fps") && !in_gltf {
        crate::args::refuse(m, &["interp"], "it applies when resampling with --fps")?;
    }
    if in_gltf || out_glb {
        return convert_gltf(m, input, output, in_gltf, out_glb);
    }
    if !input.to_ascii_lowercase().ends_with(".bvh")
        || !output.to_ascii_lowercase().ends_with(".bvh")
    {
        bail!("convert reads .bvh, .gltf or .glb and writes .bvh or .glb (got {input} → {output})");
    }
    let (mut bvh, warnings) = source::load_bvh(input)?;
    for w in &warnings {
        eprintln!("warning: {input}: {w}");
    }
    if let Some(&s) = m.get_one::<f64>("scale") {
        if !(s.is_finite() && s > 0.0) {
            bail!("--scale: expected a positive number, got {s}");
        }
        bvh.scale(s);
    }
    if let Some(&fps) = m.get_one::<f64>("fps") {
        if !(fps.is_finite() && fps > 0.0) {
            bail!("--fps: expected a positive frame rate, got {fps}");
        }
        let skel = bvh.skeleton(1.0).map_err(|e| anyhow!("{input}: {e}"))?;
        let clip = bvh.clip(&skel).map_err(|e| anyhow!("{input}: {e}"))?;
        let mut notes = Vec::new();
        bvh = bvh
            .resampled(&skel, &clip, 1.0 / fps, interp_arg(m), &mut notes)
            .map_err(|e| anyhow!("{input}: {e}"))?;
        for w in &notes {
            eprintln!("warning: {input}: {w}");
        }
    }
    std::fs::write(output, write_bvh(&bvh)).with_context(|| format!("{output}: cannot write"))?;
    eprintln!(
        "{output}: {} joints, {} frames at {:.4} s ({:.3} s)",
        bvh.joints.len(),
        bvh.frame_count,
        bvh.frame_time,
        bvh.duration()
    );
    Ok(ExitCode::SUCCESS)
}

/// A joint's key value: a number for one-value joints, an array of `nq` otherwise.
fn key_values(model: &Model, joint: usize, v: &Value, at: &str) -> anyhow::Result<Vec<Real>> {
    let j = &model.joints()[joint];
    let values: Vec<Real> = match v {
        Value::Number(n) => vec![n.as_f64().unwrap_or(Real::NAN)],
        Value::Array(a) => a.iter().map(|x| x.as_f64().unwrap_or(Real::NAN)).collect(),
        _ => bail!("{at}: expected a number or an array of numbers"),
    };
    if values.len() != j.nq || values.iter().any(|x| !x.is_finite()) {
        bail!(
            "{at}: joint `{}` ({}) takes {} finite values",
            j.name,
            j.kind.name(),
            j.nq
        );
    }
    Ok(values)
}

fn finite(x: Real, at: &str) -> anyhow::Result<Real> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(anyhow!("{at}: expected a finite number, found {x}"))
    }
}

/// A goal key's pose: `position` and `rotation` (3 rows) or `quaternion` [x, y, z, w].
fn key_pose(k: &GoalKeyInput, at: &str) -> anyhow::Result<Pose> {
    let mut pose = Pose::IDENTITY;
    if let Some(p) = k.position {
        pose.translation = Vec3(p);
    }
    if let Some(rows) = k.rotation {
        pose.rotation.0 = rows;
    } else if let Some([x, y, z, w]) = k.quaternion {
        let r = Quat([x, y, z, w])
            .normalized()
            .ok_or_else(|| anyhow!("{at}.quaternion: expected a non-zero [x, y, z, w]"))?;
        pose.rotation = r.to_rotation();
    }
    Ok(pose)
}

/// The `animate` subcommand and its arguments.
pub fn animate_command() -> Command {
    Command::new("animate")
        .about("Motion from keys: joint keys become splines, goal keys are solved by IK frame by frame (format in README)")
        .arg(Arg::new("keys").value_name("KEYS.json").required(true))
        .arg(Arg::new("model").long("model").value_name("MODEL").required(true).help(MODEL_HELP))
        .arg(floating_arg())
        .arg(Arg::new("out").long("out").short('o').value_name("OUT.bvh").required(true))
}

pub fn run_animate(m: &ArgMatches) -> anyhow::Result<ExitCode> {
    let keys_path = m
        .get_one::<String>("keys")
        .map(String::as_str)
        .unwrap_or("");
    let model_spec = m
        .get_one::<String>("model")
        .map(String::as_str)
        .unwrap_or("");
    let out = m.get_one::<String>("out").map(String::as_str).unwrap_or("");
    let text = source::read_text(keys_path)?;
    let keys = parse_key_file(&text).map_err(|e| anyhow!("{keys_path}: {e}"))?;
    let src = source::load(model_spec, m.get_flag("floating-base"))?;
    src.print_warnings();
    let model = &src.model;
    let ctx = |s: String| format!("{keys_path}: {s}");
    let fps = finite(keys.fps.unwrap_or(DEFAULT_FPS), &ctx("fps".into()))?;
    if fps <= 0.0 {
        bail!("{keys_path}: fps must be positive");
    }
    let mut seed = match &keys.seed {
        None => kinetree::model::configuration::neutral(model),
        Some(v) => q_from_json(model, &Value::Object(v.clone()))
            .map_err(|e| anyhow!("{keys_path}: seed: {e}"))?,
    };
    // Joint keys.
    let mut joint_keys = Vec::new();
    let mut last_time: Real = 0.0;
    for (name, list) in &keys.joints {
        let at = ctx(format!("joints.{name}"));
        let id = model
            .joint_id(name)
            .filter(|&i| i > 0 && model.joints()[i].kind != JointKind::Fixed)
            .ok_or_else(|| anyhow!("{at}: the model has no moving joint `{name}`"))?;
        let list: Vec<JointKeyInput> =
            kinetree_formats::input::from_value(list).map_err(|e| anyhow!("{at}: {e}"))?;
        let (mut times, mut values) = (Vec::new(), Vec::new());
        for (i, k) in list.iter().enumerate() {
            let t = finite(k.t, &format!("{at}[{i}].t"))?;
            times.push(t);
            values.extend(key_values(
                model,
                id,
                &k.value,
                &format!("{at}[{i}].value"),
            )?);
            last_time = last_time.max(t);
        }
        joint_keys.push(JointKeys {
            joint: id,
            times,
            values,
        });
    }
    let base = if joint_keys.is_empty() {
        None
    } else {
        Some(
            clip_from_joint_keys(
                model,
                "keys",
                seed.clone(),
                joint_keys,
                keys.interpolation.smoothness(),
            )
            .map_err(|e| anyhow!("{keys_path}: {e}"))?,
        )
    };
    // Goal keys and contacts.
    let mut goals = Vec::new();
    for (i, g) in keys.goals.iter().enumerate() {
        let at = ctx(format!("goals[{i}]"));
        let frame = source::frame_named(model, &src.label, &g.frame)?;
        let kind = g.kind.map_or(GoalKind::Position, KindInput::goal_kind);
        let (mut times, mut poses) = (Vec::new(), Vec::new());
        for (k, key) in g.keys.iter().enumerate() {
            let t = finite(key.t, &format!("{at}.keys[{k}].t"))?;
            times.push(t);
            poses.push(key_pose(key, &format!("{at}.keys[{k}]"))?);
            last_time = last_time.max(t);
        }
        let mut gk = GoalKeys::new(frame, kind, g.timing.timing(), times, &poses)
            .map_err(|e| anyhow!("{at}: {e}"))?;
        if let Some(w) = g.weight {
            gk.weight = finite(w, &format!("{at}.weight"))?;
        }
        goals.push(gk);
    }
    let mut contacts = Vec::new();
    for (i, c) in keys.contacts.iter().enumerate() {
        let at = ctx(format!("contacts[{i}]"));
        let (start, end) = (
            finite(c.from, &format!("{at}.from"))?,
            finite(c.to, &format!("{at}.to"))?,
        );
        if end < start {
            bail!("{at}: `to` is before `from`");
        }
        last_time = last_time.max(end);
        contacts.push(ContactKey {
            frame: source::frame_named(model, &src.label, &c.frame)?,
            kind: c.kind.map_or(GoalKind::Pose, KindInput::goal_kind),
            start,
            end,
        });
    }
    let duration = match keys.duration {
        None => last_time,
        Some(d) => finite(d, &ctx("duration".into()))?,
    };
    let clip: Clip;
    let mut summary = json!({"frames": ((duration * fps).round() as usize + 1)});
    if goals.is_empty() && contacts.is_empty() {
        clip = base.ok_or_else(|| anyhow!("no keys"))?;
    } else {
        // The budget is the iterations; the time only guards against a runaway.
        let mut ik = IkOptions {
            max_time: std::time::Duration::from_secs(1),
            max_restarts: 0,
            max_iterations: 100,
            ..IkOptions::default()
        };
        if let Some(t) = keys.tolerance {
            ik.tolerance = finite(t, &ctx("tolerance".into()))?;
        }
        if let Some(b) = &base {
            b.sample(model, 0.0, Interpolation::Cubic, Wrap::Clamp, &mut seed)
                .map_err(|e| anyhow!("{e}"))?;
        }
        let options = MotionOptions {
            fps,
            start: 0.0,
            end: duration,
            ik,
        };
        let solved = solve_goal_motion(model, &goals, &contacts, base.as_ref(), &seed, &options)
            .map_err(|e| anyhow!("{keys_path}: {e}"))?;
        let converged = solved.reports.iter().filter(|r| r.converged).count();
        let worst_p = solved
            .reports
            .iter()
            .map(|r| r.position_error)
            .fold(0.0, Real::max);
        let worst_r = solved
            .reports
            .iter()
            .map(|r| r.rotation_error)
            .fold(0.0, Real::max);
        summary = json!({
            "frames": solved.reports.len(),
            "converged": converged,
            "max_position_error": worst_p,
            "max_rotation_error": worst_r,
        });
        clip = solved.clip;
    }
    let text = match src.bvh.as_deref() {
        Some((bvh, skel)) => {
            let mut notes = Vec::new();
            let b = bvh
                .resampled(skel, &clip, 1.0 / fps, Interpolation::Cubic, &mut notes)
                .map_err(|e| anyhow!("{e}"))?;
            for w in notes {
                eprintln!("warning: {}: {w}", src.label);
            }
            write_bvh(&b)
        }
        None => {
            let options = BvhFromModelOptions {
                frame_time: 1.0 / fps,
                interpolation: Interpolation::Cubic,
                scale: 1.0,
            };
            write_bvh(&Bvh::from_model(model, &clip, &options).map_err(|e| anyhow!("{e}"))?)
        }
    };
    if !out.to_ascii_lowercase().ends_with(".bvh") {
        bail!("--out: expected a .bvh file, got {out}");
    }
    std::fs::write(out, text).with_context(|| format!("{out}: cannot write"))?;
    outln!("{summary}")?;
    Ok(ExitCode::SUCCESS)
}

/// BVH → glTF (`.glb`), glTF → BVH, glTF → glTF: through the model and a clip.
fn convert_gltf(
    m: &ArgMatches,
    input: &str,
    output: &str,
    in_gltf: bool,
    out_glb: bool,
) -> anyhow::Result<ExitCode> {
    let scale = m.get_one::<f64>("scale").copied().unwrap_or(1.0);
    if !(scale.is_finite() && scale > 0.0) {
        bail!("--scale: expected a positive number, got {scale}");
    }
    let (model, clip, fps) = if in_gltf {
        if scale != 1.0 {
            bail!("--scale applies to BVH input only");
        }
        let loaded = source::load_gltf(input)?;
        let mut warnings = loaded.warnings;
        let g = loaded.gltf;
        let skel = g
            .skeleton(&mut warnings)
            .map_err(|e| anyhow!("{input}: {e}"))?;
        for w in &warnings {
            eprintln!("warning: {input}: {w}");
        }
        let fps = m.get_one::<f64>("fps").copied().unwrap_or(30.0);
        let clip = if g.animations.is_empty() {
            None
        } else {
            Some(g.clip(&skel, 0, fps).map_err(|e| anyhow!("{input}: {e}"))?)
        };
        (skel.model, clip, fps)
    } else {
        let (mut bvh, warnings) = source::load_bvh(input)?;
        for w in &warnings {
            eprintln!("warning: {input}: {w}");
        }
        bvh.scale(scale);
        let skel = bvh.skeleton(1.0).map_err(|e| anyhow!("{input}: {e}"))?;
        let clip = bvh.clip(&skel).map_err(|e| anyhow!("{input}: {e}"))?;
        let fps = m
            .get_one::<f64>("fps")
            .copied()
            .unwrap_or(1.0 / bvh.frame_time);
        (skel.model, Some(clip), fps)
    };
    if !(fps.is_finite() && fps > 0.0) {
        bail!("--fps: expected a positive frame rate, got {fps}");
    }
    let bytes = if out_glb {
        kinetree_formats::gltf::write_glb(&model, clip.as_ref(), fps).map_err(|e| anyhow!("{e}"))?
    } else if output.to_ascii_lowercase().ends_with(".bvh") {
        let clip = clip.ok_or_else(|| anyhow!("{input}: no animation to write as BVH"))?;
        let options = BvhFromModelOptions {
            frame_time: 1.0 / fps,
            interpolation: interp_arg(m),
            scale: 1.0,
        };
        write_bvh(&Bvh::from_model(&model, &clip, &options).map_err(|e| anyhow!("{e}"))?)
            .into_bytes()
    } else {
        bail!("convert writes .bvh or .glb (got {output})");
    };
    std::fs::write(output, bytes).with_context(|| format!("{output}: cannot write"))?;
    eprintln!("{output}: {} joints, {} fps", model.njoints() - 1, fps);
    Ok(ExitCode::SUCCESS)
}
