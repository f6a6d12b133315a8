//! A task over FRI against the simulated robot in the same process: eda's client runs the
//! task's phases on one side, the simulated robot serves the task's world on the other, and
//! a shared phase index makes it mount each phase's tool and keep its canvas.

use std::net::SocketAddr;
use std::sync::atomic::AtomicUsize;
use std::sync::Arc;

use eda_fri::task::{command_mode, period_ms, ClientOptions, FriTask, FriTaskError, FriTaskRun};
use eda_fri::SessionReport;
use eda_sim::robot_side::Linked;
use eda_sim::task::{served_start, simulator, start_configuration};
use eda_sim::PreparedTask;
use eda_sim::{phase_tools, SimWorld};
use eda_task::runner::TaskOptions;
use eda_task::{TaskError, TaskRun};

use crate::robot::{serve, serve_linked, Injection, PhaseLink, SimFriConfig, SimFriReport};

/// A task run over FRI against the simulated robot, with what both sides saw.
#[derive(Debug)]
pub struct FriSimTaskRun {
    /// The run (log, phases and their metrics, fault).
    pub run: TaskRun,
    /// The client's view of the session.
    pub session: SessionReport,
    /// The simulated robot's view (none when its thread failed).
    pub robot_side: Option<SimFriReport>,
}

/// Run every phase of `task` over FRI against the simulated robot on loopback, in real time,
/// with `inject`'s faults on the robot side: the same client and runner as on a real arm.
pub fn run_task_over_fri_sim(
    task: PreparedTask,
    inject: &Injection,
    options: &TaskOptions,
    client_options: &ClientOptions,
) -> Result<FriSimTaskRun, FriTaskError> {
    let side = RobotSide {
        inject: inject.clone(),
        ..RobotSide::default()
    };
    run_task_over_fri_sim_with(task, &side, options, client_options)
}

/// How the simulated robot side of [`run_task_over_fri_sim_with`] differs from a loopback
/// session at the task's own period.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RobotSide {
    /// The arm stands here (rad) instead of at the task's start (a robot left elsewhere: the
    /// run approaches phase 0's start first).
    pub start_q: Option<Vec<f64>>,
    /// Faults to inject.
    pub inject: Injection,
    /// One reply every this many messages (default 1).
    pub receive_multiplier: Option<u32>,
    /// The lowest connection quality at which commanding goes on (default GOOD).
    pub min_commanding_quality: Option<eda_fri::protocol::ConnectionQuality>,
}

/// [`run_task_over_fri_sim`] with the robot side as `side` says. The robot side stays in
/// COMMANDING_ACTIVE for the approach, the phases and one second more (so a longer
/// `options.hold_s` is ended by the robot side).
pub fn run_task_over_fri_sim_with(
    task: PreparedTask,
    side: &RobotSide,
    options: &TaskOptions,
    client_options: &ClientOptions,
) -> Result<FriSimTaskRun, FriTaskError> {
    // the client's task, checked for a network robot before anything is bound or simulated
    let mut task = task.for_robot()?;
    let settled = start_configuration(&mut task)?;
    let (spec, model) = (task.spec(), task.model());
    let q0 = match &side.start_q {
        Some(q) => {
            eda_task::validate::within_limits(spec, model, "start_q", q)?;
            q.clone()
        }
        None => settled,
    };
    let sim = simulator(&task, &q0)?;
    let mut c = eda_task::build::phase_controller(spec, model, 0, &q0, &mut task.cache().clone())?;
    let approach = eda_task::runner::plan_approach(spec, &mut c, &q0)?
        .map_or(0.0, |a| a.duration_s + a.hold_s);
    let total: f64 = spec
        .phases
        .iter()
        .map(|p| p.duration_s * options.time_scale)
        .sum();
    let (period, mode) = (period_ms(spec), command_mode(spec.actuation));
    let world = SimWorld::new(spec, model);
    let phases = spec.phases.clone();
    let tools = phase_tools(spec);
    let bind: SocketAddr = "127.0.0.1:0".parse().expect("valid");
    let fri_task = FriTask::bind(task, bind, *client_options)?;
    let client = fri_task
        .local_addr()
        .map_err(|source| FriTaskError::Bind { addr: bind, source })?;
    let loopback = SimFriConfig::loopback(client, period, approach + total + 1.0);
    let config = SimFriConfig {
        client_command_mode: mode,
        inject: side.inject.clone(),
        receive_multiplier: side.receive_multiplier.unwrap_or(1),
        min_commanding_quality: side
            .min_commanding_quality
            .unwrap_or(loopback.min_commanding_quality),
        ..loopback
    };
    let phase = Arc::new(AtomicUsize::new(0));
    let link = PhaseLink {
        phase: phase.clone(),
        mount: Box::new(move |i, sim| world.mount(sim, &phases[i])),
    };
    let server = std::thread::spawn(move || serve_linked(sim, &config, Some(link)));
    let mut linked = Linked::new(phase, server, tools);
    let fri = fri_task.run(options, &mut linked);
    // on an error the session may still be open: the simulated robot closes it by itself
    linked.join();
    let FriTaskRun { run, session } = fri?;
    Ok(FriSimTaskRun {
        run,
        session,
        robot_side: linked.report,
    })
}

/// How `eda sim-robot` serves a task's world.
#[derive(Clone, Debug, PartialEq)]
pub struct ServeOptions {
    /// Where the client listens.
    pub client: SocketAddr,
    /// The robot side's own address, the one it sends from (a KUKA controller's FRI port is
    /// 30200).
    pub bind: SocketAddr,
    /// The send period (ms); the simulated robot's time follows it.
    pub period_ms: u32,
    /// How long to stay in COMMANDING_ACTIVE (s).
    pub active_s: f64,
    /// The robot application's client command mode (default: the task's actuation's).
    pub mode: Option<eda_fri::ClientCommandMode>,
    /// Start here instead of the task's settled start (rad).
    pub start_q: Option<Vec<f64>>,
    /// When set, the session ends at the next cycle ([`crate::config::Stop`]).
    pub stop: crate::config::Stop,
    /// TORQUE mode: the robot application's joint impedance under the overlay.
    pub joint_impedance: crate::config::JointImpedance,
}

/// Serve a task's simulated world (at its settled start, or `options.start_q`, the first
/// phase's tool mounted) over FRI to one client until the session ends.
pub fn serve_task(
    task: &mut PreparedTask,
    options: &ServeOptions,
) -> Result<std::io::Result<SimFriReport>, TaskError> {
    let q0 = served_start(task, options.start_q.as_deref())?;
    let spec = task.spec();
    let sim = simulator(task, &q0)?;
    let config = SimFriConfig {
        bind: options.bind,
        client_command_mode: options.mode.unwrap_or(command_mode(spec.actuation)),
        stop: options.stop.clone(),
        joint_impedance: options.joint_impedance.clone(),
        ..SimFriConfig::loopback(options.client, options.period_ms, options.active_s)
    };
    Ok(serve(sim, &config))
}
