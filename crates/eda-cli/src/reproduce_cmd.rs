//! `eda reproduce`: the paper's three tasks and an index of their reports.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::Context;

use crate::Failure;

/// Arguments of `eda reproduce`.
#[derive(clap::Args)]
pub struct ReproduceArgs {
    /// Output directory.
    #[arg(long, default_value = "out/reproduce")]
    out: PathBuf,
    /// A folder with the paper's task files to run instead of those built into eda (by
    /// default the copies of the repository's `tasks/` made when eda was built are written to
    /// OUT/inputs/ with the demonstration they draw, and run from there).
    #[arg(long)]
    tasks: Option<PathBuf>,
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
fn write_built_in(dir: &std::path::Path) -> anyhow::Result<PathBuf> {
    for (path, text) in BUILT_IN {
        let file = dir.join(path);
        if let Some(parent) = file.parent() {
            std::fs::create_dir_all(parent)
                .with_context(|| format!("cannot create {}", parent.display()))?;
        }
        std::fs::write(&file, text).with_context(|| format!("cannot write {}", file.display()))?;
    }
    Ok(dir.join("tasks"))
}

/// `eda reproduce`.
pub fn reproduce(a: &ReproduceArgs) -> Result<(), Failure> {
    let tasks = match &a.tasks {
        Some(dir) => dir.clone(),
        None => write_built_in(&a.out.join("inputs")).map_err(Failure::Run)?,
    };
    let files: Vec<PathBuf> = PAPER_TASKS.iter().map(|f| tasks.join(f)).collect();
    let results = crate::run_cmd::run_files(&files, &a.out, 1.0, None)?;
    let mut index = String::from("<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>eda: the paper's tasks</title></head><body style=\"font-family:sans-serif\">\n<h1>On the Modularity of Elementary Dynamic Actions: the three tasks in simulation</h1>\n<ul>\n");
    for (name, dir, ok) in &results {
        let rel = dir.strip_prefix(&a.out).unwrap_or(dir);
        let _ = writeln!(
            index,
            "<li><a href=\"{}/report.html\">{name}</a>{}</li>",
            rel.display(),
            if *ok { "" } else { " (failed)" }
        );
    }
    index.push_str("</ul>\n</body></html>\n");
    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("cannot create {}", a.out.display()))?;
    std::fs::write(a.out.join("index.html"), index).context("writing index.html")?;
    println!("report: {}", a.out.join("index.html").display());
    Ok(())
}
