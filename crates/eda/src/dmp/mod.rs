//! Dynamic Movement Primitives (paper Sec. II-B): the discrete DMP exactly as the paper defines
//! it, learned from a demonstration by imitation learning (linear least squares or locally
//! weighted regression), rolled out by an exact discretisation; and a rhythmic DMP.
//!
//! Canonical system: s(t) = exp(−α_s t/τ). Bases: φᵢ(s) = exp(−hᵢ (s − cᵢ)²) with
//! cᵢ = exp(−α_s (i−1)/(N−1)), hᵢ = 1/(cᵢ₊₁ − cᵢ)², h_N = h_{N−1}; forcing
//! F(s) = W a(s), aᵢ(s) = φᵢ(s) s / Σⱼ φⱼ(s). Transformation system:
//! τ ẋ = z, τ ż = α_z (β_z (g − x) − z) + diag(g − x_i) F(s), x(0) = x_i, z(0) = 0.
//!
//! # Learn a DMP from a CSV demonstration
//! ```no_run
//! use eda::dmp::{Demonstration, Dmp, DmpConfig, Preprocess, RolloutOptions};
//! let demo = Demonstration::from_csv("demo.csv")?
//!     .preprocess(&Preprocess { smooth_window_s: Some(0.165), ..Default::default() })?;
//! let dmp = Dmp::learn(&demo, &DmpConfig::default())?;
//! let rollout = dmp.rollout(&RolloutOptions::at_step(0.001))?;
//! # Ok::<(), eda::Error>(())
//! ```

mod basis;
mod demo;
mod discretize;
mod rhythmic;

pub use basis::GaussianBasis;
pub use demo::{
    differentiate, smooth_gaussian, window_samples, Demonstration, Differences, Preprocess,
    MIN_SAMPLES,
};
pub use rhythmic::{RhythmicConfig, RhythmicDmp};

use nalgebra::{DMatrix, SVector};
use serde::{Deserialize, Serialize};

use crate::primitives::{check_finite, check_positive, SampledTrajectory};
use crate::{Error, Result};
use discretize::SecondOrderStep;

/// The most samples a rollout may produce.
pub const MAX_ROLLOUT_SAMPLES: f64 = 1e8;

/// Steps of a rollout of `duration` at `dt`, refusing absurd counts.
pub(crate) fn rollout_steps(duration: f64, dt: f64) -> Result<usize> {
    let steps = (duration / dt).round();
    if !(steps.is_finite() && steps <= MAX_ROLLOUT_SAMPLES) {
        return Err(Error::InvalidValue {
            what: "rollout".into(),
            message: format!(
                "{duration} s at {dt} s steps is more than {MAX_ROLLOUT_SAMPLES:e} samples"
            ),
        });
    }
    Ok(steps as usize)
}

/// The most basis functions a DMP may have (the normal equations are N×N).
pub const MAX_BASIS: usize = 2000;

/// The largest α_z, β_z or α_s a DMP may have.
pub const MAX_GAIN: f64 = 1e6;

/// How the forcing weights are fitted.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Regression {
    /// Linear least squares over all bases at once, W* = B Aᵀ (A Aᵀ + λI)⁻¹, by Cholesky (the paper's).
    #[default]
    LeastSquares,
    /// Locally weighted regression, one weighted fit per basis (Schaal, Ijspeert).
    LocallyWeighted,
}

/// DMP parameters. Defaults are the paper's: N = 100, α_z = 1000, β_z = 250, α_s = 1.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DmpConfig {
    /// Number of Gaussian bases N.
    pub n_basis: usize,
    /// α_z (critically damped with β_z = α_z/4).
    pub alpha_z: f64,
    /// β_z.
    pub beta_z: f64,
    /// Canonical decay α_s (the paper does not state it; the authors' code uses 1).
    pub alpha_s: f64,
    /// Ridge λ relative to the mean diagonal of A Aᵀ (0: the paper's plain least squares).
    pub ridge: f64,
    /// Least squares or locally weighted regression.
    pub regression: Regression,
    /// A coordinate whose |g − x_i| is below this fraction of its extent has singular
    /// diag(g − x_i) scaling: it falls back to no scaling (with a warning).
    pub min_scaling_ratio: f64,
}

impl Default for DmpConfig {
    fn default() -> Self {
        Self {
            n_basis: 100,
            alpha_z: 1000.0,
            beta_z: 250.0,
            alpha_s: 1.0,
            ridge: 0.0,
            regression: Regression::LeastSquares,
            min_scaling_ratio: 1e-3,
        }
    }
}

impl DmpConfig {
    /// Check the parameters.
    pub fn validate(&self) -> Result<()> {
        if !(2..=MAX_BASIS).contains(&self.n_basis) {
            return Err(Error::InvalidValue {
                what: "DMP n_basis".into(),
                message: format!("{} must be 2 to {MAX_BASIS}", self.n_basis),
            });
        }
        for (what, v, max) in [
            ("DMP alpha_z", self.alpha_z, MAX_GAIN),
            ("DMP beta_z", self.beta_z, MAX_GAIN),
            ("DMP alpha_s", self.alpha_s, MAX_GAIN),
        ] {
            check_positive(what, v)?;
            if v > max {
                return Err(Error::InvalidValue {
                    what: what.into(),
                    message: format!("{v:e} is more than {max:e} (the rollout would overflow)"),
                });
            }
        }
        if !(self.ridge.is_finite() && self.ridge >= 0.0) {
            return Err(Error::InvalidValue {
                what: "DMP ridge".into(),
                message: "must be finite and non-negative".into(),
            });
        }
        if !(self.min_scaling_ratio.is_finite() && self.min_scaling_ratio >= 0.0) {
            return Err(Error::InvalidValue {
                what: "DMP min_scaling_ratio".into(),
                message: "must be finite and non-negative".into(),
            });
        }
        Ok(())
    }
}

/// `config` is valid, `demo` preprocessed and long enough for its basis.
fn check_learnable(demo: &Demonstration, config: &DmpConfig) -> Result<()> {
    config.validate()?;
    if demo.velocities.len() != demo.len() || demo.accelerations.len() != demo.len() {
        return Err(Error::InvalidValue {
            what: "demonstration".into(),
            message: "not preprocessed: call Demonstration::preprocess first".into(),
        });
    }
    if config.n_basis > demo.len() {
        return Err(Error::InvalidValue {
            what: "DMP n_basis".into(),
            message: format!(
                "{} is more than the demonstration's {} samples",
                config.n_basis,
                demo.len()
            ),
        });
    }
    Ok(())
}

/// A learned discrete DMP. Serialises to and from JSON.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Dmp {
    /// Parameters.
    pub config: DmpConfig,
    /// Coordinate names.
    pub names: Vec<String>,
    /// τ (s): the demonstration's duration.
    pub tau_s: f64,
    /// x_i.
    pub start: Vec<f64>,
    /// g.
    pub goal: Vec<f64>,
    /// Per coordinate: true when diag(g − x_i) was singular and no scaling is used.
    pub unscaled: Vec<bool>,
    /// W, one row of N weights per coordinate.
    pub weights: Vec<Vec<f64>>,
    /// Notes from learning (singular scaling fallbacks).
    #[serde(default)]
    pub warnings: Vec<String>,
}

/// Options of a rollout; `None` keeps the learned value.
#[derive(Clone, Debug, PartialEq)]
pub struct RolloutOptions {
    /// Output and integration step (s).
    pub dt_s: f64,
    /// Duration (s); default τ.
    pub duration_s: Option<f64>,
    /// New start x_i.
    pub start: Option<Vec<f64>>,
    /// New goal g.
    pub goal: Option<Vec<f64>>,
    /// New τ (temporal scaling).
    pub tau_s: Option<f64>,
    /// At this time (s), move to this goal (online goal change). The goal moves there through
    /// the first-order filter τ ġ = α_g (g_new − g), so x, ẋ and ẍ all stay continuous.
    pub goal_change: Option<(f64, Vec<f64>)>,
    /// α_g of the goal filter (default 12.5: the goal settles within about τ/3).
    pub goal_filter_alpha: f64,
}

impl RolloutOptions {
    /// Learned start, goal and τ, sampled every `dt_s`.
    pub fn at_step(dt_s: f64) -> Self {
        Self {
            dt_s,
            duration_s: None,
            start: None,
            goal: None,
            tau_s: None,
            goal_change: None,
            goal_filter_alpha: 12.5,
        }
    }
}

/// A rollout: uniform samples of position, velocity and acceleration, stored flat
/// (sample-major: sample k's coordinates are `positions[k*dim .. (k+1)*dim]`).
#[derive(Clone, Debug, PartialEq)]
pub struct Rollout {
    /// Number of coordinates.
    pub dim: usize,
    /// Times (s) from 0.
    pub times: Vec<f64>,
    /// Positions, flat.
    pub positions: Vec<f64>,
    /// Velocities (per s), flat.
    pub velocities: Vec<f64>,
    /// Accelerations (per s²), flat.
    pub accelerations: Vec<f64>,
}

impl Rollout {
    pub(crate) fn with_capacity(dim: usize, samples: usize) -> Self {
        Self {
            dim,
            times: Vec::with_capacity(samples),
            positions: Vec::with_capacity(samples * dim),
            velocities: Vec::with_capacity(samples * dim),
            accelerations: Vec::with_capacity(samples * dim),
        }
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.times.len()
    }

    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }

    /// Position of sample k.
    pub fn position(&self, k: usize) -> &[f64] {
        &self.positions[k * self.dim..(k + 1) * self.dim]
    }

    /// Velocity of sample k.
    pub fn velocity(&self, k: usize) -> &[f64] {
        &self.velocities[k * self.dim..(k + 1) * self.dim]
    }

    /// Acceleration of sample k.
    pub fn acceleration(&self, k: usize) -> &[f64] {
        &self.accelerations[k * self.dim..(k + 1) * self.dim]
    }

    /// As a C² trajectory of a fixed dimension (quintic Hermite through the samples).
    pub fn to_trajectory<const D: usize>(&self) -> Result<SampledTrajectory<D>> {
        if self.dim != D {
            return Err(Error::DimensionMismatch {
                what: "rollout coordinates".into(),
                got: self.dim,
                expected: D,
            });
        }
        let conv = |v: &[f64]| -> Vec<SVector<f64, D>> {
            v.chunks_exact(D).map(SVector::from_column_slice).collect()
        };
        SampledTrajectory::from_states(
            self.times.clone(),
            conv(&self.positions),
            conv(&self.velocities),
            conv(&self.accelerations),
        )
    }

    /// RMS over samples of the Euclidean distance to a demonstration sampled at the same times.
    pub fn rms_error(&self, demo: &Demonstration) -> f64 {
        let n = self.len().min(demo.len());
        let sum: f64 = (0..n)
            .map(|k| {
                self.position(k)
                    .iter()
                    .zip(&demo.positions[k])
                    .map(|(a, b)| (a - b).powi(2))
                    .sum::<f64>()
            })
            .sum();
        (sum / n as f64).sqrt()
    }
}

impl Dmp {
    /// Imitation learning from a preprocessed demonstration (velocities and accelerations set):
    /// τ is its duration, x_i and g its first and last samples, and the weights fit
    /// F(s_k) ≈ diag(g − x_i)⁻¹ (τ² ẍ_d + α_z τ ẋ_d + α_z β_z (x_d − g)).
    pub fn learn(demo: &Demonstration, config: &DmpConfig) -> Result<Self> {
        check_learnable(demo, config)?;
        let (p, dim) = (demo.len(), demo.dim());
        let tau = demo.duration_s();
        check_positive("demonstration duration", tau)?;
        let start = demo.positions[0].clone();
        let goal = demo.positions[p - 1].clone();
        let extent = demo.extents();
        let mut unscaled = vec![false; dim];
        let mut warnings = Vec::new();
        for d in 0..dim {
            let gap = (goal[d] - start[d]).abs();
            if gap <= config.min_scaling_ratio * extent[d] || gap < 1e-12 {
                unscaled[d] = true;
                warnings.push(format!(
                    "coordinate '{}': goal − start = {:.3e} is {:.2e} of its extent {:.3e}; diag(g − x_i) is singular there, so it is not scaled (its shape will not follow a new start or goal)",
                    demo.names[d], goal[d] - start[d], if extent[d] > 0.0 { gap / extent[d] } else { 0.0 }, extent[d]
                ));
            }
        }
        let scale: Vec<f64> = (0..dim)
            .map(|d| if unscaled[d] { 1.0 } else { goal[d] - start[d] })
            .collect();
        let basis = GaussianBasis::new(config.n_basis, config.alpha_s);
        let (az, bz) = (config.alpha_z, config.beta_z);
        let n = config.n_basis;
        let t0 = demo.times[0];
        let mut act = vec![0.0; n];
        let mut gram = DMatrix::<f64>::zeros(n, n);
        let mut rhs = DMatrix::<f64>::zeros(n, dim);
        // LWR accumulators: Σ ψ s f and Σ ψ s²
        let mut lwr_num = DMatrix::<f64>::zeros(n, dim);
        let mut lwr_den = vec![0.0; n];
        let mut target = vec![0.0; dim];
        for k in 0..p {
            let ln_s = -config.alpha_s * (demo.times[k] - t0) / tau;
            let s = ln_s.exp();
            for d in 0..dim {
                let b = tau * tau * demo.accelerations[k][d]
                    + az * tau * demo.velocities[k][d]
                    + az * bz * (demo.positions[k][d] - goal[d]);
                target[d] = b / scale[d];
            }
            match config.regression {
                Regression::LeastSquares => {
                    let (lo, hi) = basis.activations_ln(s, ln_s, &mut act);
                    for i in lo..hi {
                        for j in lo..=i {
                            gram[(i, j)] += act[i] * act[j];
                        }
                        for d in 0..dim {
                            rhs[(i, d)] += act[i] * target[d];
                        }
                    }
                }
                Regression::LocallyWeighted => {
                    let (lo, hi) = basis.gaussians(s, &mut act);
                    for i in lo..hi {
                        lwr_den[i] += act[i] * s * s;
                        for d in 0..dim {
                            lwr_num[(i, d)] += act[i] * s * target[d];
                        }
                    }
                }
            }
        }
        let w = match config.regression {
            Regression::LeastSquares => {
                for i in 0..n {
                    for j in 0..i {
                        gram[(j, i)] = gram[(i, j)];
                    }
                }
                let mean_diag = gram.trace() / n as f64;
                let lambda = config.ridge * mean_diag;
                for i in 0..n {
                    gram[(i, i)] += lambda;
                }
                let chol = gram.cholesky().ok_or_else(|| {
                    Error::SingularRegression(format!("A Aᵀ ({n}×{n}) is not positive definite: too few samples for {n} bases; set a ridge > 0 or use fewer bases"))
                })?;
                chol.solve(&rhs)
            }
            Regression::LocallyWeighted => {
                let mut w = DMatrix::zeros(n, dim);
                for i in 0..n {
                    if lwr_den[i] > 0.0 {
                        for d in 0..dim {
                            w[(i, d)] = lwr_num[(i, d)] / lwr_den[i];
                        }
                    }
                }
                w
            }
        };
        let weights: Vec<Vec<f64>> = (0..dim)
            .map(|d| (0..n).map(|i| w[(i, d)]).collect())
            .collect();
        check_finite("learned DMP weights", weights.iter().flatten().copied())?;
        Ok(Self {
            config: *config,
            names: demo.names.clone(),
            tau_s: tau,
            start,
            goal,
            unscaled,
            weights,
            warnings,
        })
    }

    /// Number of coordinates.
    pub fn dim(&self) -> usize {
        self.start.len()
    }

    /// Write as JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a DMP serialises")
    }

    /// Read from JSON, checking that it is consistent.
    pub fn from_json(text: &str, origin: &str) -> Result<Self> {
        let dmp: Dmp = serde_json::from_str(text).map_err(|e| Error::BadModelFile {
            origin: format!("{origin}:{}", e.line()),
            message: e.to_string(),
        })?;
        let bad = |m: String| Error::BadModelFile {
            origin: origin.to_owned(),
            message: m,
        };
        dmp.config.validate().map_err(|e| bad(e.to_string()))?;
        let d = dmp.start.len();
        if dmp.goal.len() != d
            || dmp.unscaled.len() != d
            || dmp.weights.len() != d
            || dmp.names.len() != d
        {
            return Err(bad(
                "start, goal, unscaled, names and weights must all have one entry per coordinate"
                    .into(),
            ));
        }
        if dmp.weights.iter().any(|w| w.len() != dmp.config.n_basis) {
            return Err(bad(format!(
                "every weight row needs n_basis = {} entries",
                dmp.config.n_basis
            )));
        }
        check_finite(
            "DMP numbers",
            dmp.start
                .iter()
                .chain(&dmp.goal)
                .chain(dmp.weights.iter().flatten())
                .copied()
                .chain([dmp.tau_s]),
        )
        .map_err(|e| bad(e.to_string()))?;
        check_positive("tau_s", dmp.tau_s).map_err(|e| bad(e.to_string()))?;
        Ok(dmp)
    }

    /// Roll out by the exact discretisation of the linear transformation system with the
    /// forcing held first-order (linear) between steps: stable and accurate at any step.
    pub fn rollout(&self, options: &RolloutOptions) -> Result<Rollout> {
        let dim = self.dim();
        check_positive("rollout dt_s", options.dt_s)?;
        let tau = options.tau_s.unwrap_or(self.tau_s);
        check_positive("rollout tau_s", tau)?;
        let duration = options.duration_s.unwrap_or(tau);
        check_positive("rollout duration_s", duration)?;
        let start = options.start.clone().unwrap_or_else(|| self.start.clone());
        let goal = options.goal.clone().unwrap_or_else(|| self.goal.clone());
        for (what, v) in [("rollout start", &start), ("rollout goal", &goal)] {
            if v.len() != dim {
                return Err(Error::DimensionMismatch {
                    what: what.into(),
                    got: v.len(),
                    expected: dim,
                });
            }
            check_finite(what, v.iter().copied())?;
        }
        if let Some((t, g)) = &options.goal_change {
            check_finite("goal change time", [*t])?;
            if g.len() != dim {
                return Err(Error::DimensionMismatch {
                    what: "changed goal".into(),
                    got: g.len(),
                    expected: dim,
                });
            }
            check_finite("changed goal", g.iter().copied())?;
            check_positive("goal_filter_alpha", options.goal_filter_alpha)?;
        }
        let steps = rollout_steps(duration, options.dt_s)?;
        let (az, bz) = (self.config.alpha_z, self.config.beta_z);
        let stiffness = az * bz / (tau * tau);
        let damping = az / tau;
        let step = SecondOrderStep::new(stiffness, damping, options.dt_s);
        let basis = GaussianBasis::new(self.config.n_basis, self.config.alpha_s);
        let mut act = vec![0.0; self.config.n_basis];
        let mut out = Rollout::with_capacity(dim, steps + 1);
        let mut x = start.clone();
        let mut v = vec![0.0; dim];
        let mut u = vec![0.0; dim];
        let mut u_next = vec![0.0; dim];
        let scale_for = |g: f64, d: usize| if self.unscaled[d] { 1.0 } else { g - start[d] };
        // The goal at time t: constant, or filtered towards the changed goal (closed form).
        let goal_at = |t: f64, d: usize| match &options.goal_change {
            Some((tc, g_new)) if t > *tc => {
                let decay = (-options.goal_filter_alpha * (t - tc) / tau).exp();
                g_new[d] + (goal[d] - g_new[d]) * decay
            }
            _ => goal[d],
        };
        // u(t) = (α_z β_z g + scale · F(s(t))) / τ², the input of ẍ = −K x − D ẋ + u
        let mut input = |t: f64, u: &mut [f64]| {
            let ln_s = -self.config.alpha_s * t / tau;
            let (lo, hi) = basis.activations_ln(ln_s.exp(), ln_s, &mut act);
            for d in 0..dim {
                let f: f64 = self.weights[d][lo..hi]
                    .iter()
                    .zip(&act[lo..hi])
                    .map(|(w, a)| w * a)
                    .sum();
                let g = goal_at(t, d);
                u[d] = (az * bz * g + scale_for(g, d) * f) / (tau * tau);
            }
        };
        input(0.0, &mut u);
        for k in 0..=steps {
            let t = k as f64 * options.dt_s;
            out.times.push(t);
            out.positions.extend_from_slice(&x);
            out.velocities.extend_from_slice(&v);
            out.accelerations
                .extend((0..dim).map(|d| -stiffness * x[d] - damping * v[d] + u[d]));
            if k == steps {
                break;
            }
            input(t + options.dt_s, &mut u_next);
            for d in 0..dim {
                let (xn, vn) = step.advance(x[d], v[d], u[d], u_next[d]);
                x[d] = xn;
                v[d] = vn;
            }
            std::mem::swap(&mut u, &mut u_next);
        }
        Ok(out)
    }
}
