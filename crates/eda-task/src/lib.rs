//! # eda-task: task files, and the one runner every robot uses
//!
//! A task file (TOML, `docs/task-files.md`) describes an experiment: the robot and its tools,
//! the scene around it, and phases of impedances with their virtual trajectories. This crate
//! holds everything between that file and a [`Robot`](eda::robot::Robot):
//!
//! - [`schema`]: the file as values (strict: an unknown key is an error), generic over its
//!   world's section ([`Environment`]: `eda_sim::Scene` in simulation, [`NoEnvironment`] on a
//!   real robot); [`load`]: reading it, with errors that name the file, line and key;
//! - [`validate`]: every check that needs no building; [`PreparedTask::new`]: the one
//!   constructor every back end's task goes through (validated, built, learned, its loops
//!   checked for its [`Backend`]);
//! - [`build`]: the model with tool frames, virtual trajectories and each phase's controller;
//!   [`TaskCache`] learns each DMP term once per run, before a real robot commands;
//! - [`runner`]: [`run_phases`](runner::run_phases) on any robot, [`settle`](runner::settle),
//!   and the [`World`] hooks through which a simulator adds tools and ink (the options of a
//!   run, its outcome's types and the hooks each in a module of their own, so that the
//!   runner, the session's approach and hold, and the streamed logs import none of each other
//!   in a loop);
//! - [`metrics`]: every metric a phase reports, declared once with its unit and meaning;
//!   [`record`]: a run's typed [`Outcome`] and its [`RunRecord`]; [`run_dir`]: where a
//!   run's files go.
//!
//! It never sees a simulator type or a socket: `eda-sim` runs tasks on its simulated arm,
//! `eda-fri` on a real one, both through [`runner::run_phases`].
//!
//! ## Check a task file
//! ```
//! use eda_task::{Backend, NoEnvironment, PreparedTask, TaskSpec};
//! let text = r#"
//! name = "hold"
//! [robot]
//! initial_q_rad = [0.0, 0.7, 0.0, -1.5, 0.0, 0.94, 0.0]
//! [[phases]]
//! name = "rest"
//! duration_s = 1.0
//! joint_damping = 2.0
//! "#;
//! let spec = TaskSpec::<NoEnvironment>::from_toml(text, "hold.toml")?;
//! // validated, built, learned, and every loop checked with a network robot's delay
//! let task = PreparedTask::new(spec, Backend::NETWORK)?;
//! assert_eq!(task.model().dof(), 7);
//! // a typo is refused with the file, the line and the key meant
//! let bad = TaskSpec::<NoEnvironment>::from_toml(&text.replace("duration_s", "duraton_s"), "hold.toml");
//! let message = bad.unwrap_err().to_string();
//! assert!(message.starts_with("hold.toml:7:"), "{message}");
//! assert!(message.contains("did you mean `duration_s`"), "{message}");
//! # Ok::<(), eda_task::TaskError>(())
//! ```

pub mod build;
mod dmp_term;
pub mod environment;
mod error;
pub mod fragments;
mod gain;
pub mod goals;
mod limits;
pub mod load;
pub mod log_metrics;
mod logs;
pub mod metrics;
mod options;
mod outcome;
mod prepared;
pub mod ranges;
pub mod reach;
pub mod record;
pub mod run_dir;
pub mod runner;
pub mod schema;
mod schema_robot;
mod session;
pub mod stability;
pub mod validate;
mod validate_gains;
mod world;

pub use dmp_term::{DrawnPath, TaskCache};
pub use environment::{Contact, Environment, NoContact, NoEnvironment, ToolShape};
pub use error::{invalid_key, TaskError};
pub use prepared::{Backend, PreparedTask};
pub use record::{
    CheckRecord, FaultRecord, Outcome, PhaseOutcome, PhaseRecord, RunRecord, Status, TaskRun,
};
pub use run_dir::{RunDir, RunFile};
pub use runner::{PhaseResult, PhasesRun, TaskOptions, World};
pub use schema::{Actuation, TaskSpec};
