use nalgebra::SVector;

use super::submovement::Basis;
use super::{check_finite, check_positive, Primitive, Sample};
use crate::{Error, Result};

/// A plane through the origin spanned by two orthonormal axes u and v.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plane<const D: usize> {
    u: SVector<f64, D>,
    v: SVector<f64, D>,
}

impl<const D: usize> Plane<D> {
    /// A plane from two axes; they must be orthonormal (to 1e-9).
    pub fn new(u: SVector<f64, D>, v: SVector<f64, D>) -> Result<Self> {
        check_finite("plane axes", u.iter().chain(v.iter()).copied())?;
        let bad = (u.norm() - 1.0).abs() > 1e-9
            || (v.norm() - 1.0).abs() > 1e-9
            || u.dot(&v).abs() > 1e-9;
        if bad {
            return Err(Error::InvalidValue {
                what: "oscillation plane".into(),
                message: "the two axes must be orthonormal".into(),
            });
        }
        Ok(Self { u, v })
    }

    /// The plane of coordinates i and j (for example 1 and 2: the YZ plane in 3-D).
    pub fn axes(i: usize, j: usize) -> Result<Self> {
        if i >= D || j >= D || i == j {
            return Err(Error::InvalidValue {
                what: "oscillation plane".into(),
                message: format!("axes {i} and {j} do not name two coordinates of a {D}-D space"),
            });
        }
        let mut u = SVector::zeros();
        let mut v = SVector::zeros();
        u[i] = 1.0;
        v[j] = 1.0;
        Ok(Self { u, v })
    }
}

/// A circle or ellipse traced at angular velocity ω (rad/s) in a plane:
/// x(t) = A(t) [r_u cos θ · u + r_v sin θ · v], θ = ω (t − t_start) + φ.
///
/// With `ramp_s = 0` this is the paper's form (Sec. IV-B): A = 1 from `start_s` on, so the
/// virtual trajectory jumps by r at the start. With `ramp_s > 0`, A rises from 0 to 1 over
/// `ramp_s` seconds with a minimum-jerk profile (and falls back to 0 before `stop_s`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Oscillation<const D: usize> {
    plane: Plane<D>,
    radius_u: f64,
    radius_v: f64,
    omega_rad_s: f64,
    phase_rad: f64,
    start_s: f64,
    stop_s: f64,
    ramp_s: f64,
}

impl<const D: usize> Oscillation<D> {
    /// A circle of radius r (m) at ω (rad/s), running from t = 0 on, in the paper's form.
    pub fn circle(plane: Plane<D>, radius: f64, omega_rad_s: f64) -> Result<Self> {
        Self::new(
            plane,
            radius,
            radius,
            omega_rad_s,
            0.0,
            0.0,
            f64::INFINITY,
            0.0,
        )
    }

    /// The general form: ellipse radii, ω, phase φ (rad), start and stop times (s; stop may be
    /// +inf) and the amplitude ramp duration (s, 0 for the paper's jump).
    pub fn new(
        plane: Plane<D>,
        radius_u: f64,
        radius_v: f64,
        omega_rad_s: f64,
        phase_rad: f64,
        start_s: f64,
        stop_s: f64,
        ramp_s: f64,
    ) -> Result<Self> {
        check_finite(
            "oscillation radii, omega, phase, start",
            [radius_u, radius_v, omega_rad_s, phase_rad, start_s],
        )?;
        if radius_u < 0.0 || radius_v < 0.0 {
            return Err(Error::InvalidValue {
                what: "oscillation radius".into(),
                message: "must be non-negative".into(),
            });
        }
        if stop_s.is_nan() || stop_s <= start_s {
            return Err(Error::InvalidValue {
                what: "oscillation stop_s".into(),
                message: format!("{stop_s} must be after start_s {start_s}"),
            });
        }
        if ramp_s != 0.0 {
            check_positive("oscillation ramp_s", ramp_s)?;
            if stop_s.is_finite() && 2.0 * ramp_s > stop_s - start_s {
                return Err(Error::InvalidValue {
                    what: "oscillation ramp_s".into(),
                    message: "onset and offset ramps overlap".into(),
                });
            }
        }
        Ok(Self {
            plane,
            radius_u,
            radius_v,
            omega_rad_s,
            phase_rad,
            start_s,
            stop_s,
            ramp_s,
        })
    }

    /// With a smooth amplitude onset and offset of `ramp_s` seconds.
    pub fn with_ramp(self, ramp_s: f64) -> Result<Self> {
        Self::new(
            self.plane,
            self.radius_u,
            self.radius_v,
            self.omega_rad_s,
            self.phase_rad,
            self.start_s,
            self.stop_s,
            ramp_s,
        )
    }

    /// Running only in [start_s, stop_s).
    pub fn between(self, start_s: f64, stop_s: f64) -> Result<Self> {
        Self::new(
            self.plane,
            self.radius_u,
            self.radius_v,
            self.omega_rad_s,
            self.phase_rad,
            start_s,
            stop_s,
            self.ramp_s,
        )
    }

    /// The period 2π/|ω| (s).
    pub fn period_s(&self) -> f64 {
        2.0 * std::f64::consts::PI / self.omega_rad_s.abs()
    }

    /// The amplitude envelope A(t) and its first two derivatives.
    fn envelope(&self, t: f64) -> (f64, f64, f64) {
        if t < self.start_s || t >= self.stop_s {
            return (0.0, 0.0, 0.0);
        }
        if self.ramp_s == 0.0 {
            return (1.0, 0.0, 0.0);
        }
        let k = 1.0 / self.ramp_s;
        let (a, da, dda) = Basis::MinimumJerk.eval((t - self.start_s) * k);
        let (b, db, ddb) = if self.stop_s.is_finite() {
            let (f, df, ddf) = Basis::MinimumJerk.eval((t - (self.stop_s - self.ramp_s)) * k);
            (1.0 - f, -df, -ddf)
        } else {
            (1.0, 0.0, 0.0)
        };
        // product rule on a(t)·b(t), derivatives scaled by 1/ramp
        (
            a * b,
            (da * b + a * db) * k,
            (dda * b + 2.0 * da * db + a * ddb) * k * k,
        )
    }
}

impl<const D: usize> Primitive<D> for Oscillation<D> {
    fn eval(&self, t: f64) -> Sample<D> {
        let (a, da, dda) = self.envelope(t);
        if a == 0.0 && da == 0.0 && dda == 0.0 {
            return Sample::zero();
        }
        let w = self.omega_rad_s;
        let (s, c) = (w * (t - self.start_s) + self.phase_rad).sin_cos();
        let (u, v) = (self.plane.u * self.radius_u, self.plane.v * self.radius_v);
        let x = u * c + v * s;
        let dx = (v * c - u * s) * w;
        let ddx = -x * (w * w);
        Sample {
            position: x * a,
            velocity: dx * a + x * da,
            acceleration: ddx * a + dx * (2.0 * da) + x * dda,
        }
    }
    fn span(&self) -> (f64, f64) {
        (self.start_s, self.stop_s)
    }
}

/// A general periodic curve by its Fourier series:
/// x(t) = a₀ + Σₖ aₖ cos(kωt') + bₖ sin(kωt'), t' = t − t_start, for t ≥ t_start (a₀ + Σ aₖ before).
#[derive(Clone, Debug, PartialEq)]
pub struct FourierCurve<const D: usize> {
    offset: SVector<f64, D>,
    cos: Vec<SVector<f64, D>>,
    sin: Vec<SVector<f64, D>>,
    omega_rad_s: f64,
    start_s: f64,
}

impl<const D: usize> FourierCurve<D> {
    /// From the constant term, the cosine and sine coefficients of harmonics 1..=K, the
    /// fundamental angular velocity (rad/s) and the start time (s).
    pub fn new(
        offset: SVector<f64, D>,
        cos: Vec<SVector<f64, D>>,
        sin: Vec<SVector<f64, D>>,
        omega_rad_s: f64,
        start_s: f64,
    ) -> Result<Self> {
        if cos.len() != sin.len() {
            return Err(Error::DimensionMismatch {
                what: "Fourier sine coefficients".into(),
                got: sin.len(),
                expected: cos.len(),
            });
        }
        check_finite(
            "Fourier coefficients",
            offset
                .iter()
                .chain(cos.iter().flatten())
                .chain(sin.iter().flatten())
                .copied(),
        )?;
        check_positive("Fourier omega_rad_s", omega_rad_s.abs())?;
        check_finite("Fourier start_s", [start_s])?;
        Ok(Self {
            offset,
            cos,
            sin,
            omega_rad_s,
            start_s,
        })
    }
}

impl<const D: usize> Primitive<D> for FourierCurve<D> {
    fn eval(&self, t: f64) -> Sample<D> {
        let tt = (t - self.start_s).max(0.0);
        let moving = t >= self.start_s;
        let mut out = Sample::at_rest(self.offset);
        for (k, (a, b)) in self.cos.iter().zip(&self.sin).enumerate() {
            let w = (k + 1) as f64 * self.omega_rad_s;
            let (s, c) = (w * tt).sin_cos();
            out.position += a * c + b * s;
            if moving {
                out.velocity += (b * c - a * s) * w;
                out.acceleration -= (a * c + b * s) * (w * w);
            }
        }
        out
    }
    fn span(&self) -> (f64, f64) {
        (self.start_s, f64::INFINITY)
    }
}
