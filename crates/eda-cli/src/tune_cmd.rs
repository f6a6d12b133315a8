//! `eda tune`: choose impedances by sweeping task-file keys in simulation.

use std::path::PathBuf;

use anyhow::anyhow;
use eda_tune::{search, Constraint, Method, Objective, Problem, Shard, Tuned, Vary};

use crate::output::{load, task_error};
use crate::Failure;

/// How candidates are chosen.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum MethodArg {
    /// ⌊budget^(1/keys)⌋ points per key, every combination.
    Grid,
    /// `budget` seeded random points.
    Random,
    /// CMA-ES (one objective; constraints rank infeasible candidates last), generation by
    /// generation in parallel, about `budget` evaluations.
    Cmaes,
}

/// Arguments of `eda tune`.
#[derive(clap::Args)]
pub struct TuneArgs {
    /// The task file to tune (not with --merge).
    #[arg(required_unless_present = "merge")]
    task: Option<PathBuf>,
    /// A key to vary: `KEY=LO..HI` or `KEY=LO..HI:log`, KEY a task-file path such as
    /// `phases[draw].position[0].stiffness` (a gain's entry: `…stiffness[2]`, when the file
    /// gives the gain as a list).
    #[arg(long = "vary", value_parser = parse_vary)]
    vary: Vec<Vary>,
    /// The lowest value of one key meeting every constraint (instead of --vary and
    /// --objective): `KEY=LO..HI[:log]`; feasibility must rise with the value.
    #[arg(long, value_parser = parse_vary, conflicts_with_all = ["vary", "objective", "shard", "method", "seed"])]
    lowest: Option<Vary>,
    /// An objective, minimised: `PHASE.METRIC` (as in metrics.json), `max:PHASE.METRIC`, or
    /// `stability_margin`; several give a Pareto front.
    #[arg(long = "objective", value_parser = parse_objective)]
    objective: Vec<Objective>,
    /// A bound every kept candidate meets: `PHASE.METRIC<=X`, `PHASE.METRIC>=X` or
    /// `PHASE.METRIC=LO..HI`.
    #[arg(long = "constraint", value_parser = parse_constraint)]
    constraint: Vec<Constraint>,
    /// How candidates are chosen (not with --lowest, which bisects).
    #[arg(long, value_enum)]
    method: Option<MethodArg>,
    /// How many candidates (at most 1e6).
    #[arg(long, default_value_t = 64, value_parser = clap::value_parser!(u64).range(1..=1_000_000))]
    budget: u64,
    /// The random and CMA-ES methods' seed (1 when not given; a grid and --lowest have none).
    #[arg(long)]
    seed: Option<u64>,
    /// Evaluate only shard I of N (0 ≤ I < N: candidates whose index is I modulo N), for a job
    /// array; join the shards' folders with --merge.
    #[arg(long, value_parser = Shard::parse)]
    shard: Option<Shard>,
    /// Join the output folders of a sharded sweep (every shard once) into --out.
    #[arg(long, num_args = 1.., conflicts_with_all = ["task", "vary", "lowest", "shard", "objective", "constraint", "method", "budget", "seed"])]
    merge: Vec<PathBuf>,
    /// Tune on the fitted arm: a calibration file from `eda calibrate` applied to the task's
    /// simulated arm (written into best.toml's robot.calibration).
    #[arg(long, conflicts_with = "merge")]
    calibration: Option<PathBuf>,
    /// Output folder.
    #[arg(long, default_value = "out/tune")]
    out: PathBuf,
}

fn parse_vary(s: &str) -> Result<Vary, String> {
    Vary::parse(s).map_err(|e| e.to_string())
}

fn parse_objective(s: &str) -> Result<Objective, String> {
    Objective::parse(s).map_err(|e| e.to_string())
}

fn parse_constraint(s: &str) -> Result<Constraint, String> {
    Constraint::parse(s).map_err(|e| e.to_string())
}

/// `eda tune`.
pub fn tune(a: &TuneArgs) -> Result<(), Failure> {
    if !a.merge.is_empty() {
        return merge(a);
    }
    let Some(task) = &a.task else {
        return Err(Failure::Input(anyhow!(
            "give a task file (or --merge DIR…)"
        )));
    };
    let mut spec = load(task, None)?;
    if let Some(c) = &a.calibration {
        let c = std::path::absolute(c).unwrap_or_else(|_| c.clone());
        spec.apply_calibration(&c.display().to_string())
            .map_err(task_error)?;
    }
    eda_sim::prepare(spec.clone()).map_err(task_error)?;
    // no output over the task or its files, checked before the sweep
    refuse_inputs(&spec.inputs(), &a.out)?;
    let (vary, objectives) = searched(a)?;
    let mut problem = Problem::new(spec, vary, objectives, a.constraint.clone())
        .map_err(|e| Failure::Input(anyhow!("{}: {e}", task.display())))?;
    // a signal skips the candidates not yet run and stops the running ones; what finished is
    // written
    problem.stop = Some(crate::output::stop_flag());
    // best.toml is this text with the varied keys changed (its comments kept)
    problem.source = eda::io::read_text(task, eda_task::load::MAX_TASK_BYTES).ok();
    let shard = a.shard.unwrap_or(Shard::ALL);
    let budget = a.budget as usize;
    let bar = indicatif::ProgressBar::new(budget as u64);
    if !std::io::IsTerminal::is_terminal(&std::io::stderr()) {
        bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    let done = || bar.inc(1);
    let method = a.method.unwrap_or(MethodArg::Grid);
    if matches!(method, MethodArg::Grid) && a.seed.is_some() {
        return Err(Failure::Input(anyhow!(
            "--seed is for --method random or cmaes: a grid has no randomness"
        )));
    }
    let seed = a.seed.unwrap_or(1);
    let (method, tuned) = match (&a.lowest, method) {
        (Some(_), _) => {
            let (evals, best) = search::lowest(&problem, budget, &done);
            let mut t = Tuned::from_evaluations(evals, &[]);
            t.best = best;
            t.front = best.into_iter().collect();
            (format!("lowest, budget {budget}"), t)
        }
        (None, MethodArg::Cmaes) => {
            if a.shard.is_some() {
                return Err(Failure::Input(anyhow!(
                    "--method cmaes is sequential (each generation follows the last): shard a grid or random sweep"
                )));
            }
            let run = eda_tune::evolve::cmaes(&problem, budget, seed, &done)
                .map_err(|e| Failure::Input(anyhow!(e)))?;
            let name = format!(
                "cmaes seed {seed}, budget {budget}: {} generations, stopped by {}",
                run.generations, run.stopped
            );
            (
                name,
                Tuned::from_evaluations(run.evaluations, &problem.objectives),
            )
        }
        (None, m) => {
            let (method, name) = if matches!(m, MethodArg::Grid) {
                (Method::Grid, format!("grid, budget {budget}"))
            } else {
                (
                    Method::Random,
                    format!("random seed {seed}, budget {budget}"),
                )
            };
            let points = search::candidates(method, problem.vary.len(), budget, seed);
            bar.set_length(points.len().div_ceil(shard.count) as u64);
            let evals = search::sweep(&problem, &points, shard, &done);
            (name, Tuned::from_evaluations(evals, &problem.objectives))
        }
    };
    bar.finish_and_clear();
    let setup = eda_tune::setup(&problem, method, shard);
    eda_tune::write(&a.out, &setup, &tuned, Some(&problem)).map_err(|e| Failure::Run(e.into()))?;
    println!("{}", summary(&setup, &tuned, &a.out));
    if problem.stopped() {
        return Err(Failure::Interrupted(anyhow!(
            "stopped by {} after {} evaluations, written with their front to {}",
            crate::signals::name(),
            tuned.evaluations.len(),
            a.out.display()
        )));
    }
    Ok(())
}

/// `eda tune --merge DIR…`: shards of one sweep into one result.
fn merge(a: &TuneArgs) -> Result<(), Failure> {
    let shards = a
        .merge
        .iter()
        .map(|d| eda_tune::read_shard(d))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| Failure::Input(anyhow!(e)))?;
    let (setup, tuned) = eda_tune::merge(shards).map_err(|e| Failure::Input(anyhow!(e)))?;
    let inputs = eda::output::Inputs::of(
        a.merge
            .iter()
            .flat_map(|d| eda_tune::FILES.iter().map(move |f| d.join(f))),
    );
    refuse_inputs(&inputs, &a.out)?;
    eda_tune::write(&a.out, &setup, &tuned, None).map_err(|e| Failure::Run(e.into()))?;
    println!("{}", summary(&setup, &tuned, &a.out));
    println!("  (re-run the best candidate's values with --vary at a point, or from its row of evaluations.csv: --merge writes no best.toml, having no task file)");
    Ok(())
}

/// What `--vary` / `--lowest` and `--objective` ask for, refused when incomplete.
fn searched(a: &TuneArgs) -> Result<(Vec<Vary>, Vec<Objective>), Failure> {
    let (vary, objectives) = match &a.lowest {
        Some(v) => (vec![v.clone()], vec![]),
        None => (a.vary.clone(), a.objective.clone()),
    };
    if vary.is_empty() {
        return Err(Failure::Input(anyhow!(
            "give --vary KEY=LO..HI (or --lowest KEY=LO..HI)"
        )));
    }
    if a.lowest.is_none() && objectives.is_empty() {
        return Err(Failure::Input(anyhow!(
            "give at least one --objective (or --lowest)"
        )));
    }
    if a.lowest.is_some() && a.constraint.is_empty() {
        return Err(Failure::Input(anyhow!(
            "--lowest needs at least one --constraint"
        )));
    }
    Ok((vary, objectives))
}

/// Refuse an output folder where one of the files tune writes is an input.
fn refuse_inputs(inputs: &eda::output::Inputs, out: &std::path::Path) -> Result<(), Failure> {
    for f in eda_tune::FILES {
        crate::output::not_an_input(inputs, "--out", &out.join(f))?;
    }
    Ok(())
}

fn summary(setup: &eda_tune::TuneSetup, tuned: &Tuned, out: &std::path::Path) -> String {
    let evals = &tuned.evaluations;
    let feasible = evals.iter().filter(|e| e.feasible).count();
    let failed = evals
        .iter()
        .filter(|e| e.status != eda_tune::Status::Ok)
        .count();
    let mut s = format!(
        "{}: {} candidates ({}), {feasible} feasible, {failed} refused, unstable or faulted → {}",
        setup.task,
        evals.len(),
        setup.method,
        out.display()
    );
    match tuned.best {
        Some(b) => {
            let e = &evals[b];
            for (v, x) in setup.vary.iter().zip(&e.values) {
                s.push_str(&format!("\n  best {} = {x:.6}", v.key));
            }
            for (o, x) in setup.objectives.iter().zip(&e.objectives) {
                s.push_str(&format!("\n  {} = {x:.6}", o.metric.0));
            }
            for c in &setup.constraints {
                if let Some(x) = e.metrics.get(&c.metric.0) {
                    s.push_str(&format!("\n  {} = {x:.6}", c.metric.0));
                }
            }
        }
        None => s.push_str("\n  no candidate met every constraint"),
    }
    s
}
