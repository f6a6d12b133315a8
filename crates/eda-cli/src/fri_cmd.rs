//! Where `eda run` sends a task (`--robot`), and running it over FRI: on a real KUKA robot, or
//! against the simulated FRI robot.

use std::fmt;
use std::net::SocketAddr;

use anyhow::anyhow;
use eda_fri::task::{run_task_over_fri, ClientOptions, FriTaskError, FriTaskRun};
use eda_fri_sim::task::run_task_over_fri_sim;
use eda_fri_sim::{Injection, SimFriReport};
use eda_sim::PreparedTask;
use eda_task::TaskOptions;

use crate::output::task_error;
use crate::Failure;

/// The robot of `eda run --robot`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RobotTarget {
    /// eda's simulator.
    Sim,
    /// A robot over FRI; the client binds this address and answers whoever sends.
    Fri(SocketAddr),
    /// eda's simulated FRI robot on loopback, in this process.
    FriSim,
}

impl RobotTarget {
    /// Parse `sim`, `fri`, `fri:ADDR:PORT` or `fri-sim`.
    pub fn parse(s: &str) -> Result<Self, String> {
        match s {
            "sim" => Ok(Self::Sim),
            "fri-sim" => Ok(Self::FriSim),
            "fri" => Ok(Self::Fri("0.0.0.0:30200".parse().expect("valid"))),
            other => match other.strip_prefix("fri:") {
                Some(addr) => addr
                    .parse()
                    .map(Self::Fri)
                    .map_err(|e| format!("'{addr}' is not ADDR:PORT ({e})")),
                None => Err(format!(
                    "'{other}': expected sim, fri, fri:ADDR:PORT or fri-sim"
                )),
            },
        }
    }
}

impl fmt::Display for RobotTarget {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Sim => write!(f, "sim"),
            Self::Fri(a) => write!(f, "fri:{a}"),
            Self::FriSim => write!(f, "fri-sim"),
        }
    }
}

/// One line on the session: what the client saw and, against the simulated robot, what it saw.
pub fn session_line(r: &FriTaskRun, robot_side: Option<&SimFriReport>) -> String {
    let s = &r.session;
    let mut line = format!(
        "  session  {} monitoring messages, {} commands, {} malformed datagrams ignored",
        s.received, s.sent, s.bad_datagrams
    );
    if s.dropouts > 0 {
        line.push_str(&format!(
            "; {} dropout(s): {} monitoring messages lost, {} cycles of damping alone",
            s.dropouts, s.lost_messages, s.damping_only_cycles
        ));
    }
    if let Some(why) = &s.ended {
        line.push_str(&format!("; ended: {why}"));
    }

    if let Some(robot) = robot_side {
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

/// Run every phase of a task over one FRI session, and the simulated robot's view of it for
/// `fri-sim`.
pub fn run_over_fri(
    task: PreparedTask,
    target: &RobotTarget,
    time_scale: f64,
    hold_s: f64,
    client: &ClientOptions,
    (log, log_every): (std::path::PathBuf, usize),
) -> Result<(FriTaskRun, Option<SimFriReport>), Failure> {
    let name = task.spec().name.clone();
    let options = TaskOptions {
        stop: Some(crate::output::stop_flag()),
        log_path: Some(log),
        log_every,
        hold_s,
        notices: Some(eda_task::runner::Notices(std::sync::Arc::new(
            move |m: &str| println!("{name}: {m}"),
        ))),
        ..TaskOptions::scaled(time_scale)
    };
    let result = match target {
        RobotTarget::Fri(addr) => {
            let name = task.spec().name.clone();
            let unused = eda_sim::Scene::keys_given(task.spec());
            if !unused.is_empty() {
                println!(
                    "{name}: {} describe the simulated world: not used on a real robot",
                    unused.join(", ")
                );
            }
            // a real robot's task: no world's section
            let task = task.without_world().map_err(task_error)?;
            // the robot sends first: say where this client listens while it waits
            println!(
                "{name}: waiting for the robot on {addr} (its FRI session must send here; Ctrl-C stops)"
            );
            run_task_over_fri(task, *addr, &options, client).map(|r| (r, None))
        }
        RobotTarget::FriSim => run_task_over_fri_sim(task, &Injection::default(), &options, client)
            .map(|r| {
                let fri = FriTaskRun {
                    run: r.run,
                    session: r.session,
                };
                (fri, r.robot_side)
            }),
        RobotTarget::Sim => unreachable!("simulated runs do not go over FRI"),
    };
    match result {
        Ok(r) => Ok(r),
        Err(FriTaskError::Task(e)) => Err(task_error(e)),
        Err(e @ FriTaskError::Bind { .. }) => Err(Failure::Input(e.into())),
        Err(e @ FriTaskError::Interrupted) => Err(Failure::Interrupted(anyhow!(e))),
        Err(e) => Err(Failure::Run(anyhow!(e))),
    }
}
