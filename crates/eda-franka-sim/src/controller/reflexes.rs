//! The simulated Franka controller's reflexes: a command or a state past a joint's limits,
//! named with FCI's error names, and the stop they cause.

use super::*;

impl Controller<'_> {
    /// The reflex a command triggers, named with its joint: a torque beyond the joint's
    /// limit, or changing faster than FCI allows.
    pub(super) fn broken_command(&self, wanted: &[f64; N]) -> Option<(&'static str, String)> {
        let joints = self.sim.model().joints();
        (0..N).find_map(|i| {
            let (t, e) = (wanted[i], joints[i].effort_limit);
            let rate = (t - self.tau[i]) / DT;
            if !t.is_finite() {
                Some((
                    "tau_J_range_violation",
                    format!("joint {} commanded a non-finite torque", i + 1),
                ))
            } else if t.abs() > e {
                Some((
                    "tau_J_range_violation",
                    format!(
                        "joint {} commanded {t:.2} N·m beyond its torque limit {e} N·m",
                        i + 1
                    ),
                ))
            } else if rate.abs() > MAX_TORQUE_RATE_NM_S + 1e-6 {
                Some((
                    "controller_torque_discontinuity",
                    format!(
                        "joint {} torque changed at {rate:.0} N·m/s, beyond {MAX_TORQUE_RATE_NM_S} N·m/s",
                        i + 1
                    ),
                ))
            } else {
                None
            }
        })
    }

    /// The reflex the arm's state triggers after a step, named with its joint.
    pub(super) fn broken_state(&self) -> Option<(&'static str, String)> {
        (0..N).find_map(|i| {
            let external = self.state.tau_external[i];
            if let Some((limit, why)) = broken_joint_limit(&self.sim, i) {
                let name = match limit {
                    StateLimit::Position => "joint_position_limits_violation",
                    StateLimit::Velocity => "joint_velocity_violation",
                };
                Some((name, why))
            } else if external.abs() > self.collision_nm[i] {
                Some((
                    "joint_reflex",
                    format!(
                        "joint {} external torque {external:.2} N·m beyond its collision threshold {} N·m",
                        i + 1,
                        self.collision_nm[i]
                    ),
                ))
            } else {
                None
            }
        })
    }

    /// Stop the motion with reflex `name` (one of FCI's error names): the arm brakes (an
    /// ideal brake: at rest where it is), the motion is aborted, the errors stay set until an
    /// error recovery.
    pub(super) fn reflex(&mut self, name: &'static str, why: String) {
        if let Some(k) = ERROR_NAMES.iter().position(|n| *n == name) {
            self.errors[k] = true;
            self.reflex_reason[k] = true;
        }
        if let Mode::Move(motion) = self.mode {
            let _ = self.respond(
                Command::Move.to_u32(),
                motion,
                &[MoveStatus::ReflexAborted.to_u8()],
            );
        }
        self.mode = Mode::Reflex;
        self.tau = [0.0; N];
        self.hold();
        self.report.reflexes.push(format!("{name}: {why}"));
    }
}
