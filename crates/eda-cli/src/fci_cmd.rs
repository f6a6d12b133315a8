//! Running a task over FCI from `eda run --robot franka:…`: on a real Franka arm, or against
//! the simulated Franka controller in this process (`franka-sim`).

use anyhow::anyhow;
use eda_franka::task::{run_task_over_fci, FciOptions, FciTaskError, FciTaskRun};
use eda_franka_sim::task::run_task_over_fci_sim;
use eda_franka_sim::{Injection, SimFciReport};
use eda_sim::PreparedTask;
use eda_task::TaskOptions;

use crate::fri_cmd::RobotTarget;
use crate::output::task_error;
use crate::Failure;

/// One line on the motion: what the client saw and, against the simulated controller, what
/// it saw.
pub fn motion_line(r: &FciTaskRun, robot_side: Option<&SimFciReport>) -> String {
    let m = &r.motion;
    let mut line = format!(
        "  motion   {} robot states, {} torque commands, {} states missed by the client, \
         lowest command success rate {:.2}, {} commands rate-limited",
        m.states, m.commands, m.lost_states, m.min_success_rate, m.rate_limited
    );
    if let Some(why) = &m.ended {
        line.push_str(&format!("; ended: {why}"));
    }
    if let Some(robot) = robot_side {
        line.push_str(&format!(
            "\n  robot    {} motion cycles, {} commands lost",
            robot.motion_cycles, robot.lost_commands
        ));
        if !robot.reflexes.is_empty() {
            line.push_str(&format!("; reflexes: {}", robot.reflexes.join("; ")));
        }
        if !robot.refused.is_empty() {
            line.push_str(&format!("; refused: {}", robot.refused.join("; ")));
        }
    }
    line
}

/// Run every phase of a task over one FCI motion, and the simulated controller's view of it
/// for `franka-sim`.
pub fn run_over_fci(
    task: PreparedTask,
    target: &RobotTarget,
    options: &TaskOptions,
    fci: FciOptions,
) -> Result<(FciTaskRun, Option<SimFciReport>), Failure> {
    let result = match target {
        RobotTarget::Franka(address) => {
            let (name, task) = crate::fri_cmd::for_a_real_robot(task)?;
            println!(
                "{name}: connecting to the Franka controller at {address} (FCI; Ctrl-C stops)"
            );
            run_task_over_fci(task, address, options, fci).map(|r| (r, None))
        }
        RobotTarget::FrankaSim => {
            run_task_over_fci_sim(task, None, &Injection::default(), options, fci).map(|r| {
                let fci = FciTaskRun {
                    run: r.run,
                    motion: r.motion,
                };
                (fci, r.robot_side)
            })
        }
        _ => unreachable!("only Franka targets go over FCI"),
    };
    match result {
        Ok(r) => Ok(r),
        Err(FciTaskError::Task(e)) => Err(task_error(e)),
        Err(e @ FciTaskError::Unsupported(_)) => Err(Failure::Input(anyhow!(e))),
        Err(e @ FciTaskError::Interrupted) => Err(Failure::Interrupted(anyhow!(e))),
        Err(e) => Err(Failure::Run(anyhow!(e))),
    }
}
