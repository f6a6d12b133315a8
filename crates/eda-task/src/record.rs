//! What a task run produced: the log, the phases with their figures, the drawn paths, the ink,
//! the replay frames; and the [`RunRecord`] written beside the log.

use eda::kinematics::{forward_kinematics, frame_pose};
use eda::log::Quantity;
use eda::robot::Fault;
use eda::run::Log;
use eda::{Data, Model};
use serde::{Deserialize, Serialize};

use crate::environment::Environment;
use crate::environment::{Contact, ToolShape};
use crate::outcome::{ApproachPlan, HoldResult, PhaseResult, PhasesRun};
pub use crate::outcome::{CheckRecord, FaultRecord, Outcome, PhaseOutcome, Status};
use crate::schema::{PhaseSpec, TaskSpec, TermSpec};

/// Everything a task run produced.
#[derive(Debug)]
pub struct TaskRun {
    /// The task's name.
    pub name: String,
    /// One row per control tick of every phase.
    pub log: Log,
    /// The joint configuration the run started from (settled or given), rad.
    pub start_q: Vec<f64>,
    /// Per phase.
    pub phases: Vec<PhaseResult>,
    /// The fault that ended the run early, with its robot time.
    pub fault: Option<(Fault, f64)>,
    /// Why a phase was refused at its start (the fault is then `Fault::PhaseRefused`).
    pub refusal: Option<String>,
    /// Demonstrated paths (world x, y in m) of the DMP terms, for figures and metrics.
    pub demonstrations: Vec<Vec<[f64; 2]>>,
    /// The DMP's reproduction of each demonstration (world x, y in m).
    pub reproductions: Vec<Vec<[f64; 2]>>,
    /// Ink on the canvas at the end of each phase (world x, y in m).
    pub ink_after_phase: Vec<Vec<[f64; 2]>>,
    /// The arm's points every few rows, for the report's replay.
    pub replay: Replay,
    /// The approach before phase 0 (not in `log`), when there was one.
    pub approach: Option<ApproachPlan>,
    /// The approach's log (the columns of `log`), when there was one.
    pub approach_log: Option<Log>,
    /// The hold after the last phase (not in `log`), when there was one.
    pub hold: Option<HoldResult>,
    /// The hold's log (the columns of `log`), when there was one.
    pub hold_log: Option<Log>,
}

/// World positions of the arm's points every `stride` log rows: a stick figure to replay.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Replay {
    /// What each point of a frame is: `base`, the bodies, the tip, then the frames beyond it
    /// (the tools).
    pub names: Vec<String>,
    /// Per sampled row, the points (m, world).
    pub frames: Vec<Vec<[f64; 3]>>,
    /// Log rows between two frames.
    pub stride: usize,
    /// The index of the tip among the points.
    pub tip: usize,
    /// How the links look (the model's visuals), drawn in place of the stick figure's links
    /// where a body has them.
    pub visuals: Vec<eda::model::Visual>,
    /// Per frame, each body's orientation (quaternion x, y, z, w), when there are visuals
    /// (empty otherwise).
    pub rotations: Vec<Vec<[f64; 4]>>,
}

/// Assemble a task run's results, with the replay frames.
pub fn task_run<E: Environment>(
    spec: &TaskSpec<E>,
    model: &Model,
    start_q: Vec<f64>,
    run: PhasesRun,
) -> TaskRun {
    let stride = (0.02 / spec.control_period_s).round().max(1.0) as usize;
    let replay = replay_of(model, &run.log, stride);
    let (demonstrations, reproductions) = run.paths.into_iter().unzip();
    TaskRun {
        name: spec.name.clone(),
        log: run.log,
        start_q,
        phases: run.phases,
        fault: run.fault,
        refusal: run.refusal,
        demonstrations,
        reproductions,
        ink_after_phase: run.ink_after_phase,
        replay,
        approach: run.approach,
        approach_log: run.approach_log,
        hold: run.hold,
        hold_log: run.hold_log,
    }
}

/// The names of the points of [`replay_points`].
pub fn replay_names(model: &Model) -> Vec<String> {
    let mut names = vec!["base".to_owned()];
    names.extend(model.bodies().iter().map(|b| b.name.clone()));
    let tip = &model.frame(model.tip()).name;
    names.push(tip.clone());
    names.extend(
        model
            .frames()
            .iter()
            .skip_while(|f| &f.name != tip)
            .skip(1)
            .map(|f| f.name.clone()),
    );
    names
}

/// The replay of `log` on `model`, every `stride`-th row: the points of [`replay_points`]
/// and, when the model has visuals, each body's orientation (quaternion x, y, z, w), both from
/// one forward-kinematics pass a frame.
pub fn replay_of(model: &Model, log: &Log, stride: usize) -> Replay {
    let looks = !model.visuals().is_empty();
    let n = model.dof();
    let mut data = Data::new(model);
    let (frames, rotations): (Vec<_>, Vec<_>) = match log.find(Quantity::JointPosition(0)) {
        None => (Vec::new(), Vec::new()),
        Some(q0) => (0..log.rows())
            .step_by(stride)
            .map(|k| {
                let points = replay_points(model, &mut data, &log.row(k)[q0..q0 + n]);
                let rotations: Vec<[f64; 4]> = if looks {
                    data.body_pose
                        .iter()
                        .map(|x| {
                            let q = nalgebra::UnitQuaternion::from_rotation_matrix(&x.rotation);
                            [q.i, q.j, q.k, q.w]
                        })
                        .collect()
                } else {
                    Vec::new()
                };
                (points, rotations)
            })
            .unzip(),
    };
    Replay {
        names: replay_names(model),
        frames,
        stride,
        tip: 1 + model.bodies().len(),
        visuals: model.visuals().to_vec(),
        rotations: if looks { rotations } else { Vec::new() },
    }
}

/// The points of [`replay_names`] at `q` (m, world): the base, the body origins, the tip and
/// the frames beyond it (runs forward kinematics in `data`).
pub fn replay_points(model: &Model, data: &mut Data, q: &[f64]) -> Vec<[f64; 3]> {
    forward_kinematics(model, data, q);
    let mut pts = vec![[0.0, 0.0, 0.0]];
    pts.extend(
        data.body_pose
            .iter()
            .map(|x| [x.translation.x, x.translation.y, x.translation.z]),
    );
    let tip = frame_pose(model, data, model.tip()).translation;
    pts.push([tip.x, tip.y, tip.z]);
    for f in model
        .frames()
        .iter()
        .skip_while(|f| f.name != model.frame(model.tip()).name)
        .skip(1)
    {
        let x = f
            .body
            .map_or(f.placement, |b| data.body_pose[b] * f.placement)
            .translation;
        pts.push([x.x, x.y, x.z]);
    }
    pts
}

/// What ran and what it gave, written beside the log (`record.json`): the run's [`Outcome`]
/// (`metrics.json`) and, with the log, enough to draw every figure and the report of a run,
/// whichever robot ran it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// How the run went: its status, fault, checks, each phase's metrics.
    pub outcome: Outcome,
    /// What the task shows.
    pub description: String,
    /// The robot model (`iiwa14` or the URDF given).
    pub robot: String,
    /// Control period (s).
    pub control_period_s: f64,
    /// The table's height (m), when the scene has one.
    pub table_height_m: Option<f64>,
    /// Per phase run: where it lies in the log, its submovements and its tool.
    pub phases: Vec<PhaseRecord>,
    /// Demonstrated paths of the DMP terms (world x, y in m); `record.json` keeps at most
    /// [`PATH_POINTS`] of each, at 1 µm ([`thinned`]).
    #[serde(serialize_with = "thinned")]
    pub demonstrations: Vec<Vec<[f64; 2]>>,
    /// The DMPs' reproductions of them (world x, y in m), thinned in `record.json` likewise.
    #[serde(serialize_with = "thinned")]
    pub reproductions: Vec<Vec<[f64; 2]>>,
    /// Ink on the canvas at the end of each phase (world x, y in m).
    pub ink_after_phase: Vec<Vec<[f64; 2]>>,
    /// The calibration file applied to the simulated arm, when one was.
    #[serde(default)]
    pub calibration: Option<String>,
    /// What the calibration file's own `[fit]` table says a run should know of it: written
    /// with `--force` although worse, or not converged and accepted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub calibration_caveat: Option<String>,
}

/// One phase of a [`RunRecord`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PhaseRecord {
    /// The phase's name.
    pub name: String,
    /// Robot time at its start and end (s).
    pub span_s: (f64, f64),
    /// Rows of the log belonging to it.
    pub rows: (usize, usize),
    /// The time spans (robot time, s) of its position submovements.
    pub submovements_s: Vec<(f64, f64)>,
    /// The tool it held, and the tool's contact geometry.
    pub tool: Option<(String, ToolShape)>,
}

impl TaskRun {
    /// What ended the run early, in words: the fault, and for a refused phase why.
    pub fn fault_text(&self, f: Fault) -> String {
        match (&self.refusal, f) {
            (Some(why), Fault::PhaseRefused { .. }) => format!("{f}: {why}"),
            _ => f.to_string(),
        }
    }

    /// What ended the run early and when, in a line: `… at t = … s`, then for a refused phase
    /// why.
    pub fn fault_line(&self) -> Option<String> {
        let (f, t) = self.fault?;
        Some(match (&self.refusal, f) {
            (Some(why), Fault::PhaseRefused { .. }) => format!("{f} at t = {t:.3} s: {why}"),
            _ => format!("{f} at t = {t:.3} s"),
        })
    }

    /// How many of its phases ran to their end: all that ran, unless a fault or a stop cut
    /// the last of them short (a phase refused at its start never ran: the ones before it
    /// ended).
    pub fn completed_phases(&self) -> usize {
        match self.fault {
            None | Some((eda::robot::Fault::PhaseRefused { .. }, _)) => self.phases.len(),
            Some(_) => self.phases.len().saturating_sub(1),
        }
    }

    /// How this run of `spec` went, `wall_s` of wall-clock time after it started
    /// (`metrics.json`).
    pub fn outcome<E: Environment>(&self, spec: &TaskSpec<E>, wall_s: f64) -> Outcome {
        let robot_time_s = self.log.rows() as f64 * spec.control_period_s;
        Outcome {
            task: self.name.clone(),
            actuation: spec.actuation,
            start_q_rad: self.start_q.clone(),
            status: Status::of(self.fault.map(|(f, _)| f)),
            fault: self.fault.map(|(f, t)| FaultRecord {
                what: self.fault_text(f),
                time_s: t,
            }),
            robot_time_s,
            wall_time_s: wall_s,
            faster_than_real_time: robot_time_s / wall_s.max(1e-9),
            phases: self.phases.iter().map(PhaseOutcome::of).collect(),
            checks: spec
                .checks
                .iter()
                .map(|c| CheckRecord::evaluate(c, &self.phases, self.completed_phases()))
                .collect(),
            approach: self.approach.map(|a| a.to_string()),
            hold: self
                .hold
                .as_ref()
                .map(|h| format!("held {:.3} s; ended: {}", h.duration_s, h.ended)),
        }
    }

    /// The record of this run of `spec`, `wall_s` of wall-clock time after it started.
    pub fn record<E: Environment>(&self, spec: &TaskSpec<E>, wall_s: f64) -> RunRecord {
        let phases = spec
            .phases
            .iter()
            .zip(&self.phases)
            .map(|(phase, result)| PhaseRecord {
                name: result.name.clone(),
                span_s: result.span_s,
                rows: result.rows,
                submovements_s: submovement_spans(phase, result.span_s.0),
                tool: spec
                    .tool_of(phase)
                    .map(|t| (t.name.clone(), t.contact.shape())),
            })
            .collect();
        RunRecord {
            outcome: self.outcome(spec, wall_s),
            description: spec.description.clone(),
            robot: spec.robot.model.clone(),
            control_period_s: spec.control_period_s,
            table_height_m: spec.environment.table_height_m(),
            phases,
            demonstrations: self.demonstrations.clone(),
            reproductions: self.reproductions.clone(),
            ink_after_phase: self.ink_after_phase.clone(),
            calibration: spec.robot.calibration.clone(),
            calibration_caveat: spec.calibration_caveat.clone(),
        }
    }
}

/// The time spans of a phase's position submovements, the phase starting at `t0` (s).
fn submovement_spans(phase: &PhaseSpec, t0: f64) -> Vec<(f64, f64)> {
    let mut v = Vec::new();
    for p in &phase.position {
        for term in &p.trajectory {
            if let TermSpec::Submovement {
                start_s,
                duration_s,
                ..
            } = term
            {
                v.push((t0 + start_s, t0 + start_s + duration_s));
            }
        }
    }
    v
}

/// The most points of a demonstration or a reproduction that `record.json` keeps (a figure
/// draws at most 1600; a DMP's rollout has one per control tick).
pub const PATH_POINTS: usize = 2500;

/// Paths as `record.json` keeps them: every k-th point so that at most [`PATH_POINTS`] remain
/// (the last always kept), rounded to 1 µm.
fn thinned<S: serde::Serializer>(paths: &[Vec<[f64; 2]>], s: S) -> Result<S::Ok, S::Error> {
    let um = |x: f64| (x * 1e6).round() / 1e6;
    let kept: Vec<Vec<[f64; 2]>> = paths
        .iter()
        .map(|p| {
            let step = p.len().div_ceil(PATH_POINTS).max(1);
            let mut out: Vec<[f64; 2]> = p.iter().step_by(step).copied().collect();
            if let (Some(last), Some(kept)) = (p.last(), out.last()) {
                if kept != last {
                    out.push(*last);
                }
            }
            out.into_iter().map(|[x, y]| [um(x), um(y)]).collect()
        })
        .collect();
    serde::Serialize::serialize(&kept, s)
}
