//! # eda-tune: choosing impedances in simulation
//!
//! The paper leaves "a systematic method to select the impedance parameters" to future work.
//! eda simulates a whole task in tens of milliseconds, so it can search: vary task-file keys
//! (a stiffness, a diagonal entry, a damping ratio, a duration) over ranges, run every
//! candidate through the same task layer as `eda run`, and keep the candidates that meet the
//! constraints and the front of the objectives.
//!
//! - [`keypath`]: `phases[draw].position[0].stiffness[2]` on the task as a TOML value;
//! - [`space`]: ranges, objectives, constraints;
//! - [`evaluate`]: one candidate (refused, unstable or faulting candidates are recorded);
//! - [`search`]: grid, seeded random, the lowest feasible value of one key; shards;
//! - [`pareto`]: the front; [`page`]: the HTML page.

pub mod best;
pub mod evaluate;
pub mod evolve;
pub mod keypath;
pub mod page;
pub mod pareto;
pub mod search;
pub mod space;

use std::path::Path;

pub use evaluate::{Evaluation, Problem, Status};
pub use search::{Method, Shard};
pub use space::{Constraint, Objective, Vary};

/// What a tuning run asked, as written beside its results (and read back to merge shards).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TuneSetup {
    /// The task's name.
    pub task: String,
    /// How candidates were chosen (`grid`, `random seed S`, `lowest`), with the budget.
    pub method: String,
    /// The varied keys.
    pub vary: Vec<VaryRecord>,
    /// The objectives.
    pub objectives: Vec<Objective>,
    /// The constraints.
    pub constraints: Vec<Constraint>,
    /// The shard written (`I/N`), when sharded.
    pub shard: Option<(usize, usize)>,
}

/// A varied key as recorded.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct VaryRecord {
    /// The key path.
    pub key: String,
    /// Its range.
    pub lo: f64,
    /// Its range's upper end.
    pub hi: f64,
    /// Its scale.
    pub scale: space::Scale,
}

impl VaryRecord {
    /// As a [`Vary`] again.
    pub fn vary(&self) -> Result<Vary, space::SpaceError> {
        Ok(Vary {
            key: keypath::KeyPath::parse(&self.key)?,
            lo: self.lo,
            hi: self.hi,
            scale: self.scale,
        })
    }
}

/// What a tuning run found.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Tuned {
    /// Every candidate, by index.
    pub evaluations: Vec<Evaluation>,
    /// Indices into `evaluations` of the front (by the first objective).
    pub front: Vec<usize>,
    /// Index into `evaluations` of the best: the front's first (the lowest first objective).
    pub best: Option<usize>,
}

impl Tuned {
    /// From evaluations (sorted by index here; duplicates from overlapping shards dropped).
    pub fn from_evaluations(mut evaluations: Vec<Evaluation>, objectives: &[Objective]) -> Self {
        evaluations.sort_by_key(|e| e.index);
        evaluations.dedup_by_key(|e| e.index);
        let front = pareto::front(&evaluations, objectives);
        let best = front.first().copied();
        Self {
            evaluations,
            front,
            best,
        }
    }
}

/// The setup record of `problem` run by `method`.
pub fn setup(problem: &Problem, method: String, shard: Shard) -> TuneSetup {
    TuneSetup {
        task: problem.base.name.clone(),
        method,
        vary: problem
            .vary
            .iter()
            .map(|v| VaryRecord {
                key: v.key.to_string(),
                lo: v.lo,
                hi: v.hi,
                scale: v.scale,
            })
            .collect(),
        objectives: problem.objectives.clone(),
        constraints: problem.constraints.clone(),
        shard: (shard.count > 1).then_some((shard.index, shard.count)),
    }
}

/// The files [`write`] writes into its folder.
pub const FILES: [&str; 6] = [
    "setup.json",
    "evaluations.json",
    "evaluations.csv",
    "front.csv",
    "best.toml",
    "tune.html",
];

/// Write `tuned` into `out`: `setup.json`, `evaluations.json` and `.csv`, `front.csv`, the
/// best candidate's task file `best.toml` ([`best::best_file`]: the source with only the varied
/// keys changed, file paths made absolute, so it runs from anywhere) when `problem` is given
/// and there is a best, and `tune.html`. Each file replaces
/// what is there without following a link ([`eda::output::replace`]); `out` may not be a link.
/// The caller checks first that none of [`FILES`] in `out` is an input.
pub fn write(
    out: &Path,
    setup: &TuneSetup,
    tuned: &Tuned,
    problem: Option<&Problem>,
) -> std::io::Result<()> {
    use eda::output::replace;
    eda::output::create_dir(out)?;
    replace(&out.join("setup.json"), json(setup).as_bytes())?;
    replace(
        &out.join("evaluations.json"),
        json(&tuned.evaluations).as_bytes(),
    )?;
    replace(
        &out.join("evaluations.csv"),
        csv(setup, &tuned.evaluations, None).as_bytes(),
    )?;
    replace(
        &out.join("front.csv"),
        csv(setup, &tuned.evaluations, Some(&tuned.front)).as_bytes(),
    )?;
    if let (Some(p), Some(b)) = (problem, tuned.best) {
        let text = best::best_file(p, &tuned.evaluations[b].values)?;
        replace(&out.join("best.toml"), text.as_bytes())?;
    }
    replace(&out.join("tune.html"), page::page(setup, tuned).as_bytes())
}

fn json<T: serde::Serialize + ?Sized>(v: &T) -> String {
    serde_json::to_string_pretty(v).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
}

/// The candidates as CSV: index, status, the varied keys, the objectives, every other metric
/// any candidate reported (`PHASE.METRIC`, sorted; empty where a candidate has none), then
/// feasible and why.
fn csv(setup: &TuneSetup, evals: &[Evaluation], only: Option<&[usize]>) -> String {
    let mut s = String::from("index,status");
    for v in &setup.vary {
        s.push_str(&format!(",{}", quote(&v.key)));
    }
    for o in &setup.objectives {
        s.push_str(&format!(",{}", quote(&o.metric.0)));
    }
    let rows: Vec<&Evaluation> = match only {
        Some(ix) => ix.iter().map(|&i| &evals[i]).collect(),
        None => evals.iter().collect(),
    };
    let shown = |k: &String| {
        setup.vary.iter().any(|v| &v.key == k) || setup.objectives.iter().any(|o| &o.metric.0 == k)
    };
    let others: std::collections::BTreeSet<&String> = rows
        .iter()
        .flat_map(|e| e.metrics.keys())
        .filter(|k| !shown(k))
        .collect();
    for k in &others {
        s.push_str(&format!(",{}", quote(k)));
    }
    s.push_str(",feasible,why\n");
    for e in rows {
        let (status, why) = match &e.status {
            Status::Ok => ("ok", ""),
            Status::Invalid(w) => ("invalid", w.as_str()),
            Status::Unstable(w) => ("unstable", w.as_str()),
            Status::Fault(w) => ("fault", w.as_str()),
            Status::Interrupted => ("interrupted", ""),
        };
        s.push_str(&format!("{},{status}", e.index));
        for x in e.values.iter().chain(&e.objectives) {
            s.push_str(&format!(",{x}"));
        }
        for k in &others {
            match e.metrics.get(*k) {
                Some(x) => s.push_str(&format!(",{x}")),
                None => s.push(','),
            }
        }
        s.push_str(&format!(",{},{}\n", e.feasible, quote(why)));
    }
    s
}

fn quote(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\"").replace('\n', " "))
    } else {
        s.to_owned()
    }
}

/// Read a shard's `setup.json` and `evaluations.json`.
pub fn read_shard(dir: &Path) -> Result<(TuneSetup, Vec<Evaluation>), String> {
    let read = |name: &str| {
        let p = dir.join(name);
        eda::io::read_text(&p, 1 << 30).map_err(|e| format!("{}: {e}", p.display()))
    };
    let setup: TuneSetup = serde_json::from_str(&read("setup.json")?)
        .map_err(|e| format!("{}: setup.json: {e}", dir.display()))?;
    let evals: Vec<Evaluation> = serde_json::from_str(&read("evaluations.json")?)
        .map_err(|e| format!("{}: evaluations.json: {e}", dir.display()))?;
    Ok((setup, evals))
}

/// Join shards: the same task, keys, method, objectives and constraints, each shard once.
pub fn merge(shards: Vec<(TuneSetup, Vec<Evaluation>)>) -> Result<(TuneSetup, Tuned), String> {
    let mut it = shards.into_iter();
    let (first, mut evals) = it.next().ok_or("no shard to merge")?;
    let mut seen = vec![first.shard];
    let same = |a: &TuneSetup, b: &TuneSetup| {
        a.task == b.task
            && a.method == b.method
            && a.vary == b.vary
            && a.objectives == b.objectives
            && a.constraints == b.constraints
    };
    for (s, e) in it {
        if !same(&first, &s) {
            return Err(format!(
                "shard {:?} is of another sweep than shard {:?}",
                s.shard, first.shard
            ));
        }
        if seen.contains(&s.shard) {
            return Err(format!("shard {:?} given twice", s.shard));
        }
        seen.push(s.shard);
        evals.extend(e);
    }
    if let Some((_, n)) = first.shard {
        if seen.len() != n {
            return Err(format!("{} of {n} shards given", seen.len()));
        }
    }
    let tuned = Tuned::from_evaluations(evals, &first.objectives);
    let setup = TuneSetup {
        shard: None,
        ..first
    };
    Ok((setup, tuned))
}
