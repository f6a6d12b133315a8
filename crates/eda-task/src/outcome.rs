//! What running a task's phases produced: each phase's result, the approach before them and
//! the hold after them, as plain values; and the run's [`Outcome`], the one typed record of
//! how it went (`metrics.json`, and inside `record.json`).

use std::collections::BTreeMap;

use eda::robot::Fault;
use eda::run::Log;
use serde::{Deserialize, Serialize};

use crate::dmp_term::DrawnPath;
use crate::schema::{Actuation, CheckSpec};

/// The outcome of one phase.
#[derive(Clone, Debug, PartialEq)]
pub struct PhaseResult {
    /// The phase's name.
    pub name: String,
    /// Robot time at its start and end (s).
    pub span_s: (f64, f64),
    /// Rows of the log belonging to it.
    pub rows: (usize, usize),
    /// Named figures (units in the names).
    pub metrics: BTreeMap<String, f64>,
}

/// What running a task's phases on a robot produced.
#[derive(Debug)]
pub struct PhasesRun {
    /// One row per control tick of every phase.
    pub log: Log,
    /// Per phase.
    pub phases: Vec<PhaseResult>,
    /// The fault that ended the run early, with its robot time.
    pub fault: Option<(Fault, f64)>,
    /// Why a phase was refused at its start after the robot had moved (the fault is then
    /// [`Fault::PhaseRefused`]): the refusal's message, naming the key.
    pub refusal: Option<String>,
    /// The DMP terms' demonstrations and reproductions (world x, y in m), in the order the
    /// phases built them.
    pub paths: Vec<DrawnPath>,
    /// How many of `paths` had been built by the end of each phase run.
    pub paths_after_phase: Vec<usize>,
    /// Ink on the canvas at the end of each phase (world x, y in m), from the world.
    pub ink_after_phase: Vec<Vec<[f64; 2]>>,
    /// The approach run before phase 0, when there was one.
    pub approach: Option<ApproachPlan>,
    /// The approach's log (the columns of `log`), when there was one.
    pub approach_log: Option<Log>,
    /// The hold after the last phase, when there was one.
    pub hold: Option<HoldResult>,
    /// The hold's log (the columns of `log`), when there was one.
    pub hold_log: Option<Log>,
}

impl PhasesRun {
    pub(crate) fn empty() -> Self {
        Self {
            log: Log::default(),
            phases: Vec::new(),
            fault: None,
            refusal: None,
            paths: Vec::new(),
            paths_after_phase: Vec::new(),
            ink_after_phase: Vec::new(),
            approach: None,
            approach_log: None,
            hold: None,
            hold_log: None,
        }
    }
}

/// The move from where the robot stands to phase 0's first virtual pose (`robot.approach`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ApproachPlan {
    /// How far the first virtual position is from the measured one (m).
    pub position_m: f64,
    /// How far the first orientation reference is (rad).
    pub angle_rad: f64,
    /// How far the first joint reference is (rad, the largest joint).
    pub joint_rad: f64,
    /// The minimum-jerk move's duration (s).
    pub duration_s: f64,
    /// The hold at the start before phase 0 (s).
    pub hold_s: f64,
}

impl std::fmt::Display for ApproachPlan {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "approach: phase 0 starts {:.3} m, {:.3} rad (orientation), {:.3} rad (joints) away from the measured pose; a minimum-jerk move there over {:.2} s, then {:.2} s of hold",
            self.position_m, self.angle_rad, self.joint_rad, self.duration_s, self.hold_s
        )
    }
}

/// How the hold after the last phase ended.
#[derive(Clone, Debug, PartialEq)]
pub struct HoldResult {
    /// How long it held (s).
    pub duration_s: f64,
    /// Why it ended: the robot ended the session, `hold_s` elapsed, a stop, or a fault.
    pub ended: String,
}

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// Every phase ran to its end.
    Completed,
    /// Stopped by the user (SIGINT, SIGTERM, a stop flag).
    Interrupted,
    /// A phase was refused at its start.
    Refused,
    /// A fault stopped it.
    Fault,
}

impl Status {
    /// The status of a run that ended with `fault` (none: completed).
    pub fn of(fault: Option<Fault>) -> Self {
        match fault {
            None => Status::Completed,
            Some(Fault::Interrupted) => Status::Interrupted,
            Some(Fault::PhaseRefused { .. }) => Status::Refused,
            Some(_) => Status::Fault,
        }
    }
}

/// What stopped a run early, in words (for a refused phase, why), and when.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FaultRecord {
    /// The fault, in words.
    pub what: String,
    /// Robot time (s).
    pub time_s: f64,
}

/// One phase of an [`Outcome`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PhaseOutcome {
    /// The phase's name.
    pub name: String,
    /// Robot time at its start and end (s).
    pub span_s: (f64, f64),
    /// Its metrics (declared in [`crate::metrics::METRICS`]).
    pub metrics: BTreeMap<String, f64>,
}

impl PhaseOutcome {
    /// The outcome of a phase run.
    pub fn of(p: &PhaseResult) -> Self {
        Self {
            name: p.name.clone(),
            span_s: p.span_s,
            metrics: p.metrics.clone(),
        }
    }
}

/// How a run went, the one typed record of it: `metrics.json`, and the `outcome` of
/// `record.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Outcome {
    /// The task's name.
    pub task: String,
    /// How torques reached the robot.
    pub actuation: Actuation,
    /// The configuration the run started from (rad).
    pub start_q_rad: Vec<f64>,
    /// How it ended.
    pub status: Status,
    /// What stopped it early, and when.
    pub fault: Option<FaultRecord>,
    /// Robot time of the phases run (s).
    pub robot_time_s: f64,
    /// Wall-clock time of the run (s).
    pub wall_time_s: f64,
    /// Robot time over wall-clock time.
    pub faster_than_real_time: f64,
    /// Per phase run, its metrics.
    pub phases: Vec<PhaseOutcome>,
    /// The task's checks and their verdicts.
    pub checks: Vec<CheckRecord>,
    /// What the approach before phase 0 did, when there was one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub approach: Option<String>,
    /// How the hold after the last phase went, when there was one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hold: Option<String>,
}

/// A check of an [`Outcome`]: the claim, its bounds, what was measured and the verdict.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CheckRecord {
    /// What is claimed.
    pub claim: String,
    /// The phase.
    pub phase: String,
    /// The metric.
    pub metric: String,
    /// The lowest passing value.
    pub min: Option<f64>,
    /// The highest passing value.
    pub max: Option<f64>,
    /// What the run measured (none: the phase did not run, or has no such metric).
    pub value: Option<f64>,
    /// Whether its phase ran to its end and measured the metric, so that the value is the
    /// phase's: a check of a phase that a fault or a stop cut short, or that never began, is
    /// not evaluated (and does not pass, whatever its partial value), nor is one whose metric
    /// this run could not measure (contact over a network robot, whose log has no contact
    /// signal).
    #[serde(default = "evaluated")]
    pub evaluated: bool,
    /// Whether the check was evaluated and its value is within the bounds.
    pub passed: bool,
}

fn evaluated() -> bool {
    true
}

impl CheckRecord {
    /// Evaluate `check` on the phases run, of which the first `completed` ran to their end.
    pub fn evaluate(check: &CheckSpec, phases: &[PhaseResult], completed: usize) -> Self {
        let at = phases.iter().position(|p| p.name == check.phase);
        let value = at.and_then(|i| phases[i].metrics.get(&check.metric).copied());
        let evaluated = at.is_some_and(|i| i < completed) && value.is_some();
        let passed = evaluated
            && value.is_some_and(|v| {
                check.min.is_none_or(|lo| v >= lo) && check.max.is_none_or(|hi| v <= hi)
            });
        Self {
            claim: check.claim.clone(),
            phase: check.phase.clone(),
            metric: check.metric.clone(),
            min: check.min,
            max: check.max,
            value,
            evaluated,
            passed,
        }
    }

    /// The bounds as text: `≤ 0.002`, `≥ 0.9`, `6 – 10`.
    pub fn criterion(&self) -> String {
        match (self.min, self.max) {
            (Some(lo), Some(hi)) => format!("{lo} – {hi}"),
            (Some(lo), None) => format!("≥ {lo}"),
            (None, Some(hi)) => format!("≤ {hi}"),
            (None, None) => String::new(),
        }
    }
}
