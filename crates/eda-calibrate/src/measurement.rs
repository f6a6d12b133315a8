//! A measured run and its replay in the simulator: joint residuals for the fit, and the tool's
//! path, measured and simulated, beside the virtual one.

use eda::log::{Axis, Log, Quantity, Spatial};
use eda::Model;
use eda_sim::{PreparedTask, TaskSpec};
use eda_task::{Backend, TaskCache, TaskOptions, TaskRun};
use nalgebra::Vector3;

use crate::Param;

/// A measured run: its task and the logged joint positions, with the logged commanded torques
/// and virtual tool positions when the log has them.
#[derive(Clone, Debug)]
pub struct Measurement {
    /// The task the arm ran.
    pub spec: TaskSpec,
    /// Logged times (s from phase 0's first tick: an eda log's from its first row, another
    /// controller's `t` from the task's start).
    pub times: Vec<f64>,
    /// Logged q (rad), row-major: n per time.
    pub q: Vec<f64>,
    /// Joints.
    pub n: usize,
    /// Logged commanded joint torques (N·m, without gravity), n per time.
    pub tau: Option<Vec<f64>>,
    /// Logged virtual position of the first position element (m), per time.
    pub x0: Option<Vec<[f64; 3]>>,
    /// Without `x0`: the virtual position the task gives at the logged times, replayed once
    /// with the model's values, so that the arm's tracking error is the same for every fit.
    virtual_path: Option<Vec<[f64; 3]>>,
    /// The task's DMP terms, learned once for every replay (a changed `spec` learns anew).
    cache: TaskCache,
    /// When set, a replay stops before its next tick (SIGINT, SIGTERM): the fit ends with
    /// what it had ([`crate::FitEnd::Interrupted`]).
    pub stop: Option<std::sync::Arc<std::sync::atomic::AtomicBool>>,
}

/// The task prepared for the simulator (refused here when invalid, not at every replay), for
/// its learned DMP terms.
fn learned(spec: &TaskSpec) -> Result<TaskCache, eda_task::TaskError> {
    Ok(eda_sim::prepare(spec.clone())?.cache().clone())
}

/// How far (m) a log's virtual position may stray from the task's before the log is refused
/// as not a run of that task.
pub const VIRTUAL_TOLERANCE_M: f64 = 1e-3;

/// A logged time within the simulated run: rows a and b around it and the weight of b; `None`
/// past the run's end or its fault.
pub(crate) type Sample = Option<(usize, usize, f64)>;

impl Measurement {
    /// From an eda log (any decimation: the fit compares at the logged times).
    pub fn from_log(spec: TaskSpec, log: &Log) -> Result<Self, String> {
        let n = log.layout.joints();
        let q0 = log
            .find(Quantity::JointPosition(0))
            .ok_or("the log has no q1_rad column")?;
        let t = log
            .find(Quantity::Time)
            .ok_or("the log has no t_s column")?;
        if log.rows() < 2 || n == 0 {
            return Err("the log needs two rows of joint positions".into());
        }
        let model = eda_task::build::build_model(&spec).map_err(|e| e.to_string())?;
        if n != model.dof() {
            return Err(format!(
                "the log has {n} joints' columns, but {} has {} joints",
                spec.origin,
                model.dof()
            ));
        }
        // each joint's q (and τ) in its own column, in order, as eda writes them
        let in_order = |first: usize, of: fn(usize) -> Quantity| {
            (0..n).all(|i| log.find(of(i)) == Some(first + i))
        };
        if !in_order(q0, Quantity::JointPosition) {
            return Err(format!(
                "the log's columns q1_rad … q{n}_rad are not in order"
            ));
        }
        if let Some(c) = log.find(Quantity::JointTorque(0)) {
            if !in_order(c, Quantity::JointTorque) {
                return Err(format!(
                    "the log's columns tau1_nm … tau{n}_nm are not in order"
                ));
            }
        }
        let rows = 0..log.rows();
        let t_at = |k: usize| log.row(k)[t];
        if let Some(k) = (1..log.rows())
            .find(|&k| t_at(k).partial_cmp(&t_at(k - 1)) != Some(std::cmp::Ordering::Greater))
        {
            return Err(format!("the log's time does not increase at row {}", k + 1));
        }
        // from the first row, phase 0's first tick (any approach is in approach.csv, not in the task's log)
        let t0 = log.row(0)[t];
        let times = rows.clone().map(|k| log.row(k)[t] - t0).collect();
        let q = rows
            .clone()
            .flat_map(|k| log.row(k)[q0..q0 + n].to_vec())
            .collect();
        let tau = log.find(Quantity::JointTorque(0)).map(|c| {
            rows.clone()
                .flat_map(|k| log.row(k)[c..c + n].to_vec())
                .collect()
        });
        let x0 = virtual_columns(log).map(|c| {
            rows.map(|k| {
                let r = log.row(k);
                [r[c[0]], r[c[1]], r[c[2]]]
            })
            .collect()
        });
        Ok(Self {
            cache: learned(&spec).map_err(|e| e.to_string())?,
            stop: None,
            spec,
            times,
            q,
            n,
            tau,
            x0,
            virtual_path: None,
        })
    }

    /// From a CSV of another controller's log: a header `t, q1, …, qn`, then optionally
    /// `tau1 … taun` (the commanded torques, N·m, without gravity) and `x0_x, x0_y, x0_z` (the
    /// first position element's virtual position, m), in that order; more columns after them
    /// are ignored. `t` in s from the task's start, q in rad; one row per sample, any spacing.
    pub fn from_external_csv(spec: TaskSpec, text: &str, origin: &str) -> Result<Self, String> {
        let mut lines = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty());
        let (_, header) = lines.next().ok_or(format!("{origin}: empty"))?;
        let names: Vec<&str> = header.split(',').map(str::trim).collect();
        if names.first() != Some(&"t") {
            return Err(format!(
                "{origin}:1: the first column must be `t` (s), then q1 … qn (rad)"
            ));
        }
        let run = |prefix: &str, from: usize| {
            names[from..]
                .iter()
                .enumerate()
                .take_while(|(i, c)| **c == format!("{prefix}{}", i + 1))
                .count()
        };
        let n = run("q", 1);
        if n == 0 {
            return Err(format!("{origin}:1: no q1 column after t"));
        }
        let has_tau = match run("tau", 1 + n) {
            0 => false,
            k if k == n => true,
            k => {
                return Err(format!(
                    "{origin}:1: {k} tau columns for {n} joints (give tau1 … tau{n} or none)"
                ))
            }
        };
        let at = 1 + n + if has_tau { n } else { 0 };
        let has_x0 = names.get(at..at + 3) == Some(&["x0_x", "x0_y", "x0_z"][..]);
        let width = at + if has_x0 { 3 } else { 0 };
        let model = eda_task::build::build_model(&spec).map_err(|e| format!("{origin}: {e}"))?;
        if model.dof() != n {
            return Err(format!(
                "{origin}: {n} joint columns, but {} has {} joints",
                spec.origin,
                model.dof()
            ));
        }
        let (mut times, mut q, mut tau, mut x0) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for (k, line) in lines {
            let values: Vec<f64> = line
                .split(',')
                .take(width)
                .map(|v| v.trim().parse::<f64>())
                .collect::<Result<_, _>>()
                .map_err(|e| format!("{origin}:{}: {e}", k + 1))?;
            if values.len() != width || values.iter().any(|v| !v.is_finite()) {
                return Err(format!("{origin}:{}: needs {width} finite values", k + 1));
            }
            if times.last().is_some_and(|t: &f64| values[0] <= *t) {
                return Err(format!("{origin}:{}: time does not increase", k + 1));
            }
            if let Some(e) = beyond_limits(&model, &values[1..1 + n]) {
                return Err(format!("{origin}:{}: {e}", k + 1));
            }
            times.push(values[0]);
            q.extend_from_slice(&values[1..1 + n]);
            if has_tau {
                tau.extend_from_slice(&values[1 + n..1 + 2 * n]);
            }
            if has_x0 {
                x0.push([values[at], values[at + 1], values[at + 2]]);
            }
        }
        if times.len() < 2 {
            return Err(format!("{origin}: needs at least two samples"));
        }
        within_phases(&spec, &times, origin)?;
        Ok(Self {
            cache: learned(&spec).map_err(|e| format!("{origin}: {e}"))?,
            stop: None,
            spec,
            times,
            q,
            n,
            tau: has_tau.then_some(tau),
            x0: has_x0.then_some(x0),
            virtual_path: None,
        }
        .with_virtual_path())
    }

    /// Without logged virtual positions, keep the task's at the logged times (replayed with
    /// the model's values).
    fn with_virtual_path(mut self) -> Self {
        if self.x0.is_none() {
            self.virtual_path = self.replay_with(&[], &[], false).ok().map(|r| r.virtual_);
        }
        self
    }

    pub(crate) fn measured(&self, k: usize) -> &[f64] {
        &self.q[k * self.n..(k + 1) * self.n]
    }

    /// The task run in the simulator with plant parameters `values` (`None`: it was refused).
    pub fn simulate(&self, params: &[Param], values: &[f64]) -> Option<TaskRun> {
        let mut spec = self.spec.clone();
        for (p, x) in params.iter().zip(values) {
            p.set(&mut spec.environment.sim, self.n, *x);
        }
        let mut task =
            PreparedTask::with_cache(spec, Backend::Simulator, self.cache.clone()).ok()?;
        let options = TaskOptions {
            stop: self.stop.clone(),
            ..TaskOptions::default()
        };
        eda_sim::task::run_task_cached(&mut task, &options).ok()
    }

    /// Each logged time within `run`'s log, both from phase 0's first tick (the simulated run's
    /// approach, whose length depends on where the arm settled, is not counted).
    pub(crate) fn samples(&self, run: &TaskRun) -> Vec<Sample> {
        let mut ts = run.log.values(Quantity::Time);
        let t0 = ts.first().copied().unwrap_or(0.0);
        ts.iter_mut().for_each(|t| *t -= t0);
        let end = run.fault.as_ref().map_or(f64::INFINITY, |(_, t)| *t - t0);
        self.times
            .iter()
            .map(|&t| {
                let j = ts.partition_point(|&s| s < t);
                if t > end || ts.is_empty() || j >= ts.len() && t > ts[ts.len() - 1] + 1e-9 {
                    return None;
                }
                // linear interpolation between the simulated ticks around t
                let (a, b) = (j.saturating_sub(1), j.min(ts.len() - 1));
                let w = if b > a {
                    ((t - ts[a]) / (ts[b] - ts[a])).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                Some((a, b, w))
            })
            .collect()
    }

    /// Simulated minus measured q of every joint at the logged times for plant parameters
    /// `values` (the figure the output reports per log); after a fault, 1 rad per entry.
    pub fn residuals(&self, params: &[Param], values: &[f64]) -> Vec<f64> {
        let Some(run) = self.simulate(params, values) else {
            return vec![1.0; self.n * self.times.len()];
        };
        let q0 = run.log.find(Quantity::JointPosition(0)).unwrap_or(2);
        let mut r = Vec::with_capacity(self.n * self.times.len());
        for (k, s) in self.samples(&run).into_iter().enumerate() {
            let Some((a, b, w)) = s else {
                r.extend(std::iter::repeat_n(1.0, self.n));
                continue;
            };
            let (ra, rb) = (run.log.row(a), run.log.row(b));
            let measured = self.measured(k);
            r.extend((0..self.n).map(|i| ra[q0 + i] + w * (rb[q0 + i] - ra[q0 + i]) - measured[i]));
        }
        r
    }

    /// Each phase's tool frame: its first position element's (`None`: the model's tip).
    fn frames(&self, model: &Model) -> Vec<Option<eda::FrameId>> {
        self.spec
            .phases
            .iter()
            .map(|p| {
                p.position
                    .first()
                    .and_then(|e| model.frame_id(&e.frame).ok())
            })
            .collect()
    }

    /// The replay with plant parameters `values`: the tool's measured, simulated and virtual
    /// paths at the logged times. The tool is each phase's first position element's frame (the
    /// model's tip in a phase without one, which has no virtual tool position).
    pub fn replay(&self, params: &[Param], values: &[f64]) -> Result<Replay, String> {
        self.replay_with(params, values, true)
    }

    /// [`Self::replay`], its virtual path the log's own (`logged`, when the log has one) or
    /// the simulated run's.
    fn replay_with(
        &self,
        params: &[Param],
        values: &[f64],
        logged: bool,
    ) -> Result<Replay, String> {
        let model = eda_task::build::build_model(&self.spec).map_err(|e| e.to_string())?;
        let frames = self.frames(&model);
        let mut tool = Tool::new(&model);
        let nan = [f64::NAN; 3];
        let measured_at = |tool: &mut Tool, k: usize, f| tool.at(self.measured(k), f);
        // the log's own virtual path (logged, or the task's on the model's values) where the
        // replay has no sample: the arm's tracking error does not depend on the replay
        let own = self.x0.as_ref().or(self.virtual_path.as_ref());
        let own_at = |k: usize| own.filter(|_| logged).map_or(nan, |v| v[k]);
        let Some(run) = self.simulate(params, values) else {
            let k = self.times.len();
            let mut out = Replay::empty(self, Some("the simulator refused the task".into()));
            out.measured = (0..k)
                .map(|k| measured_at(&mut tool, k, frames[0]))
                .collect();
            out.simulated = vec![nan; k];
            out.virtual_ = (0..k).map(own_at).collect();
            return Ok(out);
        };
        let (q0, phase) = (
            run.log.find(Quantity::JointPosition(0)).unwrap_or(2),
            run.log.find(Quantity::Phase),
        );
        let x0_cols = virtual_columns(&run.log);
        let tau_col = run.log.find(Quantity::JointTorque(0));
        let fault = run.fault_line();
        let mut out = Replay::empty(self, fault);
        let (mut tau_sq, mut tau_count) = (0.0, 0usize);
        for (k, s) in self.samples(&run).into_iter().enumerate() {
            let Some((a, b, w)) = s else {
                out.measured.push(measured_at(&mut tool, k, frames[0]));
                out.simulated.push(nan);
                out.virtual_.push(own_at(k));
                continue;
            };
            let (ra, rb) = (run.log.row(a), run.log.row(b));
            let lerp = |c: usize| ra[c] + w * (rb[c] - ra[c]);
            let frame = frame_at(&frames, phase, ra);
            let q: Vec<f64> = (0..self.n).map(|i| lerp(q0 + i)).collect();
            out.measured.push(measured_at(&mut tool, k, frame));
            out.simulated.push(tool.at(&q, frame));
            // the log's own virtual position when it has one: the arm's tracking error is then
            // the log's alone, whatever the plant replayed
            out.virtual_
                .push(match (own.filter(|_| logged), &x0_cols, frame) {
                    (Some(own), _, Some(_)) => own[k],
                    (None, Some(c), Some(_)) => [lerp(c[0]), lerp(c[1]), lerp(c[2])],
                    _ => nan,
                });
            if let (Some(logged), Some(c)) = (&self.tau, tau_col) {
                for i in 0..self.n {
                    let d = lerp(c + i) - logged[k * self.n + i];
                    tau_sq += d * d;
                    tau_count += 1;
                }
            }
        }
        out.torque_rms_nm = (tau_count > 0).then(|| (tau_sq / tau_count as f64).sqrt());
        Ok(out)
    }

    /// The log's own virtual positions against the task's (the simulated run's, which do not
    /// depend on the plant): farther apart than [`VIRTUAL_TOLERANCE_M`] anywhere, the log is
    /// not a run of this task (or its clock is offset). Nothing to check without them.
    pub fn check_virtual(&self) -> Result<(), String> {
        let Some(logged) = &self.x0 else {
            return Ok(());
        };
        let replay = self.replay_with(&[], &[], false)?;
        let worst = logged
            .iter()
            .zip(&replay.virtual_)
            .zip(&self.times)
            .filter(|((_, v), _)| v[0].is_finite())
            .map(|((l, v), t)| (distance(l, v), *t))
            .fold((0.0, 0.0), |a, b| if b.0 > a.0 { b } else { a });
        if worst.0 > VIRTUAL_TOLERANCE_M {
            return Err(format!(
                "its virtual position is {:.1} mm from the task's at t = {:.3} s (more than {} mm): not a run of this task, or its clock is offset",
                worst.0 * 1e3,
                worst.1,
                VIRTUAL_TOLERANCE_M * 1e3
            ));
        }
        Ok(())
    }

    /// The tool position error of the simulated run against the measured one at the logged
    /// times, RMS and max (m), for plant parameters `values`.
    pub fn tool_error(&self, params: &[Param], values: &[f64]) -> Result<(f64, f64), String> {
        let r = self.replay(params, values)?;
        Ok((r.error_rms(), r.error_max()))
    }
}

/// The tool frame of a simulated log row: its phase's (column `phase`), the first phase's when
/// the log has no phase column.
/// Refuse logged times outside the task's phases (from 0 to the sum of their durations, a
/// period either side): a log whose clock does not start at phase 0's first tick, or that
/// runs on past the task, is compared with nothing the simulator ran.
fn within_phases(spec: &TaskSpec, times: &[f64], origin: &str) -> Result<(), String> {
    let end: f64 = spec.phases.iter().map(|p| p.duration_s).sum();
    let slack = spec.control_period_s;
    let outside = |t: f64| t < -slack || t > end + slack;
    let (Some(&first), Some(&last)) = (times.first(), times.last()) else {
        return Ok(());
    };
    if outside(first) || outside(last) {
        return Err(format!(
            "{origin}: its times run from {first} to {last} s, and the task's phases from 0 to {end} s: t counts from phase 0's first tick (shift the log's clock, or cut the rows outside)"
        ));
    }
    Ok(())
}

/// How far past a joint's limit a logged position may lie (rad): a robot's encoders never
/// report farther, so a value beyond is not a measurement.
const LIMIT_SLACK_RAD: f64 = 0.1;

/// The first logged position of `q` beyond `model`'s joint limits (with [`LIMIT_SLACK_RAD`]),
/// as a message.
fn beyond_limits(model: &Model, q: &[f64]) -> Option<String> {
    let (i, (x, j)) = q
        .iter()
        .zip(model.joints())
        .enumerate()
        .find(|(_, (x, j))| **x < j.lower - LIMIT_SLACK_RAD || **x > j.upper + LIMIT_SLACK_RAD)?;
    let x = if x.abs() < 1e6 {
        x.to_string()
    } else {
        format!("{x:e}")
    };
    Some(format!(
        "q{} = {x} rad lies beyond joint '{}''s limits [{}, {}] rad by more than {LIMIT_SLACK_RAD} rad: not a measurement of this arm",
        i + 1,
        j.name,
        j.lower,
        j.upper
    ))
}

fn frame_at(
    frames: &[Option<eda::FrameId>],
    phase: Option<usize>,
    row: &[f64],
) -> Option<eda::FrameId> {
    frames[phase.map_or(0, |c| row[c] as usize).min(frames.len() - 1)]
}

/// The log's columns of the first position element's virtual position.
fn virtual_columns(log: &Log) -> Option<[usize; 3]> {
    let c = |axis| {
        log.find(Quantity::Spatial {
            signal: Spatial::VirtualPosition,
            element: 0,
            axis,
        })
    };
    Some([c(Axis::X)?, c(Axis::Y)?, c(Axis::Z)?])
}

fn distance(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    (Vector3::from(*a) - Vector3::from(*b)).norm()
}

/// Frame poses by forward kinematics.
pub(crate) struct Tool<'a> {
    model: &'a Model,
    data: eda::Data,
}

impl<'a> Tool<'a> {
    pub(crate) fn new(model: &'a Model) -> Self {
        Self {
            model,
            data: eda::Data::new(model),
        }
    }

    /// `frame`'s position at `q` (the model's tip for `None`).
    pub(crate) fn at(&mut self, q: &[f64], frame: Option<eda::FrameId>) -> [f64; 3] {
        self.pose(q, frame.unwrap_or(self.model.tip()))
            .translation
            .into()
    }

    /// `frame`'s pose at `q`.
    pub(crate) fn pose(&mut self, q: &[f64], frame: eda::FrameId) -> eda::spatial::Pose {
        eda::kinematics::forward_kinematics(self.model, &mut self.data, q);
        eda::kinematics::frame_pose(self.model, &self.data, frame)
    }
}

/// A log replayed: at each logged time the tool where it was measured, where the simulator put
/// it, and where the virtual trajectory put it (NaN when not simulated, after a fault, or in a
/// phase without a position element).
#[derive(Clone, Debug, PartialEq)]
pub struct Replay {
    /// The logged times (s).
    pub times: Vec<f64>,
    /// The tool from the measured q (m, world).
    pub measured: Vec<[f64; 3]>,
    /// The tool from the simulated q.
    pub simulated: Vec<[f64; 3]>,
    /// The virtual tool position x0.
    pub virtual_: Vec<[f64; 3]>,
    /// The simulated run's fault, if it faulted; or why it was not run.
    pub fault: Option<String>,
    /// RMS of simulated minus logged commanded torque (N·m), when the log has torques.
    pub torque_rms_nm: Option<f64>,
}

impl Replay {
    /// No samples yet, at `m`'s logged times.
    fn empty(m: &Measurement, fault: Option<String>) -> Self {
        Self {
            times: m.times.clone(),
            measured: Vec::new(),
            simulated: Vec::new(),
            virtual_: Vec::new(),
            fault,
            torque_rms_nm: None,
        }
    }

    fn rms(pairs: impl Iterator<Item = f64>) -> f64 {
        let (s, k) = pairs
            .filter(|d| d.is_finite())
            .fold((0.0, 0usize), |(s, k), d| (s + d * d, k + 1));
        if k == 0 {
            f64::NAN
        } else {
            (s / k as f64).sqrt()
        }
    }

    /// |simulated − measured| at each logged time (m; NaN where not simulated).
    pub fn errors(&self) -> Vec<f64> {
        self.simulated
            .iter()
            .zip(&self.measured)
            .map(|(s, m)| distance(s, m))
            .collect()
    }

    /// |measured − virtual| at each logged time: the arm's own tracking error (m).
    pub fn tracking(&self) -> Vec<f64> {
        self.measured
            .iter()
            .zip(&self.virtual_)
            .map(|(m, v)| distance(m, v))
            .collect()
    }

    /// RMS prediction error (m) over the simulated samples; a fault's lost samples count 1 m.
    pub fn error_rms(&self) -> f64 {
        Self::rms(
            self.errors()
                .into_iter()
                .map(|d| if d.is_nan() { 1.0 } else { d }),
        )
    }

    /// The largest prediction error (m).
    pub fn error_max(&self) -> f64 {
        self.errors()
            .into_iter()
            .map(|d| if d.is_nan() { 1.0 } else { d })
            .fold(0.0, f64::max)
    }

    /// RMS measured tracking error (m), NaN when no phase has a virtual tool position.
    pub fn tracking_rms(&self) -> f64 {
        Self::rms(self.tracking().into_iter())
    }
}
