//! Running a task file over FCI: `eda-task`'s phase runner on a [`FrankaRobot`], in torque
//! control. Nothing here knows a simulator: a simulated controller on the other side
//! (`eda-franka-sim`) is just another FCI peer, and what it adds to the run enters through a
//! [`World`].

use eda_task::record::task_run;
use eda_task::runner::{run_guarded, PhasesRun};
use eda_task::schema::Actuation;
use eda_task::{Environment, PreparedTask, TaskError, TaskOptions, TaskRun, World};
use franka::{RealtimeConfig, RobotMode, RobotOptions, VersionPolicy};

use crate::robot::{FrankaRobot, MotionReport, JOINTS, PERIOD_S};

/// How the client connects.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FciOptions {
    /// Require a real-time kernel and SCHED_FIFO for the control thread (libfranka's default,
    /// [`RealtimeConfig::Enforce`]), or run without ([`RealtimeConfig::Ignore`]: for a
    /// simulated controller, or a first look on a desktop kernel).
    pub realtime: RealtimeConfig,
    /// When the robot stands in a reflex (its errors set), clear them with FCI's automatic
    /// error recovery before the motion starts; otherwise such a robot is refused.
    pub recover: bool,
}

impl Default for FciOptions {
    fn default() -> Self {
        Self {
            realtime: RealtimeConfig::Enforce,
            recover: false,
        }
    }
}

/// Why a task could not run over FCI (a fault during the run is not an error: it ends the run
/// with its log, see [`TaskRun::fault`]).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FciTaskError {
    /// The task file is invalid, or cannot run on a Franka arm.
    #[error(transparent)]
    Task(#[from] TaskError),
    /// The task needs what eda does not drive over FCI.
    #[error("{0}")]
    Unsupported(String),
    /// No FCI connection (the robot's address, its FCI feature, the library version).
    #[error("cannot connect to the Franka controller at {address}: {why}")]
    Connect {
        /// The address.
        address: String,
        /// FCI's message.
        why: String,
    },
    /// The robot is not ready for a motion (a reflex not cleared, the user stop pressed).
    #[error("the robot is not ready for a motion: {0}")]
    NotReady(String),
    /// The torque-control motion did not start.
    #[error("the torque-control motion did not start: {0}")]
    Motion(String),
    /// Stopped (the run's stop flag) before the motion started: nothing was commanded.
    #[error("stopped before the motion started: nothing was commanded")]
    Interrupted,
}

/// A task run over FCI, with the client's view of the motion.
#[derive(Debug)]
pub struct FciTaskRun {
    /// The run (log, phases and their metrics, fault).
    pub run: TaskRun,
    /// The client's view of the motion.
    pub motion: MotionReport,
}

/// A task ready to run over FCI: prepared for a robot with a period of delay (validated, its
/// model built, every phase's loop checked), and connected to the robot's controller.
pub struct FrankaTask<E: Environment> {
    task: PreparedTask<E>,
    robot: franka::Robot,
    options: FciOptions,
    address: String,
}

impl<E: Environment> std::fmt::Debug for FrankaTask<E> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FrankaTask")
            .field("task", &self.task.spec().name)
            .field("address", &self.address)
            .field("options", &self.options)
            .finish_non_exhaustive()
    }
}

/// Refuse what a Franka arm over FCI cannot run, before anything connects.
pub fn refuse_unsupported<E: Environment>(task: &PreparedTask<E>) -> Result<(), FciTaskError> {
    let spec = task.spec();
    if spec.actuation != Actuation::Torque {
        return Err(FciTaskError::Unsupported(format!(
            "'{}' is {:?}-actuated: eda drives Franka arms in FCI's torque control only \
             (run it in simulation or over FRI, or set actuation = \"torque\")",
            spec.name, spec.actuation
        )));
    }
    if task.model().dof() != JOINTS {
        return Err(FciTaskError::Unsupported(format!(
            "'{}' is written for {} ('{}' joints): a Franka arm has {JOINTS} (models/fr3.urdf)",
            spec.name,
            task.model().name,
            task.model().dof()
        )));
    }
    if (spec.control_period_s - PERIOD_S).abs() > 1e-12 {
        return Err(FciTaskError::Unsupported(format!(
            "'{}' has control_period_s = {}: FCI runs at 1 kHz (0.001)",
            spec.name, spec.control_period_s
        )));
    }
    Ok(())
}

impl<E: Environment> FrankaTask<E> {
    /// Connect to the controller at `address` (`host` or `host:port`, FCI's port 1337 by
    /// default) for `task`. A task prepared for the simulator is prepared again for a network
    /// robot ([`PreparedTask::for_robot`]): its loops checked with a period of delay, and what
    /// FCI cannot run refused, before any connection is opened.
    pub fn connect(
        task: PreparedTask<E>,
        address: &str,
        options: FciOptions,
    ) -> Result<Self, FciTaskError> {
        let task = task.for_robot()?;
        refuse_unsupported(&task)?;
        let fci = RobotOptions::new(options.realtime).with_version(VersionPolicy::Auto);
        let robot =
            franka::Robot::with_options(address, fci).map_err(|e| FciTaskError::Connect {
                address: address.to_owned(),
                why: e.to_string(),
            })?;
        Ok(Self {
            task,
            robot,
            options,
            address: address.to_owned(),
        })
    }

    /// The task.
    pub fn task(&self) -> &PreparedTask<E> {
        &self.task
    }

    /// Start a torque-control motion and run every phase from the measured pose; the motion
    /// then finishes (the robot's own controller holds the arm). The first virtual pose must
    /// be near the robot (the phase's `max_start_jump_m`) or bridged (`bridge_s`). `world`
    /// adds what the other side knows.
    pub fn run<W>(self, options: &TaskOptions, world: &mut W) -> Result<FciTaskRun, FciTaskError>
    where
        W: for<'r> World<FrankaRobot<'r>>,
    {
        self.run_then(options, world, |_| {})
    }

    /// [`FrankaTask::run`], and `after` on the phases' run once the motion has finished and
    /// the connection is closed (a simulated robot side in the same process then ends its
    /// session and adds what it saw).
    pub fn run_then<W, F>(
        self,
        options: &TaskOptions,
        world: &mut W,
        after: F,
    ) -> Result<FciTaskRun, FciTaskError>
    where
        W: for<'r> World<FrankaRobot<'r>>,
        F: FnOnce(&mut PhasesRun),
    {
        let Self {
            task,
            robot,
            options: fci,
            ..
        } = self;
        let state = robot
            .read_once()
            .map_err(|e| FciTaskError::NotReady(e.to_string()))?;
        if state.robot_mode == RobotMode::Reflex || state.current_errors.any() {
            if !fci.recover {
                return Err(FciTaskError::NotReady(format!(
                    "it stands in a reflex, errors {}: clear them (eda run --recover, or the \
                     robot's Desk) and run again",
                    state.current_errors
                )));
            }
            robot
                .automatic_error_recovery()
                .map_err(|e| FciTaskError::NotReady(format!("error recovery failed: {e}")))?;
        }
        if options
            .stop
            .as_ref()
            .is_some_and(|s| s.load(std::sync::atomic::Ordering::Relaxed))
        {
            return Err(FciTaskError::Interrupted);
        }
        let start_q = robot
            .read_once()
            .map_err(|e| FciTaskError::NotReady(e.to_string()))?
            .q
            .to_vec();
        let control = robot
            .start_torque_control()
            .map_err(|e| FciTaskError::Motion(e.to_string()))?;
        let arm = FrankaRobot::new(control, task.model()).map_err(FciTaskError::Unsupported)?;
        let mut cache = task.cache().clone();
        let (mut run, arm) = run_guarded(&task, arm, &start_q, options, world, &mut cache)?;
        let motion = arm.finish();
        drop(robot);
        after(&mut run);
        Ok(FciTaskRun {
            run: task_run(task.spec(), task.model(), start_q, run),
            motion,
        })
    }
}

/// Run every phase of `task` over FCI on the robot at `address` (see [`FrankaTask::run`]; a
/// real robot adds nothing to the run).
pub fn run_task_over_fci<E: Environment>(
    task: PreparedTask<E>,
    address: &str,
    options: &TaskOptions,
    fci: FciOptions,
) -> Result<FciTaskRun, FciTaskError> {
    FrankaTask::connect(task, address, fci)?.run(options, &mut ())
}
