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
use crate::batch::{for_each_input, q_field};
use crate::source;

fn v_field(model: &Model, input: &Value, key: &str) -> Result<Vec<f64>, String> {
    match input.get(key) {
        None | Some(Value::Null) => Ok(vec![0.0; model.nv]),
        Some(v) => v_from_json(model, key, v),
    }
}

/// One answer of `kinetree dynamics`: every quantity the reference files hold.
fn answer(model: &Model, data: &mut Data, input: &Value) -> Result<Value, String> {
    let q = q_from_json(model, q_field(input))?;
    let v = v_field(model, input, "v")?;
    let a = v_field(model, input, "a")?;
    let tau = v_field(model, input, "tau")?;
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
    Ok(json!({
        "rnea": v_to_json(model, &rnea_tau),
        "gravity_torque": v_to_json(model, &gravity),
        "nonlinear_effects": v_to_json(model, &nle),
        "aba": v_to_json(model, &accel),
        "mass_matrix": if model.nv == 0 { json!([]) } else { json!(mass) },
        "columns": model.v_labels(),
        "center_of_mass": com.0,
        "kinetic_energy": ke,
    }))
}

pub fn run_dynamics(m: &ArgMatches) -> anyhow::Result<ExitCode> {
    let src = source::load(model_spec(m), m.get_flag("floating-base"))?;
    src.print_warnings();
    let model = &src.model;
    let mut data = Data::new(model);
    for_each_input(m, |input| answer(model, &mut data, input))
}

/// A JSON argument, if given.
pub(crate) fn parse_json_arg(m: &ArgMatches, name: &str) -> anyhow::Result<Option<Value>> {
    m.get_one::<String>(name)
        .map(|t| serde_json::from_str(t).map_err(|e| anyhow!("--{name}: not JSON: {e}")))
        .transpose()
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

/// Reads a torque schedule: JSON lines `{"t", "tau"}`, times increasing.
/// Reads timed JSON lines (`-` for stdin), calling `each(t, line)`; errors
/// name the file and the line.
fn read_timed_lines(
    path: &str,
    what: &str,
    mut each: impl FnMut(f64, &Value) -> Result<(), String>,
) -> anyhow::Result<()> {
    let reader: Box<dyn BufRead> = if path == "-" {
        Box::new(std::io::stdin().lock())
    } else {
        Box::new(std::io::BufReader::new(
            std::fs::File::open(path).with_context(|| format!("{path}: cannot open the {what}"))?,
        ))
    };
    for (n, line) in reader.lines().enumerate() {
        let line = line.with_context(|| format!("{path}: line {}: cannot read", n + 1))?;
        if line.trim().is_empty() {
            continue;
        }
        let at = |e: String| anyhow!("{path}: line {}: {e}", n + 1);
        let v: Value = serde_json::from_str(&line).map_err(|e| at(format!("not JSON: {e}")))?;
        let t = v["t"]
            .as_f64()
            .filter(|t| t.is_finite())
            .ok_or_else(|| at("expected a number \"t\" (s)".into()))?;
        each(t, &v).map_err(at)?;
    }
    Ok(())
}

fn read_schedule(model: &Model, path: &str) -> anyhow::Result<TorqueSchedule> {
    let mut s = TorqueSchedule {
        times: Vec::new(),
        torques: Vec::new(),
    };
    read_timed_lines(path, "torque schedule", |t, v| {
        if let Some(&last) = s.times.last() {
            if t <= last {
                return Err(format!("times must increase; {t} follows {last}"));
            }
        }
        s.torques.push(v_field(model, v, "tau")?);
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
        return super::contact::run(m, src);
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
    let q0 = match parse_json_arg(m, "q0")? {
        Some(v) => q_from_json(model, &v).map_err(|e| anyhow!("--q0: {e}"))?,
        None => configuration::neutral(model),
    };
    let v0 = match parse_json_arg(m, "v0")? {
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
            let target = match parse_json_arg(m, "target")? {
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
    read_timed_lines(path, "motion", |t, v| {
        qs.push(q_from_json(model, q_field(v))?);
        times.push(t);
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
