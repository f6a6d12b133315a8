//! `eda sim-robot`: serve a task's simulated robot over FRI (the robot side), as a KUKA
//! controller does: from its FRI port, at its own period, stopping at the arm's limits.

use std::net::SocketAddr;
use std::path::PathBuf;

use anyhow::{anyhow, Context};
use eda_fri::ClientCommandMode;
use eda_fri_sim::task::{serve_task, ServeOptions};

use crate::output::{load, task_error};
use crate::Failure;

/// Arguments of `eda sim-robot`.
#[derive(clap::Args)]
pub struct SimRobotArgs {
    /// The task whose world to simulate (robot, tools, table; the settled start).
    task: PathBuf,
    /// Where the FRI client listens (ADDR:PORT).
    #[arg(long, default_value = "127.0.0.1:30201")]
    client: SocketAddr,
    /// The robot side's address and port, which it sends from (a KUKA controller's FRI port is
    /// 30200; on one host give the client another port).
    #[arg(long, default_value = "0.0.0.0:30200")]
    bind: SocketAddr,
    /// Send period (ms, 1 to 100); the simulated robot's time follows it.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=100))]
    period_ms: u32,
    /// How long to stay in COMMANDING_ACTIVE (s).
    #[arg(long, default_value_t = 60.0, allow_negative_numbers = true)]
    active_s: f64,
    /// The robot application's client command mode (wrench is refused: not simulated);
    /// default the task's actuation's.
    #[arg(long, value_enum)]
    mode: Option<Mode>,
    /// Start at this joint configuration (rad, comma-separated) instead of the task's
    /// settled start.
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
    start_q: Option<Vec<f64>>,
    /// Write the session's log (one row per cycle) into this folder.
    #[arg(long, default_value = "out/sim-robot")]
    out: PathBuf,
}

/// FRI's client command modes, as `--mode` names them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
enum Mode {
    /// Joint torques (beside the joint positions the drives hold).
    Torque,
    /// Joint positions.
    Position,
    /// A Cartesian wrench (not simulated: refused).
    Wrench,
}

/// `eda sim-robot`: exit 1 when a limit stopped the robot or no client ever answered.
pub fn sim_robot(a: &SimRobotArgs) -> Result<(), Failure> {
    if !(a.active_s.is_finite() && a.active_s > 0.0) {
        return Err(Failure::Input(anyhow!(
            "--active-s {} must be positive",
            a.active_s
        )));
    }
    let mode = match a.mode {
        None => None,
        Some(Mode::Torque) => Some(ClientCommandMode::Torque),
        Some(Mode::Position) => Some(ClientCommandMode::Position),
        Some(Mode::Wrench) => {
            return Err(Failure::Input(anyhow!(
                "--mode wrench: the WRENCH client command mode is not simulated; use torque or position"
            )))
        }
    };
    let mut task = eda_sim::prepare(load(&a.task, None)?).map_err(task_error)?;
    // the session log goes where no input is (checked before the session, not after)
    let path = a.out.join("session.csv");
    crate::output::not_an_input(&task.spec().inputs(), "the session log", &path)?;
    let options = ServeOptions {
        client: a.client,
        bind: a.bind,
        period_ms: a.period_ms,
        active_s: a.active_s,
        mode,
        start_q: a.start_q.clone(),
        stop: eda_fri_sim::Stop(Some(crate::output::stop_flag())),
    };
    let report = serve_task(&mut task, &options)
        .map_err(task_error)?
        .map_err(|e| Failure::Run(anyhow!("simulated FRI robot on {}: {e}", a.bind)))?;
    crate::output::out_dir(&a.out)?;
    let file = eda::output::create_fresh(&path)
        .with_context(|| format!("cannot write {}", path.display()))?;
    report
        .log
        .write_csv(std::io::BufWriter::new(file))
        .with_context(|| format!("writing {}", path.display()))?;
    println!(
        "session ended: {} ({} active cycles, {} missed replies)",
        report.ended, report.active_cycles, report.missed
    );
    let q: Vec<String> = report.final_q.iter().map(|q| format!("{q:.4}")).collect();
    println!("final joint positions (rad): [{}]", q.join(", "));
    println!("session log: {}", path.display());
    if crate::signals::received() {
        return Err(Failure::Interrupted(anyhow!(
            "stopped by {}; the session log is in {}",
            crate::signals::name(),
            path.display()
        )));
    }
    if let Some(limit) = &report.limit {
        return Err(Failure::Run(anyhow!("the robot stopped: {limit}")));
    }
    if !report.answered {
        return Err(Failure::Run(anyhow!("no client answered at {}", a.client)));
    }
    Ok(())
}
