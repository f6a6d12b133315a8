//! `eda reproduce`: the paper's three tasks and an index of their reports.

use std::path::PathBuf;

use eda_report::html::IndexEntry;

use crate::output::ReportLevel;
use crate::Failure;

/// Arguments of `eda reproduce`.
#[derive(clap::Args)]
pub struct ReproduceArgs {
    /// Output directory.
    #[arg(long, default_value = "out/reproduce")]
    out: PathBuf,
    /// A folder with the paper's task files to run instead of those built into eda: the ones
    /// of task1_submovements.toml, task2_rhythmic.toml, task3_draw_erase.toml and
    /// task3b_draw_erase_stiff.toml that it holds, in that order (`tasks/franka` holds the
    /// first three for an FR3). By default the copies of the repository's `tasks/` made when
    /// eda was built are written to OUT/inputs/ with the demonstration they draw, and run from
    /// there.
    #[arg(long)]
    tasks: Option<PathBuf>,
    /// What to write beside each log, record and metrics: `none`, `figures` or `full`.
    #[arg(long, value_enum, default_value_t = ReportLevel::Full)]
    report: ReportLevel,
    /// Write every N-th control tick's row to the logs (1 to 1000). The default, 20 (a row
    /// every 20 ms), keeps the whole output under 10 MB (9.6 MB); 1 writes every tick (44 MB). The
    /// metrics, checks and figures use every tick whatever N is.
    #[arg(long, default_value_t = 20, value_parser = crate::output::parse_log_every)]
    log_every: usize,
    /// Replace each log by its gzip-compressed copy (`log.csv.gz`), as `eda run --gzip-logs`.
    #[arg(long)]
    gzip_logs: bool,
}

/// The paper's tasks, and the stiffened variant of task 3.
pub const PAPER_TASKS: [&str; 4] = [
    "task1_submovements.toml",
    "task2_rhythmic.toml",
    "task3_draw_erase.toml",
    "task3b_draw_erase_stiff.toml",
];

/// The paper's task files and the demonstration they draw, as built into eda (paths as in the
/// repository, so that the task files' relative `demo` paths hold).
const BUILT_IN: [(&str, &str); 5] = [
    (
        "tasks/task1_submovements.toml",
        include_str!("../../../tasks/task1_submovements.toml"),
    ),
    (
        "tasks/task2_rhythmic.toml",
        include_str!("../../../tasks/task2_rhythmic.toml"),
    ),
    (
        "tasks/task3_draw_erase.toml",
        include_str!("../../../tasks/task3_draw_erase.toml"),
    ),
    (
        "tasks/task3b_draw_erase_stiff.toml",
        include_str!("../../../tasks/task3b_draw_erase_stiff.toml"),
    ),
    (
        "data/lasa/GShape_1.csv",
        include_str!("../../../data/lasa/GShape_1.csv"),
    ),
];

/// Write the built-in inputs under `dir`; returns the folder of the task files.
fn write_built_in(dir: &std::path::Path) -> Result<PathBuf, Failure> {
    for (path, text) in BUILT_IN {
        crate::output::write_file(&dir.join(path), text.as_bytes())?;
    }
    Ok(dir.join("tasks"))
}

/// `eda reproduce`.
pub fn reproduce(a: &ReproduceArgs) -> Result<(), Failure> {
    let tasks = match &a.tasks {
        Some(dir) => dir.clone(),
        None => write_built_in(&a.out.join("inputs"))?,
    };
    let mut files: Vec<PathBuf> = PAPER_TASKS.iter().map(|f| tasks.join(f)).collect();
    if a.tasks.is_some() {
        files.retain(|f| f.is_file());
        if files.is_empty() {
            return Err(Failure::Input(anyhow::anyhow!(
                "{}: none of the paper's task files ({}) is in this folder",
                tasks.display(),
                PAPER_TASKS.join(", ")
            )));
        }
    }
    let results = crate::run_cmd::run_files(
        &files,
        &a.out,
        1.0,
        None,
        a.report,
        0.0,
        (a.log_every, a.gzip_logs),
    )?;
    let entries: Vec<IndexEntry> = results
        .iter()
        .map(|w| IndexEntry {
            record: &w.record,
            dir: w
                .dir
                .strip_prefix(&a.out)
                .unwrap_or(&w.dir)
                .display()
                .to_string(),
            report: a.report == ReportLevel::Full,
            thumbnail: w.thumbnail.clone(),
        })
        .collect();
    let page = eda_report::html::index(
        "On the Modularity of Elementary Dynamic Actions: the paper's tasks in simulation",
        "Each task with the paper's claims beside what this run measured, and the criterion each is held to (the task files' [[checks]]).",
        &entries,
    );
    let index = a.out.join("index.html");
    let mut inputs = eda::output::Inputs::new();
    for f in &files {
        inputs.add(f);
    }
    crate::output::not_an_input(&inputs, "the index", &index)?;
    crate::output::write_file(&index, page.as_bytes())?;
    let (all, passed) = results.iter().fold((0, 0), |(n, p), w| {
        let c = &w.record.outcome.checks;
        (n + c.len(), p + c.iter().filter(|c| c.passed).count())
    });
    println!("checks: {passed} of {all} pass");
    println!("report: {}", a.out.join("index.html").display());
    Ok(())
}
