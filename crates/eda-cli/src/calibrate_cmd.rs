//! `eda calibrate`: fit the simulated arm to logs of a real one.

use std::path::PathBuf;

use anyhow::anyhow;
use eda_calibrate::{fit, to_toml, Measurement, Param};

use crate::output::{load, task_error};
use crate::Failure;

/// Arguments of `eda calibrate`.
#[derive(clap::Args)]
pub struct CalibrateArgs {
    /// A task file the arm ran (once per --log, in the same order).
    #[arg(long = "task", required = true)]
    tasks: Vec<PathBuf>,
    /// The log of that run: eda's own log CSV, or another controller's CSV with the header
    /// `t,q1,…,qn` (t in s from the task's start, q in rad; any spacing).
    #[arg(long = "log", required = true)]
    logs: Vec<PathBuf>,
    /// A held-out run, `TASK.toml=LOG.csv`, not fitted: its error is reported before and after.
    #[arg(long = "validate", value_parser = parse_pair)]
    validate: Vec<(PathBuf, PathBuf)>,
    /// What to fit: `armature`, `viscous`, `coulomb` (per joint), `payload` (its mass), `lag`
    /// (the torque loop's time constant), comma-separated.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "armature,viscous,payload"
    )]
    params: Vec<String>,
    /// Levenberg–Marquardt iterations at most (1 to 200).
    #[arg(long, default_value_t = 30, value_parser = clap::value_parser!(u64).range(1..=200))]
    iterations: u64,
    /// Write the fitted `[environment.sim]` values here (TOML, uncertainties as comments).
    #[arg(short, long)]
    output: PathBuf,
}

/// `eda calibrate`.
pub fn calibrate(a: &CalibrateArgs) -> Result<(), Failure> {
    if a.tasks.len() != a.logs.len() {
        return Err(Failure::Input(anyhow!(
            "{} --task and {} --log: give one task file per log",
            a.tasks.len(),
            a.logs.len()
        )));
    }
    let ms = a
        .tasks
        .iter()
        .zip(&a.logs)
        .map(|(t, l)| measurement(t, l))
        .collect::<Result<Vec<_>, _>>()?;
    let held_out = a
        .validate
        .iter()
        .map(|(t, l)| measurement(t, l))
        .collect::<Result<Vec<_>, _>>()?;
    let n = ms[0].n;
    if let Some(m) = ms.iter().find(|m| m.n != n) {
        return Err(Failure::Input(anyhow!(
            "the logs have {} and {n} joints",
            m.n
        )));
    }
    let mut params = Vec::new();
    for g in &a.params {
        params.extend(
            Param::group(g.trim(), n).map_err(|e| Failure::Input(anyhow!("--params: {e}")))?,
        );
    }
    let f = fit(&ms, &params, a.iterations as usize).map_err(|e| Failure::Run(anyhow!(e)))?;
    for (k, l) in a.logs.iter().enumerate() {
        println!(
            "{}: RMS joint error {:.3e} rad with the model's values, {:.3e} rad fitted",
            l.display(),
            f.rms_before[k],
            f.rms_after[k]
        );
    }
    for (k, p) in f.params.iter().enumerate() {
        println!(
            "  {:28} {:10.5} ± {:.2e}{}",
            p.name(),
            f.values[k],
            f.std[k],
            if f.excited[k] {
                ""
            } else {
                "   not excited by these logs"
            }
        );
    }
    for ((_, l), m) in a.validate.iter().zip(&held_out) {
        let rms = |r: Vec<f64>| (r.iter().map(|x| x * x).sum::<f64>() / r.len() as f64).sqrt();
        println!(
            "{} (held out): RMS joint error {:.3e} rad with the model's values, {:.3e} rad fitted",
            l.display(),
            rms(m.residuals(&[], &[])),
            rms(m.residuals(&f.params, &f.values))
        );
    }
    for (m, l) in ms
        .iter()
        .zip(&a.logs)
        .chain(held_out.iter().zip(a.validate.iter().map(|(_, l)| l)))
    {
        let before = m
            .tool_error(&[], &[])
            .map_err(|e| Failure::Run(anyhow!(e)))?;
        let after = m
            .tool_error(&f.params, &f.values)
            .map_err(|e| Failure::Run(anyhow!(e)))?;
        println!(
            "{}: tool position error RMS {:.2} mm (max {:.2}) with the model's values, {:.2} mm (max {:.2}) fitted",
            l.display(),
            before.0 * 1e3,
            before.1 * 1e3,
            after.0 * 1e3,
            after.1 * 1e3
        );
    }
    std::fs::write(&a.output, to_toml(&f, &ms[0].spec.environment.sim, n))
        .map_err(|e| Failure::Run(anyhow!("cannot write {}: {e}", a.output.display())))?;
    println!(
        "{} iterations; written to {}",
        f.iterations,
        a.output.display()
    );
    Ok(())
}

fn parse_pair(s: &str) -> Result<(PathBuf, PathBuf), String> {
    let (t, l) = s.split_once('=').ok_or("give TASK.toml=LOG.csv")?;
    Ok((PathBuf::from(t), PathBuf::from(l)))
}

/// A task file and its log (eda's own, or `t,q1,…,qn`).
fn measurement(task: &std::path::Path, log: &std::path::Path) -> Result<Measurement, Failure> {
    let spec = load(task, None)?;
    let dof = eda_task::check(&spec).map_err(task_error)?.dof();
    let shown = log.display().to_string();
    let text = eda::io::read_text(log, eda::io::MAX_INPUT_BYTES)
        .map_err(|e| Failure::Input(anyhow!("{shown}: {e}")))?;
    let m = if text.starts_with("t_s,") {
        let log =
            eda::log::Log::from_csv_str(&text, &shown).map_err(|e| Failure::Input(anyhow!(e)))?;
        Measurement::from_log(spec, &log).map_err(|e| Failure::Input(anyhow!("{shown}: {e}")))?
    } else {
        // its messages name the file and line
        Measurement::from_external_csv(spec, &text, &shown)
            .map_err(|e| Failure::Input(anyhow!(e)))?
    };
    if m.n != dof {
        return Err(Failure::Input(anyhow!(
            "{shown}: {} joint columns, but {} has {dof} joints",
            m.n,
            task.display()
        )));
    }
    Ok(m)
}
