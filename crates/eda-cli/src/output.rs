//! What every command that runs a task shares: loading task files, the progress bar, and
//! writing a run's outputs (log, record, metrics, figures, report).

use std::fmt::Write as _;
use std::io::IsTerminal;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use anyhow::anyhow;
use eda::output::Inputs;
use eda_sim::TaskSpec;
use eda_task::runner::Progress;
use eda_task::{Actuation, RunDir, TaskError, TaskRun};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::Failure;

/// A task-file error: bad input, exit code 2.
pub fn task_error(e: TaskError) -> Failure {
    Failure::Input(anyhow!("{e}"))
}

/// Load a task, with its `actuation` overridden when given.
pub fn load(path: &Path, actuation: Option<Actuation>) -> Result<TaskSpec, Failure> {
    let mut spec = TaskSpec::from_file(path).map_err(task_error)?;
    if let Some(a) = actuation {
        spec.actuation = a;
    }
    Ok(spec)
}

/// `--actuation`: `torque`, `position` or `position_admittance`.
pub fn parse_actuation(s: &str) -> Result<Actuation, String> {
    match s {
        "torque" => Ok(Actuation::Torque),
        "position" => Ok(Actuation::Position),
        "position_admittance" => Ok(Actuation::PositionAdmittance),
        other => Err(format!(
            "'{other}': expected torque, position or position_admittance"
        )),
    }
}

/// A bar on a terminal's stderr (hidden otherwise) that follows a run's robot time: the task,
/// its phase, robot time done and left, and the wall-clock time to go.
pub struct RunProgress {
    bar: ProgressBar,
}

impl RunProgress {
    /// A bar for runs, hidden when stderr is not a terminal.
    pub fn new() -> Self {
        let bar = ProgressBar::new(1);
        if std::io::stderr().is_terminal() {
            bar.set_draw_target(ProgressDrawTarget::stderr());
            bar.set_style(
                ProgressStyle::with_template("{bar:30} {msg} · {eta} to go")
                    .unwrap_or_else(|_| ProgressStyle::default_bar()),
            );
        } else {
            bar.set_draw_target(ProgressDrawTarget::hidden());
        }
        Self { bar }
    }

    /// Run `f` (task `label` of `spec`, reporting into `progress`) while a thread redraws the
    /// bar five times a second from the run's counters.
    pub fn follow<T>(
        &self,
        label: &str,
        spec: &TaskSpec,
        time_scale: f64,
        progress: &Arc<Progress>,
        f: impl FnOnce() -> T,
    ) -> T {
        if self.bar.is_hidden() {
            return f();
        }
        let period = spec.control_period_s;
        let phases: Vec<(String, u64)> = spec
            .phases
            .iter()
            .map(|p| {
                (
                    p.name.clone(),
                    (p.duration_s * time_scale / period).round() as u64,
                )
            })
            .collect();
        let total: u64 = phases.iter().map(|p| p.1).sum();
        self.bar.reset();
        self.bar.set_length(total.max(1));
        let done = Arc::new(AtomicBool::new(false));
        let (bar, watched, stop) = (self.bar.clone(), progress.clone(), done.clone());
        let label = label.to_owned();
        let poller = std::thread::spawn(move || {
            while !stop.load(Ordering::Relaxed) {
                let i = watched.phase.load(Ordering::Relaxed);
                let message = if i == Progress::SETTLING {
                    format!("{label}: settling")
                } else {
                    let before: u64 = phases[..i.min(phases.len())].iter().map(|p| p.1).sum();
                    let at = before + watched.ticks.get();
                    bar.set_position(at);
                    format!(
                        "{label}: phase '{}' ({}/{}) · {:.1} of {:.1} s robot time",
                        phases.get(i).map_or("?", |p| p.0.as_str()),
                        i + 1,
                        phases.len(),
                        at as f64 * period,
                        total as f64 * period
                    )
                };
                bar.set_message(message);
                std::thread::sleep(std::time::Duration::from_millis(200));
            }
        });
        let out = f();
        done.store(true, Ordering::Relaxed);
        let _ = poller.join();
        out
    }

    /// Print above the bar.
    pub fn println(&self, text: &str) {
        self.bar.suspend(|| print!("{text}"));
    }

    /// Notices of task `name`'s run, printed above the bar.
    pub fn notices(&self, name: &str) -> eda_task::runner::Notices {
        let bar = self.bar.clone();
        let name = name.to_owned();
        eda_task::runner::Notices(std::sync::Arc::new(move |m: &str| {
            bar.suspend(|| println!("{name}: {m}"))
        }))
    }

    /// Remove the bar.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

/// The folder of `spec`'s run in `out`, with no log of an earlier run left in it (created when
/// the run writes its first file). A folder that is a link, is not eda's and holds other
/// files, or holds one of the task's inputs is bad input ([`RunDir::create`]).
pub fn run_dir(out: &Path, spec: &TaskSpec) -> Result<RunDir, Failure> {
    // a refusal names the folder already
    RunDir::create(out, &spec.name, &spec.inputs()).map_err(|e| {
        let shown = out.join(&spec.name);
        let why = match e.kind() {
            std::io::ErrorKind::InvalidInput => anyhow!("{e}"),
            _ => anyhow!("cannot use the run folder {}: {e}", shown.display()),
        };
        io_failure(&e, why)
    })
}

/// The stop flag that SIGINT and SIGTERM set ([`crate::signals`]): a run that sees it stops
/// before its next tick, keeps its log and exits 130 (143 for SIGTERM).
pub fn stop_flag() -> Arc<AtomicBool> {
    crate::signals::flag()
}

/// What a run writes beside its log, record and metrics (`--report`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum ReportLevel {
    /// Nothing more (sweeps, scripts).
    None,
    /// The figures (SVG).
    Figures,
    /// The figures and the HTML report.
    #[default]
    Full,
}

/// What [`write_outputs`] wrote.
pub type Written = eda_report::files::Saved;

impl From<ReportLevel> for eda_report::files::Level {
    fn from(level: ReportLevel) -> Self {
        match level {
            ReportLevel::None => Self::None,
            ReportLevel::Figures => Self::Figures,
            ReportLevel::Full => Self::Full,
        }
    }
}

/// Write what a run produced into its folder `dir` ([`eda_report::files::save`]): the logs,
/// the run record, the outcome (`metrics.json`), then as `level` says the figures and the
/// report.
pub fn write_outputs<E: eda_task::Environment>(
    spec: &eda_task::TaskSpec<E>,
    run: &TaskRun,
    dir: &RunDir,
    wall_s: f64,
    level: ReportLevel,
    (log_every, gzip): (usize, bool),
) -> anyhow::Result<Written> {
    let level = level.into();
    Ok(eda_report::files::save(
        spec, run, dir, wall_s, level, log_every, gzip,
    )?)
}

/// Apply the calibration file (when given) to every task's simulated arm.
pub fn calibrate_all(
    specs: &mut [eda_sim::TaskSpec],
    calibration: Option<&Path>,
) -> Result<(), Failure> {
    if let Some(c) = calibration {
        let c = std::path::absolute(c).unwrap_or_else(|_| c.to_path_buf());
        for s in specs {
            s.apply_calibration(&c.display().to_string())
                .map_err(task_error)?;
        }
    }
    Ok(())
}

/// `--log-every`: 1 to 1000 ticks.
pub fn parse_log_every(s: &str) -> Result<usize, String> {
    match s.parse::<usize>() {
        Ok(n) if (1..=1000).contains(&n) => Ok(n),
        Ok(_) => Err(format!("{s} must be from 1 to 1000 ticks")),
        Err(e) => Err(e.to_string()),
    }
}

/// The headline figures of each phase, one line each.
pub fn summary(run: &TaskRun) -> String {
    let mut s = String::new();
    for p in &run.phases {
        let pick = [
            "tracking_rms_m",
            "tracking_final_m",
            "joint_tracking_rms_rad",
            "joint_tracking_final_rad",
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
    if let Some(a) = &run.approach {
        let _ = writeln!(s, "  before   {a}");
    }
    if let Some(h) = &run.hold {
        let _ = writeln!(
            s,
            "  hold     {:.3} s at the final pose; ended: {}",
            h.duration_s, h.ended
        );
    }
    s
}

/// Refuse `output` (given as option `what`) when it is one of `inputs`: bad input, exit 2.
pub fn not_an_input(inputs: &Inputs, what: &str, output: &Path) -> Result<(), Failure> {
    inputs
        .check(what, output)
        .map_err(|e| Failure::Input(anyhow!("{e}")))
}

/// Create the folder `dir` when it is not there, never through a link (a link there is bad
/// input, exit 2).
pub fn out_dir(dir: &Path) -> Result<(), Failure> {
    eda::output::create_dir(dir)
        .map_err(|e| io_failure(&e, anyhow!("cannot create {}: {e}", dir.display())))
}

/// An output's I/O error: bad input (exit 2) when eda refused the path (a link, a folder in
/// the way), a failed run (exit 1) otherwise (a full disk, no permission).
fn io_failure(e: &std::io::Error, why: anyhow::Error) -> Failure {
    match e.kind() {
        std::io::ErrorKind::InvalidInput => Failure::Input(why),
        _ => Failure::Run(why),
    }
}

/// Write `bytes` as `path`, replacing what is there without following a link
/// ([`eda::output::replace`]); its folder is created first.
pub fn write_file(path: &Path, bytes: &[u8]) -> Result<(), Failure> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        out_dir(dir)?;
    }
    eda::output::replace(path, bytes)
        .map_err(|e| io_failure(&e, anyhow!("cannot write {}: {e}", path.display())))
}

/// The first error writing standard output, when there was one.
static STDOUT_ERROR: std::sync::OnceLock<String> = std::sync::OnceLock::new();

/// Write `args` to standard output and flush (the crate's `println!` and `print!`). The first
/// error is kept for [`stdout_error`] and later output is dropped: a full disk is an error
/// (exit 1), never a panic.
pub fn print_out(args: std::fmt::Arguments<'_>) {
    use std::io::Write as _;
    if STDOUT_ERROR.get().is_some() {
        return;
    }
    let mut out = std::io::stdout().lock();
    if let Err(e) = out.write_fmt(args).and_then(|()| out.flush()) {
        let _ = STDOUT_ERROR.set(e.to_string());
    }
}

/// The first error writing standard output, if any.
pub fn stdout_error() -> Option<&'static str> {
    STDOUT_ERROR.get().map(String::as_str)
}
