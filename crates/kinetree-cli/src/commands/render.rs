//! `kinetree render` (a pose, or a strip of a clip's frames) and
//! `kinetree plot` (a clip's joint angles over time), as PNG or SVG.

use std::process::ExitCode;

use anyhow::{anyhow, bail, Context};
use clap::{Arg, ArgAction, ArgMatches, Command};
use kinetree::animation::{Clip, Interpolation, Wrap};
use kinetree::math::Real;
use kinetree::Data;
use kinetree_formats::bvh::Channel;
use kinetree_formats::json::q_from_json;

use crate::args::{floating_arg, model_arg};
use crate::picture::canvas::{Canvas, BLACK, GREY, WHITE};
use crate::picture::drawing::Drawing;
use crate::picture::lit::{self, Triangle};
use crate::picture::skeleton::{draw, extent, nice_step, skeleton, Camera, Style, View};
use crate::source::model_spec;
use crate::source::{self, Layer, Source};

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
            Arg::new("view-camera")
                .long("view-camera")
                .value_name("AZ,EL,DIST,CX,CY,CZ")
                .allow_negative_numbers(true)
                .conflicts_with("camera")
                .help("the perspective camera of `kinetree view` (its state.camera: azimuth and elevation in radians, distance, and the centre in its z-up space), for the picture the viewer shows"),
        )
        .arg(
            Arg::new("style")
                .long("style")
                .value_parser(["auto", "lines", "meshes"])
                .default_value("auto")
                .help("lines: bones and joints; meshes: lit shapes (a skeleton's shaded bones, a glTF's skinned mesh); auto: meshes for a PNG of a model that has shapes or a skinned mesh, lines otherwise (SVG is always lines)"),
        )
        .arg(
            Arg::new("layer")
                .long("layer")
                .value_parser(["visual", "collision"])
                .default_value("visual")
                .help("with meshes: what the model looks like, or what it collides with"),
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
    let view_camera: Option<[Real; 6]> = numbers(m, "view-camera")?
        .map(|v| {
            <[Real; 6]>::try_from(v.as_slice())
                .ok()
                .filter(|c| c[2] > 0.0)
                .ok_or_else(|| anyhow!("--view-camera: expected AZ,EL,DIST,CX,CY,CZ with DIST > 0"))
        })
        .transpose()?;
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
    let up = src.y_up(m.get_one::<String>("up").map(String::as_str));
    let svg = out.to_ascii_lowercase().ends_with(".svg");
    let meshes = match m.get_one::<String>("style").map_or("auto", String::as_str) {
        "meshes" if svg => bail!("--style meshes draws pixels: write a .png (SVG keeps lines)"),
        "meshes" => true,
        "lines" => false,
        _ => !svg && (src.has_shapes() || src.skinned_gltf().is_some()),
    };
    if meshes {
        let layer = match m.get_one::<String>("layer").map(String::as_str) {
            Some("collision") => Layer::Collision,
            _ => Layer::Visual,
        };
        let panels: Vec<(Option<Real>, Vec<Triangle>)> =
            posed_shapes(&src, layer, &configurations)?;
        let all = || panels.iter().flat_map(|(_, t)| lit::corners(t));
        let n = panels.len() as u32;
        if u64::from(w) * u64::from(n) * u64::from(h) > 16 << 20 {
            bail!("{n} lit panels of {w}x{h} is over 16 million pixels; make --size smaller or the strip shorter");
        }
        let mut rgb = vec![0u8; (w * n * h * 3) as usize];
        for (k, (t, triangles)) in panels.iter().enumerate() {
            // Every panel frames the shapes of all of them, so they compare.
            let cam = match view_camera {
                Some(v) => Camera::viewer(v, up, (w, h)),
                None => Camera::framing(view, up, all(), (w, h), (0.0, 0.0)),
            };
            let mut canvas = Canvas {
                width: w,
                height: h,
                pixels: lit::render_rgb(&cam, triangles, style.grid),
            };
            if let Some(t) = t {
                canvas.text(8, 8, &format!("t = {t:.3} s"), 2, BLACK);
            }
            if k > 0 {
                canvas.fill_rect(0, 0, 1, i64::from(h), GREY);
            }
            let pixels = canvas.pixels;
            for y in 0..h as usize {
                let from = y * w as usize * 3;
                let to = (y * (w * n) as usize + k * w as usize) * 3;
                rgb[to..to + w as usize * 3].copy_from_slice(&pixels[from..from + w as usize * 3]);
            }
        }
        std::fs::write(out, crate::picture::png::encode_rgb(w * n, h, &rgb))
            .with_context(|| format!("{out}: cannot write the picture"))?;
        return Ok(ExitCode::SUCCESS);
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
    for (k, (s, (t, _))) in skeletons.iter().zip(&configurations).enumerate() {
        let origin = ((k as u32 * w) as Real, 0.0);
        // Every panel frames the points of all frames, so they compare.
        let cam = match view_camera {
            Some(v) => Camera {
                origin,
                ..Camera::viewer(v, up, (w, h))
            },
            None => Camera::framing(view, up, &all, (w, h), origin),
        };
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

/// Each panel's world triangles: a skinned glTF's meshes at the panel's
/// time (its first animation; the rest pose without one), or the model's
/// shapes of `layer` at the panel's configuration.
pub fn posed_shapes(
    src: &Source,
    layer: Layer,
    configurations: &[(Option<Real>, Vec<Real>)],
) -> anyhow::Result<Vec<(Option<Real>, Vec<Triangle>)>> {
    let mut panels = Vec::new();
    if let (Some(g), Layer::Visual) = (src.skinned_gltf(), layer) {
        let animation = (!g.animations.is_empty()).then_some(0);
        let mut skinner = kinetree_formats::gltf::Skinner::default();
        for (t, _) in configurations {
            let time = t.unwrap_or(0.0);
            let world = g.world(&g.locals_at(animation, time));
            let mut triangles = Vec::new();
            for prim in &g.all_skinned {
                let joints = g.joint_matrices(prim.skin, &world);
                let mut out = vec![[0.0; 3]; prim.positions.len()];
                skinner
                    .skin(
                        &prim.binding(),
                        &joints,
                        kinetree_formats::gltf::SkinMethod::Linear,
                        &mut out,
                    )
                    .map_err(|e| anyhow!("{}: {e}", src.label))?;
                // Textures are not sampled here: a textured or white
                // material is drawn in a skin tone, others in their colour.
                let white = prim.base_color.iter().all(|c| *c == 1.0);
                let color = if prim.texture.is_some() || white {
                    SKIN_COLOR
                } else {
                    prim.base_color.map(|c| c as f32)
                };
                lit::world_triangles(&out, &prim.triangles, color, &mut triangles);
            }
            panels.push((*t, triangles));
        }
        return Ok(panels);
    }
    let (visuals, warnings) = src.visuals(layer);
    for w in warnings {
        eprintln!("warning: {}: {w}", src.label);
    }
    let mut data = Data::new(&src.model);
    for (t, q) in configurations {
        kinetree::kinematics::frames_forward_kinematics(&src.model, &mut data, q)
            .map_err(|e| anyhow!("{e}"))?;
        let mut triangles = Vec::new();
        lit::posed_triangles(&data, &visuals, &mut triangles);
        panels.push((*t, triangles));
    }
    Ok(panels)
}

/// The colour of a skinned mesh whose texture is not sampled.
const SKIN_COLOR: kinetree::visual::Rgba = [0.85, 0.62, 0.42, 1.0];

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

    fn repo(path: &str) -> String {
        format!("{}/../../{path}", env!("CARGO_MANIFEST_DIR"))
    }

    /// Distinct colours among the raster's drawn pixels, and how many are drawn.
    fn shades(cam: &Camera, triangles: &[Triangle]) -> (usize, usize, Vec<u8>) {
        let raster = lit::render(cam, triangles, false);
        let rgb = raster.rgb();
        let mut seen = std::collections::HashSet::new();
        let mut drawn = 0;
        for (i, px) in rgb.chunks(3).enumerate() {
            let (x, y) = ((i as u32) % cam.size.0, (i as u32) / cam.size.0);
            if raster.covered(x, y) {
                drawn += 1;
                seen.insert([px[0], px[1], px[2]]);
            }
        }
        (seen.len(), drawn, rgb)
    }

    #[test]
    fn every_urdf_visual_is_read_coloured_and_drawn_on_its_link() {
        let src = source::load(&repo("tests/data/urdf/visual_arm.urdf"), false).unwrap();
        let (visuals, warnings) = src.visuals(Layer::Visual);
        assert!(warnings.is_empty(), "{warnings:?}");
        // Box, cylinder, sphere; the DAE's and the OBJ's two materials; the STL.
        assert_eq!(
            visuals.len(),
            8,
            "{:?}",
            visuals.iter().map(|v| &v.name).collect::<Vec<_>>()
        );
        let color = |name: &str| visuals.iter().find(|v| v.name == name).unwrap().color;
        assert_eq!(
            color("base/visual0"),
            [0.6, 0.62, 0.66, 1.0],
            "a material named before"
        );
        assert_eq!(
            color("upper/visual1"),
            [0.9, 0.5, 0.1, 1.0],
            "a material named after"
        );
        assert_eq!(
            color("upper/visual2"),
            [0.2, 0.3, 0.8, 1.0],
            "an inline colour"
        );
        assert_eq!(
            color("fore/visual3#0"),
            [0.1, 0.7, 0.2, 1.0],
            "the DAE's own colour"
        );
        assert_eq!(
            color("fore/visual4#1"),
            [0.8, 0.1, 0.1, 1.0],
            "the OBJ's MTL colour"
        );
        assert_eq!(
            color("fore/visual5"),
            [0.9, 0.5, 0.1, 1.0],
            "an STL takes the URDF's"
        );
        // The three wedges are the same shape: same volume from all three readers.
        // Signed volume by the divergence theorem: parts of one closed mesh add up.
        let volume = |v: &kinetree::visual::Visual| match &v.shape {
            kinetree::visual::VisualShape::Mesh(m) => (0..m.triangles.len())
                .map(|t| {
                    let [a, b, c] = m.corners(t);
                    a.dot(b.cross(c)) / 6.0
                })
                .sum(),
            _ => 0.0,
        };
        let wedge = 0.5 * 0.2 * 0.2 * 0.1;
        let dae: f64 = visuals
            .iter()
            .filter(|v| v.name.starts_with("fore/visual3"))
            .map(volume)
            .sum();
        let obj: f64 = visuals
            .iter()
            .filter(|v| v.name.starts_with("fore/visual4"))
            .map(volume)
            .sum();
        let stl = volume(visuals.iter().find(|v| v.name == "fore/visual5").unwrap());
        for v in [dae, obj, stl] {
            assert!((v - wedge).abs() < 1e-6, "{dae} {obj} {stl} vs {wedge}");
        }
        // Drawn: lit (many shades), and the wedge inside `fore` where FK puts it.
        let q = vec![0.4, 0.9];
        let panels = posed_shapes(&src, Layer::Visual, &[(None, q.clone())]).unwrap();
        let all: Vec<kinetree::math::Vec3> = lit::corners(&panels[0].1).copied().collect();
        let cam = Camera::framing(
            View::parse("iso").unwrap(),
            false,
            &all,
            (400, 300),
            (0.0, 0.0),
        );
        let (n, drawn, _) = shades(&cam, &panels[0].1);
        assert!(n > 30, "{n} shades");
        assert!(drawn > 400 * 300 / 20, "{drawn} pixels drawn");
        let mut data = Data::new(&src.model);
        kinetree::kinematics::frames_forward_kinematics(&src.model, &mut data, &q).unwrap();
        let fore = src.model.frame_id("fore").unwrap();
        let raster = lit::render(&cam, &panels[0].1, false);
        for inside in [[0.05, 0.05, 0.05], [0.05, 0.05, 0.2], [0.05, 0.05, 0.35]] {
            let p = data.world_from_frame[fore].transform_point(kinetree::math::Vec3(inside));
            let (x, y) = cam.project(p);
            assert!(raster.covered(x as u32, y as u32), "{inside:?} at {x}, {y}");
        }
        // The collision layer: the two primitives that file states.
        let (collision, _) = src.visuals(Layer::Collision);
        assert_eq!(collision.len(), 2);
    }

    #[test]
    fn skeletons_get_shaded_bones_and_a_skinned_gltf_moves() {
        let src = source::load("builtin:humanoid", false).unwrap();
        let q = src.start_q(None);
        let panels = posed_shapes(&src, Layer::Visual, &[(None, q)]).unwrap();
        let all: Vec<kinetree::math::Vec3> = lit::corners(&panels[0].1).copied().collect();
        let cam = Camera::framing(
            View::parse("front").unwrap(),
            false,
            &all,
            (300, 400),
            (0.0, 0.0),
        );
        let (n, _, _) = shades(&cam, &panels[0].1);
        assert!(n > 10, "{n} shades of bone");
        let Some(corpus) = kinetree_testkit::corpus_for("the skinned Fox") else {
            return;
        };
        let fox = corpus.join("gltf/Fox.gltf");
        let src = source::load(fox.to_str().unwrap(), false).unwrap();
        assert!(src.skinned_gltf().is_some(), "the Fox is skinned");
        let panels = posed_shapes(
            &src,
            Layer::Visual,
            &[(Some(0.3), vec![]), (Some(1.1), vec![])],
        )
        .unwrap();
        let all: Vec<kinetree::math::Vec3> = panels
            .iter()
            .flat_map(|(_, t)| lit::corners(t))
            .copied()
            .collect();
        let cam = Camera::framing(
            View::parse("side").unwrap(),
            true,
            &all,
            (400, 300),
            (0.0, 0.0),
        );
        let (n0, d0, a) = shades(&cam, &panels[0].1);
        let (_, _, b) = shades(&cam, &panels[1].1);
        assert!(n0 > 30 && d0 > 4000, "{n0} shades, {d0} pixels");
        let changed = a.chunks(3).zip(b.chunks(3)).filter(|(p, q)| p != q).count();
        assert!(changed > 1000, "the mesh moved: {changed} pixels changed");
    }

    #[test]
    fn a_gltf_mesh_without_a_skin_moves_with_its_node() {
        let dir = std::env::temp_dir().join(format!("kinetree-rigid-gltf-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut bin = Vec::new();
        for v in [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] {
            for x in v {
                bin.extend_from_slice(&x.to_le_bytes());
            }
        }
        std::fs::write(dir.join("tri.bin"), &bin).unwrap();
        let gltf = r#"{"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
          "nodes": [{"name": "base", "translation": [0, 0, 1], "scale": [2, 2, 2], "mesh": 0}],
          "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "material": 0}]}],
          "materials": [{"pbrMetallicRoughness": {"baseColorFactor": [1, 0, 0, 1]}}],
          "buffers": [{"uri": "tri.bin", "byteLength": 36}],
          "bufferViews": [{"buffer": 0, "byteLength": 36}],
          "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                         "min": [0, 0, 0], "max": [1, 1, 0]}]}"#;
        let path = dir.join("tri.gltf");
        std::fs::write(&path, gltf).unwrap();
        let src = source::load(path.to_str().unwrap(), false).unwrap();
        assert!(src.has_shapes());
        let (visuals, _) = src.visuals(Layer::Visual);
        assert_eq!(visuals.len(), 1);
        assert_eq!(visuals[0].color, [1.0, 0.0, 0.0, 1.0]);
        let panels = posed_shapes(&src, Layer::Visual, &[(None, src.start_q(None))]).unwrap();
        let (corners, _) = panels[0].1[0];
        // The node's scale and translation: (1, 0, 0) lands at (2, 0, 1).
        assert!(
            (corners[1] - kinetree::math::Vec3::new(2.0, 0.0, 1.0)).norm() < 1e-6,
            "{corners:?}"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}
