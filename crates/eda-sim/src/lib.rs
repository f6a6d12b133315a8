//! # eda-sim: a simulated torque-controlled arm behind eda's [`Robot`](eda::robot::Robot) trait
//!
//! [`SimRobot`] integrates the forward dynamics (ABA) of any [`eda::Model`] with the behaviour
//! of a real torque-controlled arm: built-in gravity compensation of the modelled arm and tool
//! (optionally with a payload the compensation does not know), viscous and Coulomb joint
//! friction, torque limits, sensor noise on q, rotor inertia from the model, and a
//! zero-order-hold torque over each control period split into physics substeps.
//!
//! The environment is a horizontal table with compliant contact (normal spring-damper,
//! regularised Coulomb friction) against a tool: a pen (one point) or an eraser (a rectangular
//! pad sampled by points). A [`Canvas`] on the table takes ink where the pen presses and loses
//! it where the eraser presses. Same inputs, bit-identical outputs.
//!
//! The simulated world's section of a task file ([`Scene`]: the table, the canvas, the
//! settings; [`Tool`]: a tool's contact) lives here, with its checks, its keys' ranges and the
//! calibration file's merge ([`calibration`]); `eda-task` parses a task with it ([`TaskSpec`]). [`SimWorld`] is the simulator's
//! [`World`](eda_task::World) for `eda-task`'s phase runner, and [`task::run_task`] runs a whole
//! task file on the simulated arm.
//!
//! ## Run a task file in simulation
//! ```
//! let spec = eda_sim::TaskSpec::from_file("../../tasks/task1_submovements.toml")?;
//! // validated, built and learned once: the only thing a back end runs
//! let task = eda_sim::prepare(spec)?;
//! let short = eda_task::TaskOptions::scaled(0.1);
//! let run = eda_sim::run_task(&task, &short)?;
//! assert!(run.fault.is_none());
//! // one log row per control tick of the 0.6 s run, tracking figures per phase
//! assert_eq!(run.log.rows(), 600);
//! assert!(run.phases[0].metrics["tracking_rms_m"] < 0.1);
//! # Ok::<(), eda_task::TaskError>(())
//! ```

pub mod calibration;
mod canvas;
mod contact;
mod keys;
pub mod metrics;
mod robot;
pub mod robot_side;
pub mod scene;
mod settings;
pub mod task;
mod world;

pub use canvas::Canvas;
pub use contact::table_force;
pub use scene::{CanvasConfig, Payload, PositionServo, Scene, SimSpec, Table, Tool};

/// A task file for the simulated world: `eda-task`'s schema with the [`Scene`] as its
/// `[environment]` and [`Tool`] as its tools' contact.
pub type TaskSpec = eda_task::TaskSpec<Scene>;

/// A task prepared for a world described by a [`Scene`]: what the simulator, the simulated FRI
/// robot, tune, calibrate and the Python package run (FRI's client runs it too: the same
/// file, checked the same way).
pub type PreparedTask = eda_task::PreparedTask<Scene>;
pub use robot::{SimConfig, SimRobot};
pub use task::{check_task, prepare, run_task};
pub use world::{add_canvas_figures, phase_tools, CanvasSnapshot, SimWorld, Simulated};
