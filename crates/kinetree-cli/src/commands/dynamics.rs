//! `kinetree dynamics`, `kinetree simulate` and `kinetree inverse-dynamics`.

use std::io::{BufRead, BufWriter, Write};
use std::process::ExitCode;

use anyhow::{anyhow, bail, Context};
use clap::ArgMatches;
use kinetree::dynamics::simulate::{
    Controller, GravityCompensation, Integrator, Passive, Pd, Simulation, SimulationOptions,
    TorqueSchedule,
};
use kinetree::dynamics::trajectory::inverse_dynamics_along;
use kinetree::dynamics::{
    aba, crba, gravity_torque, kinetic_energy, nonlinear_effects, potential_energy, rnea,
};
use kinetree::kinematics::center_of_mass;
use kinetree::model::configuration;
use kinetree::{Data, Model};
use kinetree_formats::json::{q_from_json, q_to_json, v_from_json, v_to_json};
use serde_json::{json, Value};

use super::kinematics::model_spec;
use crate::args::refuse;
use crate::batch::for_each_input;
use crate::source;

/// A batch line of `dynamics`: `{"id", "q", "v", "a", "tau"}`.
#[derive(Debug, Default, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct DynamicsLine {
    #[allow(dead_code)]
    id: Option<Value>,
    q: Option<Value>,
    v: Option<Value>,
    a: Option<Value>,
    tau: Option<Value>,
}

/// A velocity-sized value keyed by joint name; zero when absent.
fn v_field(model: &Model, value: Option<&Value>, key: &str) -> Result<Vec<f64>, String> {
    match value {
        None | Some(Value::Null) => Ok(vec![0.0; model.nv]),
        Some(v) => v_from_json(model, key, v),
    }
}

/// One answer of `kinetree dynamics`: every quantity the reference files hold.
fn answer(model: &Model, data: &mut Data, input: &DynamicsLine) -> Result<Value, String> {
    let q = match &input.q {
        Some(q) => q_from_json(model, q)?,
        None => configuration::neutral(model),
    };
    let v = v_field(model, input.v.as_ref(), "v")?;
    let a = v_field(model, input.a.as_ref(), "a")?;
    let tau = v_field(model, input.tau.as_ref(), "tau")?;
    let e = |e: kinetree::math::DimError| e.to_string();
    let rnea_tau = rnea(model, data, &q, &v, &a, None).map_err(e)?.to_vec();
    let gravity = gravity_torque(model, data, &q).map_err(e)?.to_vec();
    let nle = nonlinear_effects(model, data, &q, &v).map_err(e)?.to_vec();
    let mass: Vec<Vec<f64>> = crba(model, data, &q)
        .map_err(e)?
        .chunks(model.nv.max(1))
        .map(<[f64]>::to_vec)
        .collect();
    let com = center_of_mass(model, data, &q).map_err(e)?;
    let ke = kinetic_energy(model, data, &q, &v).map_err(e)?;
    let accel = aba(model, data, &q, &v, &tau, None)
        .map_err(|e| e.to_string())?
        .to_vec();
    let reply = json!({
        "rnea": v_to_json(model, &rnea_tau),
        "gravity_torque": v_to_json(model, &gravity),
        "nonlinear_effects": v_to_json(model, &nle),
        "aba": v_to_json(model, &accel),
        "mass_matrix": if model.nv == 0 { json!([]) } else { json!(mass) },
        "columns": model.v_labels(),
        "center_of_mass": com.0,
        "kinetic_energy": ke,
    });
    Ok(crate::batch::with_limit_warnings(reply, model, &q))
}

pub fn run_dynamics(m: &ArgMatches) -> anyhow::Result<ExitCode> {
    let src = source::load(model_spec(m), m.get_flag("floating-base"))?;
    src.print_warnings();
    let model = &src.model;
    let mut data = Data::new(model);
    let single = DynamicsLine {
        q: crate::batch::json_flag(m, "q")?,
        ..Default::default()
    };
    for_each_input(m, single, Some("--q"), |input: DynamicsLine| {
        answer(model, &mut data, &input)
    })
}

/// A start outside the joint limits is allowed (the limits push back) but said.
pub(crate) fn warn_outside_limits(model: &Model, q0: &[f64], label: &str) {
    for out in kinetree_formats::json::outside_limits(model, q0) {
        eprintln!("warning: {label}: the start has {out}");
    }
}

fn positive(m: &ArgMatches, name: &str) -> anyhow::Result<f64> {
    let x = *m
        .get_one::<f64>(name)
        .ok_or_else(|| anyhow!("--{name} is required"))?;
    if !(x.is_finite() && x > 0.0) {
        bail!("--{name} must be a positive number, got {x}");
    }
    Ok(x)
}

/// A timed line: `{"t", "tau"}` of a torque schedule, `{"t", "q"}` of a motion.
#[derive(Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct TimedLine {
    /// Seconds.
    t: f64,
    tau: Option<Value>,
    q: Option<Value>,
    /// What `simulate` writes beside `t` and `q`, so that its output is a
    /// motion: known, and said to be unread.
    v: Option<Value>,
    kinetic_energy: Option<Value>,
    potential_energy: Option<Value>,
}

impl TimedLine {
    /// The fields of a `simulate` line that a motion does not use.
    fn unread(&self) -> Vec<&'static str> {
        [
            ("v", self.v.is_some()),
            ("kinetic_energy", self.kinetic_energy.is_some()),
            ("potential_energy", self.potential_energy.is_some()),
        ]
        .into_iter()
        .filter_map(|(name, present)| present.then_some(name))
        .collect()
    }
}

/// Reads timed JSON lines (`-` for stdin), calling `each(line)`; `field` is
/// the one value field a line of this file has. Errors name the file and
/// the line.
fn read_timed_lines(
    path: &str,
    what: &str,
    field: &str,
    mut each: impl FnMut(&TimedLine) -> Result<(), String>,
) -> anyhow::Result<()> {
    let reader: Box<dyn BufRead> = if path == "-" {
        Box::new(std::io::stdin().lock())
    } else {
        Box::new(std::io::BufReader::new(
            std::fs::File::open(path).with_context(|| format!("{path}: cannot open the {what}"))?,
        ))
    };
    let mut warned = false;
    for (n, line) in reader.lines().enumerate() {
        let line = line.with_context(|| format!("{path}: line {}: cannot read", n + 1))?;
        if line.trim().is_empty() {
            continue;
        }
        let at = |e: String| anyhow!("{path}: line {}: {e}", n + 1);
        let timed: TimedLine = kinetree_formats::input::from_str(&line).map_err(at)?;
        let unread = timed.unread();
        if !unread.is_empty() && !warned {
            warned = true;
            eprintln!(
                "warning: {path}: line {}: {} not read: the {what} uses \"t\" and \"{field}\" only",
                n + 1,
                unread.join(", ")
            );
        }
        let other = if field == "q" { "tau" } else { "q" };
        let stray = if field == "q" { &timed.tau } else { &timed.q };
        if stray.is_some() {
            return Err(at(format!(
                "a {what} line has \"t\" and \"{field}\", not \"{other}\""
            )));
        }
        if !timed.t.is_finite() {
            return Err(at("expected a finite number \"t\" (s)".into()));
        }
        each(&timed).map_err(at)?;
    }
    Ok(())
}

fn read_schedule(model: &Model, path: &str) -> anyhow::Result<TorqueSchedule> {
    let mut s = TorqueSchedule {
        times: Vec::new(),
        torques: Vec::new(),
    };
    read_timed_lines(path, "torque schedule", "tau", |line| {
        let t = line.t;
        if let Some(&last) = s.times.last() {
            if t <= last {
                return Err(format!("times must increase; {t} follows {last}"));
            }
        }
        s.torques.push(v_field(model, line.tau.as_ref(), "tau")?);
        s.times.push(t);
        Ok(())
    })?;
    if s.times.is_empty() {
        bail!("{path}: the torque schedule has no lines");
    }
    Ok(s)
}

pub fn run_simulate(m: &ArgMatches) -> anyhow::Result<ExitCode> {
    let src = source::load(model_spec(m), m.get_flag("floating-base"))?;
    src.print_warnings();
    if super::contact::wanted(m) {
        refuse(
            m,
            &[
                "integrator",
                "controller",
                "target",
                "omega",
                "no-gravity-compensation",
                "torques",
                "no-friction",
            ],
            "with contacts (--ground, --self-collision, --box, --push) the simulation is passive, semi-implicit Euler with impulses and viscous joint damping",
        )?;
        return super::contact::run(m, src);
    }
    refuse(
        m,
        &[
            "up",
            "restitution",
            "friction",
            "capsule-radius",
            "density",
            "joint-damping",
            "drop",
            "from-clip",
            "scale",
        ],
        "it applies with contacts only (--ground, --self-collision, --box or --push)",
    )?;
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
    let model = &src.model;
    let duration = positive(m, "duration")?;
    let dt = positive(m, "dt")?;
    let steps = (duration / dt).round();
    if steps > 1e9 {
        bail!("--duration / --dt asks for {steps} steps; at most 1e9");
    }
    let integrator = m
        .get_one::<String>("integrator")
        .and_then(|s| Integrator::from_name(s))
        .unwrap_or(Integrator::Rk4);
    let q0 = match crate::batch::json_flag(m, "q0")? {
        Some(v) => q_from_json(model, &v).map_err(|e| anyhow!("--q0: {e}"))?,
        None => configuration::neutral(model),
    };
    warn_outside_limits(model, &q0, &src.label);
    let v0 = match crate::batch::json_flag(m, "v0")? {
        Some(v) => v_from_json(model, "v0", &v).map_err(|e| anyhow!("--v0: {e}"))?,
        None => vec![0.0; model.nv],
    };
    let options = SimulationOptions {
        dt,
        integrator,
        damping: !m.get_flag("no-damping"),
        friction: !m.get_flag("no-friction"),
        ..Default::default()
    };
    let mut controller: Box<dyn Controller> = match m
        .get_one::<String>("controller")
        .map(String::as_str)
    {
        None | Some("passive") => Box::new(Passive),
        Some("gravity-compensation") => Box::new(GravityCompensation),
        Some("pd") => {
            let target = match crate::batch::json_flag(m, "target")? {
                Some(v) => q_from_json(model, &v).map_err(|e| anyhow!("--target: {e}"))?,
                None => bail!("--controller pd needs --target JSON (joint values keyed by name)"),
            };
            let omega = positive(m, "omega")?;
            Box::new(
                Pd::critically_damped(
                    model,
                    &q0,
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
    };
    let every = (*m.get_one::<u32>("every").unwrap_or(&1)).max(1) as u64;
    let out_path = m
        .get_one::<String>("out")
        .map(String::as_str)
        .unwrap_or("-");
    let mut out = crate::batch::open_output(out_path)?;
    let mut sim = Simulation::new(model, options, q0, v0).map_err(|e| anyhow!("{e}"))?;
    let mut write_state = |sim: &mut Simulation| -> anyhow::Result<()> {
        let (q, v, t) = (sim.q.clone(), sim.v.clone(), sim.t);
        let ke = kinetic_energy(model, sim.data(), &q, &v).map_err(|e| anyhow!("{e}"))?;
        let pe = potential_energy(model, sim.data(), &q).map_err(|e| anyhow!("{e}"))?;
        let line = json!({
            "t": t,
            "q": q_to_json(model, &q),
            "v": v_to_json(model, &v),
            "kinetic_energy": ke,
            "potential_energy": pe,
        });
        serde_json::to_writer(&mut out, &line)?;
        out.write_all(b"\n")?;
        Ok(())
    };
    write_state(&mut sim)?;
    for k in 1..=steps as u64 {
        sim.step(controller.as_mut()).map_err(|e| anyhow!("{e}"))?;
        if k % every == 0 || k == steps as u64 {
            write_state(&mut sim)?;
        }
    }
    out.flush()?;
    Ok(ExitCode::SUCCESS)
}

pub fn run_inverse_dynamics(m: &ArgMatches) -> anyhow::Result<ExitCode> {
    let src = source::load(model_spec(m), m.get_flag("floating-base"))?;
    src.print_warnings();
    let model = &src.model;
    let path = m
        .get_one::<String>("motion")
        .map(String::as_str)
        .unwrap_or("-");
    let (mut times, mut qs) = (Vec::new(), Vec::new());
    read_timed_lines(path, "motion", "q", |line| {
        let q = line.q.as_ref().ok_or("expected \"q\"")?;
        qs.push(q_from_json(model, q)?);
        times.push(line.t);
        Ok(())
    })?;
    let profile = inverse_dynamics_along(model, &times, &qs).map_err(|e| anyhow!("{path}: {e}"))?;
    let mut out = BufWriter::new(std::io::stdout().lock());
    for (k, t) in times.iter().enumerate() {
        let line = json!({
            "t": t,
            "tau": v_to_json(model, &profile.tau[k]),
            "v": v_to_json(model, &profile.v[k]),
            "a": v_to_json(model, &profile.a[k]),
        });
        serde_json::to_writer(&mut out, &line)?;
        out.write_all(b"\n")?;
    }
    out.flush()?;
    Ok(ExitCode::SUCCESS)
}
