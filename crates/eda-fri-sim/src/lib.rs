//! # eda-fri-sim: a simulated KUKA controller on the robot side of FRI
//!
//! The one crate that knows both FRI and the simulator. [`robot::serve`] runs the robot side of
//! an FRI session around an [`eda_sim::SimRobot`]: monitoring messages every send period,
//! commands applied to the simulated arm, a documented connection-quality policy, and faults
//! to inject (dropped, delayed, malformed datagrams), so that FRI clients are tested over the
//! real protocol on loopback. [`task::run_task_over_fri_sim`] runs a task file through eda's
//! own client against it in one process, the simulated world following the client's phases.
//!
//! In TORQUE mode the robot application's joint impedance under the overlay
//! ([`JointImpedance`], KUKA's `JointImpedanceControlMode`: stiffness 0 by default, as in
//! `robot/kuka`'s application) is added to the client's torque as KUKA's controller adds it.
//!
//! [`messages`] holds the FRI 1.x messages as hand-written prost structs: the robot side's
//! encoder here, and the reference that `eda-fri`'s allocation-free codec is held to by the
//! differential tests and fuzz targets.

mod config;
pub mod messages;
pub mod robot;
mod session;
pub mod task;

pub use config::{JointImpedance, Stop};
pub use robot::{serve, serve_linked, Injection, PhaseLink, SimFriConfig, SimFriReport};
