//! `eda metrics`: the metrics a phase can report, and for a task file which each phase will.

use std::path::PathBuf;

use eda_task::metrics::{markdown_table, METRICS};

use crate::output::{load, task_error};
use crate::Failure;

/// Arguments of `eda metrics`.
#[derive(clap::Args)]
pub struct MetricsArgs {
    /// A task file: list, per phase, the metrics a simulated run of it reports.
    task: Option<PathBuf>,
    /// Print the list as the Markdown table of docs/task-files.md.
    #[arg(long, conflicts_with = "task")]
    markdown: bool,
}

/// `eda metrics`.
pub fn metrics(a: &MetricsArgs) -> Result<(), Failure> {
    if a.markdown {
        print!("{}", markdown_table());
        return Ok(());
    }
    let Some(path) = &a.task else {
        for m in METRICS {
            let unit = match m.unit.symbol() {
                "" => "–",
                u => u,
            };
            println!(
                "{:<26} {unit:<6} {} [{}]",
                m.name,
                m.meaning,
                m.needs.text()
            );
        }
        return Ok(());
    };
    let spec = load(path, None)?;
    eda_task::validate::validate(&spec).map_err(task_error)?;
    for (i, phase) in spec.phases.iter().enumerate() {
        let names: Vec<String> = METRICS
            .iter()
            .filter(|m| m.needs.met_by(&spec, i, true))
            .flat_map(|m| {
                let windowed = m.windowed() && phase.metrics_window_s.is_some();
                let window = windowed.then(|| format!("window_{}", m.name));
                std::iter::once(m.name.to_owned()).chain(window)
            })
            .collect();
        println!("{}: {}", phase.name, names.join(", "));
    }
    Ok(())
}
