//! `kinetree workspace` and `kinetree manipulability`.

use std::io::Write;
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{anyhow, bail, Context};
use clap::ArgMatches;
use kinetree::analysis::{conditioning, sample_workspace, Rows, WorkspaceOptions};
use kinetree::Data;
use kinetree_formats::json::q_from_json;
use serde_json::{json, Value};

use super::kinematics::model_spec;
use crate::batch::write_readable;
use crate::source;

pub fn run_workspace(m: &ArgMatches) -> anyhow::Result<ExitCode> {
    let src = source::load(model_spec(m), false)?;
    src.print_warnings();
    let model = &src.model;
    let tip = source::frame_named(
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
    let samples = *m.get_one::<usize>("samples").unwrap_or(&100_000);
    if samples == 0 || samples > 1_000_000_000 {
        bail!("--samples must be between 1 and 1e9, got {samples}");
    }
    let voxel = m.get_one::<f64>("voxel").copied();
    if let Some(v) = voxel {
        if !(v.is_finite() && v > 0.0) {
            bail!("--voxel must be a positive length (m), got {v}");
        }
    }
    let out = m.get_one::<String>("out");
    let options = WorkspaceOptions {
        samples,
        voxel,
        seed: *m.get_one::<u64>("seed").unwrap_or(&1),
        base,
        keep_points: out.is_some(),
        ..Default::default()
    };
    let t0 = Instant::now();
    let map = sample_workspace(model, tip, &options).map_err(|e| anyhow!("{e}"))?;
    let seconds = t0.elapsed().as_secs_f64();
    if let Some(path) = out {
        write_points(path, &map.points)?;
    }
    let mut result = json!({
        "samples": map.samples,
        "voxel": map.voxel,
        "bounds": {"min": map.min.0, "max": map.max.0},
        "reach": map.reach,
        "voxels": map.counts.len(),
        "max_dexterity": map.dexterity.iter().map(|(_, d)| *d).max().unwrap_or(0),
        "seconds": seconds,
        "samples_per_second": map.samples as f64 / seconds.max(1e-12),
    });
    match &map.planar {
        Some(p) => {
            result["area"] = json!(p.area);
            result["plane_normal"] = json!(p.normal.0);
        }
        None => result["volume"] = json!(map.volume),
    }
    if m.get_flag("json") {
        let mut text = String::new();
        write_readable(&result, 0, &mut text);
        println!("{text}");
    } else {
        match &map.planar {
            Some(p) => println!(
                "area {:.6} m² (planar chain, normal {:?})",
                p.area, p.normal.0
            ),
            None => println!("volume {:.6} m³", map.volume),
        }
        println!("reach {:.6} m", map.reach);
        println!("bounds min {:?} max {:?}", map.min.0, map.max.0);
        println!(
            "samples {} in {:.3} s ({:.2e} per second), voxel {} m, {} voxels",
            map.samples,
            seconds,
            map.samples as f64 / seconds.max(1e-12),
            map.voxel,
            map.counts.len()
        );
    }
    Ok(ExitCode::SUCCESS)
}

fn write_points(path: &str, points: &[kinetree::math::Vec3]) -> anyhow::Result<()> {
    let f = std::fs::File::create(path).with_context(|| format!("{path}: cannot create"))?;
    let mut w = std::io::BufWriter::new(f);
    if path.to_ascii_lowercase().ends_with(".ply") {
        writeln!(w, "ply\nformat ascii 1.0\nelement vertex {}\nproperty double x\nproperty double y\nproperty double z\nend_header", points.len())?;
        for p in points {
            writeln!(w, "{} {} {}", p.0[0], p.0[1], p.0[2])?;
        }
    } else if path.to_ascii_lowercase().ends_with(".csv") {
        writeln!(w, "x,y,z")?;
        for p in points {
            writeln!(w, "{},{},{}", p.0[0], p.0[1], p.0[2])?;
        }
    } else {
        bail!("{path}: expected a .ply or .csv file");
    }
    w.flush()?;
    Ok(())
}

pub fn run_manipulability(m: &ArgMatches) -> anyhow::Result<ExitCode> {
    let src = source::load(model_spec(m), m.get_flag("floating-base"))?;
    src.print_warnings();
    let model = &src.model;
    let tip = source::frame_named(
        model,
        &src.label,
        m.get_one::<String>("frame")
            .map(String::as_str)
            .unwrap_or(""),
    )?;
    let q_json: Value = match m.get_one::<String>("q") {
        Some(t) => serde_json::from_str(t).map_err(|e| anyhow!("--q: not JSON: {e}"))?,
        None => json!({}),
    };
    let q = q_from_json(model, &q_json).map_err(|e| anyhow!("--q: {e}"))?;
    let rows = match m.get_one::<String>("rows").map(String::as_str) {
        Some("position") => Rows::Position,
        Some("planar-xy") => Rows::PlanarXy,
        _ => Rows::All,
    };
    let mut data = Data::new(model);
    let c = conditioning(model, &mut data, &q, tip, rows).map_err(|e| anyhow!("{e}"))?;
    let finite = |x: f64| if x.is_finite() { json!(x) } else { Value::Null };
    let v = json!({
        "manipulability": c.manipulability,
        "condition_number": finite(c.condition_number),
        "min_singular_value": c.min_singular_value,
        "singular_values": c.singular_values,
        "weakest_direction": &c.weakest_direction[..c.singular_values.len()],
    });
    let mut text = String::new();
    write_readable(&v, 0, &mut text);
    println!("{text}");
    Ok(ExitCode::SUCCESS)
}
