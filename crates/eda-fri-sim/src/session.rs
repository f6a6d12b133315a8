//! One session of the simulated robot: the state it keeps from cycle to cycle, the monitoring
//! message it sends, how it takes the client's replies, steps the arm, applies its limits and
//! walks the session states (the policy is in [`crate::robot`]'s documentation).

use std::collections::VecDeque;
use std::net::UdpSocket;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use eda::log::LogLayout;
use eda::robot::{PositionRobot, Robot, RobotState};
use eda_fri::codec::{decode_command, DecodedCommand, MAX_DATAGRAM, MONITOR_MESSAGE_ID};
use eda_sim::robot_side::broken_joint_limit;
use eda_sim::SimRobot;
use prost::Message;

use crate::config::{quality, snapshot, PhaseLink, SimFriConfig, SimFriReport};
use crate::messages::*;

/// The robot side's state over one session.
pub(crate) struct Session<'a> {
    pub(crate) sim: SimRobot,
    pub(crate) config: &'a SimFriConfig,
    pub(crate) link: Option<PhaseLink>,
    /// The phase the simulated world is set up for.
    pub(crate) phase: usize,
    pub(crate) n: usize,
    pub(crate) state: RobotState,
    pub(crate) buf: Vec<u8>,
    pub(crate) session: SessionState,
    /// Missed (true) or answered replies of the last 100 cycles that expected one.
    pub(crate) window: VecDeque<bool>,
    pub(crate) report: SimFriReport,
    pub(crate) tau: Vec<f64>,
    pub(crate) q_cmd: Option<Vec<f64>>,
    pub(crate) position_mode: bool,
    pub(crate) client_seq: u32,
    /// The interpolator's position, held from the start of commanding.
    pub(crate) held_q: Option<Vec<f64>>,
    pub(crate) in_state_s: f64,
    pub(crate) cycle: u64,
    /// Cycles since the session was ended (the client sees the drop before the close).
    pub(crate) linger: u32,
    pub(crate) dt: f64,
    /// The joint position the client last sent (rad).
    pub(crate) q_sent: Option<Vec<f64>>,
    /// What the drives apply now: the measured torque (N·m).
    pub(crate) tau_drive: Vec<f64>,
    /// Wall-clock time at the session's start (s, ns since the Unix epoch).
    pub(crate) epoch: Duration,
    /// TORQUE mode: the application's joint impedance (stiffness N·m/rad, damping
    /// N·m·s/rad), none when its stiffness is 0 everywhere; and the torque the drives are
    /// then commanded (the client's plus the impedance's).
    pub(crate) impedance: Option<(Vec<f64>, Vec<f64>)>,
    pub(crate) tau_applied: Vec<f64>,
}

impl<'a> Session<'a> {
    /// A session of `sim` with `impedance`, the application's joint impedance (checked by
    /// [`crate::config::JointImpedance::gains`]).
    pub(crate) fn new(
        sim: SimRobot,
        config: &'a SimFriConfig,
        link: Option<PhaseLink>,
        impedance: Option<(Vec<f64>, Vec<f64>)>,
    ) -> Self {
        let n = sim.dof();
        Self {
            impedance,
            tau_applied: vec![0.0; n],
            phase: link.as_ref().map_or(0, |l| l.phase.load(Ordering::Acquire)),
            link,
            n,
            state: RobotState::new(n),
            buf: vec![0u8; MAX_DATAGRAM + 1],
            session: SessionState::MonitoringWait,
            window: VecDeque::with_capacity(101),
            report: SimFriReport::default(),
            tau: vec![0.0; n],
            q_cmd: None,
            position_mode: config.client_command_mode == ClientCommandMode::Position,
            client_seq: 0,
            held_q: None,
            in_state_s: 0.0,
            cycle: 0,
            linger: 0,
            dt: config.send_period_ms as f64 * 1e-3,
            q_sent: None,
            tau_drive: vec![0.0; n],
            epoch: std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .unwrap_or_default(),
            sim,
            config,
        }
    }

    /// Append this cycle to the session's log.
    pub(crate) fn record(&mut self, missed: bool) {
        let n = self.n;
        let misses = self.misses();
        let log = &mut self.report.log;
        if log.layout.is_empty() {
            let mut names = vec!["t_s".to_owned(), "session_state".into(), "quality".into()];
            names.push("missed".into());
            for (prefix, unit) in [
                ("q", "rad"),
                ("tau_commanded", "nm"),
                ("tau_measured", "nm"),
                ("tau_external", "nm"),
            ] {
                names.extend((1..=n).map(|i| format!("{prefix}{i}_{unit}")));
            }
            log.layout = LogLayout::from_names(names);
        }
        log.data.push(self.sim.time_s());
        log.data.push(self.session as i32 as f64);
        log.data.push(quality(misses) as i32 as f64);
        log.data.push(if missed { 1.0 } else { 0.0 });
        log.data.extend_from_slice(&self.state.q);
        log.data.extend_from_slice(&self.tau);
        log.data.extend_from_slice(&self.tau_drive);
        log.data.extend_from_slice(&self.state.tau_external);
    }

    /// The limit a commanded torque or the arm's state breaks, named; none when within all.
    pub(crate) fn broken_limit(&self, before_step: bool) -> Option<String> {
        let joints = self.sim.model().joints();
        if before_step {
            return (!self.position_mode)
                .then(|| {
                    (0..self.n).find_map(|i| {
                        let (t, e) = (self.tau[i], joints[i].effort_limit);
                        (t.abs() > e).then(|| {
                            format!(
                                "joint {} commanded {t:.2} N·m beyond its torque limit {e} N·m",
                                i + 1
                            )
                        })
                    })
                })
                .flatten();
        }
        (0..self.n).find_map(|i| broken_joint_limit(&self.sim, i).map(|(_, why)| why))
    }

    /// Stop for `why`: brake (the arm at rest where it is), leave commanding, end the session.
    pub(crate) fn stop(&mut self, why: String) {
        let q = self.sim.q().to_vec();
        self.sim.set_state(&q, &vec![0.0; self.n]);
        self.report.ended = format!("{why}: the robot braked and left commanding");
        self.report.limit = Some(why);
        self.session = SessionState::MonitoringWait;
    }

    pub(crate) fn misses(&self) -> usize {
        self.window.iter().filter(|m| **m).count()
    }

    /// This cycle's monitoring message, from the simulator's state now.
    pub(crate) fn monitoring_message(&mut self) -> FriMonitoringMessage {
        let _ = self.sim.read(&mut self.state);
        let commanding = matches!(
            self.session,
            SessionState::CommandingWait | SessionState::CommandingActive
        );
        if commanding && self.held_q.is_none() {
            self.held_q = Some(self.state.q.clone());
        }
        self.sim.drive_torque(&mut self.tau_drive);
        let jv = |v: &[f64]| Some(JointValues { value: v.to_vec() });
        let n = self.n;
        let (state, tau) = (&self.state, &self.tau);
        let stamp = self.epoch + Duration::from_secs_f64(self.sim.time_s());
        let commanded_q = self
            .q_sent
            .as_deref()
            .or(self.held_q.as_deref())
            .unwrap_or(&state.q);
        FriMonitoringMessage {
            header: MessageHeader {
                message_identifier: MONITOR_MESSAGE_ID,
                sequence_counter: self.cycle as u32,
                reflected_sequence_counter: self.client_seq,
            },
            robot_info: Some(RobotInfo {
                number_of_joints: Some(n as i32),
                safety_state: Some(0),
                drive_state: vec![2; n],
                operation_mode: Some(2),
                control_mode: Some(2),
            }),
            monitor_data: Some(MessageMonitorData {
                measured_joint_position: jv(&state.q),
                measured_torque: jv(&self.tau_drive),
                commanded_joint_position: jv(commanded_q),
                commanded_torque: jv(tau),
                external_torque: jv(&state.tau_external),
                timestamp: Some(TimeStamp {
                    sec: stamp.as_secs() as u32,
                    nanosec: stamp.subsec_nanos(),
                }),
            }),
            connection_info: Some(ConnectionInfo {
                session_state: self.session as i32,
                quality: quality(self.misses()) as i32,
                send_period: Some(self.config.send_period_ms),
                receive_multiplier: Some(self.config.receive_multiplier),
            }),
            ipo_data: Some(MessageIpoData {
                joint_position: if commanding {
                    self.held_q.as_deref().and_then(jv)
                } else {
                    None
                },
                client_command_mode: Some(self.config.client_command_mode as i32),
                overlay_type: Some(1),
                tracking_performance: Some(if self.session == SessionState::CommandingActive {
                    1.0
                } else {
                    0.0
                }),
            }),
            end_of_message_data: None,
        }
    }

    /// Wait for the reply to this cycle's message, up to 90 % of the period; whether it came
    /// in time.
    pub(crate) fn await_reply(
        &mut self,
        socket: &UdpSocket,
        period: Duration,
        active_cycle: u64,
    ) -> std::io::Result<bool> {
        let reply_by = Instant::now() + period.mul_f64(0.9);
        let active = self.session == SessionState::CommandingActive;
        let inject = &self.config.inject;
        // at least one look at the socket: a reply already there came in time even if this
        // thread was preempted past the window (the real controller is not)
        let mut first = true;
        while first || Instant::now() < reply_by {
            first = false;
            let now = Instant::now();
            socket.set_read_timeout(Some(
                reply_by
                    .saturating_duration_since(now)
                    .max(Duration::from_micros(10)),
            ))?;
            let Ok((len, _)) = socket.recv_from(&mut self.buf) else {
                return Ok(false);
            };
            let Ok(c) = decode_command(&self.buf[..len], self.n) else {
                continue;
            };
            if inject
                .drop_replies_after
                .is_some_and(|k| active && active_cycle >= k)
            {
                continue;
            }
            let delayed = inject
                .delay_replies
                .filter(|(k, _)| active && active_cycle >= *k);
            if let Some((_, d)) = delayed {
                if Instant::now() + d > reply_by {
                    self.report.late += 1;
                    return Ok(false);
                }
            }
            self.client_seq = c.sequence_counter;
            if c.reflected_sequence_counter == self.cycle as u32 {
                self.report.answered = true;
                if let Some(q) = c.joint_position {
                    let n = self.n;
                    self.q_sent
                        .get_or_insert_with(|| vec![0.0; n])
                        .copy_from_slice(&q);
                }
                if active {
                    self.take_command(&c);
                }
                return Ok(true);
            }
        }
        Ok(false)
    }

    /// Keep what an answer in COMMANDING_ACTIVE commands: the torque, or the joint position.
    pub(crate) fn take_command(&mut self, c: &DecodedCommand) {
        if c.wrench.is_some() && self.report.ended.is_empty() {
            self.report.ended = format!(
                "the client sent a Cartesian wrench: this robot's application runs {} mode and applies no wrench",
                if self.position_mode { "POSITION" } else { "TORQUE" }
            );
            self.session = SessionState::MonitoringWait;
            return;
        }
        if let (false, Some(t)) = (self.position_mode, c.joint_torque) {
            self.tau.copy_from_slice(&t);
        }
        if let (true, Some(q)) = (self.position_mode, c.joint_position) {
            let n = self.n;
            self.q_cmd
                .get_or_insert_with(|| vec![0.0; n])
                .copy_from_slice(&q);
        }
    }

    /// With a [`PhaseLink`]: when the client's phase changed, keep the canvas and mount the
    /// new phase's tool.
    pub(crate) fn follow_phase(&mut self) {
        if let Some(l) = self.link.as_mut() {
            let now = l.phase.load(Ordering::Acquire);
            if now != self.phase {
                snapshot(&self.sim, &mut self.report);
                (l.mount)(now, &mut self.sim);
                self.phase = now;
            }
        }
    }

    /// One active cycle: the robot applies the client torque (plus its own gravity
    /// compensation) for a period, or moves to the commanded position (held over a missed
    /// reply). False when the simulation faulted (the session ends).
    pub(crate) fn step(&mut self, missed: bool) -> bool {
        let active_cycle = self.report.active_cycles;
        self.report.active_cycles += 1;
        if missed {
            self.report.missed += 1;
            if self.report.missed_cycles.len() < 100 {
                self.report.missed_cycles.push(active_cycle);
            }
        }
        if let Some(why) = self.broken_limit(true) {
            self.stop(why);
            return true;
        }
        let stepped = match (self.position_mode, &self.q_cmd) {
            (false, _) => match (&self.impedance, &self.q_sent) {
                // KUKA's controller adds the application's joint impedance about the joint
                // position the client sent with its torque
                (Some((k, d)), Some(q_client)) => {
                    let (q, qd) = (self.sim.q(), self.sim.qd());
                    for i in 0..self.n {
                        self.tau_applied[i] =
                            self.tau[i] + k[i] * (q_client[i] - q[i]) - d[i] * qd[i];
                    }
                    self.sim.command(&self.tau_applied)
                }
                _ => self.sim.command(&self.tau),
            },
            (true, Some(q)) => self.sim.command_position(q),
            (true, None) => {
                let q = self.sim.q().to_vec();
                self.sim.command_position(&q)
            }
        };
        if stepped.is_err() {
            self.report.ended = "the simulation faulted".into();
            return false;
        }
        if let Some(why) = self.broken_limit(false) {
            self.stop(why);
        }
        true
    }

    /// The session state after this cycle (the policy in the module doc).
    pub(crate) fn advance(&mut self) {
        self.in_state_s += self.dt;
        self.cycle += 1;
        let misses = self.misses();
        let good = quality(misses) >= self.config.min_commanding_quality;
        let floor = format!("{:?}", self.config.min_commanding_quality).to_uppercase();
        let c = self.config;
        if !self.report.ended.is_empty() {
            // an ended session stays out of commanding until it closes
            self.session = SessionState::MonitoringWait;
            return;
        }
        self.session = match self.session {
            SessionState::MonitoringWait if good && self.in_state_s > 0.02 => {
                SessionState::MonitoringReady
            }
            SessionState::MonitoringReady if !good => SessionState::MonitoringWait,
            SessionState::MonitoringReady if self.in_state_s > c.monitoring_s => {
                SessionState::CommandingWait
            }
            SessionState::CommandingWait
                if self.in_state_s > c.monitoring_s + c.commanding_wait_s =>
            {
                SessionState::CommandingActive
            }
            SessionState::CommandingWait if !good => {
                self.report.ended = format!("connection quality dropped below {floor} before commanding ({misses} missed replies in the last 100 cycles)");
                SessionState::MonitoringWait
            }
            SessionState::CommandingActive if !good => {
                self.report.ended = format!("connection quality dropped below {floor} ({misses} missed replies in the last 100 cycles)");
                SessionState::MonitoringWait
            }
            s => s,
        };
    }

    /// Whether the session is over: `Some(true)` when no client ever answered, `Some(false)`
    /// when its active time is up or it dropped.
    pub(crate) fn finished(&mut self) -> Option<bool> {
        let done_active = self.report.active_cycles as f64 * self.dt >= self.config.active_s;
        // after a drop, stay in MONITORING_WAIT for a few cycles (the client sees the drop), then close
        if !self.report.ended.is_empty() {
            self.linger += 1;
        }
        let dropped = self.linger > 10;
        // a client that never answers: give up after 2 s of monitoring
        let silent = self.session == SessionState::MonitoringWait
            && self.in_state_s > 2.0
            && self.report.active_cycles == 0;
        (done_active || dropped || silent).then_some(silent)
    }

    /// Close the session: one IDLE message.
    pub(crate) fn close(&mut self, socket: &UdpSocket, last: FriMonitoringMessage, silent: bool) {
        if self.report.ended.is_empty() {
            self.report.ended = if silent {
                "no client answered".into()
            } else {
                "session closed after its active time".into()
            };
        }
        let mut idle = last;
        idle.header.sequence_counter = self.cycle as u32;
        if let Some(ci) = idle.connection_info.as_mut() {
            ci.session_state = SessionState::Idle as i32;
        }
        let _ = socket.send_to(&idle.encode_to_vec(), self.config.client);
    }
}
