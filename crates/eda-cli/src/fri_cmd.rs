//! Running task files over FRI: on a real KUKA robot, or against the simulated FRI robot.

use std::net::SocketAddr;

use anyhow::anyhow;
use eda_fri::sim_robot::{serve, Injection, SimFriConfig, SimFriReport};
use eda_fri::task::{
    command_mode, run_task_over_fri, ClientOptions, FriTaskError, FriTaskRun, Target,
};
use eda_sim::runner::{prepare, simulator, TaskOptions};
use eda_sim::task::TaskSpec;

use crate::Failure;

/// Parse `fri`, `fri:ADDR:PORT` or `fri-sim`.
pub fn target(s: &str) -> Result<Target, Failure> {
    match s {
        "fri-sim" => Ok(Target::Sim(Injection::default())),
        "fri" => Ok(Target::Real("0.0.0.0:30200".parse().expect("valid"))),
        other => match other.strip_prefix("fri:") {
            Some(addr) => addr.parse().map(Target::Real).map_err(|e| {
                Failure::Input(anyhow!("--robot {other}: '{addr}' is not ADDR:PORT ({e})"))
            }),
            None => Err(Failure::Input(anyhow!(
                "--robot '{other}': expected sim, fri, fri:ADDR:PORT or fri-sim"
            ))),
        },
    }
}

fn task_error(e: eda_sim::task::TaskError) -> Failure {
    Failure::Input(anyhow!("{e}"))
}

/// Serve a task's simulated world over FRI until the session ends.
pub fn serve_task(
    spec: &TaskSpec,
    client: SocketAddr,
    period_ms: u32,
    active_s: f64,
) -> Result<SimFriReport, Failure> {
    let (model, q0) = prepare(spec).map_err(task_error)?;
    let sim = simulator(spec, &model, &q0).map_err(task_error)?;
    let config = SimFriConfig {
        bind: "0.0.0.0:0".parse().expect("valid"),
        client_command_mode: command_mode(spec.actuation),
        ..SimFriConfig::loopback(client, period_ms, active_s)
    };
    serve(sim, &config).map_err(|e| Failure::Run(anyhow!("simulated FRI robot: {e}")))
}

/// One line on the session: what the client saw and, against the simulated robot, what it saw.
pub fn session_line(r: &FriTaskRun) -> String {
    let s = &r.session;
    let mut line = format!(
        "  session  {} monitoring messages, {} commands, {} malformed datagrams ignored",
        s.received, s.sent, s.bad_datagrams
    );
    if let Some(why) = &s.ended {
        line.push_str(&format!("; ended: {why}"));
    }
    if let Some(robot) = &r.robot_side {
        // the client answered active cycles 0..=rows; after that the robot side sees it gone
        let ran = r.run.log.rows() as u64 + 1;
        let missed = robot.missed_cycles.iter().filter(|c| **c < ran).count();
        line.push_str(&format!(
            "\n  robot    {} active cycles, {missed} replies missed while the client ran; then: {}",
            robot.active_cycles, robot.ended
        ));
    }
    line
}

/// Run every phase of a task over one FRI session (see [`run_task_over_fri`]).
pub fn run_over_fri(
    spec: &TaskSpec,
    target: &Target,
    time_scale: f64,
    client: &ClientOptions,
) -> Result<FriTaskRun, Failure> {
    match run_task_over_fri(spec, target, &TaskOptions { time_scale }, client) {
        Ok(r) => Ok(r),
        Err(FriTaskError::Task(e)) => Err(task_error(e)),
        Err(e @ FriTaskError::Bind { .. }) => Err(Failure::Input(e.into())),
        Err(e) => Err(Failure::Run(e.into())),
    }
}
