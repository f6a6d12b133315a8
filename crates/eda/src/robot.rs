//! The one boundary between the controller and a robot: measured state in, torque command out.
//! The simulator and the FRI driver implement [`Robot`]; safety limits wrap any robot
//! ([`crate::control::Guarded`]).

/// What a robot measures at one control tick. Preallocate with [`RobotState::new`].
#[derive(Clone, Debug, PartialEq)]
pub struct RobotState {
    /// Robot time (s).
    pub time_s: f64,
    /// Measured joint positions (rad).
    pub q: Vec<f64>,
    /// Measured joint velocities (rad/s), when `has_velocity`.
    pub qd: Vec<f64>,
    /// Whether `qd` was measured (otherwise the run loop differentiates q).
    pub has_velocity: bool,
    /// Measured joint torques (N·m), without gravity.
    pub tau_measured: Vec<f64>,
    /// Estimated external joint torques (N·m).
    pub tau_external: Vec<f64>,
}

impl RobotState {
    /// Zeros for n joints.
    pub fn new(n: usize) -> Self {
        Self {
            time_s: 0.0,
            q: vec![0.0; n],
            qd: vec![0.0; n],
            has_velocity: false,
            tau_measured: vec![0.0; n],
            tau_external: vec![0.0; n],
        }
    }
}

/// Why a robot (or a guard around it) stopped accepting commands.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum Fault {
    /// The command or the measured state held NaN or infinity (at this joint).
    NonFinite {
        /// Joint index.
        joint: usize,
    },
    /// A joint left its position limits (rad).
    JointLimit {
        /// Joint index.
        joint: usize,
        /// Its position (rad).
        q: f64,
    },
    /// A joint exceeded its velocity limit (rad/s).
    VelocityLimit {
        /// Joint index.
        joint: usize,
        /// Its velocity (rad/s).
        qd: f64,
    },
    /// A commanded torque exceeded the effort limit and the guard is set to fault on it.
    TorqueLimit {
        /// Joint index.
        joint: usize,
        /// The requested torque (N·m).
        tau: f64,
    },
    /// The robot's communication failed (timeout, session lost, quality dropped).
    Communication,
    /// The robot side ended the session.
    Stopped,
    /// The run was stopped from outside (SIGINT or SIGTERM, say).
    Interrupted,
    /// The run refused to start this phase where the robot was (its start too far from the
    /// phase's first reference, or its loop unstable there): the robot was damped and the run
    /// ended (the task layer says why).
    PhaseRefused {
        /// Phase index.
        phase: usize,
    },
}

impl std::fmt::Display for Fault {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Fault::NonFinite { joint } => write!(f, "non-finite value at joint {}", joint + 1),
            Fault::JointLimit { joint, q } => {
                write!(f, "joint {} at {q:.4} rad is outside its limits", joint + 1)
            }
            Fault::VelocityLimit { joint, qd } => write!(
                f,
                "joint {} at {qd:.4} rad/s exceeds its velocity limit",
                joint + 1
            ),
            Fault::TorqueLimit { joint, tau } => write!(
                f,
                "joint {} torque {tau:.3} N·m exceeds its effort limit",
                joint + 1
            ),
            Fault::Communication => write!(f, "communication with the robot failed"),
            Fault::Stopped => write!(f, "the robot ended the session"),
            Fault::Interrupted => write!(f, "the run was interrupted"),
            Fault::PhaseRefused { phase } => write!(f, "phase {phase} was refused at its start"),
        }
    }
}

/// A torque-controlled robot. Gravity compensation is the robot's business: commands never
/// include gravity.
pub trait Robot {
    /// Number of joints.
    fn dof(&self) -> usize;
    /// Control period (s).
    fn period_s(&self) -> f64;
    /// Fill the measured state for the current tick (a real robot blocks until it arrives).
    fn read(&mut self, state: &mut RobotState) -> Result<(), Fault>;
    /// Send the joint torque command (N·m) for this tick; a simulator advances one period.
    fn command(&mut self, tau: &[f64]) -> Result<(), Fault>;
    /// What the extra signals this robot reports hold (a simulator's contact force, say).
    fn signal_quantities(&self) -> &[crate::quantity::Quantity] {
        &[]
    }
    /// The extra signals of the current tick, in `signal_quantities` order.
    fn signals(&self) -> &[f64] {
        &[]
    }
    /// The world poses of the robot's bodies as the robot computed them for itself (a
    /// simulator's plant), with the q they are at and the model they are of; `None` on a real
    /// robot. The run loop gives them to the controller in place of its own forward kinematics
    /// only when that q is the one just read, bit for bit, and the model's joints are the
    /// controller's ([`crate::Model::same_kinematics`]): the same poses, computed once.
    fn body_poses(&self) -> Option<BodyPoses<'_>> {
        None
    }
}

/// What [`Robot::body_poses`] lends: `poses[i]` is body i's world pose at `q` on `model`.
#[derive(Clone, Copy, Debug)]
pub struct BodyPoses<'a> {
    /// The model the poses are of.
    pub model: &'a crate::Model,
    /// The joint positions they are at.
    pub q: &'a [f64],
    /// Each body's world pose.
    pub poses: &'a [crate::Pose],
}

/// A robot that also takes joint position commands (FRI's POSITION client mode, a position
/// servo). Torque controllers drive it through [`crate::control::PositionActuated`].
pub trait PositionRobot: Robot {
    /// Send the joint position command (rad) for this tick; a simulator advances one period.
    fn command_position(&mut self, q: &[f64]) -> Result<(), Fault>;
}
