//! `eda run`: task files in simulation or over FRI.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::anyhow;
use std::sync::Arc;

use eda::robot::Fault;
use eda_sim::PreparedTask;
use eda_task::runner::Progress;
use eda_task::{Actuation, Backend, RunDir, RunFile, TaskOptions};

use crate::fri_cmd::{run_over_fri, session_line, RobotTarget};
use crate::output::{
    calibrate_all, load, parse_actuation, run_dir, stop_flag, summary, task_error, write_outputs,
    ReportLevel, RunProgress, Written,
};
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
    #[arg(long, default_value_t = 1.0, value_parser = parse_time_scale, allow_negative_numbers = true)]
    time_scale: f64,
    /// `sim` (eda's simulator, default), `fri[:ADDR:PORT]` (a KUKA robot over FRI; the client
    /// binds ADDR:PORT, default 0.0.0.0:30200, and answers the robot), `fri-sim` (the same
    /// client against eda's simulated FRI robot on loopback, in real time),
    /// `franka:HOST[:PORT]` (a Franka FR3 or Panda over FCI, torque control; port 1337 by
    /// default) or `franka-sim` (the same client against eda's simulated Franka controller on
    /// loopback, in real time).
    #[arg(long, default_value = "sim", value_parser = RobotTarget::parse)]
    robot: RobotTarget,
    /// Override the task files' `actuation`: `torque`, `position` (paper Sec. V: each torque
    /// becomes the joint position the model reaches in one period; over FRI the robot
    /// application must then be in POSITION client command mode) or `position_admittance`
    /// (the same, with the measured external torque in the model).
    #[arg(long, value_parser = parse_actuation)]
    actuation: Option<Actuation>,
    /// What to write beside each log, record and metrics: `none`, `figures` (SVG) or `full`
    /// (figures and the HTML report).
    #[arg(long, value_enum, default_value_t = ReportLevel::Full)]
    report: ReportLevel,
    /// Over FRI: spin on the socket instead of sleeping in `recv` (one core busy; a shorter,
    /// steadier receive→send latency).
    #[arg(long)]
    busy_poll: bool,
    /// Over FRI: run the control loop under SCHED_FIFO at this priority (1–99) with memory
    /// locked (needs root or CAP_SYS_NICE / CAP_IPC_LOCK; refused privileges stop the run).
    #[arg(long, value_parser = clap::value_parser!(i32).range(1..=99))]
    realtime_priority: Option<i32>,
    /// Over FCI: when the robot stands in a reflex, clear it with FCI's automatic error
    /// recovery before the motion starts (without it such a robot is refused).
    #[arg(long)]
    recover: bool,
    /// Over FCI: `enforce` (libfranka's default and a real arm's: a real-time kernel and
    /// SCHED_FIFO, or the run is refused) or `ignore` (run on any kernel). Default: enforce
    /// for `franka:…`, ignore for `franka-sim`.
    #[arg(long, value_enum)]
    fci_realtime: Option<FciRealtime>,
    /// After the last phase keep commanding its final impedance (every reference held where it
    /// ended) for up to this long (s, 0 to 3600), until the robot ends the session or the run is
    /// stopped; then stop answering, as KUKA's client examples end.
    #[arg(long, default_value_t = 0.0, value_parser = parse_hold, allow_negative_numbers = true)]
    hold_s: f64,
    /// Apply a calibration file (`eda calibrate -o CAL.toml`) to the simulated arm of every
    /// task (as `robot.calibration` in a task file does); the run record names it.
    #[arg(long)]
    calibration: Option<PathBuf>,
    /// Write every N-th control tick's row to the logs (1 to 1000; 1: every tick). The
    /// metrics, checks and figures use every tick whatever N is.
    #[arg(long, default_value_t = 1, value_parser = crate::output::parse_log_every)]
    log_every: usize,
    /// Replace each log by its gzip-compressed copy once the run is written (`log.csv.gz`,
    /// which `eda plot` and `eda calibrate` read; about 40 % of the size). While the run
    /// goes its log is streamed as plain CSV, so that a killed run leaves a readable file.
    #[arg(long)]
    gzip_logs: bool,
    /// Serve a live 3-D view of the run on ADDR (default 127.0.0.1:8765): open
    /// http://ADDR/ in a browser. In simulation the run is then held to real time; over FRI
    /// or FCI the control loop only pushes its states into a lock-free queue, and another
    /// thread serves them.
    #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = crate::view::DEFAULT_VIEW)]
    view: Option<std::net::SocketAddr>,
}

/// FCI's real-time policy, as `--fci-realtime` names it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum FciRealtime {
    /// A real-time kernel and SCHED_FIFO, or the run is refused.
    Enforce,
    /// Any kernel.
    Ignore,
}

fn parse_hold(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(x) if (0.0..=3600.0).contains(&x) => Ok(x),
        Ok(_) => Err(format!("{s} must be from 0 to 3600 s")),
        Err(e) => Err(e.to_string()),
    }
}

fn parse_time_scale(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(x) if x > 0.0 && x <= 1.0 => Ok(x),
        _ => Err(format!("{s} must be in (0, 1]")),
    }
}

/// Two task files of one call must not name their runs alike: each writes into OUT/<name>.
pub fn refuse_shared_names(files: &[PathBuf], specs: &[eda_sim::TaskSpec]) -> Result<(), Failure> {
    for (i, a) in specs.iter().enumerate() {
        if let Some(j) = specs[..i].iter().position(|b| b.name == a.name) {
            return Err(Failure::Input(anyhow!(
                "{} and {} both name their run '{}': each would write into the same folder",
                files[j].display(),
                files[i].display(),
                a.name
            )));
        }
    }
    Ok(())
}

/// Run task files in simulation and write their outputs; (name, folder, completed) per task.
/// A run that faulted is a failed run (exit 1) once every file ran.
pub fn run_files(
    files: &[PathBuf],
    out: &Path,
    time_scale: f64,
    actuation: Option<Actuation>,
    level: ReportLevel,
    hold_s: f64,
    logs: (usize, bool),
) -> Result<Vec<Written>, Failure> {
    run_files_with(
        files, out, time_scale, actuation, level, hold_s, None, logs, None,
    )
}

/// [`run_files`] with a calibration file applied to every task's simulated arm.
#[allow(clippy::too_many_arguments)]
pub fn run_files_with(
    files: &[PathBuf],
    out: &Path,
    time_scale: f64,
    actuation: Option<Actuation>,
    level: ReportLevel,
    hold_s: f64,
    calibration: Option<&Path>,
    (log_every, gzip): (usize, bool),
    view: Option<std::net::SocketAddr>,
) -> Result<Vec<Written>, Failure> {
    let mut specs: Vec<_> = files
        .iter()
        .map(|f| load(f, actuation))
        .collect::<Result<_, _>>()?;
    calibrate_all(&mut specs, calibration)?;
    refuse_shared_names(files, &specs)?;
    // every file prepared (validated, built, learned) before the first runs
    let tasks: Vec<PreparedTask> = specs
        .into_iter()
        .map(|s| eda_sim::prepare(s).map_err(task_error))
        .collect::<Result<_, _>>()?;
    // every run folder checked before the first runs
    let dirs: Vec<RunDir> = tasks
        .iter()
        .map(|t| run_dir(out, t.spec()))
        .collect::<Result<_, _>>()?;
    let view = view
        .map(|addr| crate::view::View::start(addr, true, &tasks))
        .transpose()?;
    let bar = RunProgress::new();
    let mut results = Vec::new();
    let mut failed = Vec::new();
    for (k, (task, dir)) in tasks.iter().zip(dirs).enumerate() {
        let spec = task.spec();
        let start = Instant::now();
        let progress = Arc::new(Progress::default());
        let options = TaskOptions {
            progress: Some(progress.clone()),
            stop: Some(stop_flag()),
            log_path: Some(dir.path(RunFile::Log)),
            log_every,
            hold_s,
            notices: Some(bar.notices(&spec.name)),
            watch: view.as_ref().map(|v| v.watch(task)),
            ..TaskOptions::scaled(time_scale)
        };
        if let Some(line) = crate::check_cmd::run_stability_line(task, 0)? {
            bar.println(&format!("{line}\n"));
        }
        if let Some(line) = crate::check_cmd::calibration_warning(spec) {
            bar.println(&format!("{line}\n"));
        }
        let label = format!("{} ({}/{})", spec.name, k + 1, tasks.len());
        let run = bar
            .follow(&label, spec, time_scale, &progress, || {
                eda_sim::run_task(task, &options)
            })
            .map_err(task_error)?;
        let wall = start.elapsed().as_secs_f64();
        let written = write_outputs(spec, &run, &dir, wall, level, (log_every, gzip))
            .map_err(Failure::Run)?;
        let dir = &written.dir;
        bar.println(&format!(
            "{} → {} ({:.2} s of robot time in {:.3} s)\n{}",
            run.name,
            dir.display(),
            run.log.rows() as f64 * spec.control_period_s,
            wall,
            summary(&run)
        ));
        if let (Some((f, _)), Some(line)) = (run.fault, run.fault_line()) {
            let why = format!("{}: {line} ({})", run.name, kept(&run, dir));
            if f == Fault::Interrupted {
                bar.finish();
                return Err(Failure::Interrupted(anyhow!("{why}")));
            }
            failed.push(why);
        }
        results.push(written);
    }
    bar.finish();
    if let Some(v) = view {
        v.finish();
    }
    if !failed.is_empty() {
        return Err(Failure::Run(anyhow!("{}", failed.join("; "))));
    }
    Ok(results)
}

/// `eda run`.
pub fn run(a: &RunArgs) -> Result<(), Failure> {
    refuse_other_backends_flags(a)?;
    if a.robot == RobotTarget::Sim {
        return run_files_with(
            &a.tasks,
            &a.out,
            a.time_scale,
            a.actuation,
            a.report,
            a.hold_s,
            a.calibration.as_deref(),
            (a.log_every, a.gzip_logs),
            a.view,
        )
        .map(|_| ());
    }
    let client = eda_fri::task::ClientOptions {
        busy_poll: a.busy_poll,
        realtime_priority: a.realtime_priority,
    };
    let fci = eda_franka::task::FciOptions {
        realtime: match (a.fci_realtime, &a.robot) {
            (Some(FciRealtime::Enforce), _) | (None, RobotTarget::Franka(_)) => {
                franka::RealtimeConfig::Enforce
            }
            _ => franka::RealtimeConfig::Ignore,
        },
        recover: a.recover,
    };
    let mut specs: Vec<_> = a
        .tasks
        .iter()
        .map(|f| load(f, a.actuation))
        .collect::<Result<_, _>>()?;
    // over fri-sim and franka-sim the simulated robot side is the calibrated arm
    calibrate_all(&mut specs, a.calibration.as_deref())?;
    refuse_shared_names(&a.tasks, &specs)?;
    // every file prepared for a robot with a period of delay before any socket is bound
    let tasks: Vec<PreparedTask> = specs
        .into_iter()
        .map(|s| PreparedTask::new(s, Backend::NETWORK).map_err(task_error))
        .collect::<Result<_, _>>()?;
    if a.robot.is_fci() {
        for (t, f) in tasks.iter().zip(&a.tasks) {
            eda_franka::task::refuse_unsupported(t)
                .map_err(|e| Failure::Input(anyhow!("{}: {e}", f.display())))?;
        }
    }
    let dirs: Vec<RunDir> = tasks
        .iter()
        .map(|t| run_dir(&a.out, t.spec()))
        .collect::<Result<_, _>>()?;
    let view = a
        .view
        .map(|addr| crate::view::View::start(addr, false, &tasks))
        .transpose()?;
    for (task, dir) in tasks.into_iter().zip(dirs) {
        let start = Instant::now();
        let spec = task.spec().clone();
        let log = dir.path(RunFile::Log);
        if let Some(line) = crate::check_cmd::run_stability_line(&task, 1)? {
            println!("{line}");
        }
        if let Some(line) = crate::check_cmd::calibration_warning(&spec) {
            println!("{line}");
        }
        let logs = (log, a.log_every);
        let options = TaskOptions {
            watch: view.as_ref().map(|v| v.watch(&task)),
            ..robot_options(&spec.name, a.time_scale, a.hold_s, logs)
        };
        let (run, line) = if a.robot.is_fci() {
            let (r, side) = crate::fci_cmd::run_over_fci(task, &a.robot, &options, fci)?;
            let line = crate::fci_cmd::motion_line(&r, side.as_ref());
            (r.run, line)
        } else {
            let (r, side) = run_over_fri(task, &a.robot, &options, &client)?;
            let line = session_line(&r, side.as_ref());
            (r.run, line)
        };
        let run = &run;
        let wall = start.elapsed().as_secs_f64();
        // a real robot ran the task without its world's section, and its record says so
        let written = if a.robot.is_real() {
            let real = spec.in_world(eda_task::NoEnvironment);
            write_outputs(&real, run, &dir, wall, a.report, (a.log_every, a.gzip_logs))
        } else {
            write_outputs(&spec, run, &dir, wall, a.report, (a.log_every, a.gzip_logs))
        }
        .map_err(Failure::Run)?;
        let dir = &written.dir;
        println!("{} over {} → {}", run.name, a.robot, dir.display());
        print!("{}", summary(run));
        println!("{line}");
        if let (Some((f, _)), Some(line)) = (run.fault, run.fault_line()) {
            let why = format!("{}: {line} ({})", run.name, kept(run, dir));
            return Err(if f == Fault::Interrupted {
                Failure::Interrupted(anyhow!("{why}"))
            } else {
                Failure::Run(anyhow!("{why}"))
            });
        }
    }
    Ok(())
}

/// A flag of one robot back end given with another's target is refused, not ignored.
fn refuse_other_backends_flags(a: &RunArgs) -> Result<(), Failure> {
    let fri = matches!(a.robot, RobotTarget::Fri(_) | RobotTarget::FriSim);
    let given = |on: bool, flag: &str, for_what: &str| {
        if on {
            Err(Failure::Input(anyhow!(
                "{flag} is for {for_what}, not for --robot {}",
                a.robot
            )))
        } else {
            Ok(())
        }
    };
    given(!fri && a.busy_poll, "--busy-poll", "FRI (--robot fri…)")?;
    given(
        !fri && a.realtime_priority.is_some(),
        "--realtime-priority",
        "FRI (--robot fri…; franka-rs sets FCI's own priority, see --fci-realtime)",
    )?;
    given(
        !a.robot.is_fci() && a.recover,
        "--recover",
        "FCI (--robot franka…)",
    )?;
    given(
        !a.robot.is_fci() && a.fci_realtime.is_some(),
        "--fci-realtime",
        "FCI (--robot franka…)",
    )
}

/// The options of a run on a robot: its log, its stop flag and its notices on the console.
fn robot_options(
    name: &str,
    time_scale: f64,
    hold_s: f64,
    (log, log_every): (std::path::PathBuf, usize),
) -> TaskOptions {
    let name = name.to_owned();
    TaskOptions {
        stop: Some(stop_flag()),
        log_path: Some(log),
        log_every,
        hold_s,
        notices: Some(eda_task::runner::Notices(Arc::new(move |m: &str| {
            println!("{name}: {m}")
        }))),
        ..TaskOptions::scaled(time_scale)
    }
}

/// What a stopped or faulted run kept: its log, or none when it stopped before its first row.
fn kept(run: &eda_task::TaskRun, dir: &Path) -> String {
    if run.log.rows() == 0 {
        format!(
            "it stopped before its first tick: no log rows; its record is in {}",
            dir.display()
        )
    } else {
        format!("log kept in {}", dir.display())
    }
}
