//! The rhythmic DMP: a periodic phase φ = t/τ (τ = period/2π), von Mises bases
//! ψᵢ(φ) = exp(h (cos(φ − cᵢ) − 1)) with cᵢ = 2π(i−1)/N, forcing F(φ) = Σψᵢwᵢ/Σψᵢ, and the
//! transformation system τ ẋ = z, τ ż = α_z (β_z (g − x) − z) + F(φ) around an anchor g.

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use super::demo::Demonstration;
use super::discretize::SecondOrderStep;
use super::Rollout;
use crate::primitives::{check_finite, check_positive};
use crate::{Error, Result};

/// Rhythmic DMP parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RhythmicConfig {
    /// Number of von Mises bases N.
    pub n_basis: usize,
    /// Concentration h of each basis (default 2.5 N: neighbours overlap at about exp(−1.2)).
    pub width: Option<f64>,
    /// α_z.
    pub alpha_z: f64,
    /// β_z.
    pub beta_z: f64,
    /// Ridge relative to the mean diagonal of the normal equations.
    pub ridge: f64,
}

impl Default for RhythmicConfig {
    fn default() -> Self {
        Self {
            n_basis: 50,
            width: None,
            alpha_z: 1000.0,
            beta_z: 250.0,
            ridge: 1e-9,
        }
    }
}

/// A learned rhythmic DMP.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RhythmicDmp {
    /// Parameters.
    pub config: RhythmicConfig,
    /// Coordinate names.
    pub names: Vec<String>,
    /// The period (s).
    pub period_s: f64,
    /// Anchor g (the demonstration's mean).
    pub anchor: Vec<f64>,
    /// One row of N weights per coordinate.
    pub weights: Vec<Vec<f64>>,
    /// Position at phase 0 (the demonstration's first sample).
    pub initial: Vec<f64>,
    /// Velocity at phase 0.
    pub initial_velocity: Vec<f64>,
}

impl RhythmicDmp {
    fn width(config: &RhythmicConfig) -> f64 {
        config.width.unwrap_or(2.5 * config.n_basis as f64)
    }

    fn bases(config: &RhythmicConfig, phase: f64, out: &mut [f64]) {
        let n = config.n_basis;
        let h = Self::width(config);
        let mut sum = 0.0;
        for (i, o) in out.iter_mut().enumerate() {
            let c = 2.0 * std::f64::consts::PI * i as f64 / n as f64;
            *o = (h * ((phase - c).cos() - 1.0)).exp();
            sum += *o;
        }
        out.iter_mut().for_each(|o| *o /= sum);
    }

    /// Learn from one period of a periodic demonstration (uniform steps; the sample after the
    /// last would be the first again). Derivatives are periodic central differences.
    pub fn learn(demo: &Demonstration, config: &RhythmicConfig) -> Result<Self> {
        if config.n_basis < 3 {
            return Err(Error::InvalidValue {
                what: "rhythmic n_basis".into(),
                message: "must be at least 3".into(),
            });
        }
        check_positive("rhythmic alpha_z", config.alpha_z)?;
        check_positive("rhythmic beta_z", config.beta_z)?;
        if let Some(w) = config.width {
            check_positive("rhythmic width", w)?;
        }
        let (p, dim) = (demo.len(), demo.dim());
        let dt = demo.duration_s() / (p - 1) as f64;
        let period = dt * p as f64;
        let tau = period / (2.0 * std::f64::consts::PI);
        let x = &demo.positions;
        let wrap = |k: isize| x[k.rem_euclid(p as isize) as usize].clone();
        let vel: Vec<Vec<f64>> = (0..p as isize)
            .map(|k| {
                wrap(k + 1)
                    .iter()
                    .zip(wrap(k - 1))
                    .map(|(a, b)| (a - b) / (2.0 * dt))
                    .collect()
            })
            .collect();
        let acc: Vec<Vec<f64>> = (0..p as isize)
            .map(|k| {
                (0..dim)
                    .map(|d| (wrap(k + 1)[d] - 2.0 * wrap(k)[d] + wrap(k - 1)[d]) / (dt * dt))
                    .collect()
            })
            .collect();
        let anchor: Vec<f64> = (0..dim)
            .map(|d| x.iter().map(|r| r[d]).sum::<f64>() / p as f64)
            .collect();
        let n = config.n_basis;
        let (az, bz) = (config.alpha_z, config.beta_z);
        let mut psi = vec![0.0; n];
        let mut gram = DMatrix::<f64>::zeros(n, n);
        let mut rhs = DMatrix::<f64>::zeros(n, dim);
        for k in 0..p {
            let phase = (demo.times[k] - demo.times[0]) / tau;
            Self::bases(config, phase, &mut psi);
            for i in 0..n {
                for j in 0..n {
                    gram[(i, j)] += psi[i] * psi[j];
                }
                for d in 0..dim {
                    let f = tau * tau * acc[k][d] + az * tau * vel[k][d]
                        - az * bz * (anchor[d] - x[k][d]);
                    rhs[(i, d)] += psi[i] * f;
                }
            }
        }
        let lambda = config.ridge * gram.trace() / n as f64;
        for i in 0..n {
            gram[(i, i)] += lambda;
        }
        let w = gram
            .cholesky()
            .ok_or_else(|| {
                Error::SingularRegression(
                    "rhythmic normal equations are not positive definite; raise the ridge".into(),
                )
            })?
            .solve(&rhs);
        let weights: Vec<Vec<f64>> = (0..dim)
            .map(|d| (0..n).map(|i| w[(i, d)]).collect())
            .collect();
        check_finite("rhythmic weights", weights.iter().flatten().copied())?;
        Ok(Self {
            config: *config,
            names: demo.names.clone(),
            period_s: period,
            anchor,
            weights,
            initial: x[0].clone(),
            initial_velocity: vel[0].clone(),
        })
    }

    /// Roll out for `duration_s` at step `dt_s` from phase 0 (exact discretisation).
    pub fn rollout(&self, dt_s: f64, duration_s: f64) -> Result<Rollout> {
        check_positive("rollout dt_s", dt_s)?;
        check_positive("rollout duration_s", duration_s)?;
        let dim = self.anchor.len();
        let tau = self.period_s / (2.0 * std::f64::consts::PI);
        let (az, bz) = (self.config.alpha_z, self.config.beta_z);
        let (k_s, d_s) = (az * bz / (tau * tau), az / tau);
        let step = SecondOrderStep::new(k_s, d_s, dt_s);
        let n = self.config.n_basis;
        let mut psi = vec![0.0; n];
        let input = |t: f64, psi: &mut [f64], u: &mut [f64]| {
            Self::bases(&self.config, t / tau, psi);
            for d in 0..dim {
                let f: f64 = psi.iter().zip(&self.weights[d]).map(|(a, b)| a * b).sum();
                u[d] = (az * bz * self.anchor[d] + f) / (tau * tau);
            }
        };
        let steps = super::rollout_steps(duration_s, dt_s)?;
        let mut out = Rollout::with_capacity(dim, steps + 1);
        let (mut x, mut v) = (self.initial.clone(), self.initial_velocity.clone());
        let (mut u, mut u1) = (vec![0.0; dim], vec![0.0; dim]);
        input(0.0, &mut psi, &mut u);
        for k in 0..=steps {
            let t = k as f64 * dt_s;
            out.times.push(t);
            out.positions.extend_from_slice(&x);
            out.velocities.extend_from_slice(&v);
            out.accelerations
                .extend((0..dim).map(|d| -k_s * x[d] - d_s * v[d] + u[d]));
            if k == steps {
                break;
            }
            input(t + dt_s, &mut psi, &mut u1);
            for d in 0..dim {
                (x[d], v[d]) = step.advance(x[d], v[d], u[d], u1[d]);
            }
            std::mem::swap(&mut u, &mut u1);
        }
        Ok(out)
    }
}
