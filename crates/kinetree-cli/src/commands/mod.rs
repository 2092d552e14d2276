//! One module per subcommand (or family of them): each declares its clap
//! `Command` beside the function that runs it.

use std::process::ExitCode;

use clap::{ArgMatches, Command};

pub mod analysis;
pub mod animation;
pub mod bench;
pub mod dynamics;
pub mod gltf;
pub mod ik;
pub mod info;
pub mod kinematics;
pub mod render;
pub mod retarget;
pub mod simulate;
pub mod view;

/// A subcommand's definition and its handler.
pub type Subcommand = (fn() -> Command, fn(&ArgMatches) -> anyhow::Result<ExitCode>);

/// Every subcommand, in the order `kinetree --help` lists them.
pub const ALL: &[Subcommand] = &[
    (info::command, info::run),
    (kinematics::fk_command, kinematics::run_fk),
    (kinematics::jacobian_command, kinematics::run_jacobian),
    (dynamics::dynamics_command, dynamics::run_dynamics),
    (simulate::command, simulate::run),
    (render::render_command, render::run_render),
    (view::view_command, view::run_view),
    (render::plot_command, render::run_plot),
    (
        dynamics::inverse_dynamics_command,
        dynamics::run_inverse_dynamics,
    ),
    (ik::ik_command, ik::run_ik),
    (ik::ik_bench_command, ik::run_ik_bench),
    (analysis::workspace_command, analysis::run_workspace),
    (
        analysis::manipulability_command,
        analysis::run_manipulability,
    ),
    (animation::sample_command, animation::run_sample),
    (gltf::skin_command, gltf::run_skin),
    (animation::convert_command, animation::run_convert),
    (animation::animate_command, animation::run_animate),
    (retarget::command, retarget::run),
    (bench::command, bench::run),
];
