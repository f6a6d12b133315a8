use nalgebra::{Rotation3, Vector3};

use super::submovement::Basis;
use super::{check_finite, check_positive};
use crate::spatial::so3;
use crate::Result;

/// Orientation, angular velocity and angular acceleration (world frame) at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrientationSample {
    /// R0(t).
    pub rotation: Rotation3<f64>,
    /// ω0 (rad/s), world frame.
    pub angular_velocity: Vector3<f64>,
    /// ω̇0 (rad/s²), world frame.
    pub angular_acceleration: Vector3<f64>,
}

/// A submovement on SO(3): R0(t) = R_i Exp(f(τ) Log(R_iᵀ R_g)), τ = (t − t_start)/T.
///
/// The rotation vector φ = Log(R_iᵀ R_g) is fixed, so Exp(f φ) turns about one axis and the
/// world angular velocity is exactly ω0 = R_i φ ḟ, the acceleration R_i φ f̈.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrientationSubmovement {
    initial: Rotation3<f64>,
    phi: Vector3<f64>,
    axis_world: Vector3<f64>,
    start_s: f64,
    duration_s: f64,
    basis: Basis,
}

impl OrientationSubmovement {
    /// Turn from `initial` to `goal` between `start_s` and `start_s + duration_s`.
    pub fn new(
        initial: Rotation3<f64>,
        goal: Rotation3<f64>,
        start_s: f64,
        duration_s: f64,
        basis: Basis,
    ) -> Result<Self> {
        check_finite(
            "orientation submovement rotations",
            initial.matrix().iter().chain(goal.matrix().iter()).copied(),
        )?;
        check_finite("orientation submovement start_s", [start_s])?;
        check_positive("orientation submovement duration_s", duration_s)?;
        let phi = so3::log(&(initial.inverse() * goal));
        Ok(Self {
            initial,
            phi,
            axis_world: initial * phi,
            start_s,
            duration_s,
            basis,
        })
    }

    /// The orientation at the end.
    pub fn goal(&self) -> Rotation3<f64> {
        self.initial * so3::exp(&self.phi)
    }

    /// Evaluate at t (s). Never allocates.
    pub fn eval(&self, t: f64) -> OrientationSample {
        let k = 1.0 / self.duration_s;
        let (f, df, ddf) = self.basis.eval((t - self.start_s) * k);
        OrientationSample {
            rotation: self.initial * so3::exp(&(self.phi * f)),
            angular_velocity: self.axis_world * (df * k),
            angular_acceleration: self.axis_world * (ddf * k * k),
        }
    }

    /// [start, end] (s).
    pub fn span(&self) -> (f64, f64) {
        (self.start_s, self.start_s + self.duration_s)
    }
}
