//! The `kinetree` command: a thin layer over the library that reads files,
//! parses arguments and prints. Errors go to stderr as `error: …` with a
//! non-zero exit code; a closed output pipe is not an error.

/// `println!` that hands a closed pipe back as an error, which `main` takes
/// as the end of the output, instead of panicking.
macro_rules! outln {
    ($($arg:tt)*) => {
        $crate::batch::print_out(&format!($($arg)*))
    };
}

mod args;
mod batch;
mod commands;
mod picture;
mod progress;
mod source;
mod timed;

use std::process::ExitCode;

use clap::{ArgMatches, Command};

fn cli() -> Command {
    let cli = Command::new("kinetree")
        .version(env!("CARGO_PKG_VERSION"))
        .about("Articulated characters and kinematic chains: load, pose, measure.")
        .subcommand_required(true)
        .arg_required_else_help(true);
    commands::ALL
        .iter()
        .fold(cli, |cli, (command, _)| cli.subcommand(command()))
}

fn run(matches: &ArgMatches) -> anyhow::Result<ExitCode> {
    let Some((name, m)) = matches.subcommand() else {
        return Ok(ExitCode::from(2));
    };
    match commands::ALL
        .iter()
        .find(|(command, _)| command().get_name() == name)
    {
        Some((_, run)) => run(m),
        None => Ok(ExitCode::from(2)),
    }
}

fn main() -> ExitCode {
    let matches = cli().get_matches();
    match run(&matches) {
        Ok(code) => code,
        Err(e) => {
            if is_broken_pipe(&e) {
                return ExitCode::SUCCESS;
            }
            eprintln!("error: {e:#}");
            ExitCode::from(1)
        }
    }
}

fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
}
