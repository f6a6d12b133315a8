//! Kinematic primitives and their superposition into a virtual trajectory (paper Sec. II-A.1,
//! Eq. 5).
//!
//! Every primitive evaluates position, velocity and acceleration analytically at any time t (s)
//! and allocates nothing while doing so. A [`VirtualTrajectory`] is the plain sum of any number
//! of primitives, each with its own timing; adding one never modifies another.
//!
//! The vector space is `SVector<f64, D>`: D = 3 for task-space positions, 2 for a drawing plane,
//! n for joint space.

mod orientation;
mod oscillation;
mod sampled;
mod submovement;

pub use orientation::{OrientationSample, OrientationSubmovement};
pub use oscillation::{FourierCurve, Oscillation, Plane};
pub use sampled::SampledTrajectory;
pub use submovement::{Basis, Submovement};

use nalgebra::SVector;

/// Position, velocity and acceleration of a primitive at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample<const D: usize> {
    /// Position (m, rad, or the plane's unit).
    pub position: SVector<f64, D>,
    /// Velocity (per s).
    pub velocity: SVector<f64, D>,
    /// Acceleration (per s²).
    pub acceleration: SVector<f64, D>,
}

impl<const D: usize> Default for Sample<D> {
    fn default() -> Self {
        Self::zero()
    }
}

impl<const D: usize> Sample<D> {
    /// All zeros.
    pub fn zero() -> Self {
        Self::at_rest(SVector::zeros())
    }

    /// A position at rest.
    pub fn at_rest(position: SVector<f64, D>) -> Self {
        Self {
            position,
            velocity: SVector::zeros(),
            acceleration: SVector::zeros(),
        }
    }
}

impl<const D: usize> std::ops::AddAssign for Sample<D> {
    fn add_assign(&mut self, rhs: Self) {
        self.position += rhs.position;
        self.velocity += rhs.velocity;
        self.acceleration += rhs.acceleration;
    }
}

/// A kinematic primitive: a smooth function of time in a D-dimensional vector space.
pub trait Primitive<const D: usize>: Send + Sync + std::fmt::Debug {
    /// Position, velocity and acceleration at time t (s). Never allocates.
    fn eval(&self, t: f64) -> Sample<D>;

    /// The time interval [start, end] (s) outside which the primitive is constant
    /// (`end = +inf` for a primitive that never settles, like an unbounded oscillation).
    fn span(&self) -> (f64, f64);
}

/// A constant position: the first term of a virtual trajectory, or a hold.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Constant<const D: usize>(pub SVector<f64, D>);

impl<const D: usize> Primitive<D> for Constant<D> {
    fn eval(&self, _t: f64) -> Sample<D> {
        Sample::at_rest(self.0)
    }
    fn span(&self) -> (f64, f64) {
        (0.0, 0.0)
    }
}

/// The time reversal of a finite primitive over its span [t0, t1], replayed from `start_s`:
/// x_r(t) = x(t1 − (t − start_s)), clamped to the span; velocity changes sign.
/// The erasing task retraces the drawing with it.
#[derive(Debug)]
pub struct Reversed<const D: usize, P: Primitive<D>> {
    inner: P,
    start_s: f64,
}

impl<const D: usize, P: Primitive<D>> Reversed<D, P> {
    /// Reverse `inner`, starting the reversed motion at `start_s`. Returns `None` when the
    /// primitive has no finite span.
    pub fn new(inner: P, start_s: f64) -> Option<Self> {
        let (a, b) = inner.span();
        (a.is_finite() && b.is_finite() && start_s.is_finite()).then_some(Self { inner, start_s })
    }
}

impl<const D: usize, P: Primitive<D>> Primitive<D> for Reversed<D, P> {
    fn eval(&self, t: f64) -> Sample<D> {
        let (a, b) = self.inner.span();
        let tau = b - (t - self.start_s);
        if tau >= b {
            return Sample::at_rest(self.inner.eval(b).position);
        }
        if tau <= a {
            return Sample::at_rest(self.inner.eval(a).position);
        }
        let s = self.inner.eval(tau);
        Sample {
            position: s.position,
            velocity: -s.velocity,
            acceleration: s.acceleration,
        }
    }
    fn span(&self) -> (f64, f64) {
        let (a, b) = self.inner.span();
        (self.start_s, self.start_s + (b - a))
    }
}

/// A primitive shifted in time by `delay_s` and optionally offset in space.
#[derive(Debug)]
pub struct Shifted<const D: usize, P: Primitive<D>> {
    /// The primitive.
    pub inner: P,
    /// Time shift (s): the result at t is `inner` at t − delay.
    pub delay_s: f64,
    /// Constant added to the position.
    pub offset: SVector<f64, D>,
}

impl<const D: usize, P: Primitive<D>> Primitive<D> for Shifted<D, P> {
    fn eval(&self, t: f64) -> Sample<D> {
        let mut s = self.inner.eval(t - self.delay_s);
        s.position += self.offset;
        s
    }
    fn span(&self) -> (f64, f64) {
        let (a, b) = self.inner.span();
        (a + self.delay_s, b + self.delay_s)
    }
}

/// The virtual trajectory x0(t) = Σ primitives(t) (paper Eq. 5).
#[derive(Debug, Default)]
pub struct VirtualTrajectory<const D: usize> {
    terms: Vec<Box<dyn Primitive<D>>>,
}

impl<const D: usize> VirtualTrajectory<D> {
    /// An empty sum (x0 = 0 until terms are added).
    pub fn new() -> Self {
        Self { terms: Vec::new() }
    }

    /// Start from a constant position.
    pub fn starting_at(position: SVector<f64, D>) -> Self {
        let mut v = Self::new();
        v.add(Constant(position));
        v
    }

    /// Superimpose a primitive. Existing terms are untouched.
    pub fn add(&mut self, p: impl Primitive<D> + 'static) -> &mut Self {
        self.terms.push(Box::new(p));
        self
    }

    /// Superimpose a boxed primitive.
    pub fn add_boxed(&mut self, p: Box<dyn Primitive<D>>) -> &mut Self {
        self.terms.push(p);
        self
    }

    /// The number of terms.
    pub fn len(&self) -> usize {
        self.terms.len()
    }

    /// Whether there are no terms.
    pub fn is_empty(&self) -> bool {
        self.terms.is_empty()
    }

    /// The terms.
    pub fn terms(&self) -> &[Box<dyn Primitive<D>>] {
        &self.terms
    }
}

impl<const D: usize> Primitive<D> for VirtualTrajectory<D> {
    fn eval(&self, t: f64) -> Sample<D> {
        let mut s = Sample::zero();
        for p in &self.terms {
            s += p.eval(t);
        }
        s
    }
    fn span(&self) -> (f64, f64) {
        self.terms
            .iter()
            .map(|p| p.span())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |acc, s| {
                (acc.0.min(s.0), acc.1.max(s.1))
            })
    }
}

impl<const D: usize> Primitive<D> for Box<dyn Primitive<D>> {
    fn eval(&self, t: f64) -> Sample<D> {
        (**self).eval(t)
    }
    fn span(&self) -> (f64, f64) {
        (**self).span()
    }
}

/// A finite, non-NaN check for constructors.
pub fn check_finite(what: &str, values: impl IntoIterator<Item = f64>) -> crate::Result<()> {
    if values.into_iter().all(f64::is_finite) {
        Ok(())
    } else {
        Err(crate::Error::InvalidValue {
            what: what.into(),
            message: "must be finite (no NaN or infinity)".into(),
        })
    }
}

/// A strictly positive, finite check for durations and rates.
pub fn check_positive(what: &str, x: f64) -> crate::Result<()> {
    if x.is_finite() && x > 0.0 {
        Ok(())
    } else {
        Err(crate::Error::InvalidValue {
            what: what.into(),
            message: format!("{x} must be positive and finite"),
        })
    }
}

/// A 2-D primitive placed in 3-D: x(t) = origin + u·p₁(t) + v·p₂(t) (a drawing on a table).
#[derive(Clone, Debug)]
pub struct InPlane<P: Primitive<2>> {
    /// The 2-D primitive.
    pub inner: P,
    /// Where its (0, 0) lies (m).
    pub origin: nalgebra::Vector3<f64>,
    /// The 3-D direction of its first coordinate.
    pub u: nalgebra::Vector3<f64>,
    /// The 3-D direction of its second coordinate.
    pub v: nalgebra::Vector3<f64>,
}

impl<P: Primitive<2>> Primitive<3> for InPlane<P> {
    fn eval(&self, t: f64) -> Sample<3> {
        let s = self.inner.eval(t);
        Sample {
            position: self.origin + self.u * s.position.x + self.v * s.position.y,
            velocity: self.u * s.velocity.x + self.v * s.velocity.y,
            acceleration: self.u * s.acceleration.x + self.v * s.acceleration.y,
        }
    }
    fn span(&self) -> (f64, f64) {
        self.inner.span()
    }
}
