//! The `eda` command-line tool.
//!
//! Exit codes: 0 success, 1 a failed run (fault, NaN, limit) or an output that could not be
//! written, 2 bad input, 128 + the signal's number for a command stopped by a signal (130
//! SIGINT, 143 SIGTERM; what it finished written: [`signals`]).

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// `println!` that does not panic when standard output cannot be written (a full disk,
/// `/dev/full`): the first error is kept, later output dropped, and `main` exits 1 naming it.
macro_rules! println {
    () => {
        $crate::output::print_out(format_args!("\n"))
    };
    ($($arg:tt)*) => {
        $crate::output::print_out(format_args!("{}\n", format_args!($($arg)*)))
    };
}

/// `print!` as [`println!`] does it.
macro_rules! print {
    ($($arg:tt)*) => {
        $crate::output::print_out(format_args!($($arg)*))
    };
}

mod calibrate_cmd;
mod check_cmd;
mod fci_cmd;
mod fri_cmd;
mod learn_cmd;
mod metrics_cmd;
mod model_cmd;
mod new_cmd;
mod output;
mod plot_cmd;
mod reproduce_cmd;
mod run_cmd;
mod sensitivity_cmd;
mod signals;
mod sim_robot_cmd;
mod tune_cmd;
mod view;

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
    /// Simulate task files: write the log (CSV), metrics (JSON), figures (SVG) and a report.
    Run(run_cmd::RunArgs),
    /// Validate task files without running them.
    Check(check_cmd::CheckArgs),
    /// Redraw the figures of a log.
    Plot(plot_cmd::PlotArgs),
    /// Run the paper's three tasks and write a report (the README's main job).
    Reproduce(reproduce_cmd::ReproduceArgs),
    /// Learn a DMP from a CSV demonstration.
    Learn(learn_cmd::LearnArgs),
    /// Serve a task's simulated robot over FRI (the robot side), for a client elsewhere.
    SimRobot(sim_robot_cmd::SimRobotArgs),
    /// Choose impedances: sweep task-file keys in simulation against objectives and
    /// constraints.
    Tune(tune_cmd::TuneArgs),
    /// Fit the simulated arm (rotor inertia, joint friction, payload) to logs of a real one.
    Calibrate(calibrate_cmd::CalibrateArgs),
    /// Which of the simulated arm's parameters move a task's predicted tracking error: each
    /// group ± a step about its nominal value.
    Sensitivity(sensitivity_cmd::SensitivityArgs),
    /// List the metrics a phase can report (what checks and `eda tune` can name), or which
    /// ones each phase of a task file reports.
    Metrics(metrics_cmd::MetricsArgs),
    /// Write a commented, runnable, minimal task file for a robot from a template (hold,
    /// point-to-point, circle, joint-move, draw), its start at the robot's home pose.
    New(new_cmd::NewArgs),
}

/// Why a command failed, mapped to the exit code.
#[derive(Debug)]
pub enum Failure {
    /// Bad input: exit code 2.
    Input(anyhow::Error),
    /// A run that failed (fault, NaN, limit): exit code 1.
    Run(anyhow::Error),
    /// A run stopped by SIGINT or SIGTERM, its outputs written: exit code 130.
    Interrupted(anyhow::Error),
}

impl<E: Into<anyhow::Error>> From<E> for Failure {
    fn from(e: E) -> Self {
        Failure::Input(e.into())
    }
}

/// Output into a closed pipe (`eda model | head`) ends the process quietly, as it does other
/// Unix tools, instead of a panic in `println!`.
#[cfg(target_os = "linux")]
#[allow(unsafe_code)]
fn default_sigpipe() {
    // SAFETY: restores the default disposition of SIGPIPE before any thread is started; no
    // handler is involved.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

fn main() -> ExitCode {
    #[cfg(target_os = "linux")]
    default_sigpipe();
    let cli = Cli::parse();
    signals::install();
    let cooperative = matches!(
        cli.command,
        Command::Run(_)
            | Command::Reproduce(_)
            | Command::Tune(_)
            | Command::Calibrate(_)
            | Command::SimRobot(_)
    );
    let result = signals::watch(cooperative, move || dispatch(cli.command)).unwrap_or_else(|| {
        Err(Failure::Interrupted(anyhow::anyhow!(
            "stopped by {}; nothing was written",
            signals::name()
        )))
    });
    let code = match result {
        Ok(()) => 0,
        Err(Failure::Input(e)) => {
            eprintln!("error: {e:#}");
            2
        }
        Err(Failure::Run(e)) => {
            eprintln!("run failed: {e:#}");
            1
        }
        Err(Failure::Interrupted(e)) => {
            eprintln!("interrupted: {e:#}");
            signals::exit_code()
        }
    };
    match output::stdout_error() {
        Some(e) => {
            eprintln!("error: cannot write to standard output: {e}");
            ExitCode::from(if code == 0 { 1 } else { code })
        }
        None => ExitCode::from(code),
    }
}

/// Run the command.
fn dispatch(command: Command) -> Result<(), Failure> {
    match command {
        Command::Model(args) => model_cmd::run(&args),
        Command::Run(args) => run_cmd::run(&args),
        Command::Check(args) => check_cmd::check(&args),
        Command::Plot(args) => plot_cmd::plot(&args),
        Command::Reproduce(args) => reproduce_cmd::reproduce(&args),
        Command::Learn(args) => learn_cmd::run(&args),
        Command::SimRobot(args) => sim_robot_cmd::sim_robot(&args),
        Command::Tune(args) => tune_cmd::tune(&args),
        Command::Calibrate(args) => calibrate_cmd::calibrate(&args),
        Command::Sensitivity(args) => sensitivity_cmd::sensitivity(&args),
        Command::Metrics(args) => metrics_cmd::metrics(&args),
        Command::New(args) => new_cmd::new(&args),
    }
}
