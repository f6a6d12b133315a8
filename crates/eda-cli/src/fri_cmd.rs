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
#[derive(Clone, Debug, PartialEq)]
pub enum RobotTarget {
    /// eda's simulator.
    Sim,
    /// A robot over FRI; the client binds this address and answers whoever sends.
    Fri(SocketAddr),
    /// eda's simulated FRI robot on loopback, in this process.
    FriSim,
    /// A Franka arm over FCI: its controller's address (`host` or `host:port`).
    Franka(String),
    /// eda's simulated Franka controller on loopback, in this process.
    FrankaSim,
}

impl RobotTarget {
    /// Parse `sim`, `fri`, `fri:ADDR:PORT`, `fri-sim`, `franka:HOST[:PORT]` or `franka-sim`.
    pub fn parse(s: &str) -> Result<Self, String> {
        const EXPECTED: &str =
            "expected sim, fri, fri:ADDR:PORT, fri-sim, franka:HOST[:PORT] or franka-sim";
        match s {
            "sim" => Ok(Self::Sim),
            "fri-sim" => Ok(Self::FriSim),
            "franka-sim" => Ok(Self::FrankaSim),
            "fri" => Ok(Self::Fri("0.0.0.0:30200".parse().expect("valid"))),
            "franka" => Err(
                "'franka' needs the robot's address: franka:HOST or franka:HOST:PORT (FCI's port 1337 by default)"
                    .into(),
            ),
            other => {
                if let Some(addr) = other.strip_prefix("fri:") {
                    addr.parse()
                        .map(Self::Fri)
                        .map_err(|e| format!("'{addr}' is not ADDR:PORT ({e})"))
                } else if let Some(host) = other.strip_prefix("franka:") {
                    if host.is_empty() || host.contains(char::is_whitespace) {
                        Err(format!("'{host}' is not HOST or HOST:PORT"))
                    } else {
                        Ok(Self::Franka(host.to_owned()))
                    }
                } else {
                    Err(format!("'{other}': {EXPECTED}"))
                }
            }
        }
    }

    /// Whether a real robot is on the other side (its task runs without its world's section).
    pub fn is_real(&self) -> bool {
        matches!(self, Self::Fri(_) | Self::Franka(_))
    }

    /// Whether it is a Franka arm over FCI (real or simulated).
    pub fn is_fci(&self) -> bool {
        matches!(self, Self::Franka(_) | Self::FrankaSim)
    }
}

impl fmt::Display for RobotTarget {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Sim => write!(f, "sim"),
            Self::Fri(a) => write!(f, "fri:{a}"),
            Self::FriSim => write!(f, "fri-sim"),
            Self::Franka(h) => write!(f, "franka:{h}"),
            Self::FrankaSim => write!(f, "franka-sim"),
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

/// A real robot's task, without the world's section (a real robot has its own), after saying
/// which of the file's keys it leaves out; and the task's name.
pub fn for_a_real_robot(
    task: PreparedTask,
) -> Result<(String, eda_task::PreparedTask<eda_task::NoEnvironment>), Failure> {
    let name = task.spec().name.clone();
    let unused = eda_sim::Scene::keys_given(task.spec());
    if !unused.is_empty() {
        println!(
            "{name}: {} describe the simulated world: not used on a real robot",
            unused.join(", ")
        );
    }
    Ok((name, task.without_world().map_err(task_error)?))
}

/// Run every phase of a task over one FRI session, and the simulated robot's view of it for
/// `fri-sim`.
pub fn run_over_fri(
    task: PreparedTask,
    target: &RobotTarget,
    options: &TaskOptions,
    client: &ClientOptions,
) -> Result<(FriTaskRun, Option<SimFriReport>), Failure> {
    let result = match target {
        RobotTarget::Fri(addr) => {
            let (name, task) = for_a_real_robot(task)?;
            // the robot sends first: say where this client listens while it waits
            println!(
                "{name}: waiting for the robot on {addr} (its FRI session must send here; Ctrl-C stops)"
            );
            run_task_over_fri(task, *addr, options, client).map(|r| (r, None))
        }
        RobotTarget::FriSim => run_task_over_fri_sim(task, &Injection::default(), options, client)
            .map(|r| {
                let fri = FriTaskRun {
                    run: r.run,
                    session: r.session,
                };
                (fri, r.robot_side)
            }),
        RobotTarget::Sim | RobotTarget::Franka(_) | RobotTarget::FrankaSim => {
            unreachable!("only FRI targets go over FRI")
        }
    };
    match result {
        Ok(r) => Ok(r),
        Err(FriTaskError::Task(e)) => Err(task_error(e)),
        Err(e @ FriTaskError::Bind { .. }) => Err(Failure::Input(e.into())),
        Err(e @ FriTaskError::Interrupted) => Err(Failure::Interrupted(anyhow!(e))),
        Err(e) => Err(Failure::Run(anyhow!(e))),
    }
}
