//! One candidate: the task with its varied keys set, parsed and validated as a file would be,
//! run in simulation, its metrics read. A candidate that is refused, unstable or faults is
//! recorded as such; it never stops a sweep.

use std::collections::BTreeMap;

use eda_sim::{PreparedTask, TaskSpec};
use eda_task::{Backend, TaskOptions};
use toml::Value;

use crate::space::{Constraint, MetricRef, Objective, Vary};

/// How a candidate ended.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case", tag = "status", content = "why")]
pub enum Status {
    /// It ran to its end.
    Ok,
    /// The task with these values is refused (a bound, a build error).
    Invalid(String),
    /// The stability check refused it (its sampled loop diverges).
    Unstable(String),
    /// It ran and faulted (a joint limit, a velocity limit, …).
    Fault(String),
    /// It was stopped (SIGINT, SIGTERM: [`Problem::stop`]) before its end: no evaluation, and
    /// the searches leave it out.
    Interrupted,
}

/// One evaluated candidate.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Evaluation {
    /// Its index in the sweep (the same for every shard).
    pub index: usize,
    /// The value of each varied key.
    pub values: Vec<f64>,
    /// How it ended.
    #[serde(flatten)]
    pub status: Status,
    /// Every metric of every phase (`PHASE.METRIC`), `stability_margin` when asked for, and
    /// each varied key's value under its path.
    pub metrics: BTreeMap<String, f64>,
    /// The objectives' values (NaN when not measured).
    pub objectives: Vec<f64>,
    /// It ran to its end and meets every constraint.
    pub feasible: bool,
}

/// What every candidate shares: the task as a TOML value and what is asked of it.
#[derive(Clone, Debug)]
pub struct Problem {
    /// The base task, as read.
    pub base: TaskSpec,
    /// The base task as a TOML value (the varied keys are set on copies of it).
    pub value: Value,
    /// The base task file's text, when it came from one: `best.toml` is then that text with
    /// the varied keys changed, its comments kept ([`crate::best::best_file`]).
    pub source: Option<String>,
    /// The varied keys.
    pub vary: Vec<Vary>,
    /// The objectives.
    pub objectives: Vec<Objective>,
    /// The constraints.
    pub constraints: Vec<Constraint>,
    /// Multiply the phases' durations (1: as written).
    pub time_scale: f64,
    /// The base task's DMP terms, learned once, and its settled start: a candidate whose terms
    /// or settle inputs are the base's reuses them (one that changes a term's shape learns it
    /// anew; one that changes the first phase, the robot or the world settles anew).
    pub cache: eda_task::TaskCache,
    /// When set, candidates not yet run are skipped and a running one stops before its next
    /// tick ([`Status::Interrupted`]): a stopped sweep keeps what it finished.
    pub stop: Option<std::sync::Arc<std::sync::atomic::AtomicBool>>,
}

impl Problem {
    /// A problem on `base`, whose every key path must apply (checked on the range's lower ends).
    pub fn new(
        base: TaskSpec,
        vary: Vec<Vary>,
        objectives: Vec<Objective>,
        constraints: Vec<Constraint>,
    ) -> Result<Self, String> {
        let named = objectives.iter().map(|o| &o.metric);
        for m in named.chain(constraints.iter().map(|c| &c.metric)) {
            known(&base, &vary, m)?;
        }
        let value = Value::try_from(&base).map_err(|e| format!("the task as TOML: {e}"))?;
        let mut task = eda_sim::prepare(base.clone()).map_err(|e| e.to_string())?;
        // the base task's settle, shared by the candidates that vary nothing it depends on
        // (a task that does not settle is reported by each candidate's run)
        let _ = eda_sim::task::start_configuration(&mut task);
        let cache = task.cache().clone();
        let p = Self {
            base,
            value,
            source: None,
            vary,
            objectives,
            constraints,
            time_scale: 1.0,
            cache,
            stop: None,
        };
        let lows: Vec<f64> = p.vary.iter().map(|v| v.lo).collect();
        p.prepare(&lows)?;
        Ok(p)
    }

    /// The task with the varied keys at `values`, prepared for the simulator with the base
    /// task's DMP terms and settled start.
    pub fn prepare(&self, values: &[f64]) -> Result<PreparedTask, String> {
        let spec = self.spec(values)?;
        PreparedTask::with_cache(spec, Backend::Simulator, self.cache.clone())
            .map_err(|e| e.to_string())
    }

    /// The task file with the varied keys at `values` (parsed; [`Problem::prepare`] validates).
    pub fn spec(&self, values: &[f64]) -> Result<TaskSpec, String> {
        let mut v = self.value.clone();
        for (vary, x) in self.vary.iter().zip(values) {
            vary.key.set(&mut v, *x).map_err(|e| e.to_string())?;
        }
        let text = toml::to_string(&v).map_err(|e| e.to_string())?;
        let mut spec = TaskSpec::from_toml(&text, &self.base.origin).map_err(|e| e.to_string())?;
        spec.base_dir = self.base.base_dir.clone();
        Ok(spec)
    }

    fn asks_for(&self, name: &str) -> bool {
        let m = |r: &MetricRef| r.0 == name;
        self.objectives.iter().any(|o| m(&o.metric))
            || self.constraints.iter().any(|c| m(&c.metric))
    }

    /// Whether [`Problem::stop`] was set.
    pub fn stopped(&self) -> bool {
        self.stop
            .as_ref()
            .is_some_and(|s| s.load(std::sync::atomic::Ordering::Relaxed))
    }

    /// Run candidate `index` at `values`.
    pub fn evaluate(&self, index: usize, values: &[f64]) -> Evaluation {
        let mut metrics = BTreeMap::new();
        for (v, x) in self.vary.iter().zip(values) {
            metrics.insert(v.key.to_string(), *x);
        }
        // a stopped sweep skips the candidate before preparing it (parsed, validated, built)
        let status = if self.stopped() {
            Status::Interrupted
        } else {
            match self.prepare(values) {
                Err(e) => Status::Invalid(e),
                Ok(mut task) => self.run(&mut task, &mut metrics),
            }
        };
        let objectives = self
            .objectives
            .iter()
            .map(|o| metrics.get(&o.metric.0).copied().unwrap_or(f64::NAN))
            .collect::<Vec<_>>();
        let feasible = status == Status::Ok
            && objectives.iter().all(|x| x.is_finite())
            && self
                .constraints
                .iter()
                .all(|c| metrics.get(&c.metric.0).is_some_and(|x| c.passes(*x)));
        Evaluation {
            index,
            values: values.to_vec(),
            status,
            metrics,
            objectives,
            feasible,
        }
    }

    fn run(&self, task: &mut PreparedTask, metrics: &mut BTreeMap<String, f64>) -> Status {
        if self.asks_for("stability_margin") {
            match stability_margin(task) {
                Ok(m) => {
                    metrics.insert("stability_margin".into(), m);
                }
                Err(e) => return Status::Invalid(e),
            }
        }
        let options = TaskOptions {
            stop: self.stop.clone(),
            ..TaskOptions::scaled(self.time_scale)
        };
        match eda_sim::task::run_task_cached(task, &options) {
            Err(e) => {
                let e = e.to_string();
                if e.contains("sampled loop diverges") {
                    Status::Unstable(e)
                } else {
                    Status::Invalid(e)
                }
            }
            Ok(run) => {
                for p in &run.phases {
                    for (k, v) in &p.metrics {
                        metrics.insert(format!("{}.{k}", p.name), *v);
                    }
                }
                match (run.fault, run.fault_line()) {
                    (Some((eda::robot::Fault::Interrupted, _)), _) => Status::Interrupted,
                    (_, Some(line)) => Status::Fault(line),
                    (_, None) => Status::Ok,
                }
            }
        }
    }
}

/// Refuse a metric that no candidate could report: it names `stability_margin`, a varied
/// key, or `PHASE.METRIC` with a phase of `base` and a metric a phase reports.
fn known(base: &TaskSpec, vary: &[Vary], m: &MetricRef) -> Result<(), String> {
    let name = m.0.as_str();
    if name == "stability_margin" || vary.iter().any(|v| v.key.to_string() == name) {
        return Ok(());
    }
    let phases = || base.phases.iter();
    let Some(phase) = phases().find(|p| name.starts_with(&format!("{}.", p.name))) else {
        let first = name.split('.').next().unwrap_or(name);
        let hint = eda::error::did_you_mean(first, phases().map(|p| p.name.as_str()));
        return Err(format!(
            "metric `{name}`: not stability_margin, a varied key or PHASE.METRIC with a phase of the task{hint}"
        ));
    };
    eda_task::metrics::known_phase_metric(phase, &name[phase.name.len() + 1..])
        .map(|_| ())
        .map_err(|e| format!("metric `{name}`: {e}"))
}

/// The smallest stability margin over the phases at the task's start (eda's simulator: no
/// delay).
fn stability_margin(task: &PreparedTask) -> Result<f64, String> {
    let phases = task
        .stability(task.start_guess(), 0)
        .map_err(|e| e.to_string())?;
    Ok(phases
        .iter()
        .filter_map(|p| p.worst.as_ref().map(|w| w.1))
        .fold(f64::INFINITY, f64::min))
}
