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
    /// eda's log of that run (any decimation; the fit compares at its times).
    #[arg(long = "log", required = true)]
    logs: Vec<PathBuf>,
    /// What to fit: `armature`, `viscous`, `coulomb` (per joint), `payload` (its mass),
    /// comma-separated.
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
    let mut ms = Vec::new();
    for (t, l) in a.tasks.iter().zip(&a.logs) {
        let spec = load(t, None)?;
        eda_task::check(&spec).map_err(task_error)?;
        let text = eda::io::read_text(l, eda::io::MAX_INPUT_BYTES)
            .map_err(|e| Failure::Input(anyhow!("{}: {e}", l.display())))?;
        let log = eda::log::Log::from_csv_str(&text, &l.display().to_string())
            .map_err(|e| Failure::Input(anyhow!(e)))?;
        ms.push(
            Measurement::from_log(spec, &log)
                .map_err(|e| Failure::Input(anyhow!("{}: {e}", l.display())))?,
        );
    }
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
    std::fs::write(&a.output, to_toml(&f, &ms[0].spec.environment.sim, n))
        .map_err(|e| Failure::Run(anyhow!("cannot write {}: {e}", a.output.display())))?;
    println!(
        "{} iterations; written to {}",
        f.iterations,
        a.output.display()
    );
    Ok(())
}
