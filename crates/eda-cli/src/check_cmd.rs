//! `eda check`: validate task files without running them.

use std::path::PathBuf;

use crate::output::{load, task_error};
use crate::Failure;

/// Arguments of `eda check`.
#[derive(clap::Args)]
pub struct CheckArgs {
    /// Task files (TOML).
    #[arg(required = true)]
    tasks: Vec<PathBuf>,
}

/// `eda check`.
pub fn check(a: &CheckArgs) -> Result<(), Failure> {
    for f in &a.tasks {
        let spec = load(f, None)?;
        let model = eda_sim::check_task(&spec).map_err(task_error)?;
        let time: f64 = spec.phases.iter().map(|p| p.duration_s).sum();
        println!(
            "{}: ok — '{}', {} phase(s), {:.1} s, robot '{}' with {} joints",
            f.display(),
            spec.name,
            spec.phases.len(),
            time,
            model.name,
            model.dof()
        );
    }
    Ok(())
}
