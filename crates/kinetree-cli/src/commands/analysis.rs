//! `kinetree workspace` and `kinetree manipulability`.

use std::io::Write;
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{anyhow, bail, Context};
use clap::{Arg, ArgAction, ArgMatches, Command};
use kinetree::analysis::{
    conditioning, estimate_volume, Rows, VolumeOptions, WorkspaceMap, WorkspaceOptions,
};
use kinetree::math::Real;
use kinetree::Data;
use kinetree_formats::json::q_from_json;
use serde_json::{json, Value};

use crate::args::{floating_arg, model_arg};
use crate::batch::write_readable;
use crate::source;
use crate::source::model_spec;

/// The `workspace` subcommand and its arguments.
pub fn workspace_command() -> Command {
    // The library's defaults, stated once there.
    let d = kinetree::analysis::WorkspaceOptions::default();
    let v = kinetree::analysis::VolumeOptions::default();
    Command::new("workspace")
        .about("Where a frame can reach: Monte Carlo over the joint limits; volume (or area), bounds, reach")
        .arg(model_arg())
        .arg(Arg::new("frame").long("frame").value_name("LINK").required(true))
        .arg(Arg::new("base").long("base").value_name("LINK").help("express points in this link's frame (its joints held at neutral)"))
        .arg(Arg::new("samples").long("samples").value_name("N").default_value(d.samples.to_string()).value_parser(clap::value_parser!(usize)).help("samples to draw; alone, exactly N; by default the start, doubled until the volume converges"))
        .arg(Arg::new("precision").long("precision").value_name("FRACTION").value_parser(clap::value_parser!(f64)).help(format!("double the samples until the last doubling changes the volume by at most this fraction [default: {}]", v.precision)))
        .arg(Arg::new("max-samples").long("max-samples").value_name("N").value_parser(clap::value_parser!(usize)).help(format!("the most samples a converging run draws [default: {}]", v.max_samples)))
        .arg(Arg::new("voxel").long("voxel").value_name("M").value_parser(clap::value_parser!(f64)).help(format!("voxel edge (m); default {}% of the reach bound", kinetree::analysis::volume::DEFAULT_VOXEL_FRACTION * 100.0)))
        .arg(Arg::new("seed").long("seed").value_name("S").default_value(d.seed.to_string()).value_parser(clap::value_parser!(u64)))
        .arg(Arg::new("out").long("out").value_name("points.ply|points.csv").help("write every sampled point"))
        .arg(Arg::new("plot").long("plot").value_name("OUT.png").help("draw the reached voxels: top, front and side views"))
        .arg(Arg::new("json").long("json").action(ArgAction::SetTrue).help("print JSON"))
}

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
    let precision = *m.get_one::<f64>("precision").unwrap_or(&0.01);
    if !(precision.is_finite() && precision > 0.0 && precision < 1.0) {
        bail!("--precision must be a fraction in (0, 1), got {precision}");
    }
    let max_samples = *m.get_one::<usize>("max-samples").unwrap_or(&64_000_000);
    // Samples given alone: exactly that many. Otherwise: doubled until converged.
    let adaptive = !crate::args::given(m, "samples") || crate::args::given(m, "precision");
    let volume_options = VolumeOptions {
        precision,
        max_samples: max_samples.max(samples),
        adaptive,
    };
    let out = m.get_one::<String>("out");
    let plot = m.get_one::<String>("plot");
    if let Some(p) = plot {
        if !p.to_ascii_lowercase().ends_with(".png") {
            bail!("--plot: expected a .png file, got {p}");
        }
    }
    let progress = std::sync::Arc::new(std::sync::atomic::AtomicUsize::new(0));
    let options = WorkspaceOptions {
        progress: Some(progress.clone()),
        samples,
        voxel,
        seed: *m.get_one::<u64>("seed").unwrap_or(&1),
        base,
        keep_points: out.is_some(),
        ..Default::default()
    };
    let t0 = Instant::now();
    // The most work an adaptive run can do: its halves and full runs to the cap.
    let most = if adaptive {
        3 * volume_options.max_samples
    } else {
        2 * samples
    };
    let bar = crate::progress::Bar::start(progress.clone(), most, "samples");
    let result = estimate_volume(model, tip, &options, &volume_options);
    bar.finish();
    let (map, estimate) = result.map_err(|e| anyhow!("{e}"))?;
    let seconds = t0.elapsed().as_secs_f64();
    let drawn = progress.load(std::sync::atomic::Ordering::Relaxed);
    if let Some(path) = out {
        write_points(path, &map.points)?;
    }
    if let Some(path) = plot {
        let frame_name = m
            .get_one::<String>("frame")
            .map(String::as_str)
            .unwrap_or("");
        std::fs::write(path, plot_workspace(&map, frame_name).png())
            .with_context(|| format!("{path}: cannot write"))?;
    }
    let mut result = json!({
        "samples": estimate.samples,
        "voxel": map.voxel,
        "bounds": {"min": map.min.0, "max": map.max.0},
        "reach": map.reach,
        "voxels": map.counts.len(),
        "max_dexterity": map.dexterity.iter().map(|(_, d)| *d).max().unwrap_or(0),
        "seconds": seconds,
        // Every run's samples: the halves and the doublings before the last.
        "samples_drawn": drawn,
        "samples_per_second": drawn as f64 / seconds.max(1e-12),
    });
    match &map.planar {
        Some(p) => {
            result["area"] = json!(p.area);
            result["plane_normal"] = json!(p.normal.0);
        }
        None => {
            result["volume"] = json!(estimate.volume);
            result["volume_uncertainty"] = json!(estimate.uncertainty);
            result["volume_halves"] = json!(estimate.halves);
            result["reached_voxels_volume"] = json!(estimate.reached);
            result["converged"] = json!(estimate.converged);
            result["precision"] = json!(precision);
            if !estimate.converged {
                let change = 100.0
                    * (estimate.volume - 0.5 * (estimate.halves[0] + estimate.halves[1])).abs()
                    / estimate.volume.max(Real::MIN_POSITIVE);
                eprintln!(
                    "warning: the volume has not converged: doubling to {} samples still changed it by {change:.1} % (more than --precision {:.1} %); give more --samples or --max-samples",
                    estimate.samples,
                    100.0 * precision
                );
            }
        }
    }
    if m.get_flag("json") {
        let mut text = String::new();
        write_readable(&result, 0, &mut text);
        outln!("{text}")?;
    } else {
        match &map.planar {
            Some(p) => outln!(
                "area {:.6} m² (planar chain, normal {:?})",
                p.area,
                p.normal.0
            )?,
            None => outln!(
                "volume {:.4} ± {:.4} m³ (halves {:.4}, {:.4}; {})",
                estimate.volume,
                estimate.uncertainty,
                estimate.halves[0],
                estimate.halves[1],
                if estimate.converged {
                    "converged"
                } else {
                    "not converged"
                }
            )?,
        }
        outln!("reach {:.6} m", map.reach)?;
        outln!("bounds min {:?} max {:?}", map.min.0, map.max.0)?;
        outln!(
            "samples {} (of {drawn} drawn in {:.3} s, {:.2e} per second), voxel {} m, {} voxels",
            map.samples,
            seconds,
            drawn as f64 / seconds.max(1e-12),
            map.voxel,
            map.counts.len()
        )?;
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

/// The `manipulability` subcommand and its arguments.
pub fn manipulability_command() -> Command {
    Command::new("manipulability")
        .about(
            "Yoshikawa manipulability, condition number and singular values of a frame's Jacobian",
        )
        .arg(model_arg())
        .arg(floating_arg())
        .arg(
            Arg::new("frame")
                .long("frame")
                .value_name("LINK")
                .required(true),
        )
        .arg(
            Arg::new("q")
                .long("q")
                .value_name("JSON")
                .help("joint values keyed by name (default neutral)"),
        )
        .arg(
            Arg::new("rows")
                .long("rows")
                .default_value("all")
                .value_parser(["all", "position", "planar-xy"]),
        )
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
    outln!("{text}")?;
    Ok(ExitCode::SUCCESS)
}

/// Three views of the reached voxels (top x–y, front x–z, side y–z), darker
/// where more samples landed, with the extent of each axis in metres.
pub fn plot_workspace(map: &WorkspaceMap, frame: &str) -> crate::picture::canvas::Canvas {
    use crate::picture::canvas::{Canvas, BLACK, GREY, WHITE};
    let (panel, margin, top) = (360i64, 60i64, 70i64);
    let width = 3 * panel + 4 * margin;
    let height = top + panel + margin + 20;
    let mut c = Canvas::new(width as u32, height as u32, WHITE);
    let size = match &map.planar {
        Some(p) => format!("area {:.4} m2", p.area),
        None => format!("volume {:.4} m3", map.volume),
    };
    let title = format!(
        "workspace of {frame}: {size}, reach {:.3} m, {} samples",
        map.reach, map.samples
    );
    c.text(margin, 20, &title, 2, BLACK);
    let views = [
        ("top (x, y)", 0usize, 1usize),
        ("front (x, z)", 0, 2),
        ("side (y, z)", 1, 2),
    ];
    for (v, (name, a, b)) in views.iter().enumerate() {
        let x0 = margin + v as i64 * (panel + margin);
        let (lo_a, hi_a) = (map.min.0[*a], map.max.0[*a]);
        let (lo_b, hi_b) = (map.min.0[*b], map.max.0[*b]);
        // Equal scale on both axes, the larger range filling the panel.
        let span = (hi_a - lo_a).max(hi_b - lo_b).max(1e-9);
        let px = panel as f64 / span;
        let (ca, cb) = (0.5 * (lo_a + hi_a), 0.5 * (lo_b + hi_b));
        let to_px = |pa: f64, pb: f64| {
            (
                x0 as f64 + panel as f64 / 2.0 + (pa - ca) * px,
                top as f64 + panel as f64 / 2.0 - (pb - cb) * px,
            )
        };
        let mut density = vec![0u64; (panel * panel) as usize];
        for (k, n) in &map.counts {
            let p = |i: usize| (k[i] as f64 + 0.5) * map.voxel;
            let (x, y) = to_px(p(*a), p(*b));
            let (xi, yi) = (x as i64 - x0, y as i64 - top);
            if (0..panel).contains(&xi) && (0..panel).contains(&yi) {
                density[(yi * panel + xi) as usize] += u64::from(*n);
            }
        }
        let max = density.iter().copied().max().unwrap_or(1).max(1) as f64;
        // A voxel can be larger than a pixel: paint each over its footprint.
        let dot = (map.voxel * px).ceil().max(1.0) as i64;
        for yi in 0..panel {
            for xi in 0..panel {
                let n = density[(yi * panel + xi) as usize];
                if n > 0 {
                    let t = ((1.0 + n as f64).ln() / (1.0 + max).ln()).clamp(0.0, 1.0);
                    let shade = [
                        (200.0 - 170.0 * t) as u8,
                        (220.0 - 150.0 * t) as u8,
                        (255.0 - 100.0 * t) as u8,
                    ];
                    c.fill_rect(x0 + xi, top + yi, dot, dot, shade);
                }
            }
        }
        // Frame, axis extents and the view's name.
        c.line(
            (x0 as f64, top as f64),
            ((x0 + panel) as f64, top as f64),
            1,
            GREY,
        );
        c.line(
            (x0 as f64, (top + panel) as f64),
            ((x0 + panel) as f64, (top + panel) as f64),
            1,
            GREY,
        );
        c.line(
            (x0 as f64, top as f64),
            (x0 as f64, (top + panel) as f64),
            1,
            GREY,
        );
        c.line(
            ((x0 + panel) as f64, top as f64),
            ((x0 + panel) as f64, (top + panel) as f64),
            1,
            GREY,
        );
        let axis = ["x", "y", "z"];
        let (la, _) = to_px(lo_a, cb);
        let (ha, _) = to_px(hi_a, cb);
        let (_, lb) = to_px(ca, lo_b);
        let (_, hb) = to_px(ca, hi_b);
        let below = top + panel + 6;
        c.text(la as i64, below, &format!("{lo_a:.2}"), 1, BLACK);
        let hi_label = format!("{hi_a:.2} m");
        c.text(
            ha as i64 - Canvas::text_width(&hi_label, 1),
            below,
            &hi_label,
            1,
            BLACK,
        );
        if lb - hb > 16.0 {
            c.text(x0 - 44, lb as i64 - 8, &format!("{lo_b:.2}"), 1, BLACK);
        }
        c.text(x0 - 44, hb as i64, &format!("{hi_b:.2}"), 1, BLACK);
        c.text(x0 + panel / 2 - 4, below + 12, axis[*a], 2, BLACK);
        c.text(x0 - 20, top + panel / 2, axis[*b], 2, BLACK);
        c.text(x0, top - 18, name, 2, BLACK);
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;
    use kinetree::analysis::sample_workspace;
    use kinetree::model::builtin;

    #[test]
    fn the_plot_shows_the_reached_disc() {
        let model = builtin::planar2();
        let tip = model.frame_id("tip").expect("tip");
        let options = WorkspaceOptions {
            samples: 200_000,
            ..Default::default()
        };
        let map = sample_workspace(&model, tip, &options).expect("map");
        let png = plot_workspace(&map, "tip").png();
        let (w, h, rgb) = crate::picture::png::tests::decode(&png);
        assert_eq!((w, h), (3 * 360 + 4 * 60, 70 + 360 + 60 + 20));
        let at = |x: u32, y: u32| {
            let i = 3 * (y * w + x) as usize;
            [rgb[i], rgb[i + 1], rgb[i + 2]]
        };
        // Top view: the disc of radius 2 m fills the panel (360 px for 4 m).
        let (cx, cy) = (60 + 180, 70 + 180);
        assert_ne!(
            at(cx + 90, cy),
            [255, 255, 255],
            "1 m from the base is reached"
        );
        assert_ne!(
            at(cx, cy - 170),
            [255, 255, 255],
            "1.9 m from the base is reached"
        );
        assert_eq!(
            at(cx + 175, cy - 175),
            [255, 255, 255],
            "the panel's corner is not"
        );
    }
}
