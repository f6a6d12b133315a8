//! The robot side of FRI around eda's simulator, for testing clients without a robot.
//!
//! Every send period it sends a monitoring message, waits (up to 90 % of the period) for the
//! reply, and in COMMANDING_ACTIVE steps the simulation one period with the commanded torque
//! (its own gravity compensation added, as the real controller does; the last torque is held
//! over a missed reply). It walks IDLE → MONITORING_WAIT → MONITORING_READY → COMMANDING_WAIT →
//! COMMANDING_ACTIVE and ends with an IDLE message.
//!
//! In POSITION client command mode the arm is an ideal position-controlled one: it is at the
//! commanded joint position a period later (no contact). With a [`PhaseLink`] it follows the
//! client's task phases: mounting each phase's tool and keeping the ink at each phase's end.
//!
//! The robot's time follows its own send period (the simulation advances one send period per
//! cycle, with physics substeps no longer than the task's), whatever the client's period.
//! Monitoring carries what a KUKA controller sends: the measured joint position, the measured
//! torque (ideal sensors at the drives: the commanded torque plus the gravity compensation),
//! the commanded torque and joint position (as the client last sent them), the external torque
//! (the simulated contact's), a time stamp (wall clock at the session's start plus the robot's
//! time), and the interpolator's position.
//!
//! Limits stop the robot as a KUKA controller's safety does: a commanded torque above a joint's
//! effort limit, or a joint past its position or velocity limit after a cycle, brakes the arm
//! (an ideal brake: it stands where it is, at rest), leaves COMMANDING_ACTIVE and ends the
//! session; the report names the joint and the limit. A client that sends a Cartesian wrench
//! ends the session too: only TORQUE and POSITION client command modes are simulated.
//!
//! Connection-quality policy (KUKA's thresholds are not public): over the last 100 cycles, a
//! cycle is *missed* when no reply reflecting its sequence counter arrived within 90 % of the
//! period (a late reply is a missed one). EXCELLENT: no miss; GOOD: at most 2; FAIR: at most 10; POOR: more. Commanding needs
//! GOOD or better: below it the session drops from COMMANDING_ACTIVE to MONITORING_WAIT and the
//! run is over.

use std::collections::VecDeque;
use std::net::{SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use eda::log::LogLayout;
use eda::robot::{PositionRobot, Robot, RobotState};
use eda::run::Log;
use eda_fri::codec::{decode_command, DecodedCommand, MAX_DATAGRAM, MONITOR_MESSAGE_ID};
use eda_sim::SimRobot;
use prost::Message;

use crate::messages::*;

/// Faults to inject, for tests.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Injection {
    /// From this many active cycles on, ignore every reply (as if the client died or the network
    /// dropped them).
    pub drop_replies_after: Option<u64>,
    /// Send this datagram (garbage) instead of the monitoring message at this active cycle.
    pub malformed_at: Option<u64>,
    /// From this many active cycles on, every reply arrives this much later (network latency):
    /// a reply whose delayed arrival falls after the reply window is late, i.e. missed.
    pub delay_replies: Option<(u64, Duration)>,
}

/// How the simulated robot runs.
#[derive(Clone, Debug, PartialEq)]
pub struct SimFriConfig {
    /// Where the client listens.
    pub client: SocketAddr,
    /// Local address (port 0: any).
    pub bind: SocketAddr,
    /// Send period (ms, 1–5 recommended).
    pub send_period_ms: u32,
    /// One reply expected every this many messages.
    pub receive_multiplier: u32,
    /// Time in the monitoring states before the overlay starts (s).
    pub monitoring_s: f64,
    /// Time in COMMANDING_WAIT (s).
    pub commanding_wait_s: f64,
    /// How long COMMANDING_ACTIVE lasts before the session is closed (s).
    pub active_s: f64,
    /// The client command mode of the simulated robot application: `Torque` (the commanded
    /// torque drives the simulation) or `Position` (an ideal position-controlled arm: it is at
    /// the commanded joint position one period later; no contact is simulated).
    pub client_command_mode: ClientCommandMode,
    /// Injected faults.
    pub inject: Injection,
}

impl SimFriConfig {
    /// A torque-mode session on loopback to `client`: every message answered
    /// (receiveMultiplier 1), 0.1 s of monitoring and 0.03 s in COMMANDING_WAIT before
    /// `active_s` of COMMANDING_ACTIVE, no injected faults.
    pub fn loopback(client: SocketAddr, send_period_ms: u32, active_s: f64) -> Self {
        Self {
            client,
            bind: "127.0.0.1:0".parse().expect("valid address"),
            send_period_ms,
            receive_multiplier: 1,
            monitoring_s: 0.1,
            commanding_wait_s: 0.03,
            active_s,
            client_command_mode: ClientCommandMode::Torque,
            inject: Injection::default(),
        }
    }
}

/// Mounts a phase's tool on the simulator.
pub type Mount = Box<dyn FnMut(usize, &mut SimRobot) + Send>;

/// For a client in the same process: which task phase runs now. When it changes the simulated
/// robot snapshots its canvas (the ink at the end of the phase) and calls `mount` (to mount the
/// next phase's tool) before its next step.
pub struct PhaseLink {
    /// The phase index, set by the client when a phase starts.
    pub phase: Arc<AtomicUsize>,
    /// Called with the new phase index.
    pub mount: Mount,
}

impl std::fmt::Debug for PhaseLink {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PhaseLink")
            .field("phase", &self.phase)
            .finish_non_exhaustive()
    }
}

/// What the simulated robot saw.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SimFriReport {
    /// Cycles in COMMANDING_ACTIVE.
    pub active_cycles: u64,
    /// Missed replies while active (late ones included).
    pub missed: u64,
    /// Of those, replies that came but too late (injected delay).
    pub late: u64,
    /// The active cycles that missed their reply (the first 100).
    pub missed_cycles: Vec<u64>,
    /// Why the session ended.
    pub ended: String,
    /// The limit that stopped the robot, when one did (the joint and the limit, named).
    pub limit: Option<String>,
    /// Whether a client ever answered.
    pub answered: bool,
    /// The simulated joint positions at the end (rad).
    pub final_q: Vec<f64>,
    /// The session, one row per cycle: time, state, quality, whether the reply was missed, and
    /// per joint q, the commanded, measured and external torque.
    pub log: Log,
    /// With a [`PhaseLink`] and a canvas: the ink (cells, world x, y points in m) at the end of
    /// each phase.
    pub ink_after_phase: Vec<(usize, Vec<[f64; 2]>)>,
}

fn snapshot(sim: &SimRobot, report: &mut SimFriReport) {
    if let Some(c) = sim.canvas() {
        report.ink_after_phase.push((c.ink_cells(), c.ink_points()));
    }
}

fn quality(misses: usize) -> ConnectionQuality {
    match misses {
        0 => ConnectionQuality::Excellent,
        1..=2 => ConnectionQuality::Good,
        3..=10 => ConnectionQuality::Fair,
        _ => ConnectionQuality::Poor,
    }
}

/// Serve one session with `sim` (blocking; run it in a thread).
pub fn serve(sim: SimRobot, config: &SimFriConfig) -> std::io::Result<SimFriReport> {
    serve_linked(sim, config, None)
}

/// [`serve`], following the client's phases through `link`.
pub fn serve_linked(
    sim: SimRobot,
    config: &SimFriConfig,
    link: Option<PhaseLink>,
) -> std::io::Result<SimFriReport> {
    if config.client_command_mode != ClientCommandMode::Torque
        && config.client_command_mode != ClientCommandMode::Position
    {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!(
                "the {:?} client command mode is not simulated (TORQUE or POSITION are)",
                config.client_command_mode
            ),
        ));
    }
    let mut sim = sim;
    // the robot's time follows its own send period
    sim.set_period(f64::from(config.send_period_ms.max(1)) * 1e-3)
        .map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidInput, e.to_string()))?;
    let socket = UdpSocket::bind(config.bind)?;
    let mut s = Session::new(sim, config, link);
    let period = Duration::from_micros(config.send_period_ms.max(1) as u64 * 1000);
    let start = Instant::now();
    loop {
        let deadline = start + period * (s.cycle as u32 + 1);
        let msg = s.monitoring_message();
        let active_cycle = s.report.active_cycles;
        let bytes = if s.session == SessionState::CommandingActive
            && config.inject.malformed_at == Some(active_cycle)
        {
            vec![0xff, 0x01, 0x02]
        } else {
            msg.encode_to_vec()
        };
        socket.send_to(&bytes, config.client)?;
        let expects_reply = (s.cycle + 1) % config.receive_multiplier.max(1) as u64 == 0;
        let got = expects_reply && s.await_reply(&socket, period, active_cycle)?;
        if expects_reply {
            s.window.push_back(!got);
            if s.window.len() > 100 {
                s.window.pop_front();
            }
        }
        s.follow_phase();
        s.record(expects_reply && !got);
        if s.session == SessionState::CommandingActive && !s.step(expects_reply && !got) {
            break;
        }
        s.advance();
        if let Some(silent) = s.finished() {
            s.close(&socket, msg, silent);
            break;
        }
        let now = Instant::now();
        if now < deadline {
            std::thread::sleep(deadline - now);
        }
    }
    s.report.final_q = s.sim.q().to_vec();
    if s.link.is_some() {
        snapshot(&s.sim, &mut s.report);
    }
    Ok(s.report)
}

/// The robot side's state over one session.
struct Session<'a> {
    sim: SimRobot,
    config: &'a SimFriConfig,
    link: Option<PhaseLink>,
    /// The phase the simulated world is set up for.
    phase: usize,
    n: usize,
    state: RobotState,
    buf: Vec<u8>,
    session: SessionState,
    /// Missed (true) or answered replies of the last 100 cycles that expected one.
    window: VecDeque<bool>,
    report: SimFriReport,
    tau: Vec<f64>,
    q_cmd: Option<Vec<f64>>,
    position_mode: bool,
    client_seq: u32,
    /// The interpolator's position, held from the start of commanding.
    held_q: Option<Vec<f64>>,
    in_state_s: f64,
    cycle: u64,
    /// Cycles since the session was ended (the client sees the drop before the close).
    linger: u32,
    dt: f64,
    /// The joint position the client last sent (rad).
    q_sent: Option<Vec<f64>>,
    /// What the drives apply now: the measured torque (N·m).
    tau_drive: Vec<f64>,
    /// Wall-clock time at the session's start (s, ns since the Unix epoch).
    epoch: Duration,
}

impl<'a> Session<'a> {
    fn new(sim: SimRobot, config: &'a SimFriConfig, link: Option<PhaseLink>) -> Self {
        let n = sim.dof();
        Self {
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
    fn record(&mut self, missed: bool) {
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
    fn broken_limit(&self, before_step: bool) -> Option<String> {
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
        let (q, qd) = (self.sim.q(), self.sim.qd());
        (0..self.n).find_map(|i| {
            let j = &joints[i];
            if q[i] < j.lower || q[i] > j.upper {
                Some(format!(
                    "joint {} at {:.4} rad is past its position limits [{}, {}] rad",
                    i + 1,
                    q[i],
                    j.lower,
                    j.upper
                ))
            } else if qd[i].abs() > j.velocity_limit {
                Some(format!(
                    "joint {} at {:.4} rad/s is past its velocity limit {} rad/s",
                    i + 1,
                    qd[i],
                    j.velocity_limit
                ))
            } else {
                None
            }
        })
    }

    /// Stop for `why`: brake (the arm at rest where it is), leave commanding, end the session.
    fn stop(&mut self, why: String) {
        let q = self.sim.q().to_vec();
        self.sim.set_state(&q, &vec![0.0; self.n]);
        self.report.ended = format!("{why}: the robot braked and left commanding");
        self.report.limit = Some(why);
        self.session = SessionState::MonitoringWait;
    }

    fn misses(&self) -> usize {
        self.window.iter().filter(|m| **m).count()
    }

    /// This cycle's monitoring message, from the simulator's state now.
    fn monitoring_message(&mut self) -> FriMonitoringMessage {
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
    fn await_reply(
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
    fn take_command(&mut self, c: &DecodedCommand) {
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
    fn follow_phase(&mut self) {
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
    fn step(&mut self, missed: bool) -> bool {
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
            (false, _) => self.sim.command(&self.tau),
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
    fn advance(&mut self) {
        self.in_state_s += self.dt;
        self.cycle += 1;
        let misses = self.misses();
        let good = quality(misses) >= ConnectionQuality::Good;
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
                self.report.ended = format!("connection quality dropped below GOOD before commanding ({misses} missed replies in the last 100 cycles)");
                SessionState::MonitoringWait
            }
            SessionState::CommandingActive if !good => {
                self.report.ended = format!("connection quality dropped below GOOD ({misses} missed replies in the last 100 cycles)");
                SessionState::MonitoringWait
            }
            s => s,
        };
    }

    /// Whether the session is over: `Some(true)` when no client ever answered, `Some(false)`
    /// when its active time is up or it dropped.
    fn finished(&mut self) -> Option<bool> {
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
    fn close(&mut self, socket: &UdpSocket, last: FriMonitoringMessage, silent: bool) {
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
