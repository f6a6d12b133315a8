//! Position actuation (paper Sec. V): for robots that take joint positions only, map the
//! controller's torque to the joint position the arm would reach in one control period under
//! that torque, from the measured position (and a velocity, see [`PositionActuated`]), through the
//! forward dynamics model: M(q) q̈ = τ − c(q, q̇) (gravity is the robot's own business),
//! integrated over the period by semi-implicit Euler substeps.

use crate::dynamics::forward_dynamics;
use crate::robot::{Fault, PositionRobot, Robot, RobotState};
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

    /// The model's joint velocity (rad/s) at the end of the last [`Self::position_command`].
    pub fn model_velocity(&self) -> &[f64] {
        &self.qd
    }
}

/// A torque controller on a position-commanded robot (paper Sec. V): each commanded torque
/// becomes the joint position the model reaches in one period ([`PositionActuation`]) from the
/// measured joint position and, by default, the velocity the previous command implied (the
/// model's). To the run loop it is a torque-controlled [`Robot`]. Allocation-free per tick.
///
/// Why the model's velocity: a real position servo lags its command, so the finite difference of
/// the measured positions lags too, and extrapolating with it feeds the lag back as positive
/// velocity feedback: the loop diverges (the tests show it on a servo-driven simulated arm).
/// With an ideal position source both velocities are the same.
#[derive(Debug)]
pub struct PositionActuated<R> {
    robot: R,
    map: PositionActuation,
    q: Vec<f64>,
    q_prev: Vec<f64>,
    qd: Vec<f64>,
    q_cmd: Vec<f64>,
    started: bool,
    finite_difference: bool,
    /// The measured external joint torque, added to the model's (admittance), when set.
    tau_ext: Option<Vec<f64>>,
    tau: Vec<f64>,
}

impl<R: PositionRobot> PositionActuated<R> {
    /// Drive `robot` through `map` (built for the robot's model and period).
    pub fn new(robot: R, map: PositionActuation) -> Self {
        let n = robot.dof();
        Self {
            robot,
            map,
            q: vec![0.0; n],
            q_prev: vec![0.0; n],
            qd: vec![0.0; n],
            q_cmd: vec![0.0; n],
            started: false,
            finite_difference: false,
            tau_ext: None,
            tau: vec![0.0; n],
        }
    }

    /// Add the robot's measured external joint torque (`RobotState::tau_external`) to the
    /// controller's in the model: M q̈ = τ + τ_ext − c. The model then feels contact as the arm
    /// does, so a stiff position-controlled arm yields to the environment with the impedance's
    /// compliance instead of pushing the virtual trajectory through it (admittance).
    pub fn with_external_torque(mut self) -> Self {
        self.tau_ext = Some(vec![0.0; self.q.len()]);
        self
    }

    /// Extrapolate from the finite difference of the measured positions instead of the model's
    /// velocity (for comparison: it diverges on a lagging servo).
    pub fn with_finite_difference_velocity(mut self) -> Self {
        self.finite_difference = true;
        self
    }

    /// The robot driven.
    pub fn inner(&self) -> &R {
        &self.robot
    }

    /// The robot driven, mutably.
    pub fn inner_mut(&mut self) -> &mut R {
        &mut self.robot
    }

    /// The robot, giving up the mapping.
    pub fn into_inner(self) -> R {
        self.robot
    }
}

impl<R: PositionRobot> Robot for PositionActuated<R> {
    fn dof(&self) -> usize {
        self.robot.dof()
    }
    fn period_s(&self) -> f64 {
        self.robot.period_s()
    }
    fn read(&mut self, state: &mut RobotState) -> std::result::Result<(), Fault> {
        self.robot.read(state)?;
        let dt = self.period_s();
        for i in 0..state.q.len() {
            self.qd[i] = match (self.started, self.finite_difference) {
                (false, _) => 0.0,
                (true, true) => (state.q[i] - self.q_prev[i]) / dt,
                (true, false) => self.map.model_velocity()[i],
            };
        }
        self.q_prev.copy_from_slice(&state.q);
        self.q.copy_from_slice(&state.q);
        if let Some(t) = self.tau_ext.as_mut() {
            t.copy_from_slice(&state.tau_external);
        }
        self.started = true;
        Ok(())
    }
    fn command(&mut self, tau: &[f64]) -> std::result::Result<(), Fault> {
        let tau = match &self.tau_ext {
            Some(ext) => {
                for i in 0..tau.len() {
                    self.tau[i] = tau[i] + ext[i];
                }
                &self.tau[..]
            }
            None => tau,
        };
        self.map
            .position_command(&self.q, &self.qd, tau, &mut self.q_cmd);
        self.robot.command_position(&self.q_cmd)
    }
    fn signal_quantities(&self) -> &[crate::quantity::Quantity] {
        self.robot.signal_quantities()
    }
    fn signals(&self) -> &[f64] {
        self.robot.signals()
    }
}
