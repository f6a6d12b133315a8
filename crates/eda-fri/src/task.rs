//! Running a task file over FRI: on a real robot, or against the simulated FRI robot on
//! loopback. The phases run through the same `eda_sim::runner::run_phases` as in simulation;
//! only the robot differs.

use std::net::SocketAddr;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;

use eda::robot::Robot;
use eda::Model;
use eda_sim::runner::{
    build_model, canvas_metrics, guarded, position_actuated, prepare, run_phases, simulator,
    task_run, DrawnPath, PhasesRun, SimStage, Stage, TaskCache, TaskOptions, TaskRun,
};
use eda_sim::task::{Actuation, PhaseSpec, TaskError, TaskSpec};

use crate::messages::ClientCommandMode;
use crate::sim_robot::{serve_linked, Injection, PhaseLink, SimFriConfig, SimFriReport};
use crate::{FriConfig, FriRobot, SessionReport};

/// Where the robot is.
#[derive(Clone, Debug, PartialEq)]
pub enum Target {
    /// A robot over FRI; the client binds this address and answers whoever sends.
    Real(SocketAddr),
    /// eda's simulated FRI robot on loopback, in this process, with these injected faults.
    Sim(Injection),
}

/// How the client runs on this computer.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ClientOptions {
    /// Spin on the socket instead of sleeping in `recv` ([`FriConfig::busy_poll`]).
    pub busy_poll: bool,
    /// Run the control loop's thread under SCHED_FIFO at this priority, memory locked
    /// ([`crate::realtime`]); refused privileges are an error.
    pub realtime_priority: Option<i32>,
}

/// Why a task could not run over FRI (a fault during the run is not an error: it ends the run
/// with its log, see [`TaskRun::fault`]).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FriTaskError {
    /// The task file is invalid.
    #[error(transparent)]
    Task(#[from] TaskError),
    /// The socket could not be bound.
    #[error("cannot bind {addr}: {source}")]
    Bind {
        /// The address.
        addr: SocketAddr,
        /// Why.
        source: std::io::Error,
    },
    /// Real-time scheduling was asked for and refused.
    #[error(transparent)]
    Realtime(#[from] crate::realtime::RealtimeError),
    /// No session reached COMMANDING_ACTIVE.
    #[error("no FRI session reached COMMANDING_ACTIVE: {0}")]
    NoSession(String),
}

/// A task run over FRI, with what both sides saw.
#[derive(Debug)]
pub struct FriTaskRun {
    /// The run (log, phases and their metrics, fault).
    pub run: TaskRun,
    /// The client's view of the session.
    pub session: SessionReport,
    /// The simulated robot's view, for [`Target::Sim`].
    pub robot_side: Option<SimFriReport>,
}

/// The client's stage: tells a simulated robot in this process which phase runs, and counts the
/// drawn paths per phase for the ink figures computed after the session.
#[derive(Default)]
struct FriStage {
    phase: Option<Arc<AtomicUsize>>,
    paths_after_phase: Vec<usize>,
}

impl<R> Stage<R> for FriStage {
    fn begin_phase(&mut self, _robot: &mut R, index: usize, _phase: &PhaseSpec) {
        if let Some(p) = &self.phase {
            p.store(index, Ordering::Release);
        }
    }
    fn end_phase(
        &mut self,
        _robot: &R,
        _phase: &PhaseSpec,
        paths: &[DrawnPath],
        _metrics: &mut std::collections::BTreeMap<String, f64>,
    ) {
        self.paths_after_phase.push(paths.len());
    }
}

/// The FRI client command mode a task's actuation needs.
pub fn command_mode(actuation: Actuation) -> ClientCommandMode {
    match actuation {
        Actuation::Torque => ClientCommandMode::Torque,
        Actuation::Position | Actuation::PositionAdmittance => ClientCommandMode::Position,
    }
}

/// The phases on `robot` (guarded by the model's limits); nothing here parses or learns, so
/// it may start while the robot is already commanding.
fn run_on<R: Robot>(
    spec: &TaskSpec,
    model: &Model,
    robot: R,
    start_q: &[f64],
    options: &TaskOptions,
    stage: &mut FriStage,
    cache: &mut TaskCache,
) -> Result<(PhasesRun, R), FriTaskError> {
    let mut robot = guarded(spec, model, robot)?;
    let run = run_phases(spec, model, &mut robot, start_q, options, stage, cache)?;
    Ok((run, robot.into_inner()))
}

/// Run every phase of `spec` over one FRI session, torque- or position-actuated as the task
/// says (the robot application must be in the matching client command mode). Controllers are
/// built from the measured pose once commanding starts, so the first virtual pose must be near
/// the robot (the phase's `max_start_jump_m`) or bridged (`bridge_s`).
pub fn run_task_over_fri(
    spec: &TaskSpec,
    target: &Target,
    options: &TaskOptions,
    client_options: &ClientOptions,
) -> Result<FriTaskRun, FriTaskError> {
    let model = build_model(spec)?;
    // the DMPs are learned before any session: between two ticks a phase's controller is then
    // built in microseconds
    let mut cache = TaskCache::prepare(spec)?;
    let period_ms = (spec.control_period_s * 1e3).round().max(1.0) as u32;
    let bind = match target {
        Target::Real(a) => *a,
        Target::Sim(_) => "127.0.0.1:0".parse().expect("valid"),
    };
    let command_mode = command_mode(spec.actuation);
    let mut client = FriRobot::bind(FriConfig {
        bind,
        joints: model.dof(),
        period_s: f64::from(period_ms) * 1e-3,
        command_mode,
        busy_poll: client_options.busy_poll,
        ..Default::default()
    })
    .map_err(|source| FriTaskError::Bind { addr: bind, source })?;
    let mut stage = FriStage::default();
    let server = match target {
        Target::Real(_) => None,
        Target::Sim(inject) => {
            let client_addr = client
                .local_addr()
                .map_err(|source| FriTaskError::Bind { addr: bind, source })?;
            let (m, q0) = prepare(spec)?;
            let sim = simulator(spec, &m, &q0)?;
            let total: f64 = spec
                .phases
                .iter()
                .map(|p| p.duration_s * options.time_scale)
                .sum();
            let config = SimFriConfig {
                client_command_mode: command_mode,
                inject: inject.clone(),
                ..SimFriConfig::loopback(client_addr, period_ms, total + 1.0)
            };
            let phase = Arc::new(AtomicUsize::new(0));
            stage.phase = Some(phase.clone());
            let tools = SimStage::new(spec, &m);
            let phases = spec.phases.clone();
            let link = PhaseLink {
                phase,
                mount: Box::new(move |i, sim| tools.mount(sim, &phases[i])),
            };
            Some(std::thread::spawn(move || {
                serve_linked(sim, &config, Some(link))
            }))
        }
    };
    // after spawning the simulated robot, which keeps the default scheduler
    if let Some(p) = client_options.realtime_priority {
        crate::realtime::make_current_thread_realtime(p)?;
    }
    let start_q = match client.wait_for_commanding() {
        Ok(q) => q,
        Err(f) => {
            let why = client
                .report()
                .ended
                .clone()
                .unwrap_or_else(|| f.to_string());
            drop(client);
            if let Some(h) = server {
                let _ = h.join();
            }
            return Err(FriTaskError::NoSession(why));
        }
    };
    let (run, session) = match spec.actuation {
        Actuation::Torque => {
            let (run, c) = run_on(
                spec, &model, client, &start_q, options, &mut stage, &mut cache,
            )?;
            (run, c.report().clone())
        }
        Actuation::Position | Actuation::PositionAdmittance => {
            let robot = position_actuated(spec, &model, client)?;
            let (run, c) = run_on(
                spec, &model, robot, &start_q, options, &mut stage, &mut cache,
            )?;
            (run, c.inner().report().clone())
        }
    };
    // the client is gone: the simulated robot notices and closes the session
    let robot_side = server.and_then(|h| h.join().ok()).and_then(|r| r.ok());
    let mut run = run;
    let mut ink_after_phase = Vec::new();
    if let Some(r) = &robot_side {
        // the ink figures, from the robot side's canvas at the end of each phase
        let tools = &spec.robot.tools;
        let mut before = 0;
        for (i, (cells, ink)) in r.ink_after_phase.iter().enumerate() {
            let (Some(p), Some(&n_paths)) = (run.phases.get_mut(i), stage.paths_after_phase.get(i))
            else {
                break;
            };
            let tool = spec.phases[i]
                .tool
                .as_ref()
                .and_then(|t| tools.iter().find(|x| &x.name == t))
                .map(|t| &t.contact);
            canvas_metrics(
                tool,
                &run.paths[..n_paths],
                before,
                ink,
                *cells,
                &mut p.metrics,
            );
            before = *cells;
            ink_after_phase.push(ink.clone());
        }
    }
    Ok(FriTaskRun {
        run: task_run(spec, &model, start_q, run, ink_after_phase),
        session,
        robot_side,
    })
}
