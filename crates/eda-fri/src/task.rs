//! Running a task file over FRI: `eda-task`'s phase runner on a [`FriRobot`], torque- or
//! position-actuated. Nothing here knows a simulator: a simulated robot on the other side (or
//! in the same process, `eda-fri-sim`) is just another FRI peer, and what it adds to the run
//! enters through a [`World`].

use eda_task::Environment;
use std::net::SocketAddr;

use eda::robot::Fault;
use eda_task::record::task_run;
use eda_task::runner::{position_actuated, run_guarded};
use eda_task::schema::{Actuation, TaskSpec};
use eda_task::{PreparedTask, TaskError, TaskOptions, TaskRun, World};

use crate::protocol::ClientCommandMode;
use crate::{FriConfig, FriRobot, SessionReport};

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
    /// Stopped (the run's stop flag) while waiting for the session: nothing was commanded.
    #[error("stopped while waiting for the robot: no session was commanded")]
    Interrupted,
}

/// A task run over FRI, with the client's view of the session.
#[derive(Debug)]
pub struct FriTaskRun {
    /// The run (log, phases and their metrics, fault).
    pub run: TaskRun,
    /// The client's view of the session.
    pub session: SessionReport,
}

/// The FRI client command mode a task's actuation needs.
pub fn command_mode(actuation: Actuation) -> ClientCommandMode {
    match actuation {
        Actuation::Torque => ClientCommandMode::Torque,
        Actuation::Position | Actuation::PositionAdmittance => ClientCommandMode::Position,
    }
}

/// The FRI send period (whole ms, at least 1) closest to a task's control period.
pub fn period_ms<E: Environment>(spec: &TaskSpec<E>) -> u32 {
    (spec.control_period_s * 1e3).round().max(1.0) as u32
}

/// A task ready to run over one FRI session: prepared for a robot with a period of delay
/// (validated, its model built, its DMP terms learned, every phase's loop checked, so that
/// between two ticks a phase's controller is built in microseconds), the client bound.
#[derive(Debug)]
pub struct FriTask<E: Environment> {
    task: PreparedTask<E>,
    client: FriRobot,
    options: ClientOptions,
}

impl<E: Environment> FriTask<E> {
    /// Bind the client to `addr` (the robot sends there) for `task`. A task prepared for the
    /// simulator is prepared again for a network robot ([`PreparedTask::for_robot`]): its
    /// loops checked with a period of delay, before any socket is opened.
    pub fn bind(
        task: PreparedTask<E>,
        addr: SocketAddr,
        options: ClientOptions,
    ) -> Result<Self, FriTaskError> {
        let task = task.for_robot()?;
        let spec = task.spec();
        let client = FriRobot::bind(FriConfig {
            bind: addr,
            joints: task.model().dof(),
            period_s: f64::from(period_ms(spec)) * 1e-3,
            command_mode: command_mode(spec.actuation),
            busy_poll: options.busy_poll,
            ..Default::default()
        })
        .map_err(|source| FriTaskError::Bind { addr, source })?;
        Ok(Self {
            task,
            client,
            options,
        })
    }

    /// The address the client listens on.
    pub fn local_addr(&self) -> std::io::Result<SocketAddr> {
        self.client.local_addr()
    }

    /// Wait for COMMANDING_ACTIVE, then run every phase from the measured pose, torque- or
    /// position-actuated as the task says (the robot application must be in the matching
    /// client command mode). The first virtual pose must be near the robot (the phase's
    /// `max_start_jump_m`) or bridged (`bridge_s`). `world` adds what the other side knows.
    pub fn run<W>(self, options: &TaskOptions, world: &mut W) -> Result<FriTaskRun, FriTaskError>
    where
        W: World<FriRobot> + World<eda::control::PositionActuated<FriRobot>>,
    {
        let Self {
            task,
            mut client,
            options: client_options,
        } = self;
        if let Some(p) = client_options.realtime_priority {
            crate::realtime::make_current_thread_realtime(p)?;
        }
        if let Some(stop) = &options.stop {
            client.set_stop(stop.clone());
        }
        let start_q = match client.wait_for_commanding() {
            Ok(q) => q,
            Err(Fault::Interrupted) => return Err(FriTaskError::Interrupted),
            Err(f) => {
                let why = client.report().ended.clone();
                return Err(FriTaskError::NoSession(
                    why.unwrap_or_else(|| f.to_string()),
                ));
            }
        };
        let mut cache = task.cache().clone();
        let (run, session) = match task.spec().actuation {
            Actuation::Torque => {
                let (run, c) = run_guarded(&task, client, &start_q, options, world, &mut cache)?;
                (run, c.report().clone())
            }
            Actuation::Position | Actuation::PositionAdmittance => {
                let robot = position_actuated(&task, client)?;
                let (run, c) = run_guarded(&task, robot, &start_q, options, world, &mut cache)?;
                (run, c.inner().report().clone())
            }
        };
        Ok(FriTaskRun {
            run: task_run(task.spec(), task.model(), start_q, run),
            session,
        })
    }
}

/// Run every phase of `task` over one FRI session with a robot that sends to `addr` (see
/// [`FriTask::run`]; a real robot adds nothing to the run).
pub fn run_task_over_fri<E: Environment>(
    task: PreparedTask<E>,
    addr: SocketAddr,
    options: &TaskOptions,
    client_options: &ClientOptions,
) -> Result<FriTaskRun, FriTaskError> {
    FriTask::bind(task, addr, *client_options)?.run(options, &mut ())
}
