//! # eda-calibrate: the simulated arm fitted to a real one's logs
//!
//! Each log is a measured run of an arm under the controller its task file describes. A fit
//! replays that closed loop in eda's simulator with candidate plant parameters (per-joint
//! rotor-inertia scale, viscous and Coulomb friction, an unmodelled payload's mass:
//! `[environment.sim]`'s `armature_scale`, `joint_viscous_friction`, `joint_coulomb_friction`,
//! `payload`) and minimises the difference between simulated and measured joint positions at
//! the logged times, over all logs at once, within bounds, by Levenberg–Marquardt on
//! forward-difference Jacobians whose columns run in parallel. A candidate that faults (a joint
//! limit, say) is penalised (its residuals after the fault count 1 rad each), never an abort.
//! Uncertainties come from the Jacobian at the optimum; a parameter whose uncertainty exceeds
//! 5 % of its value (or of 0.1 near zero) is reported as not excited by the logs.

use eda::log::{Log, Quantity};
use eda_task::scene::{Payload, SimSpec};
use eda_task::{TaskOptions, TaskSpec};
use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;

/// One fitted parameter of the simulated arm.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Param {
    /// Joint i's rotor inertia as a factor of the model's.
    Armature(usize),
    /// Joint i's viscous friction (N·m·s/rad).
    Viscous(usize),
    /// Joint i's Coulomb friction (N·m).
    Coulomb(usize),
    /// The payload's mass (kg), at the tip frame's origin unless the task's sim gives its place.
    PayloadMass,
    /// The torque loop's first-order lag (s).
    TorqueLag,
}

impl Param {
    /// Its name (`armature_scale[2]`, `joint_viscous_friction[0]`, `payload.mass_kg`).
    pub fn name(&self) -> String {
        match self {
            Param::Armature(i) => format!("armature_scale[{i}]"),
            Param::Viscous(i) => format!("joint_viscous_friction[{i}]"),
            Param::Coulomb(i) => format!("joint_coulomb_friction[{i}]"),
            Param::PayloadMass => "payload.mass_kg".into(),
            Param::TorqueLag => "torque_lag_s".into(),
        }
    }

    /// A size below which the parameter counts as near zero (for steps and the excitation
    /// test).
    pub fn typical(&self) -> f64 {
        match self {
            Param::TorqueLag => 1e-3,
            _ => 0.1,
        }
    }

    /// The range searched.
    pub fn bounds(&self) -> (f64, f64) {
        match self {
            Param::Armature(_) => (0.05, 10.0),
            Param::Viscous(_) | Param::Coulomb(_) => (0.0, 100.0),
            Param::PayloadMass => (0.0, 50.0),
            Param::TorqueLag => (0.0, 0.1),
        }
    }

    /// Its value in `sim` for an arm of n joints.
    pub fn get(&self, sim: &SimSpec) -> f64 {
        let at = |v: &Option<Vec<f64>>, i: usize, all: f64| v.as_ref().map_or(all, |v| v[i]);
        match *self {
            Param::Armature(i) => at(&sim.armature_scale, i, 1.0),
            Param::Viscous(i) => at(&sim.joint_viscous_friction, i, sim.viscous_friction),
            Param::Coulomb(i) => at(&sim.joint_coulomb_friction, i, sim.coulomb_friction),
            Param::PayloadMass => sim.payload.map_or(0.0, |p| p.mass_kg),
            Param::TorqueLag => sim.torque_lag_s,
        }
    }

    /// Set it in `sim` for an arm of n joints.
    pub fn set(&self, sim: &mut SimSpec, n: usize, x: f64) {
        let put = |v: &mut Option<Vec<f64>>, i: usize, all: f64| {
            v.get_or_insert_with(|| vec![all; n])[i] = x;
        };
        match *self {
            Param::Armature(i) => put(&mut sim.armature_scale, i, 1.0),
            Param::Viscous(i) => put(&mut sim.joint_viscous_friction, i, sim.viscous_friction),
            Param::Coulomb(i) => put(&mut sim.joint_coulomb_friction, i, sim.coulomb_friction),
            Param::PayloadMass => {
                let com_m = sim.payload.map_or([0.0; 3], |p| p.com_m);
                sim.payload = Some(Payload { mass_kg: x, com_m });
            }
            Param::TorqueLag => sim.torque_lag_s = x,
        }
    }

    /// The parameters of a group: `armature`, `viscous`, `coulomb` (one per joint), `payload`,
    /// `lag`.
    pub fn group(name: &str, n: usize) -> Result<Vec<Param>, String> {
        Ok(match name {
            "armature" => (0..n).map(Param::Armature).collect(),
            "viscous" => (0..n).map(Param::Viscous).collect(),
            "coulomb" => (0..n).map(Param::Coulomb).collect(),
            "payload" => vec![Param::PayloadMass],
            "lag" => vec![Param::TorqueLag],
            other => {
                return Err(format!(
                    "'{other}' is not one of armature, viscous, coulomb, payload, lag"
                ))
            }
        })
    }
}

/// A measured run: its task and the logged joint positions.
#[derive(Clone, Debug)]
pub struct Measurement {
    /// The task the arm ran.
    pub spec: TaskSpec,
    /// Logged times (s, the run's robot time).
    pub times: Vec<f64>,
    /// Logged q (rad), row-major: n per time.
    pub q: Vec<f64>,
    /// Joints.
    pub n: usize,
}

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
        let times = (0..log.rows()).map(|k| log.row(k)[t]).collect();
        let q = (0..log.rows())
            .flat_map(|k| log.row(k)[q0..q0 + n].to_vec())
            .collect();
        Ok(Self { spec, times, q, n })
    }

    /// From a CSV of another controller's log: a header `t, q1, …, qn` (more columns are
    /// ignored; `t` in s from the task's start, q in rad), one row per sample, any spacing.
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
        let n = names
            .iter()
            .skip(1)
            .enumerate()
            .take_while(|(i, c)| **c == format!("q{}", i + 1))
            .count();
        if n == 0 {
            return Err(format!("{origin}:1: no q1 column after t"));
        }
        let (mut times, mut q) = (Vec::new(), Vec::new());
        for (k, line) in lines {
            let values: Vec<f64> = line
                .split(',')
                .take(n + 1)
                .map(|v| v.trim().parse::<f64>())
                .collect::<Result<_, _>>()
                .map_err(|e| format!("{origin}:{}: {e}", k + 1))?;
            if values.len() != n + 1 || values.iter().any(|v| !v.is_finite()) {
                return Err(format!("{origin}:{}: needs {} finite values", k + 1, n + 1));
            }
            if times.last().is_some_and(|t: &f64| values[0] <= *t) {
                return Err(format!("{origin}:{}: time does not increase", k + 1));
            }
            times.push(values[0]);
            q.extend_from_slice(&values[1..]);
        }
        if times.len() < 2 {
            return Err(format!("{origin}: needs at least two samples"));
        }
        Ok(Self { spec, times, q, n })
    }

    /// The tool (the model's tip frame) position error of the simulated run against the
    /// measured one at the logged times, RMS and max (m), for plant parameters `values`.
    pub fn tool_error(&self, params: &[Param], values: &[f64]) -> Result<(f64, f64), String> {
        let model = eda_task::build::build_model(&self.spec).map_err(|e| e.to_string())?;
        let tip = model.tip();
        let mut data = eda::Data::new(&model);
        let mut at = |q: &[f64]| {
            eda::kinematics::forward_kinematics(&model, &mut data, q);
            eda::kinematics::frame_pose(&model, &data, tip).translation
        };
        let r = self.residuals(params, values);
        let (mut sum, mut max) = (0.0f64, 0.0f64);
        for k in 0..self.times.len() {
            let measured = &self.q[k * self.n..(k + 1) * self.n];
            let simulated: Vec<f64> = measured
                .iter()
                .zip(&r[k * self.n..(k + 1) * self.n])
                .map(|(q, d)| q + d)
                .collect();
            let e = (at(&simulated) - at(measured)).norm();
            sum += e * e;
            max = max.max(e);
        }
        Ok(((sum / self.times.len() as f64).sqrt(), max))
    }

    /// Simulated minus measured q at the logged times for plant parameters `values`; after a
    /// fault, 1 rad per entry.
    pub fn residuals(&self, params: &[Param], values: &[f64]) -> Vec<f64> {
        let mut spec = self.spec.clone();
        for (p, x) in params.iter().zip(values) {
            p.set(&mut spec.environment.sim, self.n, *x);
        }
        let Ok(run) = eda_sim::run_task(&spec, &TaskOptions::default()) else {
            return vec![1.0; self.q.len()];
        };
        let ts = run.log.values(Quantity::Time);
        let q0 = run.log.find(Quantity::JointPosition(0)).unwrap_or(2);
        let end = run.fault.map_or(f64::INFINITY, |(_, t)| t);
        let mut r = Vec::with_capacity(self.q.len());
        for (k, &t) in self.times.iter().enumerate() {
            let measured = &self.q[k * self.n..(k + 1) * self.n];
            let j = ts.partition_point(|&s| s < t);
            if t > end || ts.is_empty() || j >= ts.len() && t > ts[ts.len() - 1] + 1e-9 {
                r.extend(std::iter::repeat_n(1.0, self.n));
                continue;
            }
            // linear interpolation between the simulated ticks around t
            let (a, b) = (j.saturating_sub(1), j.min(ts.len() - 1));
            let w = if b > a {
                ((t - ts[a]) / (ts[b] - ts[a])).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let (ra, rb) = (run.log.row(a), run.log.row(b));
            for i in 0..self.n {
                let sim = ra[q0 + i] + w * (rb[q0 + i] - ra[q0 + i]);
                r.push(sim - measured[i]);
            }
        }
        r
    }
}

/// What a fit found.
#[derive(Clone, Debug, PartialEq)]
pub struct Fit {
    /// The fitted parameters.
    pub params: Vec<Param>,
    /// Their fitted values.
    pub values: Vec<f64>,
    /// Their standard uncertainties (from the Jacobian at the optimum).
    pub std: Vec<f64>,
    /// Whether the logs excite each (uncertainty within 5 % of the value, or of 0.1).
    pub excited: Vec<bool>,
    /// RMS joint-position error per log (rad) before the fit and after.
    pub rms_before: Vec<f64>,
    /// After.
    pub rms_after: Vec<f64>,
    /// Levenberg–Marquardt iterations run.
    pub iterations: usize,
}

fn all_residuals(ms: &[Measurement], params: &[Param], x: &[f64]) -> Vec<f64> {
    ms.par_iter()
        .flat_map_iter(|m| m.residuals(params, x))
        .collect()
}

fn rms_per_log(ms: &[Measurement], params: &[Param], x: &[f64]) -> Vec<f64> {
    ms.par_iter()
        .map(|m| {
            let r = m.residuals(params, x);
            (r.iter().map(|v| v * v).sum::<f64>() / r.len() as f64).sqrt()
        })
        .collect()
}

/// Fit `params` of the simulated arm to `ms` from their values in the first task's sim.
pub fn fit(ms: &[Measurement], params: &[Param], max_iterations: usize) -> Result<Fit, String> {
    let first = ms.first().ok_or("no log to fit")?;
    // a lag starts at one control period: far below a substep the exact lag is no lag, and the
    // cost is flat there
    let period = first.spec.control_period_s;
    let mut x: Vec<f64> = params
        .iter()
        .map(|p| match p {
            Param::TorqueLag => p.get(&first.spec.environment.sim).max(period),
            _ => p.get(&first.spec.environment.sim),
        })
        .collect();
    let clamp = |x: &mut [f64]| {
        for (v, p) in x.iter_mut().zip(params) {
            let (lo, hi) = p.bounds();
            *v = v.clamp(lo, hi);
        }
    };
    clamp(&mut x);
    let rms_before = rms_per_log(ms, params, &x);
    let mut r = all_residuals(ms, params, &x);
    let cost = |r: &[f64]| r.iter().map(|v| v * v).sum::<f64>();
    let mut c = cost(&r);
    let mut lambda = 1e-3;
    let mut iterations = 0;
    let mut jac = jacobian(ms, params, &x, &r);
    while iterations < max_iterations {
        iterations += 1;
        let a = jac.transpose() * &jac;
        let g = jac.transpose() * DVector::from_column_slice(&r);
        let mut accepted = false;
        while lambda < 1e10 {
            let mut m = a.clone();
            for i in 0..m.nrows() {
                m[(i, i)] += lambda * a[(i, i)].max(1e-12);
            }
            let Some(step) = m.cholesky().map(|ch| ch.solve(&(-&g))) else {
                lambda *= 4.0;
                continue;
            };
            let mut trial: Vec<f64> = x.iter().zip(step.iter()).map(|(a, b)| a + b).collect();
            clamp(&mut trial);
            let rt = all_residuals(ms, params, &trial);
            let ct = cost(&rt);
            if ct < c {
                let gain = (c - ct) / c.max(1e-300);
                x = trial;
                r = rt;
                c = ct;
                lambda = (lambda / 3.0).max(1e-9);
                accepted = true;
                if gain < 1e-9 {
                    lambda = 1e10; // converged
                }
                break;
            }
            lambda *= 4.0;
        }
        if !accepted || lambda >= 1e10 {
            break;
        }
        jac = jacobian(ms, params, &x, &r);
    }
    let (m, p) = (r.len(), params.len());
    let sigma2 = c / (m.saturating_sub(p)).max(1) as f64;
    let cov = (jac.transpose() * &jac).try_inverse().map(|i| i * sigma2);
    let std: Vec<f64> = (0..p)
        .map(|i| {
            cov.as_ref()
                .map_or(f64::INFINITY, |c| c[(i, i)].max(0.0).sqrt())
        })
        .collect();
    let excited = x
        .iter()
        .zip(&std)
        .zip(params)
        .map(|((v, s), p)| *s <= 0.05 * v.abs().max(p.typical()))
        .collect();
    Ok(Fit {
        params: params.to_vec(),
        rms_after: rms_per_log(ms, params, &x),
        values: x,
        std,
        excited,
        rms_before,
        iterations,
    })
}

/// Forward-difference Jacobian of the residuals, its columns in parallel.
fn jacobian(ms: &[Measurement], params: &[Param], x: &[f64], r: &[f64]) -> DMatrix<f64> {
    let cols: Vec<Vec<f64>> = (0..params.len())
        .into_par_iter()
        .map(|i| {
            let (lo, hi) = params[i].bounds();
            let mut h = 1e-4 * x[i].abs().max(params[i].typical());
            if x[i] + h > hi {
                h = -h;
            }
            let mut xp = x.to_vec();
            xp[i] = (x[i] + h).clamp(lo, hi);
            let h = xp[i] - x[i];
            let rp = all_residuals(ms, params, &xp);
            rp.iter().zip(r).map(|(a, b)| (a - b) / h).collect()
        })
        .collect();
    DMatrix::from_fn(r.len(), params.len(), |k, i| cols[i][k])
}

/// The fitted values as an `[environment.sim]` table, with their uncertainties as comments.
pub fn to_toml(fit: &Fit, sim: &SimSpec, n: usize) -> String {
    let mut sim = sim.clone();
    for (p, x) in fit.params.iter().zip(&fit.values) {
        p.set(&mut sim, n, *x);
    }
    let mut s = String::from(
        "# Written by eda calibrate: the simulated arm's parameters fitted to logs.\n",
    );
    for ((p, x), (sd, ex)) in fit
        .params
        .iter()
        .zip(&fit.values)
        .zip(fit.std.iter().zip(&fit.excited))
    {
        s.push_str(&format!(
            "# {} = {x:.6} ± {sd:.2e}{}\n",
            p.name(),
            if *ex {
                ""
            } else {
                "  (not excited by the logs)"
            }
        ));
    }
    let list = |v: &Option<Vec<f64>>| {
        v.as_ref().map(|v| {
            format!(
                "[{}]",
                v.iter()
                    .map(|x| format!("{x}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        })
    };
    s.push_str("[environment.sim]\n");
    if let Some(v) = list(&sim.armature_scale) {
        s.push_str(&format!("armature_scale = {v}\n"));
    }
    if let Some(v) = list(&sim.joint_viscous_friction) {
        s.push_str(&format!("joint_viscous_friction = {v}\n"));
    }
    if let Some(v) = list(&sim.joint_coulomb_friction) {
        s.push_str(&format!("joint_coulomb_friction = {v}\n"));
    }
    if sim.torque_lag_s > 0.0 {
        s.push_str(&format!("torque_lag_s = {}\n", sim.torque_lag_s));
    }
    if let Some(p) = sim.payload {
        s.push_str(&format!(
            "payload = {{ mass_kg = {}, com_m = [{}, {}, {}] }}\n",
            p.mass_kg, p.com_m[0], p.com_m[1], p.com_m[2]
        ));
    }
    s
}
