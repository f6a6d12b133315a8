#![allow(missing_docs)]
//! Tests of the simulator and of the paper's tasks end to end.

mod alloc;
mod common;
mod drives;
mod fuzz;
mod limits;
mod nullspace;
mod paper_tasks;
mod plant;
mod ranges;
mod scene;
mod session_logs;
mod sim;
mod stability;
mod task_runs;
