//! Gains from a damping ratio: B for stiffness K, inertia Λ and ratio ζ, by the double
//! diagonalisation of Albu-Schäffer, Ott, Frese and Hirzinger ("Cartesian impedance control
//! of redundant robots: recent results with the DLR-light-weight-arms", ICRA 2003): with
//! Λ = L Lᵀ and L⁻¹ K L⁻ᵀ = U diag(ω²) Uᵀ, every mode of Λ ẍ + B ẋ + K x = 0 gets ratio ζ:
//! B = L U diag(2 ζ ωᵢ) Uᵀ Lᵀ. For diagonal Λ and K this is 2 ζ √(kᵢ λᵢ) per axis.

use nalgebra::{DMatrix, Matrix3};

use crate::dynamics::mass_matrix;
use crate::kinematics::{forward_kinematics, frame_jacobian};
use crate::{Data, Error, FrameId, Jacobian, Model, Result};

/// The largest damping ratio accepted.
pub const MAX_DAMPING_RATIO: f64 = 10.0;

/// The damping that gives every mode of (Λ, K) the ratio ζ (both symmetric, Λ positive
/// definite, K positive semi-definite; a direction without stiffness gets no damping).
pub fn damping_for_ratio(
    k: &DMatrix<f64>,
    inertia: &DMatrix<f64>,
    zeta: f64,
) -> Result<DMatrix<f64>> {
    if !(zeta.is_finite() && (0.0..=MAX_DAMPING_RATIO).contains(&zeta)) {
        return Err(Error::InvalidValue {
            what: "damping_ratio".into(),
            message: format!("{zeta} must be a number from 0 to {MAX_DAMPING_RATIO}"),
        });
    }
    let l = inertia
        .clone()
        .cholesky()
        .ok_or_else(|| Error::InvalidValue {
            what: "inertia for damping_ratio".into(),
            message: "is not positive definite".into(),
        })?
        .l();
    let linv = l.clone().try_inverse().ok_or_else(|| Error::InvalidValue {
        what: "inertia for damping_ratio".into(),
        message: "is singular".into(),
    })?;
    let c = &linv * k * linv.transpose();
    let c = (&c + c.transpose()) * 0.5;
    let eig = c.symmetric_eigen();
    let w = eig.eigenvalues.map(|x| 2.0 * zeta * x.max(0.0).sqrt());
    let u = &eig.eigenvectors;
    let b = &l * u * DMatrix::from_diagonal(&w) * u.transpose() * l.transpose();
    Ok((&b + b.transpose()) * 0.5)
}

/// What part of a frame's motion an inertia is for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Motion {
    /// The origin's translation (J_p).
    Linear,
    /// The rotation (J_r).
    Angular,
}

/// The largest condition number of J M⁻¹ Jᵀ for which [`task_inertia`] answers.
pub const MAX_TASK_INERTIA_CONDITION: f64 = 1e8;

/// The task-space inertia of `frame` at q for its linear or angular motion: the block of the
/// 6×6 Λ = (J M⁻¹ Jᵀ)⁻¹ (kg, or kg·m² for rotation), from the model's M(q) (armature included)
/// and the frame's Jacobian J, i.e. the inertia the frame shows along those directions while its
/// other motion is held (as the orientation element beside a position element holds it).
/// Refused near a singularity (condition of J M⁻¹ Jᵀ above [`MAX_TASK_INERTIA_CONDITION`]).
pub fn task_inertia(
    model: &Model,
    q: &[f64],
    frame: FrameId,
    motion: Motion,
) -> Result<Matrix3<f64>> {
    let n = model.dof();
    let mut data = Data::new(model);
    forward_kinematics(model, &mut data, q);
    mass_matrix(model, &mut data, q);
    let mut jac = Jacobian::zeros(n);
    frame_jacobian(model, &data, frame, &mut jac);
    let j = DMatrix::from_fn(6, n, |r, c| jac[(r, c)]);
    let minv = data
        .mass_matrix
        .clone()
        .cholesky()
        .ok_or_else(|| Error::InvalidValue {
            what: "mass matrix".into(),
            message: "is not positive definite".into(),
        })?
        .inverse();
    let a = &j * minv * j.transpose();
    let eig = a.clone().symmetric_eigenvalues();
    let (lo, hi) = (eig.min(), eig.max());
    if !(lo > 0.0 && hi / lo <= MAX_TASK_INERTIA_CONDITION) {
        return Err(Error::InvalidValue {
            what: "task-space inertia".into(),
            message: format!(
                "the frame is at or near a singularity (J M⁻¹ Jᵀ has condition {:.1e})",
                hi / lo.max(1e-300)
            ),
        });
    }
    let inv = a.try_inverse().ok_or_else(|| Error::InvalidValue {
        what: "task-space inertia".into(),
        message: "J M⁻¹ Jᵀ is singular".into(),
    })?;
    let row = if motion == Motion::Linear { 0 } else { 3 };
    let block = Matrix3::from_fn(|r, c| inv[(row + r, row + c)]);
    Ok((block + block.transpose()) * 0.5)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn diagonal_case_is_two_zeta_root_k_m() {
        let k = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![100.0, 400.0]));
        let m = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![2.0, 0.5]));
        let b = damping_for_ratio(&k, &m, 0.7).unwrap();
        assert!((b[(0, 0)] - 1.4 * (200.0f64).sqrt()).abs() < 1e-9);
        assert!((b[(1, 1)] - 1.4 * (200.0f64).sqrt()).abs() < 1e-9);
        assert!(b[(0, 1)].abs() < 1e-9);
    }

    #[test]
    fn every_mode_of_a_coupled_system_gets_the_ratio() {
        let m = DMatrix::from_row_slice(2, 2, &[3.0, 1.2, 1.2, 1.0]);
        let k = DMatrix::from_row_slice(2, 2, &[500.0, -80.0, -80.0, 200.0]);
        let zeta = 0.4;
        let b = damping_for_ratio(&k, &m, zeta).unwrap();
        // the quadratic eigenvalues of m s² + b s + k: each pair has ζ = −Re s / |s|
        let minv = m.clone().try_inverse().unwrap();
        let mut a = DMatrix::zeros(4, 4);
        a.view_mut((0, 2), (2, 2)).fill_with_identity();
        a.view_mut((2, 0), (2, 2)).copy_from(&(-&minv * &k));
        a.view_mut((2, 2), (2, 2)).copy_from(&(-&minv * &b));
        for s in a.complex_eigenvalues().iter() {
            assert!((-s.re / s.norm() - zeta).abs() < 1e-9, "{s}");
        }
    }

    #[test]
    fn bad_ratios_are_refused() {
        let one = DMatrix::identity(1, 1);
        for z in [f64::NAN, -0.1, 11.0, f64::INFINITY] {
            assert!(damping_for_ratio(&one, &one, z).is_err());
        }
        assert!(damping_for_ratio(&one, &DMatrix::zeros(1, 1), 1.0).is_err());
    }

    #[test]
    fn zeta_one_steps_without_overshoot_on_the_arms_task_inertia() {
        let model = Model::iiwa14();
        let q = [0.0, 0.7, 0.0, -1.5, 0.0, 0.94, 0.0];
        let lambda = task_inertia(
            &model,
            &q,
            model.frame_id("flange").unwrap(),
            Motion::Linear,
        )
        .unwrap();
        let m = DMatrix::from_fn(3, 3, |i, j| lambda[(i, j)]);
        let k = DMatrix::identity(3, 3) * 400.0;
        let overshoot = |zeta: f64| {
            let b = damping_for_ratio(&k, &m, zeta).unwrap();
            let minv = m.clone().try_inverse().unwrap();
            let x0 = nalgebra::DVector::from_vec(vec![0.05, 0.02, -0.03]);
            let (mut x, mut v) = (x0.clone(), nalgebra::DVector::zeros(3));
            let mut worst = 0.0f64;
            for _ in 0..200_000 {
                // semi-implicit Euler at 10 µs: the continuous response to a step of −x0
                let a = -&minv * (&k * &x + &b * &v);
                v += a * 1e-5;
                x += &v * 1e-5;
                worst = worst.max(-x.dot(&x0) / x0.norm());
            }
            worst
        };
        assert!(
            overshoot(1.0) < 1e-6,
            "ζ = 1 overshoots by {} m",
            overshoot(1.0)
        );
        assert!(
            overshoot(0.3) > 5e-3,
            "ζ = 0.3 should overshoot: {}",
            overshoot(0.3)
        );
    }
}
