//! `FriRobot`: the client side of FRI over UDP, behind eda's [`Robot`] trait.

use std::net::{SocketAddr, UdpSocket};
use std::time::{Duration, Instant};

use eda::robot::{Fault, PositionRobot, Robot, RobotState};

use crate::codec::{
    decode_monitoring, encode_command, Command, FriError, MAX_DATAGRAM, MAX_JOINTS,
};
use crate::protocol::{ClientCommandMode, SessionState};

/// How the client connects and what it sends.
#[derive(Clone, Debug, PartialEq)]
pub struct FriConfig {
    /// Local address to bind (the robot sends first; we reply to the sender). Default
    /// 0.0.0.0:30200.
    pub bind: SocketAddr,
    /// Joints of the robot.
    pub joints: usize,
    /// The send period assumed until the robot reports one (s).
    pub period_s: f64,
    /// A receive gap longer than this many send periods is a fault.
    pub timeout_periods: f64,
    /// How long to wait for the session to reach COMMANDING_ACTIVE (s).
    pub connect_timeout_s: f64,
    /// Low-pass α ∈ (0, 1] of the joint position sent with torques (1: the measured position).
    pub position_filter_alpha: f64,
    /// Consecutive malformed datagrams tolerated before faulting.
    pub max_bad_datagrams: u32,
    /// What this client commands: `Torque` (the controller's torque, through [`Robot::command`])
    /// or `Position` (joint positions, through [`PositionRobot::command_position`], e.g. from
    /// `eda::control::PositionActuated`). The robot application's client command mode must
    /// match: a mismatch ends the session before commanding starts.
    pub command_mode: ClientCommandMode,
    /// Poll the socket without blocking instead of sleeping in `recv` (one core spins; the
    /// thread never sleeps, so wake-up latency and cold caches leave the tick).
    pub busy_poll: bool,
}

impl Default for FriConfig {
    fn default() -> Self {
        Self {
            bind: "0.0.0.0:30200".parse().expect("valid address"),
            joints: 7,
            period_s: 0.001,
            timeout_periods: 20.0,
            connect_timeout_s: 10.0,
            position_filter_alpha: 1.0,
            max_bad_datagrams: 10,
            command_mode: ClientCommandMode::Torque,
            busy_poll: false,
        }
    }
}

/// Why the session stopped, for the run's report.
#[derive(Clone, Debug, PartialEq)]
pub struct SessionReport {
    /// Monitoring messages received.
    pub received: u64,
    /// Commands sent.
    pub sent: u64,
    /// Malformed or foreign datagrams ignored.
    pub bad_datagrams: u64,
    /// Why it ended, if it did.
    pub ended: Option<String>,
    /// Dropout bursts ridden through in COMMANDING_ACTIVE (monitoring messages lost).
    pub dropouts: u64,
    /// Monitoring messages lost in them.
    pub lost_messages: u64,
    /// Cycles commanded with damping alone (the bursts and their recoveries).
    pub damping_only_cycles: u64,
}

/// Consecutive gap-free monitoring messages after a dropout before the controller's torque is
/// commanded again.
pub const DROPOUT_RECOVERY_CYCLES: u32 = 20;

/// The joint damping (N·m·s/rad, every joint) commanded alone during a dropout and its
/// recovery.
pub const DROPOUT_DAMPING_NMS_PER_RAD: f64 = 5.0;

/// A KUKA LBR over FRI in torque mode (or the simulated FRI robot).
///
/// `read` blocks until a monitoring message arrives. Before COMMANDING_ACTIVE it answers by
/// itself as the protocol requires (nothing in IDLE; the commanded position in the monitoring
/// states; the interpolator position and a dummy zero torque in COMMANDING_WAIT) and returns only
/// once commanding is active. `command` then sends the joint position (measured, optionally
/// low-pass filtered) and the controller's torque. A receive timeout or a drop out of
/// COMMANDING_ACTIVE is a fault: the run loop stops and keeps its log.
#[derive(Debug)]
pub struct FriRobot {
    socket: UdpSocket,
    config: FriConfig,
    peer: Option<SocketAddr>,
    buf: Vec<u8>,
    out: Vec<u8>,
    zeros: Vec<f64>,
    received_at: Instant,
    latency: Option<Duration>,
    compute: Option<Duration>,
    sequence: u32,
    reflected: u32,
    receive_multiplier: u32,
    since_reply: u32,
    period_s: f64,
    time_s: f64,
    q: Vec<f64>,
    q_command: Vec<f64>,
    tau_measured: Vec<f64>,
    tau_external: Vec<f64>,
    active: bool,
    bad_in_a_row: u32,
    report: SessionReport,
    /// The robot's sequence counter of the last message, in COMMANDING_ACTIVE.
    last_sequence: Option<u32>,
    /// Gap-free messages still needed before the controller commands again (0: not in a
    /// dropout).
    recovering: u32,
    /// q of the previous message and the finite-difference q̇ over the gap (for the damping).
    q_previous: Vec<f64>,
    qd: Vec<f64>,
    damping: Vec<f64>,
    dropout_signal: [f64; 1],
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
        let socket = UdpSocket::bind(config.bind)?;
        socket.set_nonblocking(config.busy_poll)?;
        Ok(Self {
            socket,
            peer: None,
            buf: vec![0; MAX_DATAGRAM + 1],
            out: vec![0; MAX_DATAGRAM],
            zeros: vec![0.0; n],
            received_at: Instant::now(),
            latency: None,
            compute: None,
            sequence: 0,
            reflected: 0,
            receive_multiplier: 1,
            since_reply: 0,
            period_s: config.period_s,
            time_s: 0.0,
            q: vec![0.0; n],
            q_command: vec![0.0; n],
            tau_measured: vec![0.0; n],
            tau_external: vec![0.0; n],
            active: false,
            bad_in_a_row: 0,
            report: SessionReport {
                received: 0,
                sent: 0,
                bad_datagrams: 0,
                ended: None,
                dropouts: 0,
                lost_messages: 0,
                damping_only_cycles: 0,
            },
            last_sequence: None,
            recovering: 0,
            q_previous: vec![0.0; n],
            qd: vec![0.0; n],
            damping: vec![0.0; n],
            dropout_signal: [0.0],
            config,
        })
    }

    /// The local address (useful with port 0).
    pub fn local_addr(&self) -> std::io::Result<SocketAddr> {
        self.socket.local_addr()
    }

    /// What happened on the wire.
    pub fn report(&self) -> &SessionReport {
        &self.report
    }

    /// Of the last command sent: the time from its monitoring datagram's arrival (`recv`
    /// returning) to the command's `send` returning, decoding, control and encoding included.
    pub fn last_latency(&self) -> Option<Duration> {
        self.latency
    }

    /// Of the last command sent: the time from its monitoring datagram's arrival to the moment
    /// `send` was called (decoding, control and encoding; the kernel's send path excluded).
    pub fn last_compute(&self) -> Option<Duration> {
        self.compute
    }

    fn end<T>(&mut self, why: &str, fault: Fault) -> Result<T, Fault> {
        self.report.ended.get_or_insert_with(|| why.to_owned());
        Err(fault)
    }

    fn send(&mut self, q: Option<&[f64]>, tau: Option<&[f64]>) -> Result<(), Fault> {
        self.since_reply += 1;
        if self.since_reply < self.receive_multiplier {
            return Ok(());
        }
        self.since_reply = 0;
        let cmd = Command {
            sequence_counter: self.sequence,
            reflected_sequence_counter: self.reflected,
            joint_position: q,
            joint_torque: tau,
            wrench: None,
        };
        let len = match encode_command(&cmd, &mut self.out) {
            Ok(len) => len,
            Err(FriError::NonFinite { index, .. }) => {
                return self.end(
                    "refused to encode a non-finite command",
                    Fault::NonFinite { joint: index },
                )
            }
            Err(_) => return self.end("the command does not fit a datagram", Fault::Communication),
        };
        let Some(peer) = self.peer else { return Ok(()) };
        self.compute = Some(self.received_at.elapsed());
        if self.socket.send_to(&self.out[..len], peer).is_err() {
            return self.end("sending failed", Fault::Communication);
        }
        self.latency = Some(self.received_at.elapsed());
        self.sequence = self.sequence.wrapping_add(1);
        self.report.sent += 1;
        Ok(())
    }

    /// Wait for one valid monitoring message; answer it by protocol unless commanding is active.
    fn receive(&mut self, deadline: Instant) -> Result<SessionState, Fault> {
        loop {
            let now = Instant::now();
            if now >= deadline {
                return self.end("receive timeout", Fault::Communication);
            }
            if !self.config.busy_poll {
                let _ = self
                    .socket
                    .set_read_timeout(Some((deadline - now).max(Duration::from_micros(50))));
            }
            let (len, from) = match self.socket.recv_from(&mut self.buf) {
                Ok(x) => x,
                Err(e)
                    if matches!(
                        e.kind(),
                        std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                    ) =>
                {
                    continue
                }
                Err(_) => return self.end("receive failed", Fault::Communication),
            };
            self.received_at = Instant::now();
            let m = match decode_monitoring(&self.buf[..len], self.config.joints) {
                Ok(m) => m,
                Err(_) => {
                    self.report.bad_datagrams += 1;
                    self.bad_in_a_row += 1;
                    if self.bad_in_a_row > self.config.max_bad_datagrams {
                        return self.end("too many malformed datagrams", Fault::Communication);
                    }
                    continue;
                }
            };
            self.bad_in_a_row = 0;
            self.report.received += 1;
            self.peer = Some(from);
            self.reflected = m.sequence_counter;
            self.receive_multiplier = m.receive_multiplier;
            if let Some(p) = m.send_period_ms {
                self.period_s = p.max(1) as f64 * 1e-3;
            }
            self.q.copy_from_slice(&m.measured_q);
            if let Some(t) = &m.measured_torque {
                self.tau_measured.copy_from_slice(t);
            }
            if let Some(t) = &m.external_torque {
                self.tau_external.copy_from_slice(t);
            }
            self.time_s += self.period_s;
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
                    if let Some(mode) = m.client_command_mode {
                        if mode != self.config.command_mode {
                            let why = format!(
                                "the robot application expects {mode:?} commands but this run sends {:?} (the task's `actuation`, or --actuation)",
                                self.config.command_mode
                            );
                            return self.end(&why, Fault::Communication);
                        }
                    }
                    // mirror the interpolator; a dummy torque for KUKA's consistency check
                    let q = m.ipo_q.unwrap_or(m.measured_q);
                    self.q_command.copy_from_slice(&q);
                    let torque_mode = m.client_command_mode == Some(ClientCommandMode::Torque);
                    let zeros = std::mem::take(&mut self.zeros);
                    let sent = self.send(Some(&q), torque_mode.then_some(&zeros[..]));
                    self.zeros = zeros;
                    sent?;
                }
                SessionState::CommandingActive => {
                    if !self.active {
                        self.active = true;
                        self.q_command.copy_from_slice(&m.measured_q);
                        self.q_previous.copy_from_slice(&m.measured_q);
                    }
                    self.track_dropout(m.sequence_counter);
                    return Ok(SessionState::CommandingActive);
                }
            }
        }
    }
}

impl FriRobot {
    /// A dropout: monitoring messages lost (a gap in the robot's sequence counter). From the
    /// first message after the gap until [`DROPOUT_RECOVERY_CYCLES`] gap-free ones have come,
    /// `command` sends joint damping alone ([`DROPOUT_DAMPING_NMS_PER_RAD`], on the q̇ of the
    /// measured positions over the gap) instead of the controller's torque, and
    /// `command_position` the measured position; the log's `dropout` column is 1 meanwhile.
    /// The robot's time advances over the lost messages.
    fn track_dropout(&mut self, sequence: u32) {
        let gap = self.last_sequence.map_or(1, |s| sequence.wrapping_sub(s));
        self.last_sequence = Some(sequence);
        if gap > 1 && gap < 1 << 20 {
            let lost = u64::from(gap - 1);
            self.time_s += lost as f64 * self.period_s;
            if self.recovering == 0 {
                self.report.dropouts += 1;
            }
            self.report.lost_messages += lost;
            self.recovering = DROPOUT_RECOVERY_CYCLES;
        } else if self.recovering > 0 {
            self.recovering -= 1;
        }
        let dt = f64::from(gap.clamp(1, 1 << 20)) * self.period_s;
        for ((v, q), p) in self.qd.iter_mut().zip(&self.q).zip(&self.q_previous) {
            *v = (q - p) / dt;
        }
        self.q_previous.copy_from_slice(&self.q);
        self.dropout_signal[0] = if self.recovering > 0 { 1.0 } else { 0.0 };
    }

    /// Block until the session reaches COMMANDING_ACTIVE (answering the robot as the protocol
    /// requires), answer that first message with the measured position and zero torque, and
    /// return the measured joint positions (rad): controllers are then built from where the
    /// robot really is.
    pub fn wait_for_commanding(&mut self) -> Result<Vec<f64>, Fault> {
        self.receive(Instant::now() + Duration::from_secs_f64(self.config.connect_timeout_s))?;
        match self.config.command_mode {
            ClientCommandMode::Position => {
                let q = self.q.clone();
                self.command_position(&q)?;
            }
            _ => {
                let zeros = std::mem::take(&mut self.zeros);
                let sent = self.command(&zeros);
                self.zeros = zeros;
                sent?;
            }
        }
        Ok(self.q.clone())
    }
}

impl Robot for FriRobot {
    fn dof(&self) -> usize {
        self.config.joints
    }

    fn period_s(&self) -> f64 {
        self.period_s
    }

    fn read(&mut self, state: &mut RobotState) -> Result<(), Fault> {
        let wait = if self.active {
            self.config.timeout_periods * self.period_s
        } else {
            self.config.connect_timeout_s
        };
        self.receive(Instant::now() + Duration::from_secs_f64(wait))?;
        state.time_s = self.time_s;
        state.q.copy_from_slice(&self.q);
        state.has_velocity = false;
        state.tau_measured.copy_from_slice(&self.tau_measured);
        state.tau_external.copy_from_slice(&self.tau_external);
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
        for (c, q) in self.q_command.iter_mut().zip(&self.q) {
            *c += a * (q - *c);
        }
        let q = std::mem::take(&mut self.q_command);
        let r = if self.recovering > 0 {
            self.report.damping_only_cycles += 1;
            for (d, v) in self.damping.iter_mut().zip(&self.qd) {
                *d = -DROPOUT_DAMPING_NMS_PER_RAD * v;
            }
            let damping = std::mem::take(&mut self.damping);
            let r = self.send(Some(&q), Some(&damping));
            self.damping = damping;
            r
        } else {
            self.send(Some(&q), Some(tau))
        };
        self.q_command = q;
        r
    }

    fn signal_quantities(&self) -> &[eda::log::Quantity] {
        &[eda::log::Quantity::Dropout]
    }

    fn signals(&self) -> &[f64] {
        &self.dropout_signal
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
        if self.recovering > 0 {
            // hold where the arm is until the stream is back
            self.report.damping_only_cycles += 1;
            self.q_command.copy_from_slice(&self.q);
        } else {
            self.q_command.copy_from_slice(q);
        }
        let q = std::mem::take(&mut self.q_command);
        let r = self.send(Some(&q), None);
        self.q_command = q;
        r
    }
}
