//! What running a task's phases produced: each phase's result, the approach before them and
//! the hold after them, as plain values.

use std::collections::BTreeMap;

use eda::robot::Fault;
use eda::run::Log;

use crate::dmp_term::DrawnPath;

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
