//! A task over FCI against the simulated Franka controller in the same process: eda's FCI
//! client (franka-rs underneath) runs the task's phases on one side, the simulated controller
//! serves the task's world on the other, and a shared phase index makes it mount each phase's
//! tool and keep its canvas.

use std::net::{SocketAddr, TcpListener};
use std::sync::atomic::AtomicUsize;
use std::sync::Arc;

use eda_franka::task::{refuse_unsupported, FciOptions, FciTaskError, FciTaskRun, FrankaTask};
use eda_franka::MotionReport;
use eda_sim::robot_side::{Linked, PhaseIndex, PhaseLink};
use eda_sim::task::{served_start, simulator, start_configuration};
use eda_sim::{phase_tools, PreparedTask, SimWorld};
use eda_task::runner::TaskOptions;
use eda_task::{Environment, TaskError, TaskRun, TaskSpec};

use crate::config::{Injection, SimFciConfig, SimFciReport, Stop};
use crate::controller::serve_linked;

/// A task run over FCI against the simulated controller, with what both sides saw.
#[derive(Debug)]
pub struct FciSimTaskRun {
    /// The run (log, phases and their metrics, fault).
    pub run: TaskRun,
    /// The client's view of the motion.
    pub motion: MotionReport,
    /// The simulated controller's view (none when its thread failed).
    pub robot_side: Option<SimFciReport>,
}

/// The robot description the simulated controller serves for `spec` (GetRobotModel): the
/// task's URDF, which must be a Franka description (franka-rs reads its
/// `<position_based_velocity_limits>`).
pub fn served_urdf<E: Environment>(spec: &TaskSpec<E>) -> Result<String, String> {
    let text = if spec.robot.model == "iiwa14" {
        eda::model::IIWA14_URDF.to_owned()
    } else {
        let path = spec.resolve(&spec.robot.model);
        std::fs::read_to_string(&path)
            .map_err(|e| format!("cannot read {}: {e}", path.display()))?
    };
    if !text.contains("position_based_velocity_limits") {
        return Err(format!(
            "'{}' is not a Franka description: the simulated Franka controller serves the \
             arm's URDF to the client, and FCI clients read its \
             <position_based_velocity_limits> (use models/fr3.urdf)",
            spec.robot.model
        ));
    }
    Ok(text)
}

/// Run every phase of `task` over FCI against the simulated Franka controller on loopback,
/// in real time, with `inject`'s faults on the robot side: the same client and runner as on a
/// real arm. The arm starts at the task's settled start, or at `start_q`. `fci` is the
/// client's (a desktop kernel needs [`franka::RealtimeConfig::Ignore`]).
pub fn run_task_over_fci_sim(
    task: PreparedTask,
    start_q: Option<&[f64]>,
    inject: &Injection,
    options: &TaskOptions,
    fci: FciOptions,
) -> Result<FciSimTaskRun, FciTaskError> {
    // the client's task, checked for a network robot before anything is bound or simulated
    let mut task = task.for_robot()?;
    refuse_unsupported(&task)?;
    let settled = start_configuration(&mut task)?;
    let spec = task.spec();
    let q0 = match start_q {
        Some(q) => {
            eda_task::validate::within_limits(spec, task.model(), "start_q", q)?;
            q.to_vec()
        }
        None => settled,
    };
    let urdf = served_urdf(spec).map_err(FciTaskError::Unsupported)?;
    let sim = simulator(&task, &q0)?;
    let world = SimWorld::new(spec, task.model());
    let phases = spec.phases.clone();
    let tools = phase_tools(spec);
    let bind: SocketAddr = "127.0.0.1:0".parse().expect("valid");
    let listener = TcpListener::bind(bind).map_err(|e| FciTaskError::Connect {
        address: bind.to_string(),
        why: e.to_string(),
    })?;
    let address = listener
        .local_addr()
        .map_err(|e| FciTaskError::Connect {
            address: bind.to_string(),
            why: e.to_string(),
        })?
        .to_string();
    let config = SimFciConfig {
        inject: inject.clone(),
        ..SimFciConfig::loopback(urdf)
    };
    let phase = Arc::new(AtomicUsize::new(0));
    let link = PhaseLink {
        phase: phase.clone(),
        mount: Box::new(move |i, sim| world.mount(sim, &phases[i])),
    };
    let server = std::thread::spawn(move || serve_linked(listener, sim, &config, Some(link)));
    let mut world = PhaseIndex(phase.clone());
    let mut linked = Linked::new(phase, server, tools);
    // the client ends its motion and closes its connection after the phases: only then does
    // the controller's session end, and its ink is drawn
    let result = FrankaTask::connect(task, &address, fci)
        .and_then(|t| t.run_then(options, &mut world, |run| linked.join_and_draw(run)));
    linked.join();
    let FciTaskRun { run, motion } = result?;
    Ok(FciSimTaskRun {
        run,
        motion,
        robot_side: linked.report,
    })
}

/// How `eda sim-robot --fci` serves a task's world.
#[derive(Clone, Debug, PartialEq)]
pub struct ServeOptions {
    /// Where the command connection listens (FCI's port is 1337).
    pub bind: SocketAddr,
    /// Serve this many connections, then end (none: until stopped).
    pub sessions: Option<usize>,
    /// Start here instead of the task's settled start (rad).
    pub start_q: Option<Vec<f64>>,
    /// When set, the controller ends at the next cycle.
    pub stop: Stop,
}

/// Serve a task's simulated world (at its settled start, or `options.start_q`, the first
/// phase's tool mounted) over FCI until `options.sessions` connections ended or it is stopped.
pub fn serve_task(
    task: &mut PreparedTask,
    options: &ServeOptions,
) -> Result<std::io::Result<SimFciReport>, TaskError> {
    let q0 = served_start(task, options.start_q.as_deref())?;
    let spec = task.spec();
    let urdf = served_urdf(spec).map_err(|e| eda_task::invalid_key(spec, "robot.model", e))?;
    let sim = simulator(task, &q0)?;
    let config = SimFciConfig {
        bind: options.bind,
        sessions: options.sessions,
        accept_timeout: None,
        stop: options.stop.clone(),
        ..SimFciConfig::loopback(urdf)
    };
    Ok(crate::controller::serve(sim, &config))
}
