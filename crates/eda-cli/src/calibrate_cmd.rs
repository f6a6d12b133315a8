//! `eda calibrate`: fit the simulated arm to logs of a real one.

use std::path::PathBuf;

use anyhow::anyhow;
use eda_calibrate::report::LogPage;
use eda_calibrate::{fit, to_toml, FitOptions, Measurement, Param, Weights};

use crate::output::{load, task_error};
use crate::Failure;

/// Arguments of `eda calibrate`.
#[derive(clap::Args)]
pub struct CalibrateArgs {
    /// A task file the arm ran (once per --log, in the same order).
    #[arg(long = "task", required = true)]
    tasks: Vec<PathBuf>,
    /// The log of that run: eda's own log CSV, or another controller's CSV with the header
    /// `t,q1,…,qn` (t in s from the task's start, q in rad; any spacing), optionally followed
    /// by `tau1,…,taun` (commanded torques, N·m, without gravity) and `x0_x,x0_y,x0_z` (the
    /// first position element's virtual position, m: checked against the task's).
    #[arg(long = "log", required = true)]
    logs: Vec<PathBuf>,
    /// A held-out run, `TASK.toml=LOG.csv`, not fitted: its error is reported before and after.
    #[arg(long = "validate", value_parser = parse_pair)]
    validate: Vec<(PathBuf, PathBuf)>,
    /// What to fit, comma-separated: `armature`, `viscous`, `coulomb`, `stribeck` (per
    /// joint), `armature_all`, `viscous_all`, `coulomb_all` (one value for every joint),
    /// `payload` (its mass), `payload_com` (its centre of mass), `lag` (the torque loop's time
    /// constant), `delay` (the torque command's pure delay); or `auto`: the groups that
    /// cross-validation keeps (docs/calibration.md).
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "armature,viscous,payload"
    )]
    params: Vec<String>,
    /// Cross-validate first: K folds of the logs (log i in fold i mod K), each fitted on the
    /// others and judged on its own by the tool's error; a fold made worse than the model's
    /// values stops the command (nothing written) unless --force. With `--params auto`, the
    /// groups are chosen by the same judge (default K: the logs, at most 5).
    #[arg(long, value_parser = clap::value_parser!(u64).range(2..=20))]
    folds: Option<u64>,
    /// Levenberg–Marquardt iterations at most (1 to 200).
    #[arg(long, default_value_t = 30, value_parser = clap::value_parser!(u64).range(1..=200))]
    iterations: u64,
    /// Wall-clock seconds the fit may take at most (checked between iterations; a fit that
    /// stops on it is marked so in the file).
    #[arg(long, default_value_t = 600.0, value_parser = positive_seconds)]
    time_limit: f64,
    /// What is compared and the size of each that counts as one: `position=M` (the controlled
    /// frames' positions, default 0.001), `orientation=RAD` (their orientations, 0.01),
    /// `joint=RAD` (the controlled joints, 0.01), `joints=all` (every joint in every phase, the
    /// null space included; default `controlled`).
    #[arg(long, value_delimiter = ',')]
    weights: Vec<String>,
    /// The prior toward the task's values: each parameter's documented width
    /// (docs/calibration.md) times this.
    #[arg(long, default_value_t = 1.0, value_parser = positive_width)]
    prior_width: f64,
    /// No prior: a plain least-squares fit.
    #[arg(long, conflicts_with = "prior_width")]
    no_prior: bool,
    /// Write the file even when the fitted arm faults on a log the model's values replay, or
    /// makes a held-out log's tool error worse (refused otherwise, exit 1).
    #[arg(long)]
    force: bool,
    /// Write the fitted `[environment.sim]` values here (TOML, uncertainties as comments).
    #[arg(short, long)]
    output: PathBuf,
    /// The HTML report (per log: the tool's path and the errors over time, measured,
    /// simulated and fitted); default: the output's name with `.html`.
    #[arg(long)]
    report: Option<PathBuf>,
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
    let mut ms = a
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
    let report = checked_outputs(a, ms.iter().chain(&held_out))?;
    let options = FitOptions {
        max_iterations: a.iterations as usize,
        time_limit_s: a.time_limit,
        weights: Weights::parse(&a.weights)
            .map_err(|e| Failure::Input(anyhow!("--weights: {e}")))?,
        prior_width: (!a.no_prior).then_some(a.prior_width),
        progress: None,
    };
    let (n, params) = judged_params(a, &ms, &options)?;
    // a signal stops the replays; the fit keeps its best values so far, marked as interrupted
    for m in &mut ms {
        m.stop = Some(crate::output::stop_flag());
    }
    println!(
        "fitting {} parameters to {} log(s), at most {} iterations or {} s; compared: {}; {}…",
        params.len(),
        ms.len(),
        a.iterations,
        a.time_limit,
        options.weights.describe(),
        match options.prior_width {
            Some(k) => format!("a prior of {k} × each parameter's documented width"),
            None => "no prior".into(),
        }
    );
    let bar = iteration_bar(options.max_iterations);
    let told = bar.clone();
    let options = FitOptions {
        progress: Some(eda_calibrate::OnProgress(std::sync::Arc::new(move |p| {
            told.set_position(p.iteration as u64);
            told.set_message(format!("cost {:.4e}", p.cost));
        }))),
        ..options
    };
    let f = fit(&ms, &params, &options).map_err(|e| Failure::Run(anyhow!(e)));
    bar.finish_and_clear();
    let f = f?;
    if f.ended == eda_calibrate::FitEnd::Interrupted {
        let fitted = to_toml(&f, &ms[0].spec.environment.sim, n, None);
        crate::output::write_file(&a.output, fitted.as_bytes())?;
        return Err(Failure::Interrupted(anyhow!(
            "stopped by {} after {} iterations: the best values so far are written to {}, marked as not converged ([fit] ended = \"interrupted\"; eda refuses the file unless you set accept = true there); no report",
            crate::signals::name(),
            f.iterations,
            a.output.display()
        )));
    }
    print_fit(a, &f, &held_out);
    let named = ms.iter().zip(&a.logs).map(|(m, l)| (m, l, false)).chain(
        held_out
            .iter()
            .zip(a.validate.iter().map(|(_, l)| l))
            .map(|(m, l)| (m, l, true)),
    );
    let mut replays = Vec::new();
    for (m, l, held) in named {
        let run = |p: &[Param], x: &[f64]| m.replay(p, x).map_err(|e| Failure::Run(anyhow!(e)));
        let (before, after) = (run(&[], &[])?, run(&f.params, &f.values)?);
        let name = if held {
            format!("{} (held out)", l.display())
        } else {
            l.display().to_string()
        };
        println!("{}", tool_line(&name, &before, &after));
        replays.push((l.display().to_string(), held, before, after));
    }
    let worse = worse_logs(&replays);
    let pages: Vec<LogPage> = replays
        .iter()
        .map(|(name, held, before, after)| LogPage {
            name: name.clone(),
            held_out: *held,
            before,
            after,
        })
        .collect();
    let mut names: Vec<&str> = ms
        .iter()
        .chain(&held_out)
        .map(|m| m.spec.name.as_str())
        .collect();
    names.dedup();
    let title = names.join(", ");
    let page = eda_calibrate::report::page(&title, &f, &pages);
    crate::output::write_file(&report, page.as_bytes())?;
    println!("report: {}", report.display());
    write_fitted(a, &f, &ms[0].spec.environment.sim, n, &worse)
}

/// The report's path, once neither output is an input (a task, its files, a log) nor the
/// other output: checked before the fit, which can take minutes.
fn checked_outputs<'m>(
    a: &CalibrateArgs,
    measurements: impl Iterator<Item = &'m Measurement>,
) -> Result<PathBuf, Failure> {
    let report = a
        .report
        .clone()
        .unwrap_or_else(|| a.output.with_extension("html"));
    let mut inputs =
        eda::output::Inputs::of(a.logs.iter().chain(a.validate.iter().map(|(_, l)| l)));
    for m in measurements {
        inputs.extend(&m.spec.inputs());
    }
    let outputs = [("-o", a.output.as_path()), ("--report", report.as_path())];
    for (flag, out) in outputs {
        crate::output::not_an_input(&inputs, flag, out)?;
    }
    eda::output::distinct_outputs(&outputs).map_err(|e| Failure::Input(e.into()))?;
    Ok(report)
}

/// The parameters to fit: `--params` (cross-validated first with `--folds`), or the groups
/// `--params auto` keeps; a fold made worse stops here unless `--force`.
fn judged_params(
    a: &CalibrateArgs,
    ms: &[Measurement],
    options: &FitOptions,
) -> Result<(usize, Vec<Param>), Failure> {
    let auto = a.params.iter().any(|p| p.trim() == "auto");
    if auto && a.params.len() > 1 {
        return Err(Failure::Input(anyhow!(
            "--params: `auto` chooses the groups; give it alone"
        )));
    }
    if !auto && a.folds.is_none() {
        return fitted_params(a, ms);
    }
    let k = a.folds.map_or(ms.len().min(5), |k| k as usize);
    if ms.len() < 2 || k > ms.len() {
        return Err(Failure::Input(anyhow!(
            "{k} folds of {} logs: cross-validation holds a log out per fold (give at least 2 logs, and --folds at most their number)",
            ms.len()
        )));
    }
    let n = ms[0].n;
    let (params, folds) = if auto {
        println!(
            "choosing the groups by {k}-fold cross-validation (in the order {})…",
            eda_calibrate::AUTO_ORDER.join(", ")
        );
        let choice = eda_calibrate::choose_groups(ms, n, options, k)
            .map_err(|e| Failure::Run(anyhow!(e)))?;
        for t in &choice.trials {
            println!(
                "  tried {}: held-out tool RMS {:.3} mm{}{}",
                t.groups.join(", "),
                t.mean_after * 1e3,
                if t.worse { ", a fold WORSE" } else { "" },
                if t.kept { ": kept" } else { "" }
            );
        }
        let (groups, folds) = (choice.kept, choice.folds);
        if groups.is_empty() {
            print_folds(a, &folds);
            return Err(Failure::Run(anyhow!(
                "no group made the held-out logs better without making one worse: the model's values stand, nothing written"
            )));
        }
        println!("kept: {}", groups.join(", "));
        let params = Param::groups(&groups, n);
        (params, folds)
    } else {
        let (_, params) = fitted_params(a, ms)?;
        println!("{k}-fold cross-validation of {} parameters…", params.len());
        let folds = eda_calibrate::cross_validate(ms, &params, options, k)
            .map_err(|e| Failure::Run(anyhow!(e)))?;
        (params, folds)
    };
    print_folds(a, &folds);
    if folds.iter().any(eda_calibrate::Fold::worse) && !a.force {
        return Err(Failure::Run(anyhow!(
            "not written: a held-out log is worse than with the model's values (marked WORSE above); fit other --params, or give --force"
        )));
    }
    Ok((n, params))
}

/// Each fold's held-out logs: the tool's error with the model's values and fitted on the
/// others.
fn print_folds(a: &CalibrateArgs, folds: &[eda_calibrate::Fold]) {
    for (k, f) in folds.iter().enumerate() {
        for ((&i, b), af) in f.held_out.iter().zip(&f.before).zip(&f.after) {
            println!(
                "  fold {}: held out {}: tool RMS {:.3} mm with the model's values, {:.3} mm fitted on the others{}",
                k + 1,
                a.logs[i].display(),
                b * 1e3,
                af * 1e3,
                if af <= b { "" } else { "  WORSE" }
            );
        }
    }
}

/// The logs' joint count and the parameters `--params` names for it.
fn fitted_params(a: &CalibrateArgs, ms: &[Measurement]) -> Result<(usize, Vec<Param>), Failure> {
    let n = ms[0].n;
    if let Some(m) = ms.iter().find(|m| m.n != n) {
        return Err(Failure::Input(anyhow!(
            "the logs have {} and {n} joints",
            m.n
        )));
    }
    let mut params = Vec::new();
    Param::once_each(&a.params).map_err(|e| Failure::Input(anyhow!("--params: {e}")))?;
    for g in &a.params {
        params.extend(
            Param::group(g.trim(), n).map_err(|e| Failure::Input(anyhow!("--params: {e}")))?,
        );
    }
    Ok((n, params))
}

/// The fit's figures: each log's joint error before and after, each value, the held-out logs.
fn print_fit(a: &CalibrateArgs, f: &eda_calibrate::Fit, held_out: &[Measurement]) {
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
            eda_calibrate::notes(f, k)
        );
    }
    println!(
        "  the logs supported {} of {} parameters",
        f.supported(),
        f.params.len()
    );
    let rms = |r: Vec<f64>| (r.iter().map(|x| x * x).sum::<f64>() / r.len() as f64).sqrt();
    for ((_, l), m) in a.validate.iter().zip(held_out) {
        println!(
            "{} (held out): RMS joint error {:.3e} rad with the model's values, {:.3e} rad fitted",
            l.display(),
            rms(m.residuals(&[], &[])),
            rms(m.residuals(&f.params, &f.values))
        );
    }
}

/// The calibration file, refused when the fit made a log worse unless `--force`, and how the
/// fit ended.
fn write_fitted(
    a: &CalibrateArgs,
    f: &eda_calibrate::Fit,
    sim: &eda_sim::SimSpec,
    n: usize,
    worse: &[String],
) -> Result<(), Failure> {
    if !worse.is_empty() && !a.force {
        return Err(Failure::Run(anyhow!(
            "not written: the fitted values are worse than the model's on {} (the report shows it); fit other --params, or give --force to write them anyway",
            worse.join("; ")
        )));
    }
    let forced = (!worse.is_empty()).then(|| worse.join("; "));
    let mut fitted = to_toml(f, sim, n, forced.as_deref());
    if !worse.is_empty() {
        fitted = format!(
            "# WRITTEN WITH --force: worse than the model's values on {}\n{fitted}",
            worse.join("; ")
        );
        println!("written anyway (--force): worse on {}", worse.join("; "));
    }
    crate::output::write_file(&a.output, fitted.as_bytes())?;
    let ended = match f.ended {
        eda_calibrate::FitEnd::Converged => "converged".to_owned(),
        eda_calibrate::FitEnd::TimeLimit => format!(
            "NOT converged (the time limit): the file is marked so ([fit] ended = \"time_limit\"), and eda refuses it unless you set accept = true there; raise --time-limit (now {} s)",
            a.time_limit
        ),
        _ => format!(
            "NOT converged (the iteration limit): the file is marked so ([fit] ended = \"iteration_limit\"), and eda refuses it unless you set accept = true there; raise --iterations (now {})",
            a.iterations
        ),
    };
    println!(
        "{} iterations, {ended}; written to {}",
        f.iterations,
        a.output.display()
    );
    Ok(())
}

/// The logs the fitted values make worse than the model's: a fitted replay that faults where
/// the model's did not, or a held-out log whose tool error grows.
fn worse_logs(
    replays: &[(String, bool, eda_calibrate::Replay, eda_calibrate::Replay)],
) -> Vec<String> {
    replays
        .iter()
        .filter_map(|(name, held, before, after)| {
            if after.fault.is_some() && before.fault.is_none() {
                Some(format!("{name} (the fitted arm faults)"))
            } else if *held && after.error_rms() > before.error_rms() {
                Some(format!(
                    "{name} (held out: {:.2} → {:.2} mm)",
                    before.error_rms() * 1e3,
                    after.error_rms() * 1e3
                ))
            } else {
                None
            }
        })
        .collect()
}

/// A log's tool error line: RMS and max before and after, as a share of the arm's measured
/// tracking error where the task has a virtual tool position, and the torque difference where
/// the log has torques.
fn tool_line(name: &str, before: &eda_calibrate::Replay, after: &eda_calibrate::Replay) -> String {
    // a replay that faulted has no error to quote: its fault is the figure
    let error = |r: &eda_calibrate::Replay| match &r.fault {
        Some(f) => format!("the simulated arm faulted ({f})"),
        None => format!(
            "RMS {:.2} mm (max {:.2})",
            r.error_rms() * 1e3,
            r.error_max() * 1e3
        ),
    };
    let mut s = format!(
        "{name}: tool position error {} with the model's values, {} fitted",
        error(before),
        error(after)
    );
    let tracking = eda_calibrate::report::tracked(before, after).tracking_rms();
    if tracking.is_finite() && before.fault.is_none() && after.fault.is_none() {
        s.push_str(&format!(
            "; the arm's measured tracking error RMS {:.2} mm: {:.1} % → {:.1} %",
            tracking * 1e3,
            100.0 * before.error_rms() / tracking,
            100.0 * after.error_rms() / tracking
        ));
    }
    if let (Some(b), Some(a)) = (before.torque_rms_nm, after.torque_rms_nm) {
        s.push_str(&format!(
            "; commanded torque vs the log RMS {b:.3} → {a:.3} N·m"
        ));
    }
    s
}

/// A bar over the fit's iterations on a terminal (hidden otherwise): its ETA assumes every
/// iteration runs, so it is the most the fit can take; most converge sooner.
fn iteration_bar(max_iterations: usize) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new(max_iterations as u64);
    if std::io::IsTerminal::is_terminal(&std::io::stderr()) {
        if let Ok(style) = indicatif::ProgressStyle::with_template(
            "{bar:30} {pos}/{len} iterations, {msg}, {elapsed} (at most {eta} more)",
        ) {
            bar.set_style(style);
        }
    } else {
        bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    bar
}

fn positive_seconds(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 && v <= 86_400.0 => Ok(v),
        _ => Err(format!("'{s}': seconds above 0 and at most a day (86400)")),
    }
}

fn positive_width(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 && v <= 1e3 => Ok(v),
        _ => Err(format!("'{s}': a factor above 0 and at most 1000")),
    }
}

fn parse_pair(s: &str) -> Result<(PathBuf, PathBuf), String> {
    let (t, l) = s.split_once('=').ok_or("give TASK.toml=LOG.csv")?;
    Ok((PathBuf::from(t), PathBuf::from(l)))
}

/// A task file and its log (eda's own, or `t,q1,…,qn`).
fn measurement(task: &std::path::Path, log: &std::path::Path) -> Result<Measurement, Failure> {
    let spec = load(task, None)?;
    let dof = eda_sim::prepare(spec.clone())
        .map_err(task_error)?
        .model()
        .dof();
    let shown = log.display().to_string();
    let text = eda::io::read_log(log).map_err(|e| Failure::Input(anyhow!("{shown}: {e}")))?;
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
    m.check_virtual()
        .and_then(|()| m.check_clock())
        .map_err(|e| Failure::Input(anyhow!("{shown}: {e} ({})", task.display())))?;
    Ok(m)
}
