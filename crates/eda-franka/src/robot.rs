//! `FrankaRobot`: one FCI torque-control motion behind eda's [`Robot`] trait.

use eda::model::Model;
use eda::robot::{Fault, Robot, RobotState};
use franka::{ActiveTorqueControl, ControlException, FrankaError, Torques};

/// The joints of every Franka arm.
pub const JOINTS: usize = 7;

/// FCI's control period (s): the robot sends a state every millisecond.
pub const PERIOD_S: f64 = 1e-3;

/// What the client saw of one FCI motion.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MotionReport {
    /// Robot states read.
    pub states: u64,
    /// Torque commands written.
    pub commands: u64,
    /// Robot states the client never saw: the gaps in the robot's millisecond clock between
    /// two reads (a late read skips the states that came meanwhile).
    pub lost_states: u64,
    /// The lowest `control_command_success_rate` the robot reported after the first command
    /// (the share of the last 100 commands that reached it in time), 1 when none was read.
    pub min_success_rate: f64,
    /// Commands whose torque the rate limiter changed (FCI's 1000 N·m/s per joint).
    pub rate_limited: u64,
    /// How the motion ended, in FCI's words when the robot ended it.
    pub ended: Option<String>,
}

/// A joint's limits as the task's model gives them, to name the joint of a reflex.
#[derive(Clone, Copy, Debug)]
struct JointLimits {
    lower: f64,
    upper: f64,
    velocity: f64,
    effort: f64,
}

/// A Franka arm in torque control over FCI (franka-rs's [`ActiveTorqueControl`]).
///
/// `read` blocks until the robot's next state (the robot sends every millisecond; a second
/// without one is a communication fault, franka-rs's UDP timeout). `command` sends the torque,
/// without gravity (the robot compensates gravity itself, FCI's convention and eda's), after
/// FCI's rate limiter (`franka::limit_rate_torques`, 1000 N·m/s per joint, as libfranka's
/// control loops apply it by default). Any error of the motion is a [`Fault`], its FCI message
/// kept in [`MotionReport::ended`]: a reflex names its cause (`joint_velocity_violation`,
/// `communication_constraints_violation`, …), and eda's fault names the joint, found from the
/// last state against the model's limits (FCI's reflex names no joint; the value is the one
/// the client last read, a millisecond before the robot's). After a fault nothing more is
/// sent.
///
/// Per tick franka-rs takes an uncontended mutex of its own (its state of the motion) and
/// returns a `Result`; it allocates only on the error path (the exception's log).
pub struct FrankaRobot<'r> {
    control: Option<ActiveTorqueControl<'r>>,
    limits: [JointLimits; JOINTS],
    /// The last state read (q, q̇, commanded torque), for the faults' joint and value.
    q: [f64; JOINTS],
    qd: [f64; JOINTS],
    tau_d: [f64; JOINTS],
    /// The last torque sent (N·m): the rate limiter's reference.
    last_tau: [f64; JOINTS],
    time_s: f64,
    started: bool,
    fault: Option<Fault>,
    report: MotionReport,
}

impl std::fmt::Debug for FrankaRobot<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FrankaRobot")
            .field("active", &self.control.is_some())
            .field("time_s", &self.time_s)
            .field("report", &self.report)
            .finish_non_exhaustive()
    }
}

impl<'r> FrankaRobot<'r> {
    /// Drive `control` (a started torque-control motion) for a task on `model` (7 joints, the
    /// limits that name a reflex's joint).
    pub fn new(control: ActiveTorqueControl<'r>, model: &Model) -> Result<Self, String> {
        if model.dof() != JOINTS {
            return Err(format!(
                "the model '{}' has {} joints: a Franka arm has {JOINTS}",
                model.name,
                model.dof()
            ));
        }
        let limits = std::array::from_fn(|i| {
            let j = &model.joints()[i];
            JointLimits {
                lower: j.lower,
                upper: j.upper,
                velocity: j.velocity_limit,
                effort: j.effort_limit,
            }
        });
        Ok(Self {
            control: Some(control),
            limits,
            q: [0.0; JOINTS],
            qd: [0.0; JOINTS],
            tau_d: [0.0; JOINTS],
            last_tau: [0.0; JOINTS],
            time_s: 0.0,
            started: false,
            fault: None,
            report: MotionReport {
                min_success_rate: 1.0,
                ..MotionReport::default()
            },
        })
    }

    /// What the client saw so far.
    pub fn report(&self) -> &MotionReport {
        &self.report
    }

    /// End the motion: the last torque once more with FCI's `motion_finished` flag, after
    /// which the robot's own controller holds the arm. Nothing is sent after a fault (the
    /// robot has already ended the motion). Returns the report.
    pub fn finish(mut self) -> MotionReport {
        if let Some(mut control) = self.control.take() {
            let done = franka::motion_finished(Torques::new(self.last_tau));
            match control.write_once(&done) {
                Ok(()) => {
                    self.report.ended.get_or_insert_with(|| {
                        "the motion finished: the robot's controller holds the arm".into()
                    });
                }
                Err(e) => {
                    let why = e.to_string();
                    self.report.ended.get_or_insert(why);
                }
            }
        }
        self.report
    }

    /// The fault `e` stands for, its FCI text kept; the motion is over.
    fn fail(&mut self, e: FrankaError) -> Fault {
        let fault = match &e {
            FrankaError::Control(c) => self.reflex_fault(c),
            FrankaError::Network(_) => Fault::Communication,
            _ => Fault::Stopped,
        };
        let mut text = e.to_string();
        if let Some(joint) = fault_joint(&fault) {
            text.push_str(&format!(" (eda: joint {} — {fault})", joint + 1));
        }
        self.report.ended = Some(text);
        self.control = None;
        self.fault = Some(fault);
        fault
    }

    /// eda's fault for an aborted motion: the reflex's cause, with the joint that stands
    /// farthest past (or nearest to) its limit in the last state.
    fn reflex_fault(&self, c: &ControlException) -> Fault {
        let errors = &c.last_motion_errors;
        let worst = |ratio: &dyn Fn(usize) -> f64| {
            (0..JOINTS)
                .max_by(|&a, &b| ratio(a).total_cmp(&ratio(b)))
                .unwrap_or(0)
        };
        if errors.get("communication_constraints_violation") {
            Fault::Communication
        } else if errors.get("joint_position_limits_violation")
            || errors.get("joint_motion_generator_position_limits_violation")
        {
            let joint = worst(&|i| {
                let l = &self.limits[i];
                let half = 0.5 * (l.upper - l.lower).max(f64::MIN_POSITIVE);
                (self.q[i] - 0.5 * (l.upper + l.lower)).abs() / half
            });
            Fault::JointLimit {
                joint,
                q: self.q[joint],
            }
        } else if errors.get("joint_velocity_violation")
            || errors.get("joint_motion_generator_velocity_limits_violation")
        {
            let joint = worst(&|i| self.qd[i].abs() / self.limits[i].velocity.max(1e-9));
            Fault::VelocityLimit {
                joint,
                qd: self.qd[joint],
            }
        } else if errors.get("tau_J_range_violation")
            || errors.get("controller_torque_discontinuity")
            || errors.get("power_limit_violation")
        {
            let joint = worst(&|i| self.tau_d[i].abs() / self.limits[i].effort.max(1e-9));
            Fault::TorqueLimit {
                joint,
                tau: self.tau_d[joint],
            }
        } else {
            Fault::Stopped
        }
    }
}

/// The joint a fault names.
fn fault_joint(f: &Fault) -> Option<usize> {
    match *f {
        Fault::JointLimit { joint, .. }
        | Fault::VelocityLimit { joint, .. }
        | Fault::TorqueLimit { joint, .. }
        | Fault::NonFinite { joint } => Some(joint),
        _ => None,
    }
}

impl Robot for FrankaRobot<'_> {
    fn dof(&self) -> usize {
        JOINTS
    }

    fn period_s(&self) -> f64 {
        PERIOD_S
    }

    fn read(&mut self, state: &mut RobotState) -> Result<(), Fault> {
        if let Some(f) = self.fault {
            return Err(f);
        }
        let Some(control) = self.control.as_mut() else {
            return Err(Fault::Stopped);
        };
        let (s, since) = match control.read_once() {
            Ok(read) => read,
            Err(e) => return Err(self.fail(e)),
        };
        let ms = since.as_millis();
        if self.started {
            self.report.lost_states += ms.saturating_sub(1);
            self.time_s += ms as f64 * 1e-3;
        } else {
            // the robot's last commanded torque is the rate limiter's start
            self.last_tau = s.tau_J_d;
            self.started = true;
        }
        self.report.states += 1;
        if self.report.commands > 0 {
            // the share of the last 100 commands: none before the first
            self.report.min_success_rate = self
                .report
                .min_success_rate
                .min(s.control_command_success_rate);
        }
        self.q = s.q;
        self.qd = s.dq;
        self.tau_d = s.tau_J_d;
        state.time_s = self.time_s;
        state.q.copy_from_slice(&s.q);
        state.qd.copy_from_slice(&s.dq);
        state.has_velocity = true;
        state.tau_measured.copy_from_slice(&s.tau_J);
        state.tau_external.copy_from_slice(&s.tau_ext_hat_filtered);
        Ok(())
    }

    fn command(&mut self, tau: &[f64]) -> Result<(), Fault> {
        if let Some(f) = self.fault {
            return Err(f);
        }
        if let Some(joint) = tau.iter().position(|t| !t.is_finite()) {
            return Err(Fault::NonFinite { joint });
        }
        let mut wanted = [0.0; JOINTS];
        wanted.copy_from_slice(&tau[..JOINTS]);
        let step = franka::MAX_TORQUE_RATE[0] * franka::DELTA_T;
        let too_fast = (0..JOINTS).any(|i| (wanted[i] - self.last_tau[i]).abs() > step);
        // the limiter only where it limits: elsewhere its (x − last)/Δt·Δt + last would
        // round the controller's torque
        let limited = if too_fast {
            self.report.rate_limited += 1;
            match franka::limit_rate_torques(&franka::MAX_TORQUE_RATE, &wanted, &self.last_tau) {
                Ok(t) => t,
                Err(e) => return Err(self.fail(e)),
            }
        } else {
            wanted
        };
        let Some(control) = self.control.as_mut() else {
            return Err(Fault::Stopped);
        };
        if let Err(e) = control.write_once(&Torques::new(limited)) {
            return Err(self.fail(e));
        }
        self.last_tau = limited;
        self.report.commands += 1;
        Ok(())
    }
}
