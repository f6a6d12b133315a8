//! `eda plot`: redraw the figures of a log.

use std::path::{Path, PathBuf};

use anyhow::{anyhow, Context};
use eda::run::Log;

use crate::Failure;

/// Arguments of `eda plot`.
#[derive(clap::Args)]
pub struct PlotArgs {
    /// A log written by `eda run` (with the `record.json` beside it, every figure of the run; a
    /// log alone gives the log's own).
    log: PathBuf,
    /// Where to write the figures; the log's folder by default.
    #[arg(long)]
    out: Option<PathBuf>,
}

/// `eda plot`.
pub fn plot(a: &PlotArgs) -> Result<(), Failure> {
    let text = eda::io::read_log(&a.log)?;
    let log = Log::from_csv_str(&text, &a.log.display().to_string())?;
    if log.rows() == 0 {
        return Err(Failure::Input(anyhow::anyhow!(
            "{}: a header and no rows: nothing to plot",
            a.log.display()
        )));
    }
    let dir = a
        .out
        .clone()
        .unwrap_or_else(|| a.log.parent().map(Path::to_path_buf).unwrap_or_default());
    crate::output::out_dir(&dir)?;
    // with the run record beside the log (eda run writes it), every figure of the run
    let record_path = a.log.with_file_name("record.json");
    let figures = match std::fs::read_to_string(&record_path) {
        Ok(text) => {
            let record: eda_task::RunRecord = serde_json::from_str(&text)
                .with_context(|| format!("{}: not a run record", record_path.display()))?;
            eda_report::figures::task_figures(&record, &log)
        }
        Err(_) => eda_report::figures::log_figures(&log, &[], &[]),
    };
    if figures.is_empty() {
        return Err(Failure::Input(anyhow!(
            "{}: no position columns (p_x_m …) to plot",
            a.log.display()
        )));
    }
    let inputs = eda::output::Inputs::of([&a.log, &record_path]);
    for (name, _) in &figures {
        crate::output::not_an_input(&inputs, "a figure", &dir.join(name))?;
    }
    for (name, svg) in &figures {
        crate::output::write_file(&dir.join(name), svg.as_bytes())?;
        println!("{}", dir.join(name).display());
    }
    Ok(())
}
