//! What a task run produced: the log, the phases with their figures, the drawn paths, the ink,
//! the replay frames; and the [`RunRecord`] written beside the log.

use std::collections::BTreeMap;

use eda::kinematics::{forward_kinematics, frame_pose};
use eda::log::Quantity;
use eda::robot::Fault;
use eda::run::Log;
use eda::{Data, Model};
use serde::{Deserialize, Serialize};

use crate::runner::{PhaseResult, PhasesRun};
use crate::schema::{Actuation, PhaseSpec, TaskSpec, TermSpec};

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
    /// Demonstrated paths (world x, y in m) of the DMP terms, for figures and metrics.
    pub demonstrations: Vec<Vec<[f64; 2]>>,
    /// The DMP's reproduction of each demonstration (world x, y in m).
    pub reproductions: Vec<Vec<[f64; 2]>>,
    /// Ink on the canvas at the end of each phase (world x, y in m).
    pub ink_after_phase: Vec<Vec<[f64; 2]>>,
    /// World poses of every body at the log rows (sampled every `replay_stride` rows) for replay.
    pub replay: Vec<Vec<[f64; 3]>>,
    /// Rows between replay samples.
    pub replay_stride: usize,
}

/// Assemble a task run's results, with the replay frames.
pub fn task_run(spec: &TaskSpec, model: &Model, start_q: Vec<f64>, run: PhasesRun) -> TaskRun {
    let stride = (0.02 / spec.control_period_s).round().max(1.0) as usize;
    let replay = replay_frames(model, &run.log, stride);
    let (demonstrations, reproductions) = run.paths.into_iter().unzip();
    TaskRun {
        name: spec.name.clone(),
        log: run.log,
        start_q,
        phases: run.phases,
        fault: run.fault,
        demonstrations,
        reproductions,
        ink_after_phase: run.ink_after_phase,
        replay,
        replay_stride: stride,
    }
}

/// Body origins (and the tip) at every `stride`-th row, for a stick-figure replay.
pub fn replay_frames(model: &Model, log: &Log, stride: usize) -> Vec<Vec<[f64; 3]>> {
    let n = model.dof();
    let Some(q0) = log.find(Quantity::JointPosition(0)) else {
        return Vec::new();
    };
    let mut data = Data::new(model);
    (0..log.rows())
        .step_by(stride)
        .map(|k| {
            let q = &log.row(k)[q0..q0 + n];
            forward_kinematics(model, &mut data, q);
            let mut pts = vec![[0.0, 0.0, 0.0]];
            pts.extend(
                data.body_pose
                    .iter()
                    .map(|x| [x.translation.x, x.translation.y, x.translation.z]),
            );
            let tip = frame_pose(model, &data, model.tip()).translation;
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
        })
        .collect()
}

/// What ran and what it gave, written beside the log (`record.json`): with the log, enough to
/// draw every figure and the report of a run, whichever robot ran it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// The task's name.
    pub task: String,
    /// What the task shows.
    pub description: String,
    /// The robot model (`iiwa14` or the URDF given).
    pub robot: String,
    /// How torques reached the robot.
    pub actuation: Actuation,
    /// Control period (s).
    pub control_period_s: f64,
    /// The configuration the run started from (rad).
    pub start_q_rad: Vec<f64>,
    /// The table's height (m), when the scene has one.
    pub table_height_m: Option<f64>,
    /// Per phase run.
    pub phases: Vec<PhaseRecord>,
    /// Why the run stopped early, and when (robot time, s).
    pub fault: Option<(String, f64)>,
    /// Demonstrated paths of the DMP terms (world x, y in m).
    pub demonstrations: Vec<Vec<[f64; 2]>>,
    /// The DMPs' reproductions of them (world x, y in m).
    pub reproductions: Vec<Vec<[f64; 2]>>,
    /// Ink on the canvas at the end of each phase (world x, y in m).
    pub ink_after_phase: Vec<Vec<[f64; 2]>>,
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
    /// Its figures (units in the names).
    pub metrics: BTreeMap<String, f64>,
}

impl TaskRun {
    /// The record of this run of `spec`.
    pub fn record(&self, spec: &TaskSpec) -> RunRecord {
        let phases = spec
            .phases
            .iter()
            .zip(&self.phases)
            .map(|(phase, result)| PhaseRecord {
                name: result.name.clone(),
                span_s: result.span_s,
                rows: result.rows,
                submovements_s: submovement_spans(phase, result.span_s.0),
                metrics: result.metrics.clone(),
            })
            .collect();
        RunRecord {
            task: self.name.clone(),
            description: spec.description.clone(),
            robot: spec.robot.model.clone(),
            actuation: spec.actuation,
            control_period_s: spec.control_period_s,
            start_q_rad: self.start_q.clone(),
            table_height_m: spec.environment.table.map(|t| t.height_m),
            phases,
            fault: self.fault.map(|(f, t)| (f.to_string(), t)),
            demonstrations: self.demonstrations.clone(),
            reproductions: self.reproductions.clone(),
            ink_after_phase: self.ink_after_phase.clone(),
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
