//! `kinetree dynamics` and `kinetree inverse-dynamics`.

use std::io::{BufWriter, Write};
use std::process::ExitCode;

use anyhow::anyhow;
use clap::{Arg, ArgMatches, Command};
use kinetree::dynamics::trajectory::inverse_dynamics_along;
use kinetree::dynamics::{aba, crba, gravity_torque, kinetic_energy, nonlinear_effects, rnea};
use kinetree::kinematics::center_of_mass;
use kinetree::model::configuration;
use kinetree::{Data, Model};
use kinetree_formats::json::{q_from_json, v_to_json};
use serde_json::{json, Value};

use crate::args::{floating_arg, inputs, model_arg};
use crate::batch::for_each_input;
use crate::source;
use crate::source::model_spec;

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

/// One answer of `kinetree dynamics`: every quantity the reference files hold.
fn answer(model: &Model, data: &mut Data, input: &DynamicsLine) -> Result<Value, String> {
    let q = match &input.q {
        Some(q) => q_from_json(model, q).map_err(|e| e.to_string())?,
        None => configuration::neutral(model),
    };
    let v = crate::batch::v_field(model, input.v.as_ref(), "v")?;
    let a = crate::batch::v_field(model, input.a.as_ref(), "a")?;
    let tau = crate::batch::v_field(model, input.tau.as_ref(), "tau")?;
    let e = |e: kinetree::math::DimError| e.to_string();
    let rnea_tau = rnea(model, data, &q, &v, &a, None).map_err(e)?.to_vec();
    let gravity = gravity_torque(model, data, &q).map_err(e)?.to_vec();
    let nle = nonlinear_effects(model, data, &q, &v).map_err(e)?.to_vec();
    let mass: Vec<Vec<f64>> = crba(model, data, &q)
        .map_err(e)?
        .chunks(model.nv().max(1))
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
        "mass_matrix": if model.nv() == 0 { json!([]) } else { json!(mass) },
        "columns": model.v_labels(),
        "center_of_mass": com.0,
        "kinetic_energy": ke,
    });
    Ok(crate::batch::with_limit_warnings(reply, model, &q))
}

/// The `dynamics` subcommand and its arguments.
pub fn dynamics_command() -> Command {
    inputs(
    Command::new("dynamics")
        .about("Inverse and forward dynamics, mass matrix, CoM, kinetic energy (JSON); batch lines {\"id\", \"q\", \"v\", \"a\", \"tau\"}")
        .arg(model_arg())
        .arg(floating_arg()),
)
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

/// The `inverse-dynamics` subcommand and its arguments.
pub fn inverse_dynamics_command() -> Command {
    Command::new("inverse-dynamics")
        .about(
            "Torques along a motion: lines {\"t\", \"q\"} in, {\"t\", \"tau\", \"v\", \"a\"} out",
        )
        .arg(model_arg())
        .arg(floating_arg())
        .arg(
            Arg::new("motion")
                .long("motion")
                .value_name("FILE.jsonl")
                .default_value("-")
                .help("the motion; - for stdin"),
        )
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
    crate::timed::read_timed_lines(path, "motion", "q", |line| {
        let q = line.q.as_ref().ok_or("expected \"q\"")?;
        qs.push(q_from_json(model, q).map_err(|e| e.to_string())?);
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
