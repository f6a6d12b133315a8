//! `eda check`: validate task files without running them.

use std::path::PathBuf;

use eda_task::PreparedTask;

use crate::output::{load, task_error};
use crate::Failure;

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
}

/// `eda check`.
pub fn check(a: &CheckArgs) -> Result<(), Failure> {
    for f in &a.tasks {
        let mut task = eda_sim::prepare(load(f, None)?).map_err(task_error)?;
        let approach = eda_sim::check_task(&mut task).map_err(task_error)?;
        let (spec, model) = (task.spec(), task.model());
        let time: f64 = spec.phases.iter().map(|p| p.duration_s).sum();
        let stability = stability_line(&task)?;
        println!(
            "{}: ok — '{}', {} phase(s), {:.1} s, robot '{}' with {} joints",
            f.display(),
            spec.name,
            spec.phases.len(),
            time,
            model.name,
            model.dof()
        );
        if let Some(line) = stability {
            println!("  {line}");
        }
        for line in unmeasured_checks(spec) {
            println!("  warning: {line}");
        }
        if let Some(plan) = approach {
            println!("  in simulation, from its start: {plan}");
        }
        if let Some(q) = &a.start_q {
            println!("  from --start-q: {}", approach_from(&task, q)?);
        }
    }
    Ok(())
}

/// The worst stability margin of the task's phases at their start configuration, in eda's
/// simulator and with one period of delay (a robot over FRI); `None` when the check does not
/// apply (position actuation).
pub fn stability_line(task: &PreparedTask) -> Result<Option<String>, Failure> {
    use eda_task::stability::{applies, describe, report};
    let spec = task.spec();
    if !applies(spec) {
        return Ok(None);
    }
    let q = task.start_guess();
    let sim = report(task, q, 0).map_err(task_error)?;
    let fri = report(task, q, 1).map_err(task_error)?;
    Ok(Some(format!(
        "stability at {} ms: {} in simulation; {} with one period of delay (over FRI)",
        spec.control_period_s * 1e3,
        describe(&sim),
        describe(&fri)
    )))
}

/// "stability at … ms: …" for a run on a robot with `delay_periods` of delay, at the task's
/// start configuration (`None`: position actuation).
pub fn run_stability_line(
    task: &PreparedTask,
    delay_periods: usize,
) -> Result<Option<String>, Failure> {
    use eda_task::stability::{applies, describe, report};
    let spec = task.spec();
    if !applies(spec) {
        return Ok(None);
    }
    let phases = report(task, task.start_guess(), delay_periods).map_err(task_error)?;
    Ok(Some(format!(
        "{}: stability at {} ms with {delay_periods} period(s) of delay: {}",
        spec.name,
        spec.control_period_s * 1e3,
        describe(&phases)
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
pub fn unmeasured_checks(spec: &eda_task::TaskSpec) -> Vec<String> {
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
