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
/// best candidate's task file `best.toml` (file paths in it made absolute, so it runs from
/// anywhere) when `problem` is given and there is a best, and `tune.html`. Each file replaces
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
        let spec = p
            .spec(&tuned.evaluations[b].values)
            .map_err(std::io::Error::other)?;
        replace(
            &out.join("best.toml"),
            best_file(&spec, &p.constraints)?.as_bytes(),
        )?;
    }
    replace(&out.join("tune.html"), page::page(setup, tuned).as_bytes())
}

fn json<T: serde::Serialize + ?Sized>(v: &T) -> String {
    serde_json::to_string_pretty(v).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
}

fn csv(setup: &TuneSetup, evals: &[Evaluation], only: Option<&[usize]>) -> String {
    let mut s = String::from("index,status");
    for v in &setup.vary {
        s.push_str(&format!(",{}", quote(&v.key)));
    }
    for o in &setup.objectives {
        s.push_str(&format!(",{}", quote(&o.metric.0)));
    }
    s.push_str(",feasible,why\n");
    let rows: Vec<&Evaluation> = match only {
        Some(ix) => ix.iter().map(|&i| &evals[i]).collect(),
        None => evals.iter().collect(),
    };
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

/// A task file of `spec` whose file paths (the robot's URDF, demonstrations, sampled terms)
/// are absolute, and whose `[[checks]]` are the tuning's constraints on phase metrics (the
/// original file's claims were for its own values).
pub fn best_file(spec: &eda_task::TaskSpec, constraints: &[Constraint]) -> std::io::Result<String> {
    let mut spec = spec.clone();
    spec.checks = constraints
        .iter()
        .filter_map(|c| {
            let (phase, metric) = c.metric.0.split_once('.')?;
            spec.phases
                .iter()
                .any(|p| p.name == phase)
                .then(|| eda_task::schema::CheckSpec {
                    claim: format!("eda tune's constraint on {}", c.metric.0),
                    phase: phase.to_owned(),
                    metric: metric.to_owned(),
                    min: c.min,
                    max: c.max,
                })
        })
        .collect();
    let abs = |p: &mut String, spec_dir: &Path| {
        let path = spec_dir.join(p.as_str());
        if let Ok(a) = std::path::absolute(&path) {
            *p = a.display().to_string();
        }
    };
    let dir = spec.base_dir.clone();
    if spec.robot.model != "iiwa14" {
        abs(&mut spec.robot.model, &dir);
    }
    for phase in &mut spec.phases {
        for p in &mut phase.position {
            for t in &mut p.trajectory {
                match t {
                    eda_task::schema::TermSpec::Dmp(d) => abs(&mut d.demo, &dir),
                    eda_task::schema::TermSpec::Sampled { file, .. } => abs(file, &dir),
                    _ => {}
                }
            }
        }
    }
    let body = toml::to_string(&spec).map_err(std::io::Error::other)?;
    Ok(format!(
        "# Written by eda tune from {} (file paths made absolute).\n{body}",
        spec.origin
    ))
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
