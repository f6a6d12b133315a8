//! # eda-franka-sim: a simulated Franka controller on the robot side of FCI
//!
//! The one crate that knows both FCI and the simulator. [`serve`] runs the robot side of the
//! Franka Control Interface (FCI v10, the FR3's) around an [`eda_sim::SimRobot`], over the real
//! protocol on loopback or a network, as franka-rs's wire structures define it:
//!
//! - **Commands (TCP, port 1337).** Connect (the library version checked, the client's UDP
//!   port kept), GetRobotModel (the arm's URDF), Move (external torque control only: the
//!   controller mode `ExternalController` with no motion generator; other modes are refused,
//!   with the reason in the report), StopMove, AutomaticErrorRecovery (clears a reflex: the
//!   next Move starts a new motion), SetCollisionBehavior (its upper nominal joint torque
//!   thresholds are the joint collision reflex's), SetEEToK and SetNEToEE (reported in the
//!   state's frames), SetJointImpedance and SetCartesianImpedance (accepted: the gains of the
//!   robot's own controllers, which this controller does not run). SetLoad and SetGuidingMode
//!   are refused (the payload is the task's world).
//! - **State and commands (UDP, 1 kHz, in real time).** Every millisecond a robot state: the
//!   measured joint positions and velocities, the measured torque (what the drives apply: the
//!   commanded torque plus the robot's own gravity compensation, as a link-side sensor reads),
//!   the commanded torque, the estimated external torque (the simulated contact's), the
//!   gravity vector, the flange-based frames, the modes, the errors and the command success
//!   rate over the last 100 cycles. In a motion it waits for the command that answers the
//!   state (its `message_id`) until 90 % of the millisecond, then steps the arm with it.
//!
//! Behaviour, as libfranka's and franka-rs's documentation describe the real controller:
//!
//! - A command that does not come in time is a lost packet: the robot holds the last torque.
//!   [`LOST_COMMANDS_IN_A_ROW`] in a row stop the motion with the
//!   `communication_constraints_violation` reflex.
//! - A commanded torque beyond a joint's effort limit (`tau_J_range_violation`) or changing
//!   faster than [`MAX_TORQUE_RATE_NM_S`] (`controller_torque_discontinuity`), a joint past
//!   its position limits (`joint_position_limits_violation`) or its velocity limit
//!   (`joint_velocity_violation`, the URDF's constant limit: the FR3's position-dependent
//!   envelope is not modelled), an external torque beyond the collision threshold
//!   (`joint_reflex`): a reflex. The arm brakes (an ideal brake: at rest where it stands), the
//!   motion ends with `ReflexAborted`, the error stays set until an error recovery, and the
//!   report names the joint and the value.
//! - Outside a motion the robot's own controller holds the arm where it stands.
//!
//! [`task::run_task_over_fci_sim`] runs a task file through eda's own FCI client against it in
//! one process, the simulated world following the client's phases.

mod config;
mod controller;
pub mod task;

pub use config::{
    Injection, SimFciConfig, SimFciReport, Stop, DEFAULT_COLLISION_NM, LOST_COMMANDS_IN_A_ROW,
    MAX_TORQUE_RATE_NM_S,
};
pub use controller::{serve, serve_linked};
