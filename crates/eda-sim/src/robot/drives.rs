//! The drives: their friction (viscous, Coulomb at a level that may depend on the joint's
//! angle, Stribeck) and torque offset; what they do with commands: a position servo's
//! interpolation, a torque command's pure delay, their history and period, and the torque
//! they apply.

use eda::dynamics::gravity_torques;
use eda::robot::Fault;

use super::SimRobot;

/// The drives: friction per joint, the applied torque lagging the command, the commands of
/// the last periods for a torque delay, and a position servo's previous command.
#[derive(Debug)]
pub(super) struct Drives {
    /// Viscous and Coulomb friction per joint (N·m·s/rad, N·m).
    pub(super) viscous: Vec<f64>,
    pub(super) coulomb: Vec<f64>,
    /// Stribeck friction per joint (N·m), when the task gives it.
    pub(super) stribeck: Option<Vec<f64>>,
    /// The Coulomb level's cosine and sine terms in the joint's angle per joint (N·m), when
    /// the task gives them.
    pub(super) coulomb_position: Option<Vec<[f64; 2]>>,
    /// The torque loop's constant offset per joint (N·m), when the task gives it.
    pub(super) offset: Option<Vec<f64>>,
    /// The last command, clamped when the drives clamp (N·m).
    pub(super) tau_command: Vec<f64>,
    /// The torque the drives apply, lagging the command (`torque_lag_s`).
    pub(super) tau_applied: Vec<f64>,
    /// The commands of the last periods, a ring of `delay_slots` × n (`torque_delay_s`), and
    /// how many commands have been given.
    pub(super) delay_ring: Vec<f64>,
    pub(super) delay_slots: usize,
    pub(super) commands: u64,
    /// The delayed command over the current substep.
    pub(super) tau_delayed: Vec<f64>,
    /// The previous position command (the servo interpolates from it), once one was given.
    pub(super) q_cmd_prev: Option<Vec<f64>>,
}

impl Drives {
    /// `start` less joint `i`'s friction at angle `q` and velocity `w` (viscous, Coulomb
    /// regularised over `eps` at its level for `q`, Stribeck over `v_s`), plus its torque
    /// offset: what the drives deliver.
    pub(super) fn less_friction(
        &self,
        i: usize,
        start: f64,
        q: f64,
        w: f64,
        eps: f64,
        v_s: f64,
    ) -> f64 {
        let sign = w / (w * w + eps * eps).sqrt();
        let level = match &self.coulomb_position {
            Some(ab) => {
                let (s, c) = q.sin_cos();
                (self.coulomb[i] + ab[i][0] * c + ab[i][1] * s).max(0.0)
            }
            None => self.coulomb[i],
        };
        let mut t = start - self.viscous[i] * w - level * sign;
        if let Some(st) = &self.stribeck {
            let v = w / v_s;
            t -= st[i] * (-v * v).exp() * sign;
        }
        if let Some(o) = &self.offset {
            t += o[i];
        }
        t
    }
}

impl SimRobot {
    /// Forget the drives' history: the last command, the lagging torque, the delayed commands
    /// and the servo's previous position command (a simulation started anew).
    pub fn reset_drives(&mut self) {
        let d = &mut self.drives;
        d.tau_command.fill(0.0);
        d.tau_applied.fill(0.0);
        d.delay_ring.fill(0.0);
        d.tau_delayed.fill(0.0);
        d.commands = 0;
        d.q_cmd_prev = None;
    }

    /// Change the control period (a robot controller's own send period, say), keeping the
    /// physics step no longer than it was: the substeps grow with the period.
    pub fn set_period(&mut self, period_s: f64) -> eda::Result<()> {
        crate::scene::check_value("sim", "period_s", period_s, false)?;
        let step = self.config.period_s / self.config.substeps as f64;
        let substeps = (period_s / step * (1.0 - 1e-9)).ceil().max(1.0);
        if substeps > 1000.0 {
            return Err(eda::Error::InvalidValue {
                what: "sim".into(),
                message: format!(
                    "a period of {period_s} s at {step} s physics steps needs {substeps} substeps, more than 1000"
                ),
            });
        }
        self.config.period_s = period_s;
        self.config.spec.substeps = substeps as usize;
        // the ticks of the new period count from now
        self.time_base_s = self.time_s;
        self.ticks = 0;
        if self.drives.delay_slots > 0 {
            // the delay in the new periods (the commands given so far are forgotten)
            self.drives.delay_slots = delay_slots(self.config.torque_delay_s, period_s);
            self.drives.delay_ring = vec![0.0; self.drives.delay_slots * self.q.len()];
            self.drives.commands = 0;
        }
        Ok(())
    }

    /// The joint torques the drives apply now (N·m): the last command (clamped to the effort
    /// limits when the drives clamp; after the torque loop's delay and lag, when it has them)
    /// plus the built-in gravity compensation at the current q — what ideal joint torque
    /// sensors at the drives measure.
    pub fn drive_torque(&mut self, out: &mut [f64]) {
        out.copy_from_slice(&self.drives.tau_applied);
        if self.config.gravity_compensation {
            // at the encoders' q, as the compensation acts (the rotors' on elastic joints)
            let q = self.elastic.as_ref().map_or(&self.q, |e| &e.theta);
            gravity_torques(&self.compensation, &mut self.compensation_data, q);
            for (t, g) in out.iter_mut().zip(self.compensation_data.gravity.iter()) {
                *t += g;
            }
        }
    }
}

impl eda::robot::PositionRobot for SimRobot {
    /// Position mode, an ideal position-controlled robot: one control period later the arm is
    /// at `q_cmd` (rad), moving at the slope (q_cmd − q)/Δt. Contact, friction and the canvas
    /// are not simulated in this mode.
    fn command_position(&mut self, q_cmd: &[f64]) -> Result<(), Fault> {
        if let Some(i) = q_cmd.iter().position(|x| !x.is_finite()) {
            return Err(Fault::NonFinite { joint: i });
        }
        let dt = self.config.period_s;
        let Some(servo) = self.config.position_servo else {
            for i in 0..self.q.len() {
                self.qd[i] = (q_cmd[i] - self.q[i]) / dt;
                self.q[i] = q_cmd[i];
            }
            self.time_s += dt;
            return Ok(());
        };
        // the drives interpolate from the previous command to this one over the period
        let mut from = self
            .drives
            .q_cmd_prev
            .take()
            .unwrap_or_else(|| self.q.clone());
        let (k, d) = (servo.stiffness_nm_per_rad, servo.damping_nms_per_rad);
        let steps = self.config.substeps;
        let h = dt / steps as f64;
        for step in 1..=steps {
            let s = step as f64 / steps as f64;
            for i in 0..self.q.len() {
                let q_ref = from[i] + s * (q_cmd[i] - from[i]);
                let qd_ref = (q_cmd[i] - from[i]) / dt;
                let t = k * (q_ref - self.q[i]) + d * (qd_ref - self.qd[i]);
                self.drives.tau_command[i] = self.limit(i, t);
            }
            // the servo runs in the drives: no command delay
            self.drives
                .tau_delayed
                .copy_from_slice(&self.drives.tau_command);
            self.substep(h);
        }
        from.copy_from_slice(q_cmd);
        self.drives.q_cmd_prev = Some(from);
        self.finish_period()
    }
}

/// The commands a torque delay reaches back to, in periods: whole periods, one more for the
/// substep's span and one for the period being filled (0: no delay, no ring).
pub(super) fn delay_slots(delay_s: f64, period_s: f64) -> usize {
    if delay_s > 0.0 {
        (delay_s / period_s).ceil() as usize + 2
    } else {
        0
    }
}

impl SimRobot {
    /// The mean over substep `s` of `steps` of the command given `torque_delay_s` earlier
    /// into `tau_delayed`: in periods from this period's start, the substep spans
    /// [s/steps − D/P, (s + 1)/steps − D/P], over at most two commands (zero before the
    /// first).
    pub(super) fn delayed_command(&mut self, s: usize, steps: usize) {
        let n = self.q.len();
        let lag = self.config.torque_delay_s / self.config.period_s;
        let from = self.drives.commands as f64 + s as f64 / steps as f64 - lag;
        let width = 1.0 / steps as f64;
        let j = from.floor();
        // the share of the substep under command j; the rest is under j + 1
        let first = ((j + 1.0 - from) / width).min(1.0);
        let command = |k: f64, i: usize| -> f64 {
            if k < 0.0 || k > self.drives.commands as f64 {
                return 0.0;
            }
            let slot = (k as u64 % self.drives.delay_slots as u64) as usize;
            self.drives.delay_ring[slot * n + i]
        };
        for i in 0..n {
            let mut t = first * command(j, i);
            if first < 1.0 {
                t += (1.0 - first) * command(j + 1.0, i);
            }
            self.drives.tau_delayed[i] = t;
        }
    }
}
