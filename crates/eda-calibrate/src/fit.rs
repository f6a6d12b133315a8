//! Levenberg–Marquardt over the plant parameters, all logs at once, and the fitted values as
//! a calibration file.

use eda_sim::scene::SimSpec;
use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;
use std::sync::atomic::Ordering;

use crate::{Measurement, Param};

pub use eda_sim::calibration::FitEnd;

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
    /// How it ended. When interrupted, the uncertainties and `rms_after` are NaN (not
    /// computed: the replays they need were stopped).
    pub ended: FitEnd,
}

fn all_residuals(ms: &[Measurement], params: &[Param], x: &[f64]) -> Vec<f64> {
    ms.par_iter()
        .flat_map_iter(|m| m.fit_residuals(params, x))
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
    let period = first.spec.control_period_s;
    let mut x: Vec<f64> = params
        .iter()
        .map(|p| p.start(&first.spec.environment.sim, period))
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
    let stopped = || {
        ms.iter()
            .any(|m| m.stop.as_ref().is_some_and(|s| s.load(Ordering::Relaxed)))
    };
    let mut jac = jacobian(ms, params, &x, &r);
    let mut ended = FitEnd::IterationLimit;
    while iterations < max_iterations {
        if stopped() {
            ended = FitEnd::Interrupted;
            break;
        }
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
            // a replay stopped by a signal is no measure of the trial
            if stopped() {
                break;
            }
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
        if stopped() {
            ended = FitEnd::Interrupted;
            break;
        }
        if !accepted || lambda >= 1e10 {
            ended = FitEnd::Converged;
            break;
        }
        jac = jacobian(ms, params, &x, &r);
    }
    if ended == FitEnd::Interrupted {
        let nan = vec![f64::NAN; params.len()];
        return Ok(Fit {
            params: params.to_vec(),
            values: x,
            std: nan,
            excited: vec![false; params.len()],
            rms_before,
            rms_after: vec![f64::NAN; ms.len()],
            iterations,
            ended,
        });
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
        ended,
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
    let record = eda_sim::calibration::FitRecord {
        ended: fit.ended,
        iterations: fit.iterations,
        accept: false,
    };
    s.push_str(&eda_sim::calibration::Calibrated::of(&sim).to_toml(Some(&record)));
    s
}
