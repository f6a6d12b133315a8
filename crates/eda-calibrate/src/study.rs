//! Which plant parameters matter for a prediction: each group of parameters set ±`step` about
//! a nominal arm, and how much the predicted tracking error and the predicted tool path move.

use eda::log::{Axis, Quantity, Spatial};
use eda_sim::TaskSpec;
use eda_task::{TaskOptions, TaskRun};
use rayon::prelude::*;

use crate::Param;

/// A group of parameters studied together: each at its nominal value, then all scaled by
/// 1 ± step.
#[derive(Clone, Debug)]
pub struct Factor {
    /// Its name in the table.
    pub name: String,
    /// The parameters it sets.
    pub params: Vec<Param>,
    /// Their nominal values, one per parameter.
    pub nominal: Vec<f64>,
}

impl Factor {
    /// Every parameter of the group at one nominal value.
    pub fn uniform(name: &str, params: Vec<Param>, nominal: f64) -> Self {
        Self {
            name: name.into(),
            nominal: vec![nominal; params.len()],
            params,
        }
    }
}

/// What a factor's ±step does to the prediction.
#[derive(Clone, Debug, PartialEq)]
pub struct Effect {
    /// The factor's name.
    pub factor: String,
    /// The nominal arm's predicted tracking error (first phase's `tracking_rms_m`, m).
    pub tracking_nominal_m: f64,
    /// Relative change of the predicted tracking error at −step and +step.
    pub change: [f64; 2],
    /// RMS distance of the predicted tool path from the nominal one at −step and +step (m).
    pub shift_m: [f64; 2],
}

fn run(spec: &TaskSpec, n: usize, set: &[(Param, f64)]) -> Result<TaskRun, String> {
    let mut spec = spec.clone();
    for (p, x) in set {
        p.set(&mut spec.environment.sim, n, *x);
    }
    let task = eda_sim::prepare(spec.clone()).map_err(|e| e.to_string())?;
    let run = eda_sim::run_task(&task, &TaskOptions::default()).map_err(|e| e.to_string())?;
    match run.fault_line() {
        Some(line) => Err(format!("{}: {line}", spec.name)),
        None => Ok(run),
    }
}

fn tracking(run: &TaskRun) -> f64 {
    run.phases
        .first()
        .and_then(|p| p.metrics.get("tracking_rms_m").copied())
        .unwrap_or(f64::NAN)
}

fn path(run: &TaskRun) -> Vec<[f64; 3]> {
    let c = |axis| {
        run.log.values(Quantity::Spatial {
            signal: Spatial::Position,
            element: 0,
            axis,
        })
    };
    let (x, y, z) = (c(Axis::X), c(Axis::Y), c(Axis::Z));
    (0..x.len()).map(|k| [x[k], y[k], z[k]]).collect()
}

fn shift(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
    let k = a.len().min(b.len()).max(1);
    let s: f64 = a
        .iter()
        .zip(b)
        .map(|(p, q)| (0..3).map(|i| (p[i] - q[i]).powi(2)).sum::<f64>())
        .sum();
    (s / k as f64).sqrt()
}

/// Each factor of `factors` at (1 ± `step`) × its nominal values, the others nominal, on
/// `spec`'s task for an arm of n joints; the runs go in parallel. A run that faults is an error
/// (the study's tasks should not).
pub fn sensitivity(
    spec: &TaskSpec,
    n: usize,
    factors: &[Factor],
    step: f64,
) -> Result<Vec<Effect>, String> {
    let nominal: Vec<(Param, f64)> = factors
        .iter()
        .flat_map(|f| f.params.iter().copied().zip(f.nominal.iter().copied()))
        .collect();
    let base = run(spec, n, &nominal)?;
    let (e0, p0) = (tracking(&base), path(&base));
    factors
        .par_iter()
        .map(|f| {
            let mut change = [0.0; 2];
            let mut shift_m = [0.0; 2];
            for (k, s) in [-step, step].into_iter().enumerate() {
                let mut set = nominal.clone();
                for (p, x) in &mut set {
                    if f.params.contains(p) {
                        *x *= 1.0 + s;
                    }
                }
                let r = run(spec, n, &set)?;
                change[k] = tracking(&r) / e0 - 1.0;
                shift_m[k] = shift(&p0, &path(&r));
            }
            Ok(Effect {
                factor: f.name.clone(),
                tracking_nominal_m: e0,
                change,
                shift_m,
            })
        })
        .collect()
}
