//! `FriRobot`: the client side of FRI over UDP, behind eda's [`Robot`] trait.

use std::net::SocketAddr;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use eda::robot::{Fault, PositionRobot, Robot, RobotState};

use crate::codec::{Monitoring, MAX_JOINTS};
pub use crate::config::{FriConfig, SessionReport};
use crate::dropout::Dropout;
#[cfg(doc)]
use crate::dropout::{DROPOUT_DAMPING_NMS_PER_RAD, DROPOUT_RECOVERY_CYCLES};
use crate::link::{Link, TIMEOUT};
use crate::protocol::{ClientCommandMode, SessionState};

/// A KUKA LBR over FRI in torque mode (or the simulated FRI robot).
///
/// `read` blocks until a monitoring message arrives. Before COMMANDING_ACTIVE it answers by
/// itself as the protocol requires (nothing in IDLE; the commanded position in the monitoring
/// states; the interpolator position and a dummy zero torque in COMMANDING_WAIT) and returns only
/// once commanding is active. `command` then sends the joint position (measured, optionally
/// low-pass filtered) and the controller's torque. A receive timeout or a drop out of
/// COMMANDING_ACTIVE is a fault: the run loop stops and keeps its log.
///
/// A dropout ([`DROPOUT_RECOVERY_CYCLES`], [`DROPOUT_DAMPING_NMS_PER_RAD`]): monitoring
/// messages lost (a gap in the robot's sequence counter). From the first message after the gap
/// until the recovery's gap-free ones have come, `command` sends joint damping alone (on the q̇
/// of the measured positions over the gap) instead of the controller's torque, and
/// `command_position` the measured position; the log's `dropout` column is 1 meanwhile. The
/// robot's time advances over the lost messages.
#[derive(Debug)]
pub struct FriRobot {
    config: FriConfig,
    /// The socket, the buffers, the counters.
    link: Link,
    /// What the robot last measured, and its clock.
    measured: Measured,
    /// The joint position sent with torques (or commanded alone in POSITION mode).
    q_command: Vec<f64>,
    /// A zero torque, for the answers before commanding.
    zeros: Vec<f64>,
    /// Whether COMMANDING_ACTIVE has been reached.
    active: bool,
    /// What the controller's torque is replaced by while messages are lost.
    dropout: Dropout,
    report: SessionReport,
    /// Set (SIGINT, SIGTERM) while waiting for the session: the wait ends.
    stop: Option<Arc<AtomicBool>>,
}

/// What the robot's last monitoring message measured, and the robot's clock.
#[derive(Debug)]
struct Measured {
    period_s: f64,
    time_s: f64,
    q: Vec<f64>,
    tau: Vec<f64>,
    tau_external: Vec<f64>,
}

impl Measured {
    /// Take `m`'s values; the clock advances a send period (the robot's, once it reports one).
    fn update(&mut self, m: &Monitoring) {
        if let Some(p) = m.send_period_ms {
            self.period_s = p.max(1) as f64 * 1e-3;
        }
        self.q.copy_from_slice(&m.measured_q);
        if let Some(t) = &m.measured_torque {
            self.tau.copy_from_slice(t);
        }
        if let Some(t) = &m.external_torque {
            self.tau_external.copy_from_slice(t);
        }
        self.time_s += self.period_s;
    }
}

impl FriRobot {
    /// Bind the socket (nothing is sent until the robot sends). More joints than
    /// [`MAX_JOINTS`] are refused.
    pub fn bind(config: FriConfig) -> std::io::Result<Self> {
        let n = config.joints;
        if n == 0 || n > MAX_JOINTS {
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                format!("{n} joints: an FRI client supports 1 to {MAX_JOINTS}"),
            ));
        }
        if !matches!(
            config.command_mode,
            ClientCommandMode::Torque | ClientCommandMode::Position
        ) {
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                format!(
                    "command mode {:?}: eda commands joint torques or joint positions",
                    config.command_mode
                ),
            ));
        }
        Ok(Self {
            link: Link::bind(&config)?,
            measured: Measured {
                period_s: config.period_s,
                time_s: 0.0,
                q: vec![0.0; n],
                tau: vec![0.0; n],
                tau_external: vec![0.0; n],
            },
            q_command: vec![0.0; n],
            zeros: vec![0.0; n],
            active: false,
            dropout: Dropout::new(n),
            report: SessionReport {
                received: 0,
                sent: 0,
                bad_datagrams: 0,
                ended: None,
                dropouts: 0,
                lost_messages: 0,
                damping_only_cycles: 0,
            },
            config,
            stop: None,
        })
    }

    /// A flag that ends the wait for the session (`wait_for_commanding`, a `read` before
    /// COMMANDING_ACTIVE) with [`Fault::Interrupted`] when set; checked every 50 ms of the wait.
    /// Once commanding, the run loop checks its own stop flag between ticks.
    pub fn set_stop(&mut self, stop: Arc<AtomicBool>) {
        self.stop = Some(stop);
    }

    /// The local address (useful with port 0).
    pub fn local_addr(&self) -> std::io::Result<SocketAddr> {
        self.link.local_addr()
    }

    /// What happened on the wire.
    pub fn report(&self) -> &SessionReport {
        &self.report
    }

    /// Of the last command sent: the time from its monitoring datagram's arrival (`recv`
    /// returning) to the command's `send` returning, decoding, control and encoding included.
    pub fn last_latency(&self) -> Option<Duration> {
        self.link.latency
    }

    /// Of the last command sent: the time from its monitoring datagram's arrival to the moment
    /// `send` was called (decoding, control and encoding; the kernel's send path excluded).
    pub fn last_compute(&self) -> Option<Duration> {
        self.link.compute
    }

    fn end<T>(&mut self, why: &str, fault: Fault) -> Result<T, Fault> {
        self.report.ended.get_or_insert_with(|| why.to_owned());
        Err(fault)
    }

    /// Send through the link, counting what was sent; a failure ends the session.
    fn send(&mut self, q: Option<&[f64]>, tau: Option<&[f64]>) -> Result<(), Fault> {
        match self.link.send(q, tau) {
            Ok(sent) => {
                self.report.sent += u64::from(sent);
                Ok(())
            }
            Err((why, fault)) => self.end(why, fault),
        }
    }

    /// Wait for one valid monitoring message; answer it by protocol unless commanding is active.
    fn receive(&mut self, deadline: Instant) -> Result<SessionState, Fault> {
        loop {
            // before commanding, wait in slices so that a stop ends the wait
            let slice = if self.active {
                deadline
            } else {
                deadline.min(Instant::now() + Duration::from_millis(50))
            };
            let m = match self.link.receive(slice, &self.config, &mut self.report) {
                Ok(m) => m,
                Err((TIMEOUT, _)) if slice < deadline => {
                    if self
                        .stop
                        .as_ref()
                        .is_some_and(|s| s.load(Ordering::Relaxed))
                    {
                        return self.end("stopped while waiting for the robot", Fault::Interrupted);
                    }
                    continue;
                }
                Err((why, fault)) => return self.end(why, fault),
            };
            self.measured.update(&m);
            match m.session_state {
                SessionState::Idle => {
                    if self.active {
                        return self.end("the robot closed the session", Fault::Stopped);
                    }
                }
                SessionState::MonitoringWait | SessionState::MonitoringReady => {
                    if self.active {
                        return self.end(
                            "the session left COMMANDING_ACTIVE (connection quality)",
                            Fault::Communication,
                        );
                    }
                    self.send(m.commanded_q.as_deref(), None)?;
                }
                SessionState::CommandingWait => {
                    if self.active {
                        return self
                            .end("the session left COMMANDING_ACTIVE", Fault::Communication);
                    }
                    self.answer_commanding_wait(&m)?;
                }
                SessionState::CommandingActive => {
                    if !self.active {
                        self.active = true;
                        self.q_command.copy_from_slice(&m.measured_q);
                        self.dropout.start(&m.measured_q);
                    }
                    let gap = self.dropout.track(
                        m.sequence_counter,
                        &self.measured.q,
                        self.measured.period_s,
                    );
                    if gap.lost > 0 {
                        // the robot's time advances over the lost messages
                        self.measured.time_s += gap.lost as f64 * self.measured.period_s;
                        self.report.dropouts += u64::from(gap.new_dropout);
                        self.report.lost_messages += gap.lost;
                    }
                    return Ok(SessionState::CommandingActive);
                }
            }
        }
    }

    /// COMMANDING_WAIT: refuse a session in another command mode; otherwise mirror the
    /// interpolator, with a dummy zero torque for KUKA's consistency check in TORQUE mode.
    fn answer_commanding_wait(&mut self, m: &Monitoring) -> Result<(), Fault> {
        if let Some(mode) = m.client_command_mode {
            if mode != self.config.command_mode {
                let why = format!(
                    "the robot application expects {mode:?} commands but this run sends {:?} (the task's `actuation`, or --actuation)",
                    self.config.command_mode
                );
                return self.end(&why, Fault::Communication);
            }
        }
        let q = m.ipo_q.unwrap_or(m.measured_q);
        self.q_command.copy_from_slice(&q);
        let torque_mode = m.client_command_mode == Some(ClientCommandMode::Torque);
        let zeros = std::mem::take(&mut self.zeros);
        let sent = self.send(Some(&q), torque_mode.then_some(&zeros[..]));
        self.zeros = zeros;
        sent
    }

    /// Block until the session reaches COMMANDING_ACTIVE (answering the robot as the protocol
    /// requires), answer that first message with the measured position and zero torque, and
    /// return the measured joint positions (rad): controllers are then built from where the
    /// robot really is.
    pub fn wait_for_commanding(&mut self) -> Result<Vec<f64>, Fault> {
        self.receive(Instant::now() + Duration::from_secs_f64(self.config.connect_timeout_s))?;
        match self.config.command_mode {
            ClientCommandMode::Position => {
                let q = self.measured.q.clone();
                self.command_position(&q)?;
            }
            _ => {
                let zeros = std::mem::take(&mut self.zeros);
                let sent = self.command(&zeros);
                self.zeros = zeros;
                sent?;
            }
        }
        Ok(self.measured.q.clone())
    }
}

impl Robot for FriRobot {
    fn dof(&self) -> usize {
        self.config.joints
    }

    fn period_s(&self) -> f64 {
        self.measured.period_s
    }

    fn read(&mut self, state: &mut RobotState) -> Result<(), Fault> {
        let wait = if self.active {
            self.config.timeout_periods * self.measured.period_s
        } else {
            self.config.connect_timeout_s
        };
        self.receive(Instant::now() + Duration::from_secs_f64(wait))?;
        state.time_s = self.measured.time_s;
        state.q.copy_from_slice(&self.measured.q);
        state.has_velocity = false;
        state.tau_measured.copy_from_slice(&self.measured.tau);
        state
            .tau_external
            .copy_from_slice(&self.measured.tau_external);
        Ok(())
    }

    /// The joint position (measured, optionally low-pass filtered) and `tau`. In a
    /// POSITION-mode session this is refused (the run stops): wrap the robot in
    /// `eda::control::PositionActuated` instead.
    fn command(&mut self, tau: &[f64]) -> Result<(), Fault> {
        if self.config.command_mode != ClientCommandMode::Torque {
            return self.end(
                "a torque command in a POSITION-mode session",
                Fault::Communication,
            );
        }
        let a = self.config.position_filter_alpha;
        for (c, q) in self.q_command.iter_mut().zip(&self.measured.q) {
            *c += a * (q - *c);
        }
        let tau = if self.dropout.active() {
            self.report.damping_only_cycles += 1;
            self.dropout.damping()
        } else {
            tau
        };
        match self.link.send(Some(&self.q_command), Some(tau)) {
            Ok(sent) => {
                self.report.sent += u64::from(sent);
                Ok(())
            }
            Err((why, fault)) => self.end(why, fault),
        }
    }

    fn signal_quantities(&self) -> &[eda::log::Quantity] {
        &[eda::log::Quantity::Dropout]
    }

    fn signals(&self) -> &[f64] {
        self.dropout.signal()
    }
}

impl PositionRobot for FriRobot {
    /// The joint position command alone (FRI's POSITION client mode). Refused (the run stops)
    /// in a TORQUE-mode session.
    fn command_position(&mut self, q: &[f64]) -> Result<(), Fault> {
        if self.config.command_mode != ClientCommandMode::Position {
            return self.end(
                "a position command in a TORQUE-mode session",
                Fault::Communication,
            );
        }
        if self.dropout.active() {
            // hold where the arm is until the stream is back
            self.report.damping_only_cycles += 1;
            self.q_command.copy_from_slice(&self.measured.q);
        } else {
            self.q_command.copy_from_slice(q);
        }
        match self.link.send(Some(&self.q_command), None) {
            Ok(sent) => {
                self.report.sent += u64::from(sent);
                Ok(())
            }
            Err((why, fault)) => self.end(why, fault),
        }
    }
}
