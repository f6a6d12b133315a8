//! The `eda` command-line tool.
//!
//! Exit codes: 0 success, 1 a failed run, 2 bad input.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod model_cmd;

/// Modular robot control with Elementary Dynamic Actions.
#[derive(Parser)]
#[command(name = "eda", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Check a robot description: joints, limits, masses, frames, and kinematics and dynamics
    /// at given states.
    Model(model_cmd::ModelArgs),
}

/// Why a command failed, mapped to the exit code.
#[derive(Debug)]
pub enum Failure {
    /// Bad input: exit code 2.
    Input(anyhow::Error),
    /// A run that failed (fault, NaN, limit): exit code 1.
    #[allow(dead_code)]
    Run(anyhow::Error),
}

impl<E: Into<anyhow::Error>> From<E> for Failure {
    fn from(e: E) -> Self {
        Failure::Input(e.into())
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Model(args) => model_cmd::run(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::Input(e)) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
        Err(Failure::Run(e)) => {
            eprintln!("run failed: {e:#}");
            ExitCode::from(1)
        }
    }
}
