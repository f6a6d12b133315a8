//! Position actuation (paper Sec. V): for robots that take joint positions only, map the
//! controller's torque to the joint position the arm would reach in one control period under
//! that torque, from the measured state, through the forward dynamics model:
//! M(q) q̈ = τ − c(q, q̇) (gravity is the robot's own business), integrated over the period by
//! semi-implicit Euler substeps.

use crate::dynamics::forward_dynamics;
use crate::{Data, Model, Result};

/// Torque → next joint position through the model.
#[derive(Debug)]
pub struct PositionActuation {
    model: Model,
    data: Data,
    period_s: f64,
    substeps: usize,
    q: Vec<f64>,
    qd: Vec<f64>,
}

impl PositionActuation {
    /// For `model` (its gravity is ignored) at the control period, with `substeps` Euler steps.
    pub fn new(model: &Model, period_s: f64, substeps: usize) -> Result<Self> {
        crate::primitives::check_positive("position actuation period_s", period_s)?;
        let mut model = model.clone();
        model.gravity = nalgebra::Vector3::zeros();
        let n = model.dof();
        Ok(Self {
            data: Data::new(&model),
            model,
            period_s,
            substeps: substeps.max(1),
            q: vec![0.0; n],
            qd: vec![0.0; n],
        })
    }

    /// The joint position (rad) one period ahead of (q, q̇) under τ, into `out`. Allocation-free.
    pub fn position_command(&mut self, q: &[f64], qd: &[f64], tau: &[f64], out: &mut [f64]) {
        self.q.copy_from_slice(q);
        self.qd.copy_from_slice(qd);
        let h = self.period_s / self.substeps as f64;
        for _ in 0..self.substeps {
            forward_dynamics(&self.model, &mut self.data, &self.q, &self.qd, tau);
            for i in 0..self.q.len() {
                self.qd[i] += h * self.data.ddq[i];
                self.q[i] += h * self.qd[i];
            }
        }
        out.copy_from_slice(&self.q);
    }
}
