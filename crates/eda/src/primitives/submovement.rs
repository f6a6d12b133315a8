use nalgebra::SVector;

use super::{check_finite, check_positive, Primitive, Sample};
use crate::Result;

/// The normalised position profile f(τ) of a submovement, τ ∈ [0, 1], f(0) = 0, f(1) = 1,
/// smooth, with a unimodal velocity of finite support.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Basis {
    /// Minimum jerk, 10τ³ − 15τ⁴ + 6τ⁵ (the paper's; C² at both ends).
    #[default]
    MinimumJerk,
    /// Minimum snap, 35τ⁴ − 84τ⁵ + 70τ⁶ − 20τ⁷ (C³ at both ends).
    MinimumSnap,
    /// Raised-cosine velocity, τ − sin(2πτ)/(2π) (C² at both ends).
    RaisedCosine,
}

impl Basis {
    /// (f, f', f'') at τ, with derivatives with respect to τ; clamped outside [0, 1].
    #[inline]
    pub fn eval(self, tau: f64) -> (f64, f64, f64) {
        if tau <= 0.0 {
            return (0.0, 0.0, 0.0);
        }
        if tau >= 1.0 {
            return (1.0, 0.0, 0.0);
        }
        let t = tau;
        match self {
            Basis::MinimumJerk => {
                let t2 = t * t;
                let t3 = t2 * t;
                (
                    t3 * (10.0 - 15.0 * t + 6.0 * t2),
                    30.0 * t2 * (1.0 - 2.0 * t + t2),
                    60.0 * t * (1.0 - 3.0 * t + 2.0 * t2),
                )
            }
            Basis::MinimumSnap => {
                let t2 = t * t;
                let t3 = t2 * t;
                let t4 = t3 * t;
                (
                    t4 * (35.0 - 84.0 * t + 70.0 * t2 - 20.0 * t3),
                    140.0 * t3 * (1.0 - 3.0 * t + 3.0 * t2 - t3),
                    420.0 * t2 * (1.0 - 4.0 * t + 5.0 * t2 - 2.0 * t3),
                )
            }
            Basis::RaisedCosine => {
                let w = 2.0 * std::f64::consts::PI;
                let (s, c) = (w * t).sin_cos();
                (t - s / w, 1.0 - c, w * s)
            }
        }
    }
}

/// A submovement x(t) = x_i + A·f((t − t_start)/T) (paper Sec. II-A.1, Eq. 6): zero
/// displacement before t_start, the full amplitude A after t_start + T.
///
/// As a term of a virtual trajectory a submovement after the first is a pure displacement
/// (`initial` = 0): a goal change at t_g is a new submovement of amplitude p_new − p_old starting
/// at t_g, superimposed on the old one (see the erratum on the paper's Eq. 6 in the notes).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Submovement<const D: usize> {
    initial: SVector<f64, D>,
    amplitude: SVector<f64, D>,
    start_s: f64,
    duration_s: f64,
    basis: Basis,
}

impl<const D: usize> Submovement<D> {
    /// A displacement of `amplitude` starting at `start_s` (s) and lasting `duration_s` (s > 0).
    pub fn displacement(
        amplitude: SVector<f64, D>,
        start_s: f64,
        duration_s: f64,
        basis: Basis,
    ) -> Result<Self> {
        Self::from_to(SVector::zeros(), amplitude, start_s, duration_s, basis)
    }

    /// A movement from `initial` to `goal` (the first submovement of a trajectory).
    pub fn from_to(
        initial: SVector<f64, D>,
        goal: SVector<f64, D>,
        start_s: f64,
        duration_s: f64,
        basis: Basis,
    ) -> Result<Self> {
        check_finite(
            "submovement positions",
            initial.iter().chain(goal.iter()).copied(),
        )?;
        check_finite("submovement start_s", [start_s])?;
        check_positive("submovement duration_s", duration_s)?;
        Ok(Self {
            initial,
            amplitude: goal - initial,
            start_s,
            duration_s,
            basis,
        })
    }

    /// The displacement A (goal − initial).
    pub fn amplitude(&self) -> SVector<f64, D> {
        self.amplitude
    }

    /// The position before the start.
    pub fn initial(&self) -> SVector<f64, D> {
        self.initial
    }

    /// The position after the end.
    pub fn goal(&self) -> SVector<f64, D> {
        self.initial + self.amplitude
    }
}

impl<const D: usize> Primitive<D> for Submovement<D> {
    #[inline]
    fn eval(&self, t: f64) -> Sample<D> {
        let inv_t = 1.0 / self.duration_s;
        let (f, df, ddf) = self.basis.eval((t - self.start_s) * inv_t);
        Sample {
            position: self.initial + self.amplitude * f,
            velocity: self.amplitude * (df * inv_t),
            acceleration: self.amplitude * (ddf * inv_t * inv_t),
        }
    }
    fn span(&self) -> (f64, f64) {
        (self.start_s, self.start_s + self.duration_s)
    }
}
