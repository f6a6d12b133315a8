//! Stability of the sampled impedance loop: the controller's elements, linearised at a
//! configuration, closed around the arm's inertia M(q) (armature included) through the
//! control period, the finite-difference velocity estimate (with its low-pass α) and a
//! transport delay of whole periods.
//!
//! The loop per tick k, with q relative to the virtual pose (the reference held still):
//!
//! ```text
//! q̂̇ₖ = α (qₖ − qₖ₋₁)/Δt + (1 − α) q̂̇ₖ₋₁          the estimate eda::run computes
//! uₖ  = −K qₖ − B q̂̇ₖ                              Σ of the elements' Jᵀ K J, Jᵀ B J
//! qₖ₊₁ = qₖ + Δt q̇ₖ + Δt²/2 M⁻¹ uₖ₋d,  q̇ₖ₊₁ = q̇ₖ + Δt M⁻¹ uₖ₋d   (torque held over a period)
//! ```
//!
//! The loop is stable when every eigenvalue of this linear map lies inside the unit circle.
//! An element's **margin** is the factor by which its stiffness and damping can be scaled
//! (the others unchanged) before an eigenvalue leaves the circle: below 1 the loop diverges
//! as set. Gravity is compensated by the robot and friction is left out (it only helps), so
//! the margin is the conservative one for the rigid arm. In eda's simulator the torque of tick k
//! acts from tick k (d = 0); a real robot over FRI applies it a period later (d = 1).

use nalgebra::DMatrix;

use super::gains::JointSpaceGains;
use super::impedance::{Controller, ElementKind};
use crate::dynamics::mass_matrix;
use crate::{Data, Error, Result};

/// How the loop is sampled.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoopTiming {
    /// Control period Δt (s).
    pub period_s: f64,
    /// Whole periods between a measurement and the torque computed from it taking effect.
    pub delay_periods: usize,
    /// Low-pass α of the velocity estimate (1: the plain finite difference).
    pub velocity_alpha: f64,
}

/// The largest delay [`LoopTiming`] accepts (periods).
pub const MAX_DELAY_PERIODS: usize = 8;

/// Margins above this are reported as this (the element is far from any limit).
pub const MARGIN_CAP: f64 = 1e4;

/// One element's margin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ElementMargin {
    /// Its index among the controller's elements.
    pub element: usize,
    /// Its kind.
    pub kind: ElementKind,
    /// The factor its gains can be scaled by before the loop is unstable (< 1: unstable as
    /// set; [`MARGIN_CAP`] at most).
    pub margin: f64,
}

/// What [`analyse`] found.
#[derive(Clone, Debug, PartialEq)]
pub struct Stability {
    /// The largest eigenvalue modulus of the loop as set (≤ 1: stable).
    pub spectral_radius: f64,
    /// Per element with a gain.
    pub elements: Vec<ElementMargin>,
}

impl Stability {
    /// The element with the smallest margin.
    pub fn worst(&self) -> Option<&ElementMargin> {
        self.elements
            .iter()
            .min_by(|a, b| a.margin.total_cmp(&b.margin))
    }

    /// Whether the loop as set is stable.
    pub fn is_stable(&self) -> bool {
        self.spectral_radius <= UNIT_CIRCLE
    }
}

/// Modulus above which an eigenvalue counts as outside the unit circle (free directions of
/// the arm, with no stiffness or damping, are eigenvalues at 1).
pub const UNIT_CIRCLE: f64 = 1.0 + 1e-9;

/// The sampled loop's one-tick map for inertia `m`, joint-space stiffness `k` and damping
/// `b` (all n×n), as a matrix on the state [q, q̇, qₖ₋₁, q̂̇ₖ₋₁, uₖ₋₁ … uₖ₋d].
pub fn loop_matrix(
    m: &DMatrix<f64>,
    k: &DMatrix<f64>,
    b: &DMatrix<f64>,
    timing: &LoopTiming,
) -> Result<DMatrix<f64>> {
    check_timing(timing)?;
    let n = m.nrows();
    let minv = m
        .clone()
        .cholesky()
        .ok_or_else(|| Error::InvalidValue {
            what: "mass matrix".into(),
            message: "is not positive definite (a massless joint?)".into(),
        })?
        .inverse();
    let (dt, a, d) = (timing.period_s, timing.velocity_alpha, timing.delay_periods);
    let size = n * (4 + d);
    let mut map = DMatrix::zeros(size, size);
    // blocks: 0 q, 1 q̇, 2 q_prev, 3 estimate_prev, 4.. the delayed torques (newest first)
    let mut set = |row: usize, col: usize, block: &DMatrix<f64>| {
        map.view_mut((row * n, col * n), (n, n)).copy_from(block);
    };
    let eye = DMatrix::<f64>::identity(n, n);
    // the estimate and the torque computed this tick, as rows over [q, q_prev, estimate_prev]
    let e_q = &eye * (a / dt);
    let e_p = &eye * (-a / dt);
    let e_e = &eye * (1.0 - a);
    let u_q = -k - b * &e_q;
    let u_p = -(b * &e_p);
    let u_e = -(b * &e_e);
    // the torque that acts this tick: computed now (d = 0) or the oldest stored one
    let acc = |scale: f64| &minv * scale;
    if d == 0 {
        set(0, 0, &(&eye + acc(dt * dt / 2.0) * &u_q));
        set(0, 2, &(acc(dt * dt / 2.0) * &u_p));
        set(0, 3, &(acc(dt * dt / 2.0) * &u_e));
        set(1, 0, &(acc(dt) * &u_q));
        set(1, 2, &(acc(dt) * &u_p));
        set(1, 3, &(acc(dt) * &u_e));
    } else {
        set(0, 0, &eye);
        set(0, 3 + d, &acc(dt * dt / 2.0));
        set(1, 3 + d, &acc(dt));
        set(4, 0, &u_q);
        set(4, 2, &u_p);
        set(4, 3, &u_e);
        for i in 1..d {
            set(4 + i, 3 + i, &eye);
        }
    }
    set(0, 1, &(&eye * dt));
    set(1, 1, &eye);
    set(2, 0, &eye);
    set(3, 0, &e_q);
    set(3, 2, &e_p);
    set(3, 3, &e_e);
    Ok(map)
}

fn check_timing(timing: &LoopTiming) -> Result<()> {
    crate::primitives::check_positive("loop period_s", timing.period_s)?;
    if !(timing.velocity_alpha > 0.0 && timing.velocity_alpha <= 1.0) {
        return Err(Error::InvalidValue {
            what: "velocity filter alpha".into(),
            message: format!("{} must be in (0, 1]", timing.velocity_alpha),
        });
    }
    if timing.delay_periods > MAX_DELAY_PERIODS {
        return Err(Error::InvalidValue {
            what: "loop delay".into(),
            message: format!(
                "{} periods is more than {MAX_DELAY_PERIODS}",
                timing.delay_periods
            ),
        });
    }
    Ok(())
}

/// The largest eigenvalue modulus ρ(A) of a square matrix, as lim ‖A^N‖^(1/N) over N = 2⁴⁸
/// by repeated squaring (each square rescaled, its logarithm kept). Unlike a Schur
/// iteration this cannot stall on the loop's repeated eigenvalues (the free directions of
/// the arm are Jordan blocks at 1, whose polynomial growth adds under 1e-12 here).
pub fn spectral_radius(map: &DMatrix<f64>) -> f64 {
    const SQUARINGS: i32 = 48;
    let norm = map.norm();
    if !norm.is_finite() {
        return f64::NAN;
    }
    if norm == 0.0 {
        return 0.0;
    }
    let mut b = map / norm;
    let mut log = norm.ln(); // A^(2^j) = b · exp(log)
    let mut square = b.clone();
    for _ in 0..SQUARINGS {
        b.mul_to(&b, &mut square);
        let s = square.norm();
        if s == 0.0 {
            return 0.0; // nilpotent
        }
        std::mem::swap(&mut b, &mut square);
        b /= s;
        log = 2.0 * log + s.ln();
    }
    (log / 2f64.powi(SQUARINGS)).exp()
}

/// The spectral radius of `controller`'s loop at q as set (one eigenvalue computation; ≤ 1
/// stable), without the margins of [`analyse`].
pub fn spectral_radius_of(
    controller: &mut Controller,
    q: &[f64],
    timing: &LoopTiming,
) -> Result<f64> {
    let model = controller.model().clone();
    let mut data = Data::new(&model);
    mass_matrix(&model, &mut data, q);
    let gains = controller.joint_space_gains(q);
    let (k, b) = total(&gains, &vec![1.0; gains.len()], model.dof());
    Ok(spectral_radius(&loop_matrix(
        &data.mass_matrix,
        &k,
        &b,
        timing,
    )?))
}

/// The loop of `controller` at q, with the model's inertia there: its spectral radius and
/// every element's margin.
pub fn analyse(controller: &mut Controller, q: &[f64], timing: &LoopTiming) -> Result<Stability> {
    analyse_plant(controller, q, timing, None)
}

/// [`analyse`] on a plant whose rotor inertia per joint (kg·m², reflected to the joint) is
/// `armature` instead of the controller's model's (a calibrated or mismatched arm: the loop
/// closes through the plant's inertia, not the model's). `None`: the model's.
pub fn analyse_plant(
    controller: &mut Controller,
    q: &[f64],
    timing: &LoopTiming,
    armature: Option<&[f64]>,
) -> Result<Stability> {
    let model = controller.model().clone();
    let mut data = Data::new(&model);
    mass_matrix(&model, &mut data, q);
    let mut m = data.mass_matrix.clone();
    if let Some(a) = armature {
        if a.len() != m.nrows() {
            return Err(Error::DimensionMismatch {
                what: "plant armature".into(),
                got: a.len(),
                expected: m.nrows(),
            });
        }
        for (i, (a, j)) in a.iter().zip(model.joints()).enumerate() {
            m[(i, i)] += a - j.armature;
        }
    }
    let gains = controller.joint_space_gains(q);
    let radius = |scales: &[f64]| -> Result<f64> {
        let (k, b) = total(&gains, scales, m.nrows());
        let r = spectral_radius(&loop_matrix(&m, &k, &b, timing)?);
        if r.is_nan() {
            return Err(Error::InvalidValue {
                what: "stability check".into(),
                message: "the eigenvalues of the sampled loop did not converge".into(),
            });
        }
        Ok(r)
    };
    let ones = vec![1.0; gains.len()];
    let spectral_radius = radius(&ones)?;
    let mut elements = Vec::new();
    for (i, g) in gains.iter().enumerate() {
        if g.stiffness.amax() == 0.0 && g.damping.amax() == 0.0 {
            continue;
        }
        let mut scales = ones.clone();
        let mut stable_at = |s: f64| -> Result<bool> {
            scales[i] = s;
            Ok(radius(&scales)? <= UNIT_CIRCLE)
        };
        let margin = margin(&mut stable_at)?;
        elements.push(ElementMargin {
            element: i,
            kind: g.kind,
            margin,
        });
    }
    Ok(Stability {
        spectral_radius,
        elements,
    })
}

/// The smallest scale at which `stable_at` turns false, to 1 %: doubling up from 1 (or
/// halving down), then bisection.
fn margin(stable_at: &mut dyn FnMut(f64) -> Result<bool>) -> Result<f64> {
    let (mut lo, mut hi);
    if stable_at(1.0)? {
        lo = 1.0;
        loop {
            hi = lo * 2.0;
            if hi > MARGIN_CAP {
                return Ok(MARGIN_CAP);
            }
            if !stable_at(hi)? {
                break;
            }
            lo = hi;
        }
    } else {
        hi = 1.0;
        loop {
            lo = hi / 2.0;
            if lo < 1e-6 {
                return Ok(0.0);
            }
            if stable_at(lo)? {
                break;
            }
            hi = lo;
        }
    }
    while hi / lo > 1.01 {
        let mid = (lo * hi).sqrt();
        if stable_at(mid)? {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(lo)
}

fn total(gains: &[JointSpaceGains], scales: &[f64], n: usize) -> (DMatrix<f64>, DMatrix<f64>) {
    let mut k = DMatrix::zeros(n, n);
    let mut b = DMatrix::zeros(n, n);
    for (g, s) in gains.iter().zip(scales) {
        k += &g.stiffness * *s;
        b += &g.damping * *s;
    }
    (k, b)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scalar(m: f64, k: f64, b: f64, timing: &LoopTiming) -> f64 {
        let one = |x| DMatrix::from_element(1, 1, x);
        spectral_radius(&loop_matrix(&one(m), &one(k), &one(b), timing).unwrap())
    }

    #[test]
    fn a_pure_damper_with_finite_differences_is_stable_below_its_known_limit() {
        // m v' = −b (x_k − x_{k−1})/Δt with the torque held over a period, iterated directly:
        // the map's radius crosses 1 where the iteration starts to grow
        let timing = LoopTiming {
            period_s: 0.003,
            delay_periods: 0,
            velocity_alpha: 1.0,
        };
        let (m, dt) = (0.01, 0.003);
        let grows = |b: f64| {
            let (mut x, mut v, mut xp) = (0.0f64, 1.0f64, 0.0f64);
            for _ in 0..4000 {
                let u = -b * (x - xp) / dt;
                xp = x;
                x += dt * v + dt * dt / 2.0 * u / m;
                v += dt * u / m;
            }
            v.abs() > 1.0
        };
        let mut limit = 0.0;
        for i in 1..400 {
            let b = i as f64 * 0.05;
            if grows(b) {
                limit = b;
                break;
            }
        }
        assert!(limit > 0.0);
        assert!(scalar(m, 0.0, limit - 0.1, &timing) <= UNIT_CIRCLE);
        assert!(scalar(m, 0.0, limit + 0.05, &timing) > UNIT_CIRCLE);
    }

    #[test]
    fn a_delay_and_a_filter_lower_the_limit_and_a_shorter_period_raises_it() {
        let limit = |timing: LoopTiming| {
            let mut stable = |s: f64| Ok(scalar(0.01, 0.0, s, &timing) <= UNIT_CIRCLE);
            margin(&mut stable).unwrap()
        };
        let base = LoopTiming {
            period_s: 0.003,
            delay_periods: 0,
            velocity_alpha: 1.0,
        };
        let b0 = limit(base);
        let delayed = limit(LoopTiming {
            delay_periods: 1,
            ..base
        });
        let faster = limit(LoopTiming {
            period_s: 0.001,
            ..base
        });
        assert!(delayed < 0.8 * b0, "{delayed} vs {b0}");
        assert!((faster / b0 - 3.0).abs() < 0.05, "{faster} vs {b0}");
        // and stiffness alone on a mass is stable below ω Δt ≈ 2 (symplectic-like bound)
        let stiff = |k: f64| scalar(1.0, k, 2.0 * k.sqrt(), &base);
        assert!(stiff(100.0) <= UNIT_CIRCLE);
        assert!(stiff(1e7) > UNIT_CIRCLE);
    }

    #[test]
    fn bad_timing_is_refused() {
        let one = DMatrix::from_element(1, 1, 1.0);
        let t = |p, d, a| LoopTiming {
            period_s: p,
            delay_periods: d,
            velocity_alpha: a,
        };
        for bad in [
            t(0.0, 0, 1.0),
            t(f64::NAN, 0, 1.0),
            t(0.001, 99, 1.0),
            t(0.001, 0, 0.0),
        ] {
            assert!(loop_matrix(&one, &one, &one, &bad).is_err());
        }
        let zero = DMatrix::from_element(1, 1, 0.0);
        assert!(loop_matrix(&zero, &one, &one, &t(0.001, 0, 1.0)).is_err());
    }
}
