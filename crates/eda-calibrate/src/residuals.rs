//! What a fit compares, in the task's terms: the paths of the frames the task controls
//! (position, and orientation where it controls one) and the joints it controls, each divided by
//! the size that counts as one ([`Weights`]). A redundant arm's self-motion, which the task
//! leaves free, enters only when asked for (`joints=all`): fitted to, it spends the
//! parameters on drift the task does not control.

use eda::{FrameId, Model};
use eda_sim::TaskSpec;

use crate::measurement::Tool;
use crate::{Measurement, Param};

/// The size of each kind of residual that counts as one (a fit adds their squares).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Weights {
    /// The tool's position (m): each phase's first position element's frame.
    pub position_m: f64,
    /// The tool's orientation (rad): each phase's first orientation element's frame.
    pub orientation_rad: f64,
    /// Joint positions (rad), in the phases that control the joints (a joint impedance, a
    /// null-space posture).
    pub joint_rad: f64,
    /// Every joint in every phase, the null space included.
    pub all_joints: bool,
}

impl Default for Weights {
    /// 1 mm, 0.01 rad (0.57°), 0.01 rad in the phases that control the joints.
    fn default() -> Self {
        Self {
            position_m: 1e-3,
            orientation_rad: 1e-2,
            joint_rad: 1e-2,
            all_joints: false,
        }
    }
}

impl Weights {
    /// From `position=M`, `orientation=RAD`, `joint=RAD` and `joints=all` (or `controlled`),
    /// the defaults for what is not given.
    pub fn parse(items: &[String]) -> Result<Self, String> {
        let mut w = Self::default();
        for item in items {
            let (key, value) = item
                .split_once('=')
                .ok_or_else(|| format!("'{item}': give KEY=VALUE"))?;
            let size = || -> Result<f64, String> {
                let v: f64 = value
                    .trim()
                    .parse()
                    .map_err(|_| format!("{key}: '{value}' is not a number"))?;
                if v.is_finite() && v > 0.0 && v <= 10.0 {
                    Ok(v)
                } else {
                    Err(format!("{key} = {value}: a size above 0 and at most 10"))
                }
            };
            match key.trim() {
                "position" => w.position_m = size()?,
                "orientation" => w.orientation_rad = size()?,
                "joint" => w.joint_rad = size()?,
                "joints" => {
                    w.all_joints = match value.trim() {
                        "all" => true,
                        "controlled" => false,
                        other => return Err(format!("joints = {other}: all or controlled")),
                    }
                }
                other => {
                    return Err(format!(
                        "'{other}' is not one of position, orientation, joint, joints"
                    ))
                }
            }
        }
        Ok(w)
    }

    /// In words, for the output and the report.
    pub fn describe(&self) -> String {
        let joints = if self.all_joints {
            "every joint"
        } else {
            "the joints a phase controls"
        };
        format!(
            "tool position per {} mm, orientation per {} rad, {joints} per {} rad",
            self.position_m * 1e3,
            self.orientation_rad,
            self.joint_rad
        )
    }
}

/// What one phase's logged times are compared by.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Compared {
    /// The frame whose position is compared.
    pub position: Option<FrameId>,
    /// The frame whose orientation is compared.
    pub orientation: Option<FrameId>,
    /// Whether the joints are.
    pub joints: bool,
}

impl Compared {
    /// Residuals per logged time for an arm of `n` joints.
    pub fn len(&self, n: usize) -> usize {
        3 * usize::from(self.position.is_some())
            + 3 * usize::from(self.orientation.is_some())
            + if self.joints { n } else { 0 }
    }
}

/// Per phase of `spec`, what `weights` compare.
pub(crate) fn compared(spec: &TaskSpec, model: &Model, weights: &Weights) -> Vec<Compared> {
    spec.phases
        .iter()
        .map(|p| Compared {
            position: p
                .position
                .first()
                .and_then(|e| model.frame_id(&e.frame).ok()),
            orientation: p
                .orientation
                .first()
                .and_then(|e| model.frame_id(&e.frame).ok()),
            joints: weights.all_joints || !p.joint_impedance.is_empty() || p.null_space.is_some(),
        })
        .collect()
}

/// The phase a time from phase 0's first tick falls in, by the phases' durations.
pub(crate) fn phase_at(spec: &TaskSpec, t: f64) -> usize {
    let mut end = 0.0;
    for (i, p) in spec.phases.iter().enumerate() {
        end += p.duration_s;
        if t < end {
            return i;
        }
    }
    spec.phases.len().saturating_sub(1)
}

impl Measurement {
    /// What a fit minimises: at each logged time, in its phase, the compared frames' simulated
    /// minus measured position (per `weights.position_m`) and orientation (the rotation
    /// vector of R_measuredᵀ R_simulated, per `weights.orientation_rad`), and the compared
    /// joints' simulated minus measured q (per `weights.joint_rad`). Where the simulated run
    /// has no sample (a fault, a refusal), each entry is 1 m or 1 rad, scaled alike. The
    /// layout depends on the task and the logged times alone, never on `values`.
    pub fn fit_residuals(&self, params: &[Param], values: &[f64], weights: &Weights) -> Vec<f64> {
        let Ok(model) = eda_task::build::build_model(&self.spec) else {
            return Vec::new();
        };
        let compared = compared(&self.spec, &model, weights);
        let phases: Vec<Compared> = self
            .times
            .iter()
            .map(|&t| compared[phase_at(&self.spec, t)])
            .collect();
        let scales = |c: &Compared, out: &mut Vec<f64>, unit: f64| {
            let (p, o) = (unit / weights.position_m, unit / weights.orientation_rad);
            if c.position.is_some() {
                out.extend([p; 3]);
            }
            if c.orientation.is_some() {
                out.extend([o; 3]);
            }
            if c.joints {
                out.extend(std::iter::repeat_n(unit / weights.joint_rad, self.n));
            }
        };
        let Some(run) = self.simulate(params, values) else {
            let mut r = Vec::new();
            phases.iter().for_each(|c| scales(c, &mut r, 1.0));
            return r;
        };
        let mut tool = Tool::new(&model);
        let mut pose = |q: &[f64], f: FrameId| tool.pose(q, f);
        let q0 = run
            .log
            .find(eda::log::Quantity::JointPosition(0))
            .unwrap_or(2);
        let mut q = vec![0.0; self.n];
        let mut r = Vec::with_capacity(phases.iter().map(|c| c.len(self.n)).sum());
        for ((k, s), c) in self.samples(&run).into_iter().enumerate().zip(&phases) {
            let Some((a, b, w)) = s else {
                scales(c, &mut r, 1.0);
                continue;
            };
            let (ra, rb) = (run.log.row(a), run.log.row(b));
            for (i, qi) in q.iter_mut().enumerate() {
                *qi = ra[q0 + i] + w * (rb[q0 + i] - ra[q0 + i]);
            }
            let measured = self.measured(k);
            if let Some(f) = c.position {
                let (sim, real) = (pose(&q, f).translation, pose(measured, f).translation);
                r.extend((0..3).map(|d| (sim[d] - real[d]) / weights.position_m));
            }
            if let Some(f) = c.orientation {
                let (sim, real) = (pose(&q, f).rotation, pose(measured, f).rotation);
                let e = eda::spatial::so3::log(&(real.inverse() * sim));
                r.extend((0..3).map(|d| e[d] / weights.orientation_rad));
            }
            if c.joints {
                r.extend((0..self.n).map(|i| (q[i] - measured[i]) / weights.joint_rad));
            }
        }
        r
    }
}
