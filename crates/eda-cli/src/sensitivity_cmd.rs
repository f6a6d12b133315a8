//! `eda sensitivity`: which of the simulated arm's parameters move a task's predictions.

use std::path::PathBuf;

use anyhow::anyhow;
use eda_calibrate::study::{sensitivity as study, Factor};
use eda_calibrate::Param;

use crate::output::{load, task_error};
use crate::Failure;

/// Arguments of `eda sensitivity`.
#[derive(clap::Args)]
pub struct SensitivityArgs {
    /// The task file (its first phase's tracking error is studied).
    task: PathBuf,
    /// The parameter groups, comma-separated (those of `eda calibrate --params`).
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "armature,viscous,coulomb,stribeck,payload,payload_com,lag,delay"
    )]
    params: Vec<String>,
    /// A group's nominal value instead of the task's, `GROUP=X` (every entry of the group);
    /// without it each entry varies about its own value in the task, and a group at 0 there
    /// (a payload, a lag) is not studied.
    #[arg(long = "set", value_parser = parse_set)]
    set: Vec<(String, f64)>,
    /// The relative step about each nominal value (0 < step < 1).
    #[arg(long, default_value_t = 0.25)]
    step: f64,
}

fn parse_set(s: &str) -> Result<(String, f64), String> {
    let (g, x) = s.split_once('=').ok_or("give GROUP=X, e.g. payload=1.0")?;
    let x: f64 = x
        .trim()
        .parse()
        .map_err(|_| format!("{s}: `{x}` is not a number"))?;
    if !x.is_finite() {
        return Err(format!("{s}: the value must be finite"));
    }
    Ok((g.trim().to_owned(), x))
}

/// `eda sensitivity`.
pub fn sensitivity(a: &SensitivityArgs) -> Result<(), Failure> {
    if !(a.step > 0.0 && a.step < 1.0) {
        return Err(Failure::Input(anyhow!(
            "--step {} must lie between 0 and 1",
            a.step
        )));
    }
    let spec = load(&a.task, None)?;
    let n = eda_sim::prepare(spec.clone())
        .map_err(task_error)?
        .model()
        .dof();
    let bad = |e: String| Failure::Input(anyhow!(e));
    // the study is of the first phase's tracking error, which a position element defines
    let first = &spec.phases[0];
    if first.position.is_empty() {
        return Err(bad(format!(
            "{}: phase '{}' has no position element, so no tracking error to study (a joint-space phase): eda sensitivity studies the first phase's task-space tracking",
            a.task.display(),
            first.name
        )));
    }
    for (g, _) in &a.set {
        if !a.params.iter().any(|p| p.trim() == g) {
            return Err(bad(format!("--set {g}: not among --params")));
        }
    }
    let mut factors = Vec::new();
    Param::once_each(&a.params).map_err(|e| bad(format!("--params: {e}")))?;
    for g in &a.params {
        let g = g.trim();
        let params = Param::group(g, n).map_err(|e| bad(format!("--params: {e}")))?;
        let given = a.set.iter().rev().find(|(k, _)| k == g).map(|(_, x)| *x);
        // each entry about its own value in the task, unless --set gives one for all
        let nominal: Vec<f64> = params
            .iter()
            .map(|p| given.unwrap_or_else(|| p.get(&spec.environment.sim)))
            .collect();
        if nominal.iter().all(|x| *x == 0.0) {
            println!("{g}: 0 in this task, not studied (give --set {g}=X)");
            continue;
        }
        for (p, x) in params.iter().zip(&nominal) {
            let (lo, hi) = p.bounds();
            let (down, up) = (x * (1.0 - a.step), x * (1.0 + a.step));
            if down.min(up) < lo || down.max(up) > hi {
                return Err(bad(format!(
                    "{g}: {x} ± {} % leaves {}'s range [{lo}, {hi}]",
                    100.0 * a.step,
                    p.name()
                )));
            }
        }
        let shown = if nominal.iter().all(|x| *x == nominal[0]) {
            format!("{g} ({})", nominal[0])
        } else {
            format!("{g} (per entry)")
        };
        factors.push(Factor {
            name: shown,
            params,
            nominal,
        });
    }
    let effects = study(&spec, n, &factors, a.step).map_err(|e| Failure::Run(anyhow!(e)))?;
    let Some(first) = effects.first() else {
        println!("nothing to study");
        return Ok(());
    };
    let e0 = first.tracking_nominal_m;
    if !(e0.is_finite() && e0 > 0.0) {
        return Err(Failure::Run(anyhow!(
            "{}: the nominal run's tracking error is {e0} m, not a positive number to compare with (did the run fault?)",
            a.task.display()
        )));
    }
    println!(
        "{}: predicted tracking error {:.3} mm (RMS, phase {}) with every group nominal; at −{s} % / +{s} %:",
        spec.name,
        e0 * 1e3,
        spec.phases[0].name,
        s = 100.0 * a.step
    );
    println!(
        "  {:40} {:>22} {:>26}",
        "group (nominal)", "tracking error change", "path moves (of tracking)"
    );
    for e in &effects {
        println!(
            "  {:40} {:>+9.2} % / {:>+7.2} % {:>14.2} % / {:>6.2} %",
            e.factor,
            100.0 * e.change[0],
            100.0 * e.change[1],
            100.0 * e.shift_m[0] / e0,
            100.0 * e.shift_m[1] / e0
        );
    }
    Ok(())
}
