use crate::robot::{Fault, Robot, RobotState};
use crate::Model;

/// The limits a [`Guarded`] robot enforces.
#[derive(Clone, Debug, PartialEq)]
pub struct Limits {
    /// Per-joint torque saturation (N·m); the model's effort limits by default.
    pub effort: Vec<f64>,
    /// Stop (instead of saturating) when a command exceeds its effort limit.
    pub fault_on_effort: bool,
    /// Largest change of the command per second (N·m/s) against the last torque sent; `None`
    /// for no limit. Real arms fault on torque discontinuities.
    pub torque_rate: Option<f64>,
    /// Lower and upper position limits (rad); a measured q outside them stops the run.
    pub lower: Vec<f64>,
    /// Upper position limits (rad).
    pub upper: Vec<f64>,
    /// Velocity limits (rad/s); a measured (or differenced) |q̇| above them stops the run.
    pub velocity: Vec<f64>,
    /// What a measured q outside the position limits does.
    pub position_policy: LimitPolicy,
}

/// What a joint past its position limit does to a run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LimitPolicy {
    /// Stop the run (a fault, the log kept).
    #[default]
    Fault,
    /// Go on, counting the ticks with a joint past its limit ([`Guarded::limit_excursions`]):
    /// the robot's own safety still acts (a KUKA controller brakes at its limits).
    Warn,
}

impl Limits {
    /// The model's limits (effort, position, velocity), no rate limit.
    pub fn from_model(model: &Model) -> Self {
        let j = model.joints();
        Self {
            effort: j.iter().map(|j| j.effort_limit).collect(),
            fault_on_effort: false,
            torque_rate: None,
            lower: j.iter().map(|j| j.lower).collect(),
            upper: j.iter().map(|j| j.upper).collect(),
            velocity: j.iter().map(|j| j.velocity_limit).collect(),
            position_policy: LimitPolicy::Fault,
        }
    }
}

/// Safety as a wrapper around any [`Robot`]: NaN/inf guard (commands zero torque and faults),
/// per-joint torque saturation, a torque-rate limit against the last torque sent, and
/// joint-position and joint-velocity guards on the measured state.
#[derive(Debug)]
pub struct Guarded<R: Robot> {
    inner: R,
    limits: Limits,
    last_sent: Vec<f64>,
    scratch: Vec<f64>,
    previous_q: Vec<f64>,
    previous_time: f64,
    has_previous: bool,
    fault: Option<Fault>,
    saturations: u64,
    excursions: u64,
}

impl<R: Robot> Guarded<R> {
    /// Guard `inner` with `limits` (one entry per joint in every vector).
    pub fn new(inner: R, limits: Limits) -> crate::Result<Self> {
        let n = inner.dof();
        for (what, v) in [
            ("effort", &limits.effort),
            ("lower", &limits.lower),
            ("upper", &limits.upper),
            ("velocity", &limits.velocity),
        ] {
            if v.len() != n {
                return Err(crate::Error::DimensionMismatch {
                    what: format!("{what} limits"),
                    got: v.len(),
                    expected: n,
                });
            }
        }
        if limits.effort.iter().any(|e| e.is_nan() || *e <= 0.0) {
            return Err(crate::Error::InvalidValue {
                what: "effort limits".into(),
                message: "must be positive".into(),
            });
        }
        if let Some(r) = limits.torque_rate {
            crate::primitives::check_positive("torque_rate", r)?;
        }
        Ok(Self {
            inner,
            limits,
            last_sent: vec![0.0; n],
            scratch: vec![0.0; n],
            previous_q: vec![0.0; n],
            previous_time: 0.0,
            has_previous: false,
            fault: None,
            saturations: 0,
            excursions: 0,
        })
    }

    /// Start anew around the same robot (its state set by the caller): no fault, no torque
    /// sent, no previous reading, the counters at zero.
    pub fn restart(&mut self) {
        self.last_sent.fill(0.0);
        self.previous_q.fill(0.0);
        self.previous_time = 0.0;
        self.has_previous = false;
        self.fault = None;
        self.saturations = 0;
        self.excursions = 0;
    }

    /// The wrapped robot.
    pub fn inner(&self) -> &R {
        &self.inner
    }

    /// The wrapped robot, mutably.
    pub fn inner_mut(&mut self) -> &mut R {
        &mut self.inner
    }

    /// The wrapped robot, unguarded.
    pub fn into_inner(self) -> R {
        self.inner
    }

    /// The first fault raised, if any.
    pub fn fault(&self) -> Option<Fault> {
        self.fault
    }

    /// How many joint commands were saturated or rate-limited.
    pub fn saturations(&self) -> u64 {
        self.saturations
    }

    /// Ticks read with a joint past its position limit (under [`LimitPolicy::Warn`]).
    pub fn limit_excursions(&self) -> u64 {
        self.excursions
    }

    /// The last torque actually sent (N·m).
    pub fn last_sent(&self) -> &[f64] {
        &self.last_sent
    }

    fn raise(&mut self, f: Fault) -> Result<(), Fault> {
        self.fault.get_or_insert(f);
        Err(f)
    }
}

impl<R: Robot> Robot for Guarded<R> {
    fn dof(&self) -> usize {
        self.inner.dof()
    }

    fn body_poses(&self) -> Option<crate::robot::BodyPoses<'_>> {
        self.inner.body_poses()
    }

    fn period_s(&self) -> f64 {
        self.inner.period_s()
    }

    fn read(&mut self, state: &mut RobotState) -> Result<(), Fault> {
        if let Some(f) = self.fault {
            return Err(f);
        }
        if let Err(f) = self.inner.read(state) {
            return self.raise(f);
        }
        let mut outside = false;
        for i in 0..state.q.len() {
            let q = state.q[i];
            if !q.is_finite() || (state.has_velocity && !state.qd[i].is_finite()) {
                return self.raise(Fault::NonFinite { joint: i });
            }
            if q < self.limits.lower[i] || q > self.limits.upper[i] {
                match self.limits.position_policy {
                    LimitPolicy::Fault => return self.raise(Fault::JointLimit { joint: i, q }),
                    LimitPolicy::Warn => outside = true,
                }
            }
            let dt = state.time_s - self.previous_time;
            let qd = if state.has_velocity {
                state.qd[i]
            } else if self.has_previous && dt > 0.0 {
                (q - self.previous_q[i]) / dt
            } else {
                0.0
            };
            if qd.abs() > self.limits.velocity[i] {
                return self.raise(Fault::VelocityLimit { joint: i, qd });
            }
        }
        if outside {
            self.excursions += 1;
        }
        self.previous_q.copy_from_slice(&state.q);
        self.previous_time = state.time_s;
        self.has_previous = true;
        Ok(())
    }

    fn command(&mut self, tau: &[f64]) -> Result<(), Fault> {
        if let Some(i) = tau.iter().position(|t| !t.is_finite()) {
            self.scratch.fill(0.0);
            let _ = self.inner.command(&self.scratch);
            self.last_sent.fill(0.0);
            return self.raise(Fault::NonFinite { joint: i });
        }
        if let Some(f) = self.fault {
            self.scratch.fill(0.0);
            let _ = self.inner.command(&self.scratch);
            return Err(f);
        }
        let max_step = self.limits.torque_rate.map(|r| r * self.inner.period_s());
        for i in 0..tau.len() {
            let e = self.limits.effort[i];
            let mut t = tau[i];
            if t.abs() > e {
                if self.limits.fault_on_effort {
                    self.scratch.fill(0.0);
                    let _ = self.inner.command(&self.scratch);
                    return self.raise(Fault::TorqueLimit { joint: i, tau: t });
                }
                t = t.clamp(-e, e);
                self.saturations += 1;
            }
            if let Some(step) = max_step {
                let lo = self.last_sent[i] - step;
                let hi = self.last_sent[i] + step;
                if t < lo || t > hi {
                    t = t.clamp(lo, hi);
                    self.saturations += 1;
                }
            }
            self.scratch[i] = t;
        }
        self.last_sent.copy_from_slice(&self.scratch);
        match self.inner.command(&self.scratch) {
            Ok(()) => Ok(()),
            Err(f) => self.raise(f),
        }
    }

    fn signal_quantities(&self) -> &[crate::quantity::Quantity] {
        self.inner.signal_quantities()
    }

    fn signals(&self) -> &[f64] {
        self.inner.signals()
    }
}
