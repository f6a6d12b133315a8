//! `eda run`, `eda check`, `eda plot` and `eda reproduce`.

use std::fmt::Write as _;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{anyhow, Context};
use eda::run::Log;
use eda_sim::runner::{check_task, run_task, TaskOptions, TaskRun};
use eda_sim::task::{Actuation, TaskError, TaskSpec};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde_json::json;

use crate::Failure;

/// Arguments of `eda run`.
#[derive(clap::Args)]
pub struct RunArgs {
    /// Task files (TOML).
    #[arg(required = true)]
    tasks: Vec<PathBuf>,
    /// Output directory; each task writes into a folder named after it.
    #[arg(long, default_value = "out")]
    out: PathBuf,
    /// Multiply every phase's duration (< 1 for a quick look).
    #[arg(long, default_value_t = 1.0)]
    time_scale: f64,
    /// `sim` (eda's simulator, default), `fri[:ADDR:PORT]` (a KUKA robot over FRI; the client
    /// binds ADDR:PORT, default 0.0.0.0:30200, and answers the robot), or `fri-sim` (the same
    /// client against eda's simulated FRI robot on loopback, in real time).
    #[arg(long, default_value = "sim")]
    robot: String,
    /// Override the task files' `actuation`: `torque`, `position` (paper Sec. V: each torque
    /// becomes the joint position the model reaches in one period; over FRI the robot
    /// application must then be in POSITION client command mode) or `position_admittance`
    /// (the same, with the measured external torque in the model).
    #[arg(long)]
    actuation: Option<String>,
    /// Over FRI: spin on the socket instead of sleeping in `recv` (one core busy; a shorter,
    /// steadier receive→send latency).
    #[arg(long)]
    busy_poll: bool,
    /// Over FRI: run the control loop under SCHED_FIFO at this priority (1–99) with memory
    /// locked (needs root or CAP_SYS_NICE / CAP_IPC_LOCK; refused privileges stop the run).
    #[arg(long)]
    realtime_priority: Option<i32>,
}

/// Arguments of `eda sim-robot`.
#[derive(clap::Args)]
pub struct SimRobotArgs {
    /// The task whose world to simulate (robot, tools, table; the settled start).
    task: PathBuf,
    /// Where the FRI client listens (ADDR:PORT).
    #[arg(long, default_value = "127.0.0.1:30200")]
    client: String,
    /// Send period (ms).
    #[arg(long, default_value_t = 1)]
    period_ms: u32,
    /// How long to stay in COMMANDING_ACTIVE (s).
    #[arg(long, default_value_t = 60.0)]
    active_s: f64,
}

/// Arguments of `eda check`.
#[derive(clap::Args)]
pub struct CheckArgs {
    /// Task files (TOML).
    #[arg(required = true)]
    tasks: Vec<PathBuf>,
}

/// Arguments of `eda plot`.
#[derive(clap::Args)]
pub struct PlotArgs {
    /// A log written by `eda run`.
    log: PathBuf,
    /// Where to write the figures; the log's folder by default.
    #[arg(long)]
    out: Option<PathBuf>,
}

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

fn task_error(e: TaskError) -> Failure {
    Failure::Input(anyhow!("{e}"))
}

fn load(path: &Path) -> Result<TaskSpec, Failure> {
    TaskSpec::from_file(path).map_err(task_error)
}

/// Load a task, with its `actuation` overridden when given.
fn load_as(path: &Path, actuation: Option<Actuation>) -> Result<TaskSpec, Failure> {
    let mut spec = load(path)?;
    if let Some(a) = actuation {
        spec.actuation = a;
    }
    Ok(spec)
}

fn progress(n: u64) -> ProgressBar {
    let bar = ProgressBar::new(n);
    if std::io::stderr().is_terminal() {
        bar.set_draw_target(ProgressDrawTarget::stderr());
        bar.set_style(
            ProgressStyle::with_template("{bar:30} {pos}/{len} {msg}")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
    } else {
        bar.set_draw_target(ProgressDrawTarget::hidden());
    }
    bar
}

/// Write everything a run produced; returns the folder.
fn write_outputs(
    spec: &TaskSpec,
    run: &TaskRun,
    out: &Path,
    wall_s: f64,
) -> anyhow::Result<PathBuf> {
    let dir = out.join(&run.name);
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    // the log first, so that it exists even if a figure fails
    let file = std::fs::File::create(dir.join("log.csv"))
        .with_context(|| format!("cannot write {}", dir.join("log.csv").display()))?;
    run.log
        .write_csv(std::io::BufWriter::new(file))
        .context("writing log.csv")?;
    let robot_time = run.log.rows() as f64 * spec.control_period_s;
    let metrics = json!({
        "task": run.name,
        "actuation": spec.actuation,
        "start_q_rad": run.start_q,
        "fault": run.fault.map(|(f, t)| json!({"what": f.to_string(), "time_s": t})),
        "robot_time_s": robot_time,
        "wall_time_s": wall_s,
        "faster_than_real_time": robot_time / wall_s.max(1e-9),
        "phases": run.phases.iter().map(|p| json!({"name": p.name, "span_s": [p.span_s.0, p.span_s.1], "metrics": p.metrics})).collect::<Vec<_>>(),
    });
    std::fs::write(
        dir.join("metrics.json"),
        serde_json::to_string_pretty(&metrics)?,
    )?;
    let figures = eda_report::figures::task_figures(spec, run);
    for (name, svg) in &figures {
        std::fs::write(dir.join(name), svg)?;
    }
    std::fs::write(
        dir.join("report.html"),
        eda_report::html::report(spec, run, &figures),
    )?;
    Ok(dir)
}

fn summary(run: &TaskRun) -> String {
    let mut s = String::new();
    for p in &run.phases {
        let pick = [
            "tracking_rms_m",
            "tracking_final_m",
            "contact_fraction",
            "contact_force_mean_n",
            "ink_to_demo_mean_mm",
            "ink_erased_fraction",
        ];
        let parts: Vec<String> = pick
            .iter()
            .filter_map(|k| p.metrics.get(*k).map(|v| format!("{k} {v:.4}")))
            .collect();
        let _ = writeln!(s, "  {:<8} {}", p.name, parts.join(", "));
    }
    s
}

fn run_files(
    files: &[PathBuf],
    out: &Path,
    time_scale: f64,
    actuation: Option<Actuation>,
) -> Result<Vec<(String, PathBuf, bool)>, Failure> {
    let specs: Vec<TaskSpec> = files
        .iter()
        .map(|f| load_as(f, actuation))
        .collect::<Result<_, _>>()?;
    let bar = progress(specs.len() as u64);
    let mut results = Vec::new();
    let mut failed = Vec::new();
    for spec in &specs {
        bar.set_message(spec.name.clone());
        let start = Instant::now();
        let run = run_task(spec, &TaskOptions { time_scale }).map_err(task_error)?;
        let wall = start.elapsed().as_secs_f64();
        let dir = write_outputs(spec, &run, out, wall).map_err(Failure::Run)?;
        bar.inc(1);
        bar.suspend(|| {
            println!(
                "{} → {} ({:.2} s of robot time in {:.3} s)",
                run.name,
                dir.display(),
                run.log.rows() as f64 * spec.control_period_s,
                wall
            );
            print!("{}", summary(&run));
        });
        if let Some((f, t)) = run.fault {
            failed.push(format!(
                "{}: {f} at t = {t:.3} s (log kept in {})",
                run.name,
                dir.display()
            ));
        }
        results.push((run.name.clone(), dir, run.fault.is_none()));
    }
    bar.finish_and_clear();
    if !failed.is_empty() {
        return Err(Failure::Run(anyhow!("{}", failed.join("; "))));
    }
    Ok(results)
}

/// `eda run`.
pub fn run(a: &RunArgs) -> Result<(), Failure> {
    if !(a.time_scale > 0.0 && a.time_scale <= 1.0) {
        return Err(Failure::Input(anyhow!(
            "--time-scale {} must be in (0, 1]",
            a.time_scale
        )));
    }
    let actuation = match a.actuation.as_deref() {
        None => None,
        Some("torque") => Some(Actuation::Torque),
        Some("position") => Some(Actuation::Position),
        Some("position_admittance") => Some(Actuation::PositionAdmittance),
        Some(other) => {
            return Err(Failure::Input(anyhow!(
                "--actuation '{other}': expected torque, position or position_admittance"
            )))
        }
    };
    match a.robot.as_str() {
        "sim" => run_files(&a.tasks, &a.out, a.time_scale, actuation).map(|_| ()),
        other => {
            let target = crate::fri_cmd::target(other)?;
            for f in &a.tasks {
                let spec = load_as(f, actuation)?;
                let start = Instant::now();
                let client = eda_fri::task::ClientOptions {
                    busy_poll: a.busy_poll,
                    realtime_priority: a.realtime_priority,
                };
                let fri = crate::fri_cmd::run_over_fri(&spec, &target, a.time_scale, &client)?;
                let run = &fri.run;
                let dir = write_outputs(&spec, run, &a.out, start.elapsed().as_secs_f64())
                    .map_err(Failure::Run)?;
                println!("{} over {other} → {}", run.name, dir.display());
                print!("{}", summary(run));
                println!("{}", crate::fri_cmd::session_line(&fri));
                if let Some((f, t)) = run.fault {
                    return Err(Failure::Run(anyhow!(
                        "{}: {f} at t = {t:.3} s (log kept in {})",
                        run.name,
                        dir.display()
                    )));
                }
            }
            Ok(())
        }
    }
}

/// `eda sim-robot`.
pub fn sim_robot(a: &SimRobotArgs) -> Result<(), Failure> {
    let spec = load(&a.task)?;
    let client = a
        .client
        .parse()
        .map_err(|e| Failure::Input(anyhow!("--client '{}': {e}", a.client)))?;
    let report = crate::fri_cmd::serve_task(&spec, client, a.period_ms, a.active_s)?;
    println!(
        "session ended: {} ({} active cycles, {} missed replies)",
        report.ended, report.active_cycles, report.missed
    );
    Ok(())
}

/// `eda check`.
pub fn check(a: &CheckArgs) -> Result<(), Failure> {
    for f in &a.tasks {
        let spec = load(f)?;
        let model = check_task(&spec).map_err(task_error)?;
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

/// `eda plot`.
pub fn plot(a: &PlotArgs) -> Result<(), Failure> {
    let text = std::fs::read_to_string(&a.log)
        .with_context(|| format!("cannot read {}", a.log.display()))?;
    let log = Log::from_csv_str(&text, &a.log.display().to_string())?;
    let dir = a
        .out
        .clone()
        .unwrap_or_else(|| a.log.parent().map(Path::to_path_buf).unwrap_or_default());
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let figures = eda_report::figures::log_figures(&log, &[]);
    if figures.is_empty() {
        return Err(Failure::Input(anyhow!(
            "{}: no position columns (p_x_m …) to plot",
            a.log.display()
        )));
    }
    for (name, svg) in &figures {
        std::fs::write(dir.join(name), svg).with_context(|| format!("cannot write {name}"))?;
        println!("{}", dir.join(name).display());
    }
    Ok(())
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
    let results = run_files(&files, &a.out, 1.0, None)?;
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
