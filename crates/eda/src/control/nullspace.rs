//! A posture impedance in the null space of a frame's task, for a redundant arm:
//!
//! τ = Nᵀ(q) [K_n (q_n − q) − B_n q̇],  Nᵀ = I − Jᵀ Λ J M⁻¹,  Λ = (J M⁻¹ Jᵀ)⁻¹,
//!
//! with J the frame's 6×n Jacobian and M(q) the inertia (armature included): the dynamically
//! consistent projector of Khatib (1987), so the posture torque produces no acceleration of the
//! frame (its pose task is left alone) and acts only on the arm's self-motion (the iiwa's
//! elbow). Computed every tick without allocating: M by the composite rigid-body algorithm, a
//! Cholesky factor in place, six solves for M⁻¹ Jᵀ, a 6×6 inverse on the stack. Near a
//! singularity of J the 6×6 is regularised (ε = 1e-9 of its trace).

use nalgebra::{DMatrix, DVector, Matrix6, Vector6};

use crate::dynamics::mass_matrix;
use crate::kinematics::frame_jacobian;
use crate::{Data, FrameId, Jacobian, Model};

/// The posture element: frame, gains, posture and its buffers.
#[derive(Debug)]
pub struct NullSpacePosture {
    pub(crate) frame: FrameId,
    pub(crate) k: DMatrix<f64>,
    pub(crate) b: DMatrix<f64>,
    posture: DVector<f64>,
    m: DMatrix<f64>,
    x: DMatrix<f64>,
    y: DVector<f64>,
    jacobian: Jacobian,
}

impl NullSpacePosture {
    /// For `model`'s n joints (at most [`MAX_DOF`]): K_n, B_n (n×n, checked by the
    /// controller) and the posture q_n.
    pub(crate) fn new(
        model: &Model,
        frame: FrameId,
        k: DMatrix<f64>,
        b: DMatrix<f64>,
        posture: DVector<f64>,
    ) -> crate::Result<Self> {
        let n = model.dof();
        if n > MAX_DOF || posture.len() != n {
            return Err(crate::Error::DimensionMismatch {
                what: format!("null-space posture (at most {MAX_DOF} joints)"),
                got: posture.len(),
                expected: n,
            });
        }
        if posture.iter().any(|x| !x.is_finite()) {
            return Err(crate::Error::InvalidValue {
                what: "null-space posture".into(),
                message: "has NaN or infinite entries".into(),
            });
        }
        Ok(Self {
            frame,
            k,
            b,
            posture,
            m: DMatrix::zeros(n, n),
            x: DMatrix::zeros(n, 6),
            y: DVector::zeros(n),
            jacobian: Jacobian::zeros(n),
        })
    }

    /// The posture q_n (rad).
    pub fn posture(&self) -> &DVector<f64> {
        &self.posture
    }

    /// Add the projected posture torque at q, q̇ to `tau` (runs the model's kinematics and
    /// CRBA on `data`; allocation-free).
    pub(crate) fn add_torque(
        &mut self,
        model: &Model,
        data: &mut Data,
        q: &[f64],
        qd: &[f64],
        tau: &mut [f64],
    ) {
        let n = q.len();
        for i in 0..n {
            let mut s = 0.0;
            for j in 0..n {
                s += self.k[(i, j)] * (self.posture[j] - q[j]) - self.b[(i, j)] * qd[j];
            }
            self.y[i] = s;
        }
        if self.project(model, data, q) {
            for (t, y) in tau.iter_mut().zip(self.y.iter()) {
                *t += y;
            }
        }
    }

    /// Replace `self.y` by Nᵀ(q) y; false (y untouched) when M is not positive definite.
    fn project(&mut self, model: &Model, data: &mut Data, q: &[f64]) -> bool {
        let n = q.len();
        mass_matrix(model, data, q);
        frame_jacobian(model, data, self.frame, &mut self.jacobian);
        let mut m = std::mem::replace(&mut self.m, DMatrix::zeros(0, 0));
        m.copy_from(&data.mass_matrix);
        let Some(chol) = m.cholesky() else {
            self.m = DMatrix::zeros(n, n);
            return false;
        };
        // X = M⁻¹ Jᵀ (n×6), z = M⁻¹ y
        for r in 0..n {
            for c in 0..6 {
                self.x[(r, c)] = self.jacobian[(c, r)];
            }
        }
        chol.solve_mut(&mut self.x);
        let mut original = [0.0; MAX_DOF];
        original[..n].copy_from_slice(self.y.as_slice());
        chol.solve_mut(&mut self.y); // y ← M⁻¹ y
        self.m = chol.unpack();
        // Λ⁻¹ = J X
        let mut a = Matrix6::zeros();
        for r in 0..6 {
            for c in 0..6 {
                let mut s = 0.0;
                for k in 0..n {
                    s += self.jacobian[(r, k)] * self.x[(k, c)];
                }
                a[(r, c)] = s;
            }
        }
        let eps = 1e-9 * a.trace().max(1e-300);
        a += Matrix6::identity() * eps;
        let Some(lambda) = a.try_inverse() else {
            self.y.as_mut_slice().copy_from_slice(&original[..n]);
            return false;
        };
        // w = Λ J M⁻¹ y; Nᵀ y = y − Jᵀ w
        let mut jz = Vector6::zeros();
        for r in 0..6 {
            let mut s = 0.0;
            for k in 0..n {
                s += self.jacobian[(r, k)] * self.y[k];
            }
            jz[r] = s;
        }
        let w = lambda * jz;
        for i in 0..n {
            let mut s = 0.0;
            for r in 0..6 {
                s += self.jacobian[(r, i)] * w[r];
            }
            self.y[i] = original[i] - s;
        }
        true
    }

    /// Nᵀ(q) applied to every column of `v` (n×n), for the stability check (allocates).
    pub(crate) fn project_columns(
        &mut self,
        model: &Model,
        q: &[f64],
        v: &DMatrix<f64>,
    ) -> DMatrix<f64> {
        let mut data = Data::new(model);
        let mut out = v.clone();
        for c in 0..v.ncols() {
            self.y.copy_from(&v.column(c));
            if self.project(model, &mut data, q) {
                out.set_column(c, &self.y);
            }
        }
        out
    }
}

/// The most joints the null-space element projects for (a stack buffer's size).
pub const MAX_DOF: usize = 32;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_projected_torque_does_not_accelerate_the_frame() {
        let model = Model::iiwa14();
        let q = [0.3, 0.7, -0.2, -1.5, 0.4, 0.94, 0.1];
        let frame = model.frame_id("flange").unwrap();
        let posture = DVector::from_column_slice(&[0.0, 0.5, 0.0, -1.2, 0.0, 1.0, 0.0]);
        let mut ns = NullSpacePosture::new(
            &model,
            frame,
            DMatrix::identity(7, 7) * 20.0,
            DMatrix::identity(7, 7) * 2.0,
            posture,
        )
        .unwrap();
        let mut data = Data::new(&model);
        let mut tau = [0.0; 7];
        ns.add_torque(
            &model,
            &mut data,
            &q,
            &[0.1, -0.2, 0.3, 0.0, 0.1, 0.0, -0.1],
            &mut tau,
        );
        // J M⁻¹ τ = 0: the frame's acceleration from τ (at rest, no bias) is zero
        mass_matrix(&model, &mut data, &q);
        let mut jac = Jacobian::zeros(7);
        frame_jacobian(&model, &data, frame, &mut jac);
        let minv = data.mass_matrix.clone().try_inverse().unwrap();
        let a =
            DMatrix::from_fn(6, 7, |r, c| jac[(r, c)]) * minv * DVector::from_column_slice(&tau);
        let t = DVector::from_column_slice(&tau).norm();
        assert!(t > 1.0, "{t}");
        assert!(a.norm() < 1e-7 * t, "{a}");
    }
}
