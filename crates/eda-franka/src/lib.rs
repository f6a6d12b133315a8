//! # eda-franka: Franka arms over the Franka Control Interface
//!
//! [`FrankaRobot`] drives an FR3 or a Panda in torque control through the `franka-rs` crate
//! (a pure-Rust FCI client, FCI v5 and v10): the robot behind eda's `Robot` trait, FCI's
//! reflexes and lost packets mapped to eda's faults with FCI's own messages. [`task`] runs a
//! prepared task's phases over one FCI motion through `eda-task`'s runner, as `eda-fri` does
//! over FRI. The commanded torque is FCI's: without gravity, which the robot compensates.
//! Nothing here knows a simulator: `eda-franka-sim` is the simulated robot side.

mod robot;
pub mod task;

pub use robot::{FrankaRobot, MotionReport, JOINTS, PERIOD_S};
