//! The position-actuated mode (paper Sec. V) on a position-controlled simulated robot.

use eda::control::PositionActuation;
use eda::robot::{Fault, Robot, RobotState};

use crate::SimRobot;

/// A torque controller on a position-controlled robot: each commanded torque becomes the joint
/// position the model reaches in one period from the measured state ([`PositionActuation`]),
/// sent to the simulated robot in position mode ([`SimRobot::command_position`]).
#[derive(Debug)]
pub struct PositionActuated {
    sim: SimRobot,
    map: PositionActuation,
    q: Vec<f64>,
    q_prev: Vec<f64>,
    qd: Vec<f64>,
    q_cmd: Vec<f64>,
    started: bool,
}

impl PositionActuated {
    /// Drive `sim` in position mode through `map`.
    pub fn new(sim: SimRobot, map: PositionActuation) -> Self {
        let n = sim.dof();
        Self {
            sim,
            map,
            q: vec![0.0; n],
            q_prev: vec![0.0; n],
            qd: vec![0.0; n],
            q_cmd: vec![0.0; n],
            started: false,
        }
    }

    /// The simulator.
    pub fn sim(&self) -> &SimRobot {
        &self.sim
    }
}

impl Robot for PositionActuated {
    fn dof(&self) -> usize {
        self.sim.dof()
    }
    fn period_s(&self) -> f64 {
        self.sim.period_s()
    }
    fn read(&mut self, state: &mut RobotState) -> Result<(), Fault> {
        self.sim.read(state)?;
        // the mapping's q̇: the same finite difference the controller uses
        let dt = self.period_s();
        for i in 0..state.q.len() {
            self.qd[i] = if self.started {
                (state.q[i] - self.q_prev[i]) / dt
            } else {
                0.0
            };
        }
        self.q_prev.copy_from_slice(&state.q);
        self.q.copy_from_slice(&state.q);
        self.started = true;
        Ok(())
    }
    fn command(&mut self, tau: &[f64]) -> Result<(), Fault> {
        self.map
            .position_command(&self.q, &self.qd, tau, &mut self.q_cmd);
        self.sim.command_position(&self.q_cmd)
    }
    fn signal_names(&self) -> Vec<String> {
        self.sim.signal_names()
    }
    fn signals(&self) -> &[f64] {
        self.sim.signals()
    }
}
