//! Levenberg–Marquardt over the plant parameters, all logs at once, and the fitted values as
//! a calibration file.

use eda_sim::scene::SimSpec;
use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;
use std::sync::atomic::Ordering;

use crate::{Measurement, Param, Weights};

pub use eda_sim::calibration::FitEnd;

/// Where a fit is, after each iteration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Progress {
    /// Iterations run.
    pub iteration: usize,
    /// Iterations at most.
    pub max_iterations: usize,
    /// The cost now (the sum of the squared residuals, the prior's included).
    pub cost: f64,
    /// Seconds since the fit started.
    pub elapsed_s: f64,
}

/// What is told of each iteration ([`FitOptions::progress`]).
#[derive(Clone)]
pub struct OnProgress(pub std::sync::Arc<dyn Fn(&Progress) + Send + Sync>);

impl std::fmt::Debug for OnProgress {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("OnProgress")
    }
}

/// How a fit runs: what it compares, its prior, and when it stops.
#[derive(Clone, Debug)]
pub struct FitOptions {
    /// Levenberg–Marquardt iterations at most.
    pub max_iterations: usize,
    /// Wall-clock seconds at most (checked between iterations).
    pub time_limit_s: f64,
    /// What is compared, and the size of each kind that counts as one.
    pub weights: Weights,
    /// The prior toward the task's values: each parameter's [`Param::prior_sigma`] times this
    /// (`None`: no prior, a plain least-squares fit).
    pub prior_width: Option<f64>,
    /// Told after every iteration (a progress bar).
    pub progress: Option<OnProgress>,
}

impl Default for FitOptions {
    /// 30 iterations, 10 minutes, the default weights, the documented priors.
    fn default() -> Self {
        Self {
            max_iterations: 30,
            time_limit_s: 600.0,
            weights: Weights::default(),
            prior_width: Some(1.0),
            progress: None,
        }
    }
}

impl FitOptions {
    /// Tell [`FitOptions::progress`] where the fit is.
    fn tell(&self, iteration: usize, cost: f64, started: std::time::Instant) {
        if let Some(OnProgress(tell)) = &self.progress {
            tell(&Progress {
                iteration,
                max_iterations: self.max_iterations,
                cost,
                elapsed_s: started.elapsed().as_secs_f64(),
            });
        }
    }
}

/// The relative decrease of the cost below which a step counts as converged.
pub const COST_TOLERANCE: f64 = 1e-9;

/// What a fit found.
#[derive(Clone, Debug, PartialEq)]
pub struct Fit {
    /// The fitted parameters.
    pub params: Vec<Param>,
    /// Their fitted values.
    pub values: Vec<f64>,
    /// Their standard uncertainties, from the regularised problem at the optimum (the prior
    /// keeps them finite).
    pub std: Vec<f64>,
    /// The prior's width of each (NaN without a prior).
    pub prior: Vec<f64>,
    /// The prior's centre of each: the task's value (NaN without a prior).
    pub prior_centre: Vec<f64>,
    /// Whether the logs support each: with a prior, its uncertainty is below half the
    /// prior's width (the data narrowed it); without, below 5 % of its value (or of its
    /// typical size near zero).
    pub excited: Vec<bool>,
    /// Whether each ended on a bound of its search range.
    pub at_bound: Vec<bool>,
    /// RMS joint-position error per log (rad) before the fit and after.
    pub rms_before: Vec<f64>,
    /// After.
    pub rms_after: Vec<f64>,
    /// Levenberg–Marquardt iterations run.
    pub iterations: usize,
    /// How it ended. When interrupted, the uncertainties and `rms_after` are NaN (not
    /// computed: the replays they need were stopped).
    pub ended: FitEnd,
    /// What it compared.
    pub weights: Weights,
}

impl Fit {
    /// How many parameters the logs supported ([`Fit::excited`]).
    pub fn supported(&self) -> usize {
        self.excited.iter().filter(|e| **e).count()
    }
}

fn all_residuals(ms: &[Measurement], params: &[Param], x: &[f64], w: &Weights) -> Vec<f64> {
    ms.par_iter()
        .flat_map_iter(|m| m.fit_residuals(params, x, w))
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

/// A prior toward the task's values, as residuals σ (x − centre) / width: the data's noise σ
/// (their RMS per degree of freedom at the current values, in the weights' units) makes the
/// widths physical whatever the weights, so that a well-measured parameter leaves its prior
/// behind and an unexcited one stays with it (empirical Bayes: σ is re-estimated after every
/// accepted step).
struct Prior {
    centre: Vec<f64>,
    width: Vec<f64>,
    noise: std::cell::Cell<f64>,
}

/// Each value within its parameter's search range.
fn clamp_to_bounds(params: &[Param], x: &mut [f64]) {
    for (v, p) in x.iter_mut().zip(params) {
        let (lo, hi) = p.bounds();
        *v = v.clamp(lo, hi);
    }
}

impl Prior {
    /// Around `sim`'s values, each [`Param::prior_sigma`] times `k` wide.
    fn new(params: &[Param], sim: &SimSpec, k: f64) -> Self {
        let mut centre: Vec<f64> = params.iter().map(|p| p.get(sim)).collect();
        clamp_to_bounds(params, &mut centre);
        Self {
            centre,
            width: params.iter().map(|p| k * p.prior_sigma()).collect(),
            noise: std::cell::Cell::new(1.0),
        }
    }

    fn residuals<'a>(&'a self, x: &'a [f64]) -> impl Iterator<Item = f64> + 'a {
        let s = self.noise.get();
        x.iter()
            .zip(&self.centre)
            .zip(&self.width)
            .map(move |((x, c), w)| s * (x - c) / w)
    }

    /// Re-estimate σ from the data's residuals `data` with `p` parameters.
    fn estimate_noise(&self, data: &[f64], p: usize) {
        let dof = data.len().saturating_sub(p).max(1) as f64;
        let sigma = (data.iter().map(|v| v * v).sum::<f64>() / dof).sqrt();
        self.noise.set(sigma.max(1e-12));
    }
}

/// Fit `params` of the simulated arm to `ms` from their values in the first task's sim, by
/// Levenberg–Marquardt on the residuals of [`Measurement::fit_residuals`] and, with a prior,
/// (x − x_task) / width per parameter (regularised least squares).
pub fn fit(ms: &[Measurement], params: &[Param], options: &FitOptions) -> Result<Fit, String> {
    let started = std::time::Instant::now();
    let first = ms.first().ok_or("no log to fit")?;
    let sim = &first.spec.environment.sim;
    let period = first.spec.control_period_s;
    let clamp = |x: &mut [f64]| clamp_to_bounds(params, x);
    let mut x: Vec<f64> = params.iter().map(|p| p.start(sim, period)).collect();
    clamp(&mut x);
    let prior = options.prior_width.map(|k| Prior::new(params, sim, k));
    let w = &options.weights;
    let residuals = |x: &[f64]| -> Vec<f64> {
        let mut r = all_residuals(ms, params, x, w);
        if let Some(p) = &prior {
            r.extend(p.residuals(x));
        }
        r
    };
    let rms_before = rms_per_log(ms, params, &x);
    let data = all_residuals(ms, params, &x, w).len();
    if data == 0 {
        return Err(
            "the tasks' phases control no frame or joint to compare: give --weights joints=all"
                .into(),
        );
    }
    // σ from the data at x, then the residuals with the prior at that σ
    let renoise = |x: &[f64], r: &mut Vec<f64>| {
        if let Some(p) = &prior {
            p.estimate_noise(&r[..data], params.len());
            r.truncate(data);
            r.extend(p.residuals(x));
        }
    };
    let mut r = residuals(&x);
    renoise(&x, &mut r);
    let cost = |r: &[f64]| r.iter().map(|v| v * v).sum::<f64>();
    let mut c = cost(&r);
    let mut lambda = 1e-3;
    let mut iterations = 0;
    let stopped = || {
        ms.iter()
            .any(|m| m.stop.as_ref().is_some_and(|s| s.load(Ordering::Relaxed)))
    };
    let jac_of = |x: &[f64], r: &[f64]| jacobian(ms, params, x, r, w, prior.as_ref());
    let mut jac = jac_of(&x, &r);
    let mut ended = FitEnd::IterationLimit;
    while iterations < options.max_iterations {
        if stopped() {
            ended = FitEnd::Interrupted;
            break;
        }
        if started.elapsed().as_secs_f64() > options.time_limit_s {
            ended = FitEnd::TimeLimit;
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
            let rt = residuals(&trial);
            let ct = cost(&rt);
            // a replay stopped by a signal is no measure of the trial
            if stopped() {
                break;
            }
            if ct < c {
                let gain = (c - ct) / c.max(1e-300);
                x = trial;
                r = rt;
                renoise(&x, &mut r);
                c = cost(&r);
                lambda = (lambda / 3.0).max(1e-9);
                accepted = true;
                if gain < COST_TOLERANCE {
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
        options.tell(iterations, c, started);
        if !accepted || lambda >= 1e10 {
            ended = FitEnd::Converged;
            break;
        }
        jac = jac_of(&x, &r);
    }
    Ok(summarise(
        ms,
        params,
        prior.as_ref(),
        w,
        rms_before,
        Minimum {
            x,
            r,
            jac,
            iterations,
            ended,
        },
    ))
}

/// Where Levenberg–Marquardt ended.
struct Minimum {
    x: Vec<f64>,
    r: Vec<f64>,
    jac: DMatrix<f64>,
    iterations: usize,
    ended: FitEnd,
}

/// The fit at its minimum: bounds met, uncertainties, support.
fn summarise(
    ms: &[Measurement],
    params: &[Param],
    prior: Option<&Prior>,
    w: &Weights,
    rms_before: Vec<f64>,
    min: Minimum,
) -> Fit {
    let Minimum {
        x,
        r,
        jac,
        iterations,
        ended,
    } = min;
    let cost = |r: &[f64]| r.iter().map(|v| v * v).sum::<f64>();
    let at_bound = x
        .iter()
        .zip(params)
        .map(|(v, p)| {
            let (lo, hi) = p.bounds();
            let tol = 1e-9 * p.typical().max(v.abs());
            (v - lo).abs() <= tol || (hi - v).abs() <= tol
        })
        .collect();
    let widths = prior
        .as_ref()
        .map_or(vec![f64::NAN; params.len()], |p| p.width.clone());
    let centres = prior
        .as_ref()
        .map_or(vec![f64::NAN; params.len()], |p| p.centre.clone());
    let p = params.len();
    if ended == FitEnd::Interrupted {
        return Fit {
            params: params.to_vec(),
            values: x,
            std: vec![f64::NAN; p],
            prior: widths,
            prior_centre: centres,
            excited: vec![false; p],
            at_bound,
            rms_before,
            rms_after: vec![f64::NAN; ms.len()],
            iterations,
            ended,
            weights: *w,
        };
    }
    // the data's reduced χ² scales the covariance of the regularised problem
    let m = r.len() - prior.as_ref().map_or(0, |p| p.width.len());
    let data_cost = cost(&r[..m]);
    let sigma2 = data_cost / (m.saturating_sub(p)).max(1) as f64;
    let cov = (jac.transpose() * &jac).try_inverse().map(|i| i * sigma2);
    let std: Vec<f64> = (0..p)
        .map(|i| cov.as_ref().map_or(f64::NAN, |c| c[(i, i)].max(0.0).sqrt()))
        .collect();
    let excited = (0..p)
        .map(|i| match &prior {
            Some(pr) => std[i] < 0.5 * pr.width[i],
            None => std[i] <= 0.05 * x[i].abs().max(params[i].typical()),
        })
        .collect();
    Fit {
        params: params.to_vec(),
        rms_after: rms_per_log(ms, params, &x),
        values: x,
        std,
        prior: widths,
        prior_centre: centres,
        excited,
        at_bound,
        rms_before,
        iterations,
        ended,
        weights: *w,
    }
}

/// Forward-difference Jacobian of the residuals, its columns in parallel; the prior's rows
/// are exact (1 / width on the diagonal).
fn jacobian(
    ms: &[Measurement],
    params: &[Param],
    x: &[f64],
    r: &[f64],
    w: &Weights,
    prior: Option<&Prior>,
) -> DMatrix<f64> {
    let data = r.len() - prior.map_or(0, |p| p.width.len());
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
            let rp = all_residuals(ms, params, &xp, w);
            rp.iter()
                .zip(&r[..data])
                .map(|(a, b)| (a - b) / h)
                .collect()
        })
        .collect();
    DMatrix::from_fn(r.len(), params.len(), |k, i| {
        if k < data {
            cols[i][k]
        } else if k - data == i {
            prior.map_or(1.0, |p| p.noise.get() / p.width[i])
        } else {
            0.0
        }
    })
}

/// Whether the logs supported parameter `k`, in words: yes; no, and it stayed near its
/// prior; or no, yet far from its prior (over two widths: the logs pull it where they do not
/// pin it down, which points to structure the fitted groups lack).
pub fn support(fit: &Fit, k: usize) -> String {
    if fit.excited[k] {
        return "yes".into();
    }
    let away = (fit.values[k] - fit.prior_centre[k]).abs() / fit.prior[k];
    if away > 2.0 {
        format!("not supported by the logs, yet {away:.1} prior widths from the task's value: the logs pull it where they do not pin it down (something the fitted groups lack?)")
    } else {
        "not supported by the logs (held near its prior)".into()
    }
}

/// What the output says of parameter `k` beside its value: its prior, not supported, at a
/// bound.
pub fn notes(fit: &Fit, k: usize) -> String {
    let mut s = String::new();
    if fit.prior[k].is_finite() {
        s.push_str(&format!("  (prior ± {:.2e})", fit.prior[k]));
    }
    if !fit.excited[k] {
        s.push_str(&format!("  {}", support(fit, k)));
    }
    if fit.at_bound[k] {
        let (lo, hi) = fit.params[k].bounds();
        s.push_str(&format!("  AT A BOUND of its range [{lo}, {hi}]"));
    }
    s
}

/// The fitted values as an `[environment.sim]` table, with their uncertainties, priors and
/// what the logs supported as comments; `forced` names what the values made worse when the
/// file is written anyway (`--force`: its `[fit]` table keeps it, and every run on the file
/// names it).
pub fn to_toml(fit: &Fit, sim: &SimSpec, n: usize, forced: Option<&str>) -> String {
    let mut sim = sim.clone();
    for (p, x) in fit.params.iter().zip(&fit.values) {
        p.set(&mut sim, n, *x);
    }
    let mut s = String::from(
        "# Written by eda calibrate: the simulated arm's parameters fitted to logs.\n",
    );
    s.push_str(&format!(
        "# Compared: {}; the logs supported {} of {} parameters.\n",
        fit.weights.describe(),
        fit.supported(),
        fit.params.len()
    ));
    for (k, (p, x)) in fit.params.iter().zip(&fit.values).enumerate() {
        s.push_str(&format!(
            "# {} = {x:.6} ± {:.2e}{}\n",
            p.name(),
            fit.std[k],
            notes(fit, k)
        ));
    }
    let record = eda_sim::calibration::FitRecord {
        ended: fit.ended,
        iterations: fit.iterations,
        accept: false,
        forced: forced.map(str::to_owned),
    };
    s.push_str(&eda_sim::calibration::Calibrated::of(&sim).to_toml(Some(&record)));
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A parameter the logs do not pin down is said to stay near its prior only when it did:
    /// one pulled ten widths away is named so (seen on task 1 with unmodelled Stribeck
    /// friction: joint 3's rotor scale went to 6.3 from 1 ± 0.5).
    #[test]
    fn an_unsupported_value_far_from_its_prior_is_named_so() {
        let fit = |value: f64| Fit {
            params: vec![Param::Armature(2)],
            values: vec![value],
            std: vec![0.43],
            prior: vec![0.5],
            prior_centre: vec![1.0],
            excited: vec![false],
            at_bound: vec![false],
            rms_before: vec![],
            rms_after: vec![],
            iterations: 30,
            ended: FitEnd::IterationLimit,
            weights: Weights::default(),
        };
        let far = support(&fit(6.3), 0);
        assert!(
            far.contains("10.6 prior widths from the task's value"),
            "{far}"
        );
        assert_eq!(
            support(&fit(1.4), 0),
            "not supported by the logs (held near its prior)"
        );
        assert!(notes(&fit(6.3), 0).contains("10.6 prior widths"));
    }
}
