//! `kinetree fk` and `kinetree jacobian`.

use std::process::ExitCode;

use clap::{Arg, ArgMatches, Command};
use kinetree::kinematics::{frame_jacobian, frames_forward_kinematics, Jacobian, Reference};
use kinetree::model::FrameKind;
use kinetree::Data;
use kinetree_formats::json::{jacobian_to_json, pose_to_json, q_from_json};
use serde_json::{json, Map, Value};

use crate::args::{floating_arg, inputs, model_arg};
use crate::batch::{for_each_input, q_flag, QLine};
use crate::source::{self, model_spec};

/// The `fk` subcommand and its arguments.
pub fn fk_command() -> Command {
    inputs(
        Command::new("fk")
            .about("Forward kinematics: the world pose of every link (JSON)")
            .arg(model_arg())
            .arg(floating_arg()),
    )
}

pub fn run_fk(m: &ArgMatches) -> anyhow::Result<ExitCode> {
    let src = source::load(model_spec(m), m.get_flag("floating-base"))?;
    src.print_warnings();
    let model = &src.model;
    let mut data = Data::new(model);
    for_each_input(m, q_flag(m)?, Some("--q"), |input: QLine| {
        let q = q_from_json(model, input.q()).map_err(|e| e.to_string())?;
        frames_forward_kinematics(model, &mut data, &q).map_err(|e| e.to_string())?;
        let mut frames = Map::new();
        for (f, pose) in model.frames().iter().zip(&data.world_from_frame) {
            if f.kind == FrameKind::Body {
                frames.insert(f.name.clone(), pose_to_json(pose));
            }
        }
        let reply = json!({ "frames": Value::Object(frames) });
        Ok(crate::batch::with_limit_warnings(reply, model, &q))
    })
}

/// The `jacobian` subcommand and its arguments.
pub fn jacobian_command() -> Command {
    inputs(
        Command::new("jacobian")
            .about("The 6 × nv Jacobian of a frame, rows [vx, vy, vz, wx, wy, wz] (JSON)")
            .arg(model_arg())
            .arg(floating_arg())
            .arg(
                Arg::new("frame")
                    .long("frame")
                    .value_name("LINK")
                    .required(true)
                    .help("the link (or joint or frame) whose Jacobian to compute"),
            )
            .arg(
                Arg::new("reference")
                    .long("reference")
                    .value_name("AXES")
                    .default_value("local-world-aligned")
                    .value_parser(["world", "local", "local-world-aligned"])
                    .help("the axes the velocity is expressed in"),
            ),
    )
}

pub fn run_jacobian(m: &ArgMatches) -> anyhow::Result<ExitCode> {
    let src = source::load(model_spec(m), m.get_flag("floating-base"))?;
    src.print_warnings();
    let model = &src.model;
    let frame_name = m
        .get_one::<String>("frame")
        .map(String::as_str)
        .unwrap_or("");
    let frame = source::frame_named(model, &src.label, frame_name)?;
    let reference = m
        .get_one::<String>("reference")
        .and_then(|r| Reference::from_name(r))
        .unwrap_or(Reference::LocalWorldAligned);
    let columns = model.v_labels();
    let mut data = Data::new(model);
    let mut jac = Jacobian::zeros(model.nv());
    for_each_input(m, q_flag(m)?, Some("--q"), |input: QLine| {
        let q = q_from_json(model, input.q()).map_err(|e| e.to_string())?;
        frame_jacobian(model, &mut data, &q, frame, reference, &mut jac)
            .map_err(|e| e.to_string())?;
        let reply = json!({ "jacobian": jacobian_to_json(&jac), "columns": columns });
        Ok(crate::batch::with_limit_warnings(reply, model, &q))
    })
}
