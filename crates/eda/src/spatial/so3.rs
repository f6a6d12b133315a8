//! The exponential and logarithm maps of SO(3).
//!
//! `exp` maps a rotation vector φ = θ·a (axis a, angle θ in rad) to a rotation; `log` is its
//! inverse on the ball |φ| ≤ π. Both are exact to rounding on their whole domain:
//! - near θ = 0 the θ/sin θ and (1 − cos θ)/θ² factors are evaluated by Taylor series;
//! - the angle is `atan2(|vee(R − Rᵀ)|/2, (tr R − 1)/2)`, never `acos` of a trace that rounding
//!   may push past ±1;
//! - near θ = π, where sin θ → 0 and the skew part carries no axis information, the axis is read
//!   from the symmetric part (R + Rᵀ)/2 − cos θ·I = (1 − cos θ)·a aᵀ, with its sign taken from the
//!   skew part. (nalgebra's `Rotation3::scaled_axis` loses the axis there.)

use nalgebra::{Matrix3, Rotation3, Vector3};

use super::skew;

/// Angle below which series expansions replace the closed forms.
const SMALL_ANGLE: f64 = 1e-4;
/// cos θ below which `log` reads the axis from the symmetric part (θ ≳ 2.3 rad).
const NEAR_PI_COS: f64 = -0.7;

/// The rotation `Exp(φ)` for a rotation vector φ (axis × angle, rad), by Rodrigues' formula.
pub fn exp(phi: &Vector3<f64>) -> Rotation3<f64> {
    let theta2 = phi.norm_squared();
    let theta = theta2.sqrt();
    // R = I + A [φ]× + B [φ]×², A = sin θ / θ, B = (1 − cos θ) / θ².
    let (a, b) = if theta < SMALL_ANGLE {
        (
            1.0 - theta2 / 6.0 + theta2 * theta2 / 120.0,
            0.5 - theta2 / 24.0 + theta2 * theta2 / 720.0,
        )
    } else {
        (theta.sin() / theta, (1.0 - theta.cos()) / theta2)
    };
    let k = skew(phi);
    Rotation3::from_matrix_unchecked(Matrix3::identity() + k * a + k * k * b)
}

/// The rotation vector `Log(R)` (axis × angle, |Log R| ≤ π) of a rotation.
///
/// At exactly θ = π both ±π·a are valid; the sign is chosen so that the largest component of the
/// axis is positive. Accepts any matrix that is a rotation to rounding.
pub fn log(rotation: &Rotation3<f64>) -> Vector3<f64> {
    let r = rotation.matrix();
    let cos_theta = ((r.trace() - 1.0) * 0.5).clamp(-1.0, 1.0);
    // vee(R − Rᵀ)/2 = sin θ · a
    let s = Vector3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    ) * 0.5;
    let sin_theta = s.norm();
    let theta = sin_theta.atan2(cos_theta);
    if cos_theta > NEAR_PI_COS {
        // θ / sin θ, by series near zero.
        let factor = if theta < SMALL_ANGLE {
            1.0 + theta * theta / 6.0 + 7.0 * theta.powi(4) / 360.0
        } else {
            theta / sin_theta
        };
        return s * factor;
    }
    // Symmetric part: B = (R + Rᵀ)/2 − cos θ I = (1 − cos θ) a aᵀ, 1 − cos θ ≥ 1.7 here.
    let one_minus_cos = 1.0 - cos_theta;
    let b = (r + r.transpose()) * 0.5 - Matrix3::identity() * cos_theta;
    let k = (0..3)
        .max_by(|&i, &j| b[(i, i)].total_cmp(&b[(j, j)]))
        .unwrap_or(0);
    let ak = (b[(k, k)] / one_minus_cos).max(0.0).sqrt();
    let mut axis = b.column(k) / (one_minus_cos * ak);
    axis[k] = ak;
    axis.normalize_mut();
    // The skew part fixes the sign (it vanishes only at θ = π exactly, where both signs are valid).
    if axis.dot(&s) < 0.0 {
        axis = -axis;
    }
    axis * theta
}

/// The angle θ ∈ [0, π] of a rotation, robust at both ends.
pub fn angle(rotation: &Rotation3<f64>) -> f64 {
    let r = rotation.matrix();
    let cos_theta = ((r.trace() - 1.0) * 0.5).clamp(-1.0, 1.0);
    let s = Vector3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    ) * 0.5;
    s.norm().atan2(cos_theta)
}

/// The rotation from fixed-axis roll, pitch, yaw (URDF's `rpy`): R = Rz(yaw) Ry(pitch) Rx(roll).
pub fn from_rpy(roll: f64, pitch: f64, yaw: f64) -> Rotation3<f64> {
    Rotation3::from_axis_angle(&Vector3::z_axis(), yaw)
        * Rotation3::from_axis_angle(&Vector3::y_axis(), pitch)
        * Rotation3::from_axis_angle(&Vector3::x_axis(), roll)
}

/// Re-orthonormalise a matrix that is a rotation up to rounding (polar decomposition by SVD).
pub fn orthonormalize(m: &Matrix3<f64>) -> Rotation3<f64> {
    let svd = m.svd(true, true);
    let (u, vt) = (svd.u.unwrap_or_default(), svd.v_t.unwrap_or_default());
    let mut r = u * vt;
    if r.determinant() < 0.0 {
        let mut u2 = u;
        u2.column_mut(2).neg_mut();
        r = u2 * vt;
    }
    Rotation3::from_matrix_unchecked(r)
}
