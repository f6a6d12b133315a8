//! # eda-sim: a simulated torque-controlled arm behind eda's [`Robot`](eda::robot::Robot) trait
//!
//! [`SimRobot`] integrates the forward dynamics (ABA) of any [`eda::Model`] with the behaviour
//! of a real torque-controlled arm: built-in gravity compensation of the modelled arm and tool
//! (optionally with a payload the compensation does not know), viscous and Coulomb joint
//! friction, torque limits, sensor noise on q, rotor inertia from the model, and a
//! zero-order-hold torque over each control period split into physics substeps.
//!
//! The environment is a horizontal [`Table`] with compliant contact (normal spring-damper,
//! regularised Coulomb friction) against a tool: a pen (one point) or an eraser (a rectangular
//! pad sampled by points). A [`Canvas`] on the table takes ink where the pen presses and loses
//! it where the eraser presses. Same inputs, bit-identical outputs.

mod canvas;
mod contact;
mod robot;

pub use canvas::{Canvas, CanvasConfig};
pub use contact::{Table, Tool};
pub use robot::{PositionServo, SimConfig, SimRobot};

pub mod runner;
pub mod task;
