//! glTF in the CLI: `kinetree sample FILE.glb` (node world matrices and skin
//! joint matrices at times), `kinetree skin` (deformed vertices), and the
//! glTF part of `kinetree bench`.

use std::io::Write;
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{anyhow, bail, Context};
use clap::{Arg, ArgMatches, Command};
use kinetree_formats::gltf::{parse_gltf, Gltf, SkinMethod, Skinner};
use serde_json::{json, Map, Value};

use crate::args::{parse_frames, parse_times};
use crate::source::{beside, load_gltf, load_gltf_noisy};

/// `--animation K|NAME` (default: the first, or the rest pose without animations).
fn animation(g: &Gltf, m: &ArgMatches, path: &str) -> anyhow::Result<Option<usize>> {
    let Some(spec) = m.get_one::<String>("animation") else {
        return Ok(if g.animations.is_empty() {
            None
        } else {
            Some(0)
        });
    };
    if let Ok(k) = spec.parse::<usize>() {
        if k < g.animations.len() {
            return Ok(Some(k));
        }
    }
    g.animations
        .iter()
        .position(|a| a.name.as_deref() == Some(spec.as_str()))
        .map(Some)
        .ok_or_else(|| {
            let names: Vec<String> = g
                .animations
                .iter()
                .enumerate()
                .map(|(i, a)| format!("{i} ({})", a.name.as_deref().unwrap_or("unnamed")))
                .collect();
            anyhow!(
                "{path}: no animation `{spec}`; there are: {}",
                names.join(", ")
            )
        })
}

fn times(m: &ArgMatches) -> anyhow::Result<Vec<f64>> {
    match m.get_one::<String>("times") {
        Some(t) => parse_times(t),
        None => Ok(vec![0.0]),
    }
}

pub fn run_sample(m: &ArgMatches, path: &str) -> anyhow::Result<ExitCode> {
    let loaded = load_gltf_noisy(path)?;
    let g = &loaded.gltf;
    let anim = animation(g, m, path)?;
    let mut frames = Vec::new();
    for t in times(m)? {
        let world = g.world(&g.locals_at(anim, t));
        let mut nodes = Map::new();
        for (i, w) in world.iter().enumerate() {
            nodes.insert(i.to_string(), json!(w));
        }
        let skins: Vec<Value> = (0..g.skins.len())
            .map(|s| json!(g.joint_matrices(s, &world)))
            .collect();
        frames.push(json!({"time": t, "nodes": nodes, "skins": skins}));
    }
    let mut text = String::new();
    crate::batch::write_readable(&json!({ "frames": frames }), 0, &mut text);
    crate::batch::print_out(&text)?;
    Ok(ExitCode::SUCCESS)
}

/// The `skin` subcommand and its arguments.
pub fn skin_command() -> Command {
    Command::new("skin")
        .about("Skinned vertex positions of a glTF's first skinned primitive at times (JSON)")
        .arg(
            Arg::new("file")
                .value_name("FILE.glb|FILE.gltf")
                .required(true),
        )
        .arg(Arg::new("animation").long("animation").value_name("K|NAME"))
        .arg(
            Arg::new("times")
                .long("times")
                .value_name("LIST")
                .help("times in seconds (default 0)"),
        )
        .arg(
            Arg::new("vertices")
                .long("vertices")
                .value_name("LIST")
                .help("vertex numbers, e.g. 0,5,10-12 (default all)"),
        )
        .arg(
            Arg::new("method")
                .long("method")
                .default_value("linear")
                .value_parser(["linear", "dual-quaternion"]),
        )
        .arg(
            Arg::new("mesh")
                .long("mesh")
                .value_name("K")
                .value_parser(clap::value_parser!(usize))
                .help("the skinned mesh, by index (default the first)"),
        )
        .arg(
            Arg::new("primitive")
                .long("primitive")
                .value_name("K")
                .value_parser(clap::value_parser!(usize))
                .help("its primitive, by index (default 0)"),
        )
        .arg(
            Arg::new("out")
                .long("out")
                .value_name("mesh.obj")
                .help("write the last time's vertices as OBJ"),
        )
}

pub fn run_skin(m: &ArgMatches) -> anyhow::Result<ExitCode> {
    let path = m
        .get_one::<String>("file")
        .map(String::as_str)
        .unwrap_or("");
    let loaded = load_gltf(path)?;
    let g = &loaded.gltf;
    let mesh = m.get_one::<usize>("mesh").copied();
    let primitive = m.get_one::<usize>("primitive").copied().unwrap_or(0);
    let prim = match mesh {
        None if m.get_one::<usize>("primitive").is_none() => g.skinned.as_ref(),
        _ => g
            .all_skinned
            .iter()
            .find(|p| mesh.is_none_or(|k| p.mesh == k) && p.primitive == primitive),
    }
    .ok_or_else(|| {
        let have: Vec<String> = g
            .all_skinned
            .iter()
            .map(|p| format!("mesh {} primitive {}", p.mesh, p.primitive))
            .collect();
        anyhow!(
            "{path}: no such skinned primitive; skinned: {}",
            if have.is_empty() {
                "none".to_string()
            } else {
                have.join(", ")
            }
        )
    })?;
    let anim = animation(g, m, path)?;
    let method = match m.get_one::<String>("method").map(String::as_str) {
        Some("dual-quaternion") => SkinMethod::DualQuaternion,
        _ => SkinMethod::Linear,
    };
    let vertices: Vec<usize> = match m.get_one::<String>("vertices") {
        Some(list) => parse_frames(list)
            .map_err(|_| anyhow!("--vertices: expected vertex numbers, e.g. 0,5,10-12"))?,
        None => (0..prim.positions.len()).collect(),
    };
    if let Some(v) = vertices.iter().find(|&&v| v >= prim.positions.len()) {
        bail!(
            "{path}: --vertices: vertex {v} does not exist (the mesh has {})",
            prim.positions.len()
        );
    }
    let mut out = vec![[0.0; 3]; prim.positions.len()];
    let mut frames = Vec::new();
    let mut skinner = Skinner::default();
    let obj = m.get_one::<String>("out");
    for t in times(m)? {
        let world = g.world(&g.locals_at(anim, t));
        let joints = g.joint_matrices(prim.skin, &world);
        skinner
            .skin(&prim.binding(), &joints, method, &mut out)
            .map_err(|e| anyhow!("{path}: {e}"))?;
        let positions: Vec<[f64; 3]> = vertices.iter().map(|&v| out[v]).collect();
        frames.push(json!({"time": t, "positions": positions}));
    }
    if let Some(obj) = obj {
        write_obj(obj, path, &out, &prim.triangles)?;
        if prim.triangles.is_empty() {
            eprintln!("warning: {path}: the primitive has no triangles (points or lines): {obj} holds vertices only");
        }
    }
    let mut text = String::new();
    crate::batch::write_readable(&json!({ "frames": frames }), 0, &mut text);
    crate::batch::print_out(&text)?;
    Ok(ExitCode::SUCCESS)
}

/// The skinned mesh as Wavefront OBJ: vertices, per-vertex normals of the
/// skinned surface (area-weighted face normals), and faces (1-based).
fn write_obj(
    obj: &str,
    path: &str,
    positions: &[[f64; 3]],
    triangles: &[[usize; 3]],
) -> anyhow::Result<()> {
    let f = std::fs::File::create(obj).with_context(|| format!("{obj}: cannot create"))?;
    let mut w = std::io::BufWriter::new(f);
    writeln!(w, "# kinetree skin {path}")?;
    for p in positions {
        writeln!(w, "v {} {} {}", p[0], p[1], p[2])?;
    }
    let normals = vertex_normals(positions, triangles);
    if !triangles.is_empty() {
        for n in &normals {
            writeln!(w, "vn {} {} {}", n[0], n[1], n[2])?;
        }
    }
    for t in triangles {
        let [a, b, c] = t.map(|v| v + 1);
        writeln!(w, "f {a}//{a} {b}//{b} {c}//{c}")?;
    }
    w.flush()?;
    Ok(())
}

/// Unit normals at the vertices: the sum of the cross products of the faces
/// around each (so larger faces weigh more); `[0, 0, 1]` where none is defined.
fn vertex_normals(positions: &[[f64; 3]], triangles: &[[usize; 3]]) -> Vec<[f64; 3]> {
    use kinetree::math::Vec3;
    let at = |i: usize| Vec3::new(positions[i][0], positions[i][1], positions[i][2]);
    let mut sums = vec![Vec3::ZERO; positions.len()];
    for &[a, b, c] in triangles {
        let n = (at(b) - at(a)).cross(at(c) - at(a));
        for v in [a, b, c] {
            sums[v] += n;
        }
    }
    sums.iter()
        .map(|n| match n.normalized() {
            Some(u) => u.0,
            None => [0.0, 0.0, 1.0],
        })
        .collect()
}

/// Load time (median of 9) and skinning throughput (vertex influences per second, one core).
pub fn run_bench(path: &str) -> anyhow::Result<ExitCode> {
    let bytes = std::fs::read(path).with_context(|| format!("{path}: cannot read the file"))?;
    let read = beside(path);
    let mut loads = Vec::new();
    let mut last = None;
    for _ in 0..9 {
        let t0 = Instant::now();
        let l =
            parse_gltf(std::hint::black_box(&bytes), &read).map_err(|e| anyhow!("{path}: {e}"))?;
        loads.push(t0.elapsed().as_secs_f64());
        last = Some(l);
    }
    loads.sort_by(f64::total_cmp);
    let g = last.ok_or_else(|| anyhow!("no rounds"))?.gltf;
    outln!(
        "load {:.3} ms ({} bytes read, median of 9)",
        loads[4] * 1e3,
        bytes.len()
    )?;
    let Some(prim) = &g.skinned else {
        return Ok(ExitCode::SUCCESS);
    };
    let world = g.world(&g.locals_at(
        if g.animations.is_empty() {
            None
        } else {
            Some(0)
        },
        0.5,
    ));
    let joints = g.joint_matrices(prim.skin, &world);
    let influences: usize = prim
        .weights
        .iter()
        .map(|w| w.iter().filter(|&&x| x != 0.0).count())
        .sum();
    let mut out = vec![[0.0; 3]; prim.positions.len()];
    let mut skinner = Skinner::default();
    for (label, method) in [
        ("linear", SkinMethod::Linear),
        ("dual-quaternion", SkinMethod::DualQuaternion),
    ] {
        let rounds = (20_000_000 / influences.max(1)).clamp(3, 10_000);
        let mut times = Vec::new();
        for _ in 0..9 {
            let t0 = Instant::now();
            for _ in 0..rounds {
                skinner
                    .skin(
                        &prim.binding(),
                        std::hint::black_box(&joints),
                        method,
                        &mut out,
                    )
                    .map_err(|e| anyhow!("{path}: {e}"))?;
            }
            times.push(t0.elapsed().as_secs_f64() / rounds as f64);
        }
        times.sort_by(f64::total_cmp);
        outln!(
            "skin {label} {:.1} M vertex-influences/s ({} vertices, {influences} influences, {:.1} µs a pose)",
            influences as f64 / times[4] / 1e6,
            prim.positions.len(),
            times[4] * 1e6
        )?;
    }
    Ok(ExitCode::SUCCESS)
}
