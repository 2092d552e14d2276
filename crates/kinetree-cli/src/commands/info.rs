//! `kinetree info`: what the model is made of.

use std::fmt::Write as _;
use std::process::ExitCode;

use clap::{Arg, ArgAction, ArgMatches, Command};
use kinetree::model::{FrameKind, Model};
use serde_json::{json, Value};

use crate::args::{floating_arg, model_arg};
use crate::source::model_spec;
use crate::source::{self, Source};

/// The `info` subcommand and its arguments.
pub fn command() -> Command {
    Command::new("info")
        .about("The tree: joints, kinds, parents, limits; nq, nv, DOF, mass; warnings")
        .arg(model_arg())
        .arg(floating_arg())
        .arg(
            Arg::new("json")
                .long("json")
                .action(ArgAction::SetTrue)
                .help("print JSON"),
        )
        .arg(
            Arg::new("chain")
                .long("chain")
                .value_name("BASE:TIP")
                .help("the chain's structure instead: its joint axes, which meet or are parallel, and its closed-form IK family (or why it has none)"),
        )
        .arg(
            Arg::new("length-tolerance")
                .long("length-tolerance")
                .value_name("M")
                .value_parser(clap::value_parser!(f64))
                .requires("chain")
                .help("with --chain: how near axes must pass to meet (default 1e-6 m)"),
        )
        .arg(
            Arg::new("angle-tolerance")
                .long("angle-tolerance")
                .value_name("RAD")
                .value_parser(clap::value_parser!(f64))
                .requires("chain")
                .help("with --chain: how near parallel axes must be (default 1e-6 rad)"),
        )
}

pub fn run(m: &ArgMatches) -> anyhow::Result<ExitCode> {
    let src = source::load(model_spec(m), m.get_flag("floating-base"))?;
    if let Some(spec) = m.get_one::<String>("chain") {
        return chain(m, &src, spec);
    }
    if m.get_flag("json") {
        let mut v = info_json(&src);
        if let (Some(b), Some(obj)) = (src.bvh.as_deref(), v.as_object_mut()) {
            obj.insert("bvh".into(), bvh_json(&b.0));
        }
        let mut text = String::new();
        crate::batch::write_readable(&v, 0, &mut text);
        crate::batch::print_out(&text)?;
    } else {
        src.print_warnings();
        let mut text = String::new();
        match src.bvh.as_deref() {
            Some(b) => print_bvh(&b.0, &src, &mut text)?,
            None => print_text(&src, &mut text)?,
        }
        crate::batch::print_out(text.trim_end())?;
    }
    Ok(ExitCode::SUCCESS)
}

/// `info --chain BASE:TIP`: the axes, their relations and the family.
fn chain(m: &ArgMatches, src: &Source, spec: &str) -> anyhow::Result<ExitCode> {
    use kinetree::ik::closed_form::{analyse_chain, RelationKind, StructureTolerance};
    let model = &src.model;
    let (base, tip) = spec.split_once(':').ok_or_else(|| {
        anyhow::anyhow!("--chain: expected BASE:TIP (two link names), got `{spec}`")
    })?;
    let base_id = source::frame_named(model, &src.label, base)?;
    let tip_id = source::frame_named(model, &src.label, tip)?;
    let defaults = StructureTolerance::default();
    let tolerance = StructureTolerance {
        length: m
            .get_one::<f64>("length-tolerance")
            .copied()
            .unwrap_or(defaults.length),
        angle: m
            .get_one::<f64>("angle-tolerance")
            .copied()
            .unwrap_or(defaults.angle),
    };
    let usable = |x: f64| x.is_finite() && x >= 0.0;
    if !usable(tolerance.length) || !usable(tolerance.angle) {
        anyhow::bail!("--length-tolerance and --angle-tolerance must be finite and not negative");
    }
    let report = analyse_chain(model, Some(base_id), tip_id, &tolerance)
        .map_err(|e| anyhow::anyhow!("--chain {spec}: {e}"))?;
    let name = |i: usize| model.joints()[report.joints[i]].name.as_str();
    let relations: Vec<Value> = report
        .relations
        .iter()
        .map(|r| {
            json!({
                "joints": r.joints.iter().map(|&i| name(i)).collect::<Vec<_>>(),
                "relation": match r.kind { RelationKind::Meet => "meet", RelationKind::Parallel => "parallel" },
                "miss": r.miss,
            })
        })
        .collect();
    let axes: Vec<Value> = report
        .axes
        .iter()
        .enumerate()
        .map(|(i, (h, p))| json!({ "joint": name(i), "axis": h.0, "point": p.0 }))
        .collect();
    let (closed, family, description) = match &report.family {
        Ok(f) => (true, json!(f.name()), f.describe()),
        Err(why) => (false, Value::Null, format!("not closed-form: {why}")),
    };
    if m.get_flag("json") {
        let v = json!({
            "chain": spec,
            "joints": (0..report.joints.len()).map(name).collect::<Vec<_>>(),
            "axes": axes,
            "relations": relations,
            "closed_form": closed,
            "family": family,
            "description": description,
            "tolerance": { "length_m": tolerance.length, "angle_rad": tolerance.angle },
        });
        let mut text = String::new();
        crate::batch::write_readable(&v, 0, &mut text);
        crate::batch::print_out(&text)?;
        return Ok(ExitCode::SUCCESS);
    }
    let mut text = String::new();
    writeln!(
        text,
        "chain {base} → {tip}: {} moving joints (axes in the base frame, all angles zero)",
        report.joints.len()
    )?;
    for (i, (h, p)) in report.axes.iter().enumerate() {
        writeln!(
            text,
            "  {}. {:<24} axis [{:+.4}, {:+.4}, {:+.4}] through [{:+.4}, {:+.4}, {:+.4}] m",
            i + 1,
            name(i),
            h[0],
            h[1],
            h[2],
            p[0],
            p[1],
            p[2]
        )?;
    }
    for r in &report.relations {
        let numbers: Vec<String> = r.joints.iter().map(|i| (i + 1).to_string()).collect();
        let (what, miss) = match r.kind {
            RelationKind::Meet => ("meet", format!("within {:.1e} m", r.miss)),
            RelationKind::Parallel => ("are parallel", format!("within {:.1e} rad", r.miss)),
        };
        writeln!(text, "  axes {} {what} ({miss})", numbers.join(", "))?;
    }
    writeln!(
        text,
        "{description} (tolerance {} m, {} rad)",
        tolerance.length, tolerance.angle
    )?;
    crate::batch::print_out(text.trim_end())?;
    Ok(ExitCode::SUCCESS)
}

fn limit(x: f64) -> Value {
    if x.is_finite() {
        json!(x)
    } else {
        Value::Null
    }
}

/// The link a joint's child is: the body frame hanging from the joint's frame.
fn child_link(model: &Model, joint: usize) -> Option<&str> {
    let jf = model
        .frames()
        .iter()
        .position(|f| f.kind == FrameKind::Joint && f.parent_joint == joint)?;
    model
        .frames()
        .iter()
        .find(|f| f.kind == FrameKind::Body && f.parent_frame == jf)
        .map(|f| f.name.as_str())
}

fn parent_link(model: &Model, frame: usize) -> Option<&str> {
    let mut f = model.frames()[frame].parent_frame;
    // Walk up to the nearest body frame.
    for _ in 0..model.frames().len() {
        if model.frames()[f].kind == FrameKind::Body {
            return Some(&model.frames()[f].name);
        }
        if model.frames()[f].parent_frame == f {
            return None;
        }
        f = model.frames()[f].parent_frame;
    }
    None
}

fn info_json(src: &Source) -> Value {
    let model = &src.model;
    let joints: Vec<Value> = model.joints()[1..]
        .iter()
        .enumerate()
        .map(|(k, j)| {
            let id = k + 1;
            let jf = model
                .frames()
                .iter()
                .position(|f| f.kind == FrameKind::Joint && f.parent_joint == id);
            json!({
                "name": j.name,
                "kind": j.kind.name(),
                "parent_joint": model.joints()[j.parent].name,
                "parent_link": jf.and_then(|f| parent_link(model, f)),
                "child_link": child_link(model, id),
                "axis": if j.kind.uses_axis() { json!(j.axis.0) } else { Value::Null },
                "nq": j.nq,
                "nv": j.nv,
                "lower": (j.idx_q..j.idx_q + j.nq).map(|i| limit(model.lower()[i])).collect::<Vec<_>>(),
                "upper": (j.idx_q..j.idx_q + j.nq).map(|i| limit(model.upper()[i])).collect::<Vec<_>>(),
                "velocity_limit": (j.idx_v..j.idx_v + j.nv).map(|i| limit(model.velocity_limit()[i])).collect::<Vec<_>>(),
                "effort_limit": (j.idx_v..j.idx_v + j.nv).map(|i| limit(model.effort_limit()[i])).collect::<Vec<_>>(),
                "mimic": j.mimic.map(|mm| json!({
                    "joint": model.joints()[mm.source].name,
                    "multiplier": mm.multiplier,
                    "offset": mm.offset,
                })),
            })
        })
        .collect();
    let fixed: Vec<Value> = model
        .frames()
        .iter()
        .enumerate()
        .filter(|(_, f)| f.kind == FrameKind::FixedJoint)
        .map(|(i, f)| {
            let child = model
                .frames()
                .iter()
                .find(|c| c.kind == FrameKind::Body && c.parent_frame == i)
                .map(|c| c.name.clone());
            json!({ "name": f.name, "kind": "fixed", "parent_link": parent_link(model, i), "child_link": child })
        })
        .collect();
    let links: Vec<Value> = model
        .frames()
        .iter()
        .enumerate()
        .filter(|(_, f)| f.kind == FrameKind::Body)
        .map(|(i, f)| {
            json!({
                "name": f.name,
                "parent_link": if model.frames()[i].parent_frame == i { None } else { parent_link(model, i) },
                "joint": model.joints()[f.parent_joint].name,
            })
        })
        .collect();
    json!({
        "name": model.name(),
        "source": src.label,
        "nq": model.nq(),
        "nv": model.nv(),
        "dof": model.dof(),
        "total_mass": model.total_mass(),
        "base_mass": model.base_mass(),
        "joints": joints,
        "fixed_joints": fixed,
        "links": links,
        "v_labels": model.v_labels(),
        "warnings": src.warnings.iter().map(|w| json!({
            "line": w.position.map(|p| p.line),
            "message": w.message,
        })).collect::<Vec<_>>(),
    })
}

fn fmt_limit(lo: f64, hi: f64) -> String {
    if lo.is_finite() || hi.is_finite() {
        format!("[{lo:.4}, {hi:.4}]")
    } else {
        "unbounded".to_string()
    }
}

fn print_text(src: &Source, o: &mut String) -> std::fmt::Result {
    let model = &src.model;
    writeln!(o, "model {} ({})", model.name(), src.label)?;
    writeln!(
        o,
        "nq {}  nv {}  DOF {}  total mass {:.4} kg (plus {:.4} kg welded to the world)",
        model.nq(),
        model.nv(),
        model.dof(),
        model.total_mass(),
        model.base_mass()
    )?;
    writeln!(
        o,
        "joints ({} moving, {} fixed):",
        model.njoints() - 1,
        model
            .frames()
            .iter()
            .filter(|f| f.kind == FrameKind::FixedJoint)
            .count()
    )?;
    for (k, j) in model.joints().iter().enumerate().skip(1) {
        let depth = model.support(k).len();
        let mut line = format!(
            "{:indent$}{} ({}, parent {})",
            "",
            j.name,
            j.kind.name(),
            model.joints()[j.parent].name,
            indent = 2 * depth
        );
        if j.kind.uses_axis() {
            line += &format!(
                " axis [{:.3}, {:.3}, {:.3}]",
                j.axis.0[0], j.axis.0[1], j.axis.0[2]
            );
        }
        if j.nq == 1 {
            line += &format!(
                " limits {}",
                fmt_limit(model.lower()[j.idx_q], model.upper()[j.idx_q])
            );
        }
        if let Some(mm) = j.mimic {
            line += &format!(
                " mimic {} × {} + {}",
                mm.multiplier,
                model.joints()[mm.source].name,
                mm.offset
            );
        }
        writeln!(o, "{line}")?;
    }
    let links: Vec<&str> = model
        .frames()
        .iter()
        .filter(|f| f.kind == FrameKind::Body)
        .map(|f| f.name.as_str())
        .collect();
    writeln!(o, "links ({}): {}", links.len(), links.join(", "))?;
    if !src.warnings.is_empty() {
        writeln!(o, "warnings: {}", src.warnings.len())?;
    }
    Ok(())
}

fn bvh_json(bvh: &kinetree_formats::bvh::Bvh) -> Value {
    json!({
        "joints": bvh.joints.iter().map(|j| json!({
            "name": j.name,
            "parent": j.parent.map(|p| bvh.joints[p].name.clone()),
            "offset": j.offset.0,
            "channels": j.channels.iter().map(|c| c.name()).collect::<Vec<_>>(),
            "end_site": j.end_site.map(|e| e.0),
        })).collect::<Vec<_>>(),
        "channels": bvh.channel_count,
        "frames": bvh.frame_count,
        "frame_time": bvh.frame_time,
        "duration": bvh.duration(),
    })
}

/// A BVH file: its joints with channels, then frames, frame time, duration.
fn print_bvh(bvh: &kinetree_formats::bvh::Bvh, src: &Source, o: &mut String) -> std::fmt::Result {
    writeln!(o, "motion capture {}", src.label)?;
    writeln!(
        o,
        "{} joints, {} channels; {} frames, frame time {} s ({:.2} fps), duration {:.3} s",
        bvh.joints.len(),
        bvh.channel_count,
        bvh.frame_count,
        bvh.frame_time,
        1.0 / bvh.frame_time,
        bvh.duration()
    )?;
    let mut depth = vec![0usize; bvh.joints.len()];
    for (i, j) in bvh.joints.iter().enumerate() {
        depth[i] = j.parent.map_or(0, |p| depth[p] + 1);
        let channels: Vec<String> = j.channels.iter().map(|c| c.name()).collect();
        let end = if j.end_site.is_some() {
            " + End Site"
        } else {
            ""
        };
        writeln!(
            o,
            "{:indent$}{} [{}]{end}",
            "",
            j.name,
            channels.join(" "),
            indent = 2 * depth[i] + 2
        )?;
    }
    writeln!(
        o,
        "as a model: nq {}  nv {}  ({} moving joints)",
        src.model.nq(),
        src.model.nv(),
        src.model.njoints() - 1
    )?;
    if !src.warnings.is_empty() {
        writeln!(o, "warnings: {}", src.warnings.len())?;
    }
    Ok(())
}
