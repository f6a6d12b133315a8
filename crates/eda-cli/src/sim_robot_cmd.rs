//! `eda sim-robot`: serve a task's simulated robot over FRI (the robot side).

use std::net::SocketAddr;
use std::path::PathBuf;

use anyhow::anyhow;

use crate::output::{load, task_error};
use crate::Failure;

/// Arguments of `eda sim-robot`.
#[derive(clap::Args)]
pub struct SimRobotArgs {
    /// The task whose world to simulate (robot, tools, table; the settled start).
    task: PathBuf,
    /// Where the FRI client listens (ADDR:PORT).
    #[arg(long, default_value = "127.0.0.1:30200")]
    client: SocketAddr,
    /// Send period (ms).
    #[arg(long, default_value_t = 1)]
    period_ms: u32,
    /// How long to stay in COMMANDING_ACTIVE (s).
    #[arg(long, default_value_t = 60.0)]
    active_s: f64,
}

/// `eda sim-robot`.
pub fn sim_robot(a: &SimRobotArgs) -> Result<(), Failure> {
    let spec = load(&a.task, None)?;
    let report = eda_fri_sim::task::serve_task(&spec, a.client, a.period_ms, a.active_s)
        .map_err(task_error)?
        .map_err(|e| Failure::Run(anyhow!("simulated FRI robot: {e}")))?;
    println!(
        "session ended: {} ({} active cycles, {} missed replies)",
        report.ended, report.active_cycles, report.missed
    );
    Ok(())
}
