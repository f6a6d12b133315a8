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
    /// The folder with the paper's task files.
    #[arg(long, default_value = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tasks"))]
    tasks: PathBuf,
}

/// The paper's tasks, and the stiffened variant of task 3.
pub const PAPER_TASKS: [&str; 4] = [
    "task1_submovements.toml",
    "task2_rhythmic.toml",
    "task3_draw_erase.toml",
    "task3b_draw_erase_stiff.toml",
];

/// `eda reproduce`.
pub fn reproduce(a: &ReproduceArgs) -> Result<(), Failure> {
    let files: Vec<PathBuf> = PAPER_TASKS.iter().map(|f| a.tasks.join(f)).collect();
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
