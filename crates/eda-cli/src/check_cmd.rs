//! `eda check`: what a run of a task file would meet, before it runs: every static check,
//! stability for the back end asked about, and (unless `--static`) the whole run simulated,
//! its first fault or refusal named with the term that drove the arm there.

use std::path::PathBuf;

use anyhow::anyhow;
use eda::robot::Fault;
use eda_sim::{PreparedTask, TaskSpec};
use eda_task::{Backend, TaskOptions, TaskRun};

use crate::output::{load, stop_flag, task_error};
use crate::Failure;

/// The back end `eda check` checks for.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum CheckRobot {
    /// eda's simulator (`eda run`).
    #[default]
    Sim,
    /// A robot over FRI (`eda run --robot fri…`): every phase's loop with one period of delay.
    Fri,
    /// A Franka arm over FCI (`eda run --robot franka:…`): every phase's loop with one period
    /// of delay, and what FCI cannot run (not torque-actuated, not 7 joints, not 1 kHz)
    /// refused.
    Franka,
}

/// Arguments of `eda check`.
#[derive(clap::Args)]
pub struct CheckArgs {
    /// Task files (TOML).
    #[arg(required = true)]
    tasks: Vec<PathBuf>,
    /// Say what a run would do from this configuration (rad, comma-separated: where a real
    /// robot stands), beside the simulated start.
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
    start_q: Option<Vec<f64>>,
    /// The back end the run is for: its loop delay decides stability (`fri`, `franka`:
    /// unstable with a period of delay is refused, as `eda run --robot fri…` or
    /// `--robot franka:…` refuses it).
    #[arg(long, value_enum, default_value_t)]
    robot: CheckRobot,
    /// Only the checks that need no simulation of the whole task (the settle and the first
    /// phase's start are still simulated).
    #[arg(long = "static")]
    static_only: bool,
    /// A calibration file (`eda calibrate -o`) applied to every task's simulated arm, as
    /// `eda run --calibration` applies it.
    #[arg(long)]
    calibration: Option<PathBuf>,
}

/// `eda check`.
pub fn check(a: &CheckArgs) -> Result<(), Failure> {
    for f in &a.tasks {
        let mut spec = load(f, None)?;
        crate::output::calibrate_all(std::slice::from_mut(&mut spec), a.calibration.as_deref())?;
        let mut task = eda_sim::prepare(spec.clone()).map_err(task_error)?;
        if matches!(a.robot, CheckRobot::Fri | CheckRobot::Franka) {
            // prepared as a run over FRI or FCI prepares it: refused where its loop diverges
            // with a period of delay
            let robot = PreparedTask::with_cache(spec, Backend::NETWORK, task.cache().clone())
                .map_err(task_error)?;
            if a.robot == CheckRobot::Franka {
                eda_franka::task::refuse_unsupported(&robot)
                    .map_err(|e| Failure::Input(anyhow!("{}: {e}", f.display())))?;
            }
        }
        let approach = eda_sim::check_task(&mut task).map_err(task_error)?;
        let mut lines = Vec::new();
        if let Some(line) = stability_line(&task)? {
            lines.push(line);
        }
        lines.extend(calibration_warning(task.spec()));
        lines.extend(
            unmeasured_checks(task.spec())
                .into_iter()
                .map(|l| format!("warning: {l}")),
        );
        if let Some(plan) = approach {
            lines.push(format!("in simulation, from its start: {plan}"));
        }
        if let Some(q) = &a.start_q {
            lines.push(format!("from --start-q: {}", approach_from(&task, q)?));
        }
        let simulated = if a.static_only {
            Ok(None)
        } else {
            simulate(f, &task).map(Some)
        };
        let (spec, model) = (task.spec(), task.model());
        let time: f64 = spec.phases.iter().map(|p| p.duration_s).sum();
        println!(
            "{}: {} — '{}', {} phase(s), {:.1} s, robot '{}' with {} joints",
            f.display(),
            if simulated.is_ok() { "ok" } else { "REFUSED" },
            spec.name,
            spec.phases.len(),
            time,
            model.name,
            model.dof()
        );
        for line in lines
            .iter()
            .chain(simulated.as_ref().ok().and_then(|s| s.as_ref()))
        {
            println!("  {line}");
        }
        simulated?;
    }
    Ok(())
}

/// Run the whole task in eda's simulator as `eda run` would (nothing written): its checks'
/// verdicts, or the fault or refusal it meets with what drove the arm there (exit 1, as the
/// run's).
fn simulate(file: &std::path::Path, task: &PreparedTask) -> Result<String, Failure> {
    let options = TaskOptions {
        stop: Some(stop_flag()),
        ..TaskOptions::scaled(1.0)
    };
    let start = std::time::Instant::now();
    let run = eda_sim::run_task(task, &options).map_err(task_error)?;
    let spec = task.spec();
    let robot_s = run.log.rows() as f64 * spec.control_period_s;
    let Some((fault, t)) = run.fault else {
        let outcome = run.outcome(spec, start.elapsed().as_secs_f64());
        let passed = outcome.checks.iter().filter(|c| c.passed).count();
        let checks = match outcome.checks.len() {
            0 => String::new(),
            n => format!("; {passed} of {n} checks pass"),
        };
        return Ok(format!(
            "simulated: the run completes ({robot_s:.1} s of robot time in {:.2} s){checks}",
            start.elapsed().as_secs_f64()
        ));
    };
    let line = run.fault_line().unwrap_or_default();
    let why = format!(
        "{}: eda run would stop: {line}{}",
        file.display(),
        cause(spec, &run, t)
    );
    Err(if fault == Fault::Interrupted {
        Failure::Interrupted(anyhow!("{why}"))
    } else {
        Failure::Run(anyhow!("{why}"))
    })
}

/// Where the run was when it stopped at robot time `t`, and the terms that were moving then:
/// "; in phase 'reach' at 1.100 s of it, while … moved".
fn cause(spec: &TaskSpec, run: &TaskRun, t: f64) -> String {
    let Some((i, p)) = run
        .phases
        .iter()
        .enumerate()
        .rev()
        .find(|(_, p)| p.span_s.0 <= t + 1e-12)
    else {
        return "; before the first phase (the settle holds phase 0's first virtual pose from robot.home_q_rad)".into();
    };
    let tp = t - p.span_s.0;
    let moving = moving_terms(spec, i, tp);
    let terms = if moving.is_empty() {
        " (no term of its trajectories was moving then)".to_owned()
    } else {
        format!(", while {} moved", moving.join(", "))
    };
    format!("; in phase '{}' at {tp:.3} s of it{terms}", p.name)
}

/// The keys of phase `i`'s terms that move at phase time `t`.
fn moving_terms(spec: &TaskSpec, i: usize, t: f64) -> Vec<String> {
    let phase = &spec.phases[i];
    let during = |a: f64, b: f64| a <= t && t <= b;
    let mut keys = Vec::new();
    for (k, p) in phase.position.iter().enumerate() {
        for (j, term) in p.trajectory.iter().enumerate() {
            let on = term.moving_s().is_some_and(|(a, b)| during(a, b));
            if on {
                keys.push(format!("phases[{i}].position[{k}].trajectory[{j}]"));
            }
        }
    }
    for (k, o) in phase.orientation.iter().enumerate() {
        if let Some(turn) = &o.turn {
            if during(turn.start_s, turn.start_s + turn.duration_s) {
                keys.push(format!("phases[{i}].orientation[{k}].turn"));
            }
        }
    }
    for (k, ji) in phase.joint_impedance.iter().enumerate() {
        for (m, mv) in ji.moves.iter().enumerate() {
            if during(mv.start_s, mv.start_s + mv.duration_s) {
                keys.push(format!("phases[{i}].joint_impedance[{k}].moves[{m}]"));
            }
        }
    }
    keys
}

/// The element that sets each loop's limit and what its margin means, at the task's start
/// configuration, in eda's simulator and with one period of delay (a robot over FRI or FCI); `None`
/// when the check does not apply (position actuation).
pub fn stability_line(task: &PreparedTask) -> Result<Option<String>, Failure> {
    use eda_task::stability::{applies, describe};
    let spec = task.spec();
    if !applies(spec) {
        return Ok(None);
    }
    let q = task.start_guess();
    let period = spec.control_period_s;
    let sim = task.stability(q, 0).map_err(task_error)?;
    let fri = task.stability(q, 1).map_err(task_error)?;
    Ok(Some(format!(
        "{}
  {}",
        describe(&sim, period, 0),
        describe(&fri, period, 1)
    )))
}

/// What the task's calibration file's `[fit]` table says a run should know of it (written
/// with `--force` although worse, or not converged and accepted), as a warning line.
pub fn calibration_warning(spec: &eda_sim::TaskSpec) -> Option<String> {
    let caveat = spec.calibration_caveat.as_ref()?;
    let file = spec
        .robot
        .calibration
        .as_deref()
        .unwrap_or("the calibration file");
    Some(format!("warning: {}: {file}: {caveat}", spec.name))
}

/// The limiting element's margin for a run on a robot with `delay_periods` of delay, at the
/// task's start configuration (`None`: position actuation).
pub fn run_stability_line(
    task: &PreparedTask,
    delay_periods: usize,
) -> Result<Option<String>, Failure> {
    use eda_task::stability::{applies, describe};
    let spec = task.spec();
    if !applies(spec) {
        return Ok(None);
    }
    let phases = task
        .stability(task.start_guess(), delay_periods)
        .map_err(task_error)?;
    // the loop closes through the calibrated arm's rotors: say whose arm it is
    let arm = spec
        .robot
        .calibration
        .as_ref()
        .map(|c| format!(" (the simulated arm calibrated by {c})"))
        .unwrap_or_default();
    Ok(Some(format!(
        "{}: {}{arm}",
        spec.name,
        describe(&phases, spec.control_period_s, delay_periods)
    )))
}

/// The approach from q run in eda's simulator up to phase 0's first tick: whether it would
/// bring the arm within phase 0's bounds (a real arm's friction and payload may differ).
fn simulated_approach(task: &PreparedTask, q: &[f64]) -> String {
    let mut from_q = task.spec().clone();
    from_q.robot.initial_q_rad = Some(q.to_vec());
    let cache = task.cache().clone();
    let checked = PreparedTask::with_cache(from_q, task.backend(), cache)
        .and_then(|mut t| eda_sim::check_task(&mut t));
    match checked {
        Ok(_) => "in simulation it brings the arm within phase 0's bounds".into(),
        Err(e) => format!("in simulation it would be refused: {e}"),
    }
}

/// What phase 0's start needs from a robot standing at q: an approach, nothing, or a refusal.
fn approach_from(task: &PreparedTask, q: &[f64]) -> Result<String, Failure> {
    let (spec, model) = (task.spec(), task.model());
    eda_task::validate::within_limits(spec, model, "--start-q", q).map_err(task_error)?;
    let mut cache = task.cache().clone();
    let mut c =
        eda_task::build::phase_controller(spec, model, 0, q, &mut cache).map_err(task_error)?;
    Ok(
        match eda_task::runner::plan_approach(spec, &mut c, q).map_err(task_error)? {
            Some(plan) => format!("{plan}; {}", simulated_approach(task, q)),
            None => {
                let p = &spec.phases[0];
                match c.check_continuity(
                    0.0,
                    q,
                    p.max_start_jump_m,
                    p.max_start_angle_rad,
                    p.max_start_joint_rad,
                ) {
                    Ok(()) => "phase 0 starts there: no approach".into(),
                    Err(e) if p.bridge_s.is_some() => {
                        format!("phase 0 bridges the gap over bridge_s ({e})")
                    }
                    Err(e) => format!("refused (robot.approach = \"refuse\"): {e}"),
                }
            }
        },
    )
}

/// The task's checks on a metric their phase will not report in simulation, each in a line
/// naming what the metric needs (such a check fails as "not measured").
pub fn unmeasured_checks(spec: &eda_sim::TaskSpec) -> Vec<String> {
    let mut lines = Vec::new();
    for (k, c) in spec.checks.iter().enumerate() {
        let Some(i) = spec.phases.iter().position(|p| p.name == c.phase) else {
            continue;
        };
        let Some(named) = eda_task::metrics::lookup(&c.metric) else {
            continue;
        };
        if !named.metric.needs.met_by(spec, i, true) {
            lines.push(format!(
                "checks[{k}] ('{}'): phase '{}' reports no {} (it needs {}), so the check fails as not measured",
                c.claim,
                c.phase,
                c.metric,
                named.metric.needs.text()
            ));
        }
    }
    lines
}
