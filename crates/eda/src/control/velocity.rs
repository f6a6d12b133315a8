/// Joint velocity from measured positions: the first-order finite difference at the control
/// period (what the paper's robot did), optionally low-pass filtered:
/// q̇ₖ = (qₖ − qₖ₋₁)/Δt, then q̇_f ← q̇_f + α (q̇ₖ − q̇_f) with α ∈ (0, 1] (1: no filter).
#[derive(Clone, Debug)]
pub struct VelocityEstimator {
    previous: Vec<f64>,
    estimate: Vec<f64>,
    period_s: f64,
    alpha: f64,
    started: bool,
}

impl VelocityEstimator {
    /// For n joints at period Δt (s), with filter coefficient α (1 = unfiltered).
    pub fn new(n: usize, period_s: f64, alpha: f64) -> crate::Result<Self> {
        crate::primitives::check_positive("velocity estimator period_s", period_s)?;
        if !(alpha > 0.0 && alpha <= 1.0) {
            return Err(crate::Error::InvalidValue {
                what: "velocity filter alpha".into(),
                message: format!("{alpha} must be in (0, 1]"),
            });
        }
        Ok(Self {
            previous: vec![0.0; n],
            estimate: vec![0.0; n],
            period_s,
            alpha,
            started: false,
        })
    }

    /// α of a first-order low-pass with cut-off `cutoff_hz` sampled at `period_s`.
    pub fn alpha_for_cutoff(cutoff_hz: f64, period_s: f64) -> f64 {
        let wc = 2.0 * std::f64::consts::PI * cutoff_hz * period_s;
        wc / (1.0 + wc)
    }

    /// Update with the measured q; returns q̇ (zero at the first call).
    pub fn update(&mut self, q: &[f64]) -> &[f64] {
        if !self.started {
            self.previous.copy_from_slice(q);
            self.estimate.fill(0.0);
            self.started = true;
            return &self.estimate;
        }
        for ((e, p), x) in self.estimate.iter_mut().zip(&self.previous).zip(q) {
            let raw = (x - p) / self.period_s;
            *e += self.alpha * (raw - *e);
        }
        self.previous.copy_from_slice(q);
        &self.estimate
    }

    /// Continue from an earlier run: the previous measured q and its q̇ estimate (the next
    /// update differences against them instead of returning zero).
    pub fn prime(&mut self, previous_q: &[f64], estimate: &[f64]) {
        self.previous.copy_from_slice(previous_q);
        self.estimate.copy_from_slice(estimate);
        self.started = true;
    }

    /// Forget the history (the next update returns zero).
    pub fn reset(&mut self) {
        self.started = false;
    }
}
