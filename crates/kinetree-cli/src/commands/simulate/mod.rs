//! `kinetree simulate`: forward dynamics over time, driven by a controller,
//! with contacts when a flag asks for them (`contacts`). One simulator
//! (`kinetree::dynamics::simulation`) runs every combination.

mod contacts;

use std::io::Write;
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{anyhow, bail};
use clap::{Arg, ArgAction, ArgMatches, Command};
use kinetree::animation::{Clip, Interpolation};
use kinetree::collision::Other;
use kinetree::dynamics::simulation::{
    Controller, GravityCompensation, Integrator, Passive, Pd, Simulation, SimulationOptions,
    TorqueSchedule,
};
use kinetree::math::Real;
use kinetree::model::configuration;
use kinetree::Model;
use kinetree_formats::bvh::{write_bvh, Bvh, BvhFromModelOptions};
use kinetree_formats::json::{q_from_json, q_to_json, v_from_json, v_to_json};
use serde_json::json;

use crate::args::{floating_arg, model_arg, positive, refuse};
use crate::source::{self, model_spec};

/// Whether the arguments ask for contacts.
fn wants_contacts(m: &ArgMatches) -> bool {
    m.get_flag("ground")
        || m.get_flag("self-collision")
        || m.get_many::<String>("box").is_some()
        || m.get_many::<String>("push").is_some()
}

/// The `simulate` subcommand and its arguments.
pub fn command() -> Command {
    // The library's defaults, stated once there.
    let contact_defaults = kinetree::dynamics::simulation::ContactOptions::default();
    Command::new("simulate")
        .about("Forward dynamics over time; writes the trajectory as JSON lines {\"t\", \"q\", \"v\", energies}; with --ground, --self-collision, --box or --push, with contacts (lines add \"contacts\"; OUT.bvh writes the motion)")
        .arg(model_arg())
        .arg(floating_arg())
        .arg(Arg::new("duration").long("duration").allow_negative_numbers(true).value_name("S").required(true).value_parser(clap::value_parser!(f64)).help("simulated time (s)"))
        .arg(Arg::new("dt").long("dt").allow_negative_numbers(true).value_name("DT").required(true).value_parser(clap::value_parser!(f64)).help("time step (s)"))
        .arg(Arg::new("integrator").long("integrator").value_parser(["semi-implicit-euler", "rk4"]).help("default rk4; with contacts semi-implicit-euler (the only one that takes impulses)"))
        .arg(
            Arg::new("controller")
                .long("controller")
                .default_value("passive")
                .value_parser(["passive", "gravity-compensation", "pd", "torques"])
                .help("what drives the joints"),
        )
        .arg(Arg::new("target").long("target").value_name("JSON").help("pd: the joint values to reach, keyed by name"))
        .arg(Arg::new("omega").long("omega").value_name("RAD/S").default_value("10").value_parser(clap::value_parser!(f64)).help("pd: natural frequency of each joint's critically damped response"))
        .arg(Arg::new("no-gravity-compensation").long("no-gravity-compensation").action(ArgAction::SetTrue).help("pd: without gravity compensation"))
        .arg(Arg::new("torques").long("torques").value_name("FILE.jsonl").help("torques: lines {\"t\", \"tau\"}, interpolated linearly"))
        .arg(Arg::new("q0").long("q0").visible_alias("q").value_name("JSON").help("initial joint values (default neutral, or the file's own start)"))
        .arg(Arg::new("v0").long("v0").visible_alias("v").value_name("JSON").help("initial joint velocities (default zero)"))
        .arg(Arg::new("ground").long("ground").action(ArgAction::SetTrue).help("contacts: a floor through the origin, normal to up (MJCF files bring their own)"))
        .arg(Arg::new("up").long("up").value_parser(["y", "z"]).help("contacts: the up axis, against gravity (default y for BVH and glTF, z otherwise)"))
        .arg(Arg::new("self-collision").long("self-collision").action(ArgAction::SetTrue).help("contacts: links against each other (not a link and the one above it)"))
        .arg(Arg::new("box").long("box").value_name("CX,CY,CZ,HX,HY,HZ").action(ArgAction::Append).help("contacts: a static box (center, half extents; m)"))
        .arg(Arg::new("push").long("push").value_name("LINK:FX,FY,FZ@T0-T1").action(ArgAction::Append).help("contacts: a force (N, world axes) on a link's origin from T0 to T1 (s)"))
        .arg(Arg::new("restitution").long("restitution").allow_negative_numbers(true).value_name("E").value_parser(clap::value_parser!(f64)).help(format!("contacts: coefficient of restitution in [0, 1] (default {})", contact_defaults.restitution)))
        .arg(Arg::new("friction").long("friction").allow_negative_numbers(true).value_name("MU").value_parser(clap::value_parser!(f64)).help(format!("contacts: Coulomb friction coefficient (default {})", contact_defaults.friction)))
        .arg(Arg::new("capsule-radius").long("capsule-radius").allow_negative_numbers(true).value_name("RATIO").value_parser(clap::value_parser!(f64)).help(format!("contacts: radius of the capsules generated along bones, × bone length (default {})", contacts::CAPSULE_RADIUS_RATIO)))
        .arg(Arg::new("density").long("density").allow_negative_numbers(true).value_name("KG/M3").value_parser(clap::value_parser!(f64)).help(format!("contacts: density of the shapes of a model without masses (default {})", contacts::SHAPE_DENSITY)))
        .arg(Arg::new("joint-damping").long("joint-damping").allow_negative_numbers(true).value_name("B").value_parser(clap::value_parser!(f64)).help(format!("contacts: viscous damping of every joint (N·m·s/rad; default the file's, or {} where the file has none)", contacts::DEFAULT_JOINT_DAMPING)))
        .arg(Arg::new("drop").long("drop").allow_negative_numbers(true).value_name("H").value_parser(clap::value_parser!(f64)).help("contacts: raise the floating base by H metres (along up) first"))
        .arg(Arg::new("from-clip").long("from-clip").allow_negative_numbers(true).value_name("T").value_parser(clap::value_parser!(f64)).help("contacts: start from a BVH clip's pose and velocity at T seconds (a ragdoll)"))
        .arg(Arg::new("scale").long("scale").allow_negative_numbers(true).value_name("S").value_parser(clap::value_parser!(f64)).help("contacts: metres per BVH unit (default: a figure taller than 3 units is made 1.7 m)"))
        .arg(Arg::new("no-damping").long("no-damping").action(ArgAction::SetTrue).help("ignore the joints' damping"))
        .arg(Arg::new("no-friction").long("no-friction").action(ArgAction::SetTrue).help("ignore the joints' friction"))
        .arg(Arg::new("every").long("every").value_name("N").default_value("1").value_parser(clap::value_parser!(u32).range(1..)).help("write every Nth step"))
        .arg(Arg::new("out").long("out").short('o').value_name("FILE").default_value("-").help("output JSON-lines file; - for stdout"))
}

/// Runs `simulate`.
pub fn run(m: &ArgMatches) -> anyhow::Result<ExitCode> {
    let mut src = source::load(model_spec(m), m.get_flag("floating-base"))?;
    src.print_warnings();
    let with_contacts = wants_contacts(m);
    if !with_contacts {
        refuse(
            m,
            contacts::CONTACT_FLAGS,
            "it applies with contacts only (--ground, --self-collision, --box or --push)",
        )?;
    }
    let controller_name = m
        .get_one::<String>("controller")
        .map_or("passive", String::as_str);
    if controller_name != "pd" {
        refuse(
            m,
            &["target", "omega", "no-gravity-compensation"],
            "it applies to --controller pd",
        )?;
    }
    if controller_name != "torques" {
        refuse(m, &["torques"], "it applies to --controller torques")?;
    }
    let duration = positive(m, "duration")?;
    let dt = positive(m, "dt")?;
    let steps = (duration / dt).round();
    if steps > 1e9 {
        bail!("--duration / --dt asks for {steps} steps; at most 1e9");
    }
    let integrator = match m.get_one::<String>("integrator") {
        Some(name) => {
            Integrator::from_name(name).ok_or_else(|| anyhow!("unknown integrator `{name}`"))?
        }
        None if with_contacts => Integrator::SemiImplicitEuler,
        None => Integrator::Rk4,
    };
    let label = src.label.clone();
    let setup = if with_contacts {
        Some(contacts::prepare(m, &mut src)?)
    } else {
        None
    };
    let model = setup.as_ref().map_or(&src.model, |s| &s.model);
    let (q0, v0) = match &setup {
        Some(s) => (s.q0.clone(), s.v0.clone()),
        None => start_state(m, model)?,
    };
    crate::batch::warn_outside_limits(model, &q0, &label);
    let mut controller = controller(m, model, &q0)?;
    let options = SimulationOptions {
        dt,
        integrator,
        joint_damping: !m.get_flag("no-damping"),
        joint_friction: !m.get_flag("no-friction"),
        joint_limits: true,
    };
    let mut sim = Simulation::new(model, options, q0, v0).map_err(|e| anyhow!("{label}: {e}"))?;
    if let Some(s) = &setup {
        sim = sim
            .with_contacts(s.geometry.clone(), s.obstacles.clone(), s.options)
            .map_err(|e| anyhow!("{label}: {e}"))?;
        contacts::add_pushes(m, &mut sim, &label)?;
    }
    let every = u64::from(*m.get_one::<u32>("every").unwrap_or(&1)).max(1);
    let out_path = m
        .get_one::<String>("out")
        .map(String::as_str)
        .unwrap_or("-");
    let as_bvh = out_path.ends_with(".bvh");
    let mut frames: Vec<Real> = Vec::new();
    let mut out = crate::batch::open_output(out_path)?;
    let mut record = |sim: &mut Simulation| -> anyhow::Result<()> {
        if as_bvh {
            frames.extend_from_slice(sim.q());
            return Ok(());
        }
        write_state(sim, with_contacts, &mut out)
    };
    record(&mut sim)?;
    let started = Instant::now();
    let mut deepest: Real = 0.0;
    for k in 1..=steps as u64 {
        sim.step(controller.as_mut())
            .map_err(|e| anyhow!("{label}: {e}"))?;
        for c in sim.contacts() {
            if matches!(c.contact.other, Other::Obstacle(_)) {
                deepest = deepest.max(c.contact.depth);
            }
        }
        if k % every == 0 || k == steps as u64 {
            record(&mut sim)?;
        }
    }
    let wall = started.elapsed().as_secs_f64();
    if as_bvh {
        let frame_time = dt * every as Real;
        let clip = Clip::from_frames(model, "simulation", 0.0, frame_time, &frames)
            .map_err(|e| anyhow!("{e}"))?;
        let scaled = setup.as_ref().and_then(|s| s.bvh.as_ref().map(|b| b.1));
        let written = bvh_of(model, &src, &clip, frame_time, scaled)?;
        out.write_all(write_bvh(&written).as_bytes())?;
    }
    out.flush()?;
    if with_contacts {
        let energy = sim.energy().map_err(|e| anyhow!("{e}"))?;
        eprintln!(
            "simulated {:.3} s in {steps} steps of {dt} s: {:.2} µs/step ({:.0}× real time), \
             {} self-collision pairs, deepest floor contact {:.2e} m, energy {energy:.4} J, pushes did {:.4} J",
            sim.t(),
            wall / steps * 1e6,
            sim.t() / wall.max(1e-12),
            sim.pair_count(),
            deepest,
            sim.push_work(),
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// `--q0` (default neutral) and `--v0` (default zero).
fn start_state(m: &ArgMatches, model: &Model) -> anyhow::Result<(Vec<Real>, Vec<Real>)> {
    let q0 = match crate::batch::json_flag(m, "q0")? {
        Some(v) => q_from_json(model, &v).map_err(|e| anyhow!("--q0: {e}"))?,
        None => configuration::neutral(model),
    };
    let v0 = match crate::batch::json_flag(m, "v0")? {
        Some(v) => v_from_json(model, "v0", &v).map_err(|e| anyhow!("--v0: {e}"))?,
        None => vec![0.0; model.nv()],
    };
    Ok((q0, v0))
}

/// The controller the flags name.
fn controller(m: &ArgMatches, model: &Model, q0: &[Real]) -> anyhow::Result<Box<dyn Controller>> {
    Ok(
        match m.get_one::<String>("controller").map(String::as_str) {
            None | Some("passive") => Box::new(Passive),
            Some("gravity-compensation") => Box::new(GravityCompensation),
            Some("pd") => {
                let target = match crate::batch::json_flag(m, "target")? {
                    Some(v) => q_from_json(model, &v).map_err(|e| anyhow!("--target: {e}"))?,
                    None => {
                        bail!("--controller pd needs --target JSON (joint values keyed by name)")
                    }
                };
                let omega = positive(m, "omega")?;
                Box::new(
                    Pd::critically_damped(
                        model,
                        q0,
                        target,
                        omega,
                        !m.get_flag("no-gravity-compensation"),
                    )
                    .map_err(|e| anyhow!("{e}"))?,
                )
            }
            Some("torques") => {
                let path = m
                    .get_one::<String>("torques")
                    .ok_or_else(|| anyhow!("--controller torques needs --torques FILE.jsonl"))?;
                Box::new(read_schedule(model, path)?)
            }
            Some(other) => bail!("unknown controller `{other}`"),
        },
    )
}

/// One line: `{"t", "q", "v", "kinetic_energy", "potential_energy"}`, with
/// contacts also `"energy"` and `"contacts"`.
fn write_state(
    sim: &mut Simulation,
    with_contacts: bool,
    out: &mut impl Write,
) -> anyhow::Result<()> {
    let model = sim.model();
    let ke = sim.kinetic_energy().map_err(|e| anyhow!("{e}"))?;
    let pe = sim.potential_energy().map_err(|e| anyhow!("{e}"))?;
    let mut line = json!({
        "t": sim.t(),
        "q": q_to_json(model, sim.q()),
        "v": v_to_json(model, sim.v()),
        "kinetic_energy": ke,
        "potential_energy": pe,
    });
    if with_contacts {
        line["energy"] = json!(ke + pe);
        line["contacts"] = contacts::contacts_json(sim);
    }
    serde_json::to_writer(&mut *out, &line)?;
    out.write_all(b"\n")?;
    Ok(())
}

/// The simulated motion as BVH: a BVH source's own skeleton (back in its
/// units when it was rescaled), else the model's.
fn bvh_of(
    model: &Model,
    src: &source::Source,
    clip: &Clip,
    frame_time: Real,
    scaled: Option<Real>,
) -> anyhow::Result<Bvh> {
    if let (Some(scale), Some((b, skeleton))) = (scaled, src.bvh.as_deref()) {
        let mut warnings = Vec::new();
        let mut back = b
            .resampled(
                skeleton,
                clip,
                frame_time,
                Interpolation::Linear,
                &mut warnings,
            )
            .map_err(|e| anyhow!("{e}"))?;
        back.scale(1.0 / scale);
        return Ok(back);
    }
    Bvh::from_model(
        model,
        clip,
        &BvhFromModelOptions {
            frame_time,
            interpolation: Interpolation::Linear,
            scale: 1.0,
        },
    )
    .map_err(|e| anyhow!("{e}"))
}

fn read_schedule(model: &Model, path: &str) -> anyhow::Result<TorqueSchedule> {
    let mut s = TorqueSchedule {
        times: Vec::new(),
        torques: Vec::new(),
    };
    crate::timed::read_timed_lines(path, "torque schedule", "tau", |line| {
        let t = line.t;
        if let Some(&last) = s.times.last() {
            if t <= last {
                return Err(format!("times must increase; {t} follows {last}"));
            }
        }
        s.torques
            .push(crate::batch::v_field(model, line.tau.as_ref(), "tau")?);
        s.times.push(t);
        Ok(())
    })?;
    if s.times.is_empty() {
        bail!("{path}: the torque schedule has no lines");
    }
    Ok(s)
}
