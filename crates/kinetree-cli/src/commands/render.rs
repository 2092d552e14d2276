//! `kinetree render` (a pose, or a strip of a clip's frames) and
//! `kinetree plot` (a clip's joint angles over time), as PNG or SVG.

use std::process::ExitCode;

use anyhow::{anyhow, bail};
use clap::{Arg, ArgAction, ArgMatches, Command};
use kinetree::animation::{Clip, Interpolation, Wrap};
use kinetree::math::Real;
use kinetree::Data;
use kinetree_formats::bvh::Channel;
use kinetree_formats::json::q_from_json;

use crate::args::{floating_arg, model_arg};
use crate::picture::canvas::{BLACK, GREY, WHITE};
use crate::picture::drawing::Drawing;
use crate::picture::skeleton::{draw, extent, nice_step, skeleton, Camera, Style, View};
use crate::source::model_spec;
use crate::source::{self, Source};

/// `WxH`, each within 16 ..= 8192.
pub fn parse_size(s: &str) -> anyhow::Result<(u32, u32)> {
    let bad = || anyhow!("--size `{s}`: expected WxH in pixels, e.g. 800x600 (16 to 8192 each)");
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(bad)?;
    let (w, h): (u32, u32) = (
        w.trim().parse().map_err(|_| bad())?,
        h.trim().parse().map_err(|_| bad())?,
    );
    if !(16..=8192).contains(&w) || !(16..=8192).contains(&h) {
        return Err(bad());
    }
    Ok((w, h))
}

/// A source's clip: a BVH's motion, or a glTF's first animation.
pub fn clip_of(src: &Source) -> anyhow::Result<Option<Clip>> {
    match src.bvh.as_deref() {
        Some((bvh, skeleton)) => Ok(Some(
            bvh.clip(skeleton)
                .map_err(|e| anyhow!("{}: {e}", src.label))?,
        )),
        None => Ok(src.clip.clone()),
    }
}

fn numbers(m: &ArgMatches, name: &str) -> anyhow::Result<Option<Vec<Real>>> {
    m.get_one::<String>(name)
        .map(|s| {
            s.split(',')
                .map(|p| {
                    p.trim()
                        .parse::<Real>()
                        .ok()
                        .filter(|x| x.is_finite())
                        .ok_or_else(|| anyhow!("--{name}: `{p}` is not a finite number"))
                })
                .collect()
        })
        .transpose()
}

/// The `render` subcommand and its arguments.
pub fn render_command() -> Command {
    Command::new("render")
        .about("Draws a pose, or a strip of a BVH clip's frames, to PNG or SVG")
        .arg(model_arg())
        .arg(floating_arg())
        .arg(
            Arg::new("q")
                .long("q")
                .value_name("JSON")
                .help("joint values keyed by name (default neutral, or the clip's first frame)"),
        )
        .arg(
            Arg::new("time")
                .long("time")
                .value_name("T")
                .allow_negative_numbers(true)
                .help("a clip's pose at T seconds"),
        )
        .arg(
            Arg::new("times")
                .long("times")
                .value_name("LIST")
                .help("a strip: a clip's poses at these times (s), comma-separated"),
        )
        .arg(
            Arg::new("frames")
                .long("frames")
                .value_name("LIST")
                .help("a strip: a BVH clip's frames by index, comma-separated"),
        )
        .arg(
            Arg::new("camera")
                .long("camera")
                .value_name("VIEW")
                .default_value("iso")
                .help("front, side, back, top, iso, or AZ,EL in degrees"),
        )
        .arg(
            Arg::new("size")
                .long("size")
                .value_name("WxH")
                .default_value("800x600")
                .help("pixels per panel"),
        )
        .arg(
            Arg::new("up")
                .long("up")
                .value_parser(["y", "z"])
                .help("the up axis (default y for BVH and glTF, z otherwise)"),
        )
        .arg(
            Arg::new("axes")
                .long("axes")
                .action(ArgAction::SetTrue)
                .help("draw each joint's axes (x red, y green, z blue)"),
        )
        .arg(
            Arg::new("labels")
                .long("labels")
                .action(ArgAction::SetTrue)
                .help("name the joints"),
        )
        .arg(
            Arg::new("no-grid")
                .long("no-grid")
                .action(ArgAction::SetTrue)
                .help("no floor grid"),
        )
        .arg(
            Arg::new("out")
                .long("out")
                .short('o')
                .value_name("OUT.png|OUT.svg")
                .required(true),
        )
}

pub fn run_render(m: &ArgMatches) -> anyhow::Result<ExitCode> {
    let src = source::load(model_spec(m), m.get_flag("floating-base"))?;
    src.print_warnings();
    let model = &src.model;
    let out = m
        .get_one::<String>("out")
        .ok_or_else(|| anyhow!("-o OUT.png|OUT.svg is required"))?;
    let (w, h) = parse_size(
        m.get_one::<String>("size")
            .map_or("800x600", String::as_str),
    )?;
    let view = View::parse(m.get_one::<String>("camera").map_or("iso", String::as_str))?;
    let style = Style {
        axes: m.get_flag("axes"),
        labels: m.get_flag("labels"),
        grid: !m.get_flag("no-grid"),
    };
    let clip = clip_of(&src)?;
    // The configurations to draw, one panel each.
    let mut configurations: Vec<(Option<Real>, Vec<Real>)> = Vec::new();
    let times: Option<Vec<Real>> = match (
        numbers(m, "time")?,
        numbers(m, "times")?,
        numbers(m, "frames")?,
    ) {
        (Some(t), None, None) | (None, Some(t), None) => Some(t),
        (None, None, Some(frames)) => {
            let Some(b) = src.bvh.as_deref() else {
                bail!("--frames needs a BVH clip; give --q for a model");
            };
            let ft = b.0.frame_time;
            Some(frames.iter().map(|f| f * ft).collect())
        }
        (None, None, None) => None,
        _ => bail!("give one of --time, --times or --frames"),
    };
    match (times, &clip) {
        (Some(ts), Some(clip)) => {
            if ts.len() > 64 {
                bail!("at most 64 frames in a strip, got {}", ts.len());
            }
            for t in ts {
                let mut q = vec![0.0; model.nq()];
                clip.sample(model, t, Interpolation::Linear, Wrap::Clamp, &mut q)
                    .map_err(|e| anyhow!("{e}"))?;
                configurations.push((Some(t), q));
            }
        }
        (Some(_), None) => {
            bail!("--time, --times and --frames need a clip (a BVH file); give --q for a model")
        }
        (None, _) => {
            let q = match m.get_one::<String>("q") {
                Some(text) => {
                    let v: serde_json::Value =
                        serde_json::from_str(text).map_err(|e| anyhow!("--q: not JSON: {e}"))?;
                    q_from_json(model, &v).map_err(|e| anyhow!("--q: {e}"))?
                }
                None => src.start_q(clip.as_ref()),
            };
            configurations.push((None, q));
        }
    }
    let mut data = Data::new(model);
    let skeletons: Vec<_> = configurations
        .iter()
        .map(|(_, q)| skeleton(model, &mut data, q))
        .collect::<Result<_, _>>()?;
    let all: Vec<_> = skeletons
        .iter()
        .flat_map(|s| s.points.iter().copied())
        .collect();
    let size = extent(&all);
    let n = skeletons.len() as u32;
    if u64::from(w) * u64::from(n) * u64::from(h) > 64 << 20 {
        bail!("{n} panels of {w}x{h} is over 64 million pixels; make --size smaller or the strip shorter");
    }
    let mut d = Drawing::new(w * n, h, WHITE);
    let up = src.y_up(m.get_one::<String>("up").map(String::as_str));
    for (k, (s, (t, _))) in skeletons.iter().zip(&configurations).enumerate() {
        let origin = ((k as u32 * w) as Real, 0.0);
        // Every panel frames the points of all frames, so they compare.
        let cam = Camera::framing(view, up, &all, (w, h), origin);
        draw(&mut d, &cam, s, style, size);
        if let Some(t) = t {
            d.text((origin.0 + 8.0, 8.0), &format!("t = {t:.3} s"), 14.0, BLACK);
        }
        if k > 0 {
            d.line((origin.0, 0.0), (origin.0, h as Real), 1.0, GREY);
        }
    }
    d.write(out)?;
    Ok(ExitCode::SUCCESS)
}

const SERIES: [[u8; 3]; 8] = [
    [31, 119, 180],
    [255, 127, 14],
    [44, 160, 44],
    [214, 39, 40],
    [148, 103, 189],
    [140, 86, 75],
    [227, 119, 194],
    [23, 190, 207],
];

/// "Nice" tick values covering [lo, hi].
fn ticks(lo: Real, hi: Real) -> Vec<Real> {
    let step = nice_step((hi - lo) / 5.0);
    let mut t = (lo / step).ceil() * step;
    let mut out = Vec::new();
    while t <= hi + 1e-9 * step && out.len() < 50 {
        out.push(if t.abs() < 1e-12 * step { 0.0 } else { t });
        t += step;
    }
    out
}

/// The `plot` subcommand and its arguments.
pub fn plot_command() -> Command {
    Command::new("plot")
        .about("Plots a BVH clip's joint angles (degrees) or effector positions over time, keys marked, to PNG or SVG")
        .arg(model_arg())
        .arg(Arg::new("joints").long("joints").value_name("LIST").help("joint names, comma-separated (default the first nine rotation channels)"))
        .arg(Arg::new("effectors").long("effectors").value_name("LINKS").conflicts_with("joints").help("plot these links' positions (x, y, z in the file's units) instead"))
        .arg(Arg::new("size").long("size").value_name("WxH").default_value("1000x500"))
        .arg(Arg::new("out").long("out").short('o').value_name("OUT.png|OUT.svg").required(true))
}

pub fn run_plot(m: &ArgMatches) -> anyhow::Result<ExitCode> {
    let spec = model_spec(m);
    let src = source::load(spec, false)?;
    src.print_warnings();
    let Some((bvh, _)) = src.bvh.as_deref() else {
        bail!("{spec}: plot needs a clip (a BVH file)");
    };
    let out = m
        .get_one::<String>("out")
        .ok_or_else(|| anyhow!("-o OUT.png|OUT.svg is required"))?;
    let (w, h) = parse_size(
        m.get_one::<String>("size")
            .map_or("1000x500", String::as_str),
    )?;
    let wanted: Option<Vec<&str>> = m
        .get_one::<String>("joints")
        .map(|s| s.split(',').map(str::trim).collect());
    if let Some(names) = &wanted {
        for n in names {
            if !bvh.joints.iter().any(|j| j.name == *n) {
                let all: Vec<&str> = bvh.joints.iter().map(|j| j.name.as_str()).collect();
                bail!(
                    "{spec}: no joint named `{n}`; joints are: {}",
                    all.join(", ")
                );
            }
        }
    }
    let frames = bvh.frame_count;
    let ft = bvh.frame_time;
    let duration = (frames.max(1) - 1) as Real * ft;
    // Curves, one value per frame: effector positions, or rotation channels in degrees.
    let mut series: Vec<(String, Vec<Real>)> = Vec::new();
    let y_label;
    if let Some(links) = m.get_one::<String>("effectors") {
        let (_, skeleton) = src.bvh.as_deref().ok_or_else(|| anyhow!("no BVH"))?;
        let model = &skeleton.model;
        let mut ids = Vec::new();
        for name in links.split(',').map(str::trim) {
            ids.push((name, source::frame_named(model, spec, name)?));
        }
        let mut data = Data::new(model);
        let mut q = vec![0.0; model.nq()];
        let mut curves = vec![Vec::with_capacity(frames); 3 * ids.len()];
        for f in 0..frames {
            bvh.frame_q(skeleton, f, &mut q);
            kinetree::kinematics::frames_forward_kinematics(model, &mut data, &q)
                .map_err(|e| anyhow!("{e}"))?;
            for (k, (_, id)) in ids.iter().enumerate() {
                let p = data.world_from_frame[*id].translation;
                for a in 0..3 {
                    curves[3 * k + a].push(p.0[a]);
                }
            }
        }
        for (k, (name, _)) in ids.iter().enumerate() {
            for (a, axis) in ["x", "y", "z"].iter().enumerate() {
                series.push((
                    format!("{name}.{axis}"),
                    std::mem::take(&mut curves[3 * k + a]),
                ));
            }
        }
        y_label = "position (file units)";
    } else {
        // The chosen joints' rotation channels (default: the first nine).
        for j in &bvh.joints {
            let chosen = wanted.as_ref().is_none_or(|w| w.contains(&j.name.as_str()));
            for (k, c) in j.channels.iter().enumerate() {
                if chosen && matches!(c, Channel::Rotation(_)) {
                    let col = j.channel_start + k;
                    let values = (0..frames).map(|f| bvh.row(f)[col]).collect();
                    series.push((format!("{}.{}", j.name, c.name()), values));
                }
            }
        }
        if wanted.is_none() {
            series.truncate(9);
        }
        y_label = "angle (deg)";
    }
    if series.is_empty() {
        bail!("{spec}: the chosen joints have no rotation channels");
    }
    if series.len() > SERIES.len() * 4 {
        bail!(
            "{spec}: {} curves is too many for one plot; choose --joints or fewer --effectors",
            series.len()
        );
    }
    let (mut lo, mut hi) = (Real::INFINITY, Real::NEG_INFINITY);
    for (_, values) in &series {
        for &v in values {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    if !(lo.is_finite() && hi.is_finite()) {
        bail!("{spec}: no values to plot");
    }
    if hi - lo < 1e-9 {
        lo -= 1.0;
        hi += 1.0;
    }
    let legend_width = series
        .iter()
        .map(|(n, _)| Drawing::text_width(n, 14.0))
        .fold(0.0, Real::max)
        + 40.0;
    let (left, right, top, bottom) = (
        70.0,
        w as Real - legend_width - 20.0,
        50.0,
        h as Real - 50.0,
    );
    if right - left < 100.0 {
        bail!("--size is too small for the legend");
    }
    let mut d = Drawing::new(w, h, WHITE);
    let x_of = |t: Real| left + (right - left) * t / duration.max(1e-12);
    let y_of = |v: Real| bottom - (bottom - top) * (v - lo) / (hi - lo);
    let file = std::path::Path::new(spec)
        .file_name()
        .map_or(spec.into(), |f| f.to_string_lossy());
    let what = if y_label.starts_with("angle") {
        "joint angles"
    } else {
        "effector positions"
    };
    d.text((left, 12.0), &format!("{file}: {what}"), 14.0, BLACK);
    for t in ticks(0.0, duration) {
        d.line((x_of(t), bottom), (x_of(t), top), 1.0, [230, 230, 230]);
        let label = format!("{t}");
        d.text(
            (
                x_of(t) - Drawing::text_width(&label, 7.0) / 2.0,
                bottom + 6.0,
            ),
            &label,
            7.0,
            BLACK,
        );
    }
    for v in ticks(lo, hi) {
        d.line((left, y_of(v)), (right, y_of(v)), 1.0, [230, 230, 230]);
        let label = format!("{v}");
        d.text(
            (left - 8.0 - Drawing::text_width(&label, 7.0), y_of(v) - 3.0),
            &label,
            7.0,
            BLACK,
        );
    }
    d.line((left, bottom), (right, bottom), 1.5, BLACK);
    d.line((left, bottom), (left, top), 1.5, BLACK);
    d.text(
        ((left + right) / 2.0 - 40.0, bottom + 24.0),
        "time (s)",
        14.0,
        BLACK,
    );
    d.text((8.0, top - 16.0), y_label, 7.0, BLACK);
    // Keys: the file's frames, marked where they are far enough apart to see.
    let mark_keys = (right - left) / frames.max(1) as Real >= 4.0;
    for (k, (name, values)) in series.iter().enumerate() {
        let color = SERIES[k % SERIES.len()];
        let pts: Vec<(Real, Real)> = values
            .iter()
            .copied()
            .enumerate()
            .map(|(f, v)| (x_of(f as Real * ft), y_of(v)))
            .collect();
        for p in pts.windows(2) {
            d.line(p[0], p[1], 2.0, color);
        }
        if mark_keys {
            for p in &pts {
                d.disc(*p, 3.0, color);
            }
        }
        let y = top + 8.0 + 20.0 * k as Real;
        d.line((right + 15.0, y + 7.0), (right + 35.0, y + 7.0), 3.0, color);
        d.text((right + 40.0, y), name, 14.0, BLACK);
    }
    d.write(out)?;
    Ok(ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::picture::skeleton::{JOINT, ROOT};
    use kinetree::model::builtin;

    /// The planar arm straight along x: from the front, its root (the first
    /// joint, at the origin) and tip lie on a horizontal line, drawn where
    /// the camera puts them.
    #[test]
    fn the_root_and_joints_are_drawn_where_the_camera_puts_them() {
        let model = builtin::planar2();
        let mut data = Data::new(&model);
        let s = skeleton(&model, &mut data, &[0.0, 0.0]).unwrap();
        let view = View::parse("front").unwrap();
        let cam = Camera::framing(view, false, &s.points, (400, 300), (0.0, 0.0));
        let mut d = Drawing::new(400, 300, WHITE);
        draw(&mut d, &cam, &s, Style::default(), extent(&s.points));
        let c = d.canvas();
        assert_eq!((c.width, c.height), (400, 300));
        let (rx, ry) = cam.project(s.points[s.root]);
        // The arm spans 2 m over 80 % of 400 px, centered: 160 px a metre,
        // the root 160 px left of the middle.
        assert!((rx - 40.0).abs() < 1.0, "root at {rx}");
        assert!((ry - 150.0).abs() < 1.0, "root at {ry}");
        assert_eq!(c.get(rx.round() as i64, ry.round() as i64), Some(ROOT));
        let tip = s.points.last().unwrap();
        let (tx, ty) = cam.project(*tip);
        assert!(
            (tx - 360.0).abs() < 1.0 && (ty - 150.0).abs() < 1.0,
            "tip at {tx}, {ty}"
        );
        assert_eq!(c.get(tx.round() as i64, ty.round() as i64), Some(JOINT));
        // Not blank: bones between.
        let bone = c.get(((rx + tx) / 2.0) as i64, ty as i64).unwrap();
        assert_ne!(bone, WHITE);
        assert_eq!(c.get(5, 5), Some(WHITE));
        let svg = d.svg().unwrap();
        assert!(svg.starts_with("<svg") && svg.contains("<circle") && svg.contains("<line"));
    }

    #[test]
    fn sizes_and_views_are_checked() {
        assert_eq!(parse_size("640x480").unwrap(), (640, 480));
        for bad in ["640", "0x10", "10x99999", "axb", "-5x5"] {
            assert!(parse_size(bad).is_err(), "{bad}");
        }
        assert!(View::parse("30,20").is_ok());
        assert!(View::parse("sideways").is_err());
        assert!(View::parse("0,95").is_err());
        assert!(View::parse("nan,0").is_err());
        assert_eq!(
            ticks(0.0, 1.0),
            vec![0.0, 0.2, 0.4, 0.6000000000000001, 0.8, 1.0]
        );
    }
}
