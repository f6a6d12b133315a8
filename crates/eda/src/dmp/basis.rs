/// Cutoff on the Gaussian exponent difference: bases more than e⁻³⁶ ≈ 2e−16 below the largest
/// one at a phase are left out (at the rounding level of the normalised sum).
const CUTOFF: f64 = 36.0;

/// The paper's Gaussian bases on the canonical phase s ∈ (0, 1], evaluated only where they
/// matter: for each s, a window of bases around the nearest centre.
///
/// The normalisation Σⱼ φⱼ(s) is computed relative to the largest term, so it never underflows
/// (the plain sum does for s well below c_N, i.e. t beyond about 1.3τ).
#[derive(Clone, Debug, PartialEq)]
pub struct GaussianBasis {
    centres: Vec<f64>,
    widths: Vec<f64>,
    alpha_s: f64,
}

impl GaussianBasis {
    /// cᵢ = exp(−α_s (i−1)/(N−1)), hᵢ = 1/(cᵢ₊₁ − cᵢ)², h_N = h_{N−1}.
    pub fn new(n: usize, alpha_s: f64) -> Self {
        let centres: Vec<f64> = (0..n)
            .map(|i| (-alpha_s * i as f64 / (n - 1) as f64).exp())
            .collect();
        let mut widths: Vec<f64> = centres
            .windows(2)
            .map(|w| 1.0 / (w[1] - w[0]).powi(2))
            .collect();
        widths.push(widths[n - 2]);
        Self {
            centres,
            widths,
            alpha_s,
        }
    }

    /// The centres cᵢ.
    pub fn centres(&self) -> &[f64] {
        &self.centres
    }

    /// The widths hᵢ.
    pub fn widths(&self) -> &[f64] {
        &self.widths
    }

    /// The window of bases that matter at phase s, with their exponents hᵢ(s − cᵢ)² − e_min
    /// written into `out[lo..hi]`. `ln_s` = ln s locates the nearest centre directly, since
    /// cᵢ = exp(−α_s i/(N−1)).
    #[inline]
    fn window(&self, s: f64, ln_s: f64, out: &mut [f64]) -> (usize, usize, f64) {
        let n = self.centres.len();
        let e = |i: usize| self.widths[i] * (s - self.centres[i]) * (s - self.centres[i]);
        let guess = (n - 1) as f64 * (-ln_s) / self.alpha_s + 0.5;
        let mut best = if guess > 0.0 {
            (guess as usize).min(n - 1)
        } else {
            0
        };
        let mut e_best = e(best);
        while best > 0 && e(best - 1) < e_best {
            best -= 1;
            e_best = e(best);
        }
        while best + 1 < n && e(best + 1) < e_best {
            best += 1;
            e_best = e(best);
        }
        out[best] = 0.0;
        let mut lo = best;
        while lo > 0 {
            let d = e(lo - 1) - e_best;
            if d >= CUTOFF {
                break;
            }
            lo -= 1;
            out[lo] = d;
        }
        let mut hi = best + 1;
        while hi < n {
            let d = e(hi) - e_best;
            if d >= CUTOFF {
                break;
            }
            out[hi] = d;
            hi += 1;
        }
        (lo, hi, e_best)
    }

    /// Normalised activations aᵢ(s) = φᵢ(s) s / Σⱼ φⱼ(s) into `out[lo..hi]`; returns (lo, hi).
    /// Entries outside the window are not written (they are below rounding).
    pub fn activations(&self, s: f64, out: &mut [f64]) -> (usize, usize) {
        self.activations_ln(s, s.max(f64::MIN_POSITIVE).ln(), out)
    }

    /// As [`GaussianBasis::activations`] with ln s given (−α_s t/τ along a rollout).
    #[inline]
    pub fn activations_ln(&self, s: f64, ln_s: f64, out: &mut [f64]) -> (usize, usize) {
        let (lo, hi, _) = self.window(s, ln_s, out);
        let mut sum = 0.0;
        for x in &mut out[lo..hi] {
            *x = (-*x).exp();
            sum += *x;
        }
        let k = s / sum;
        for x in &mut out[lo..hi] {
            *x *= k;
        }
        (lo, hi)
    }

    /// Unnormalised Gaussians φᵢ(s) into `out[lo..hi]` (for locally weighted regression).
    pub fn gaussians(&self, s: f64, out: &mut [f64]) -> (usize, usize) {
        let (lo, hi, e_min) = self.window(s, s.max(f64::MIN_POSITIVE).ln(), out);
        for x in &mut out[lo..hi] {
            *x = (-(*x + e_min)).exp();
        }
        (lo, hi)
    }
}
