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

use eda::robot::{PositionRobot, Robot, RobotState};
use eda_sim::SimRobot;
use prost::Message;

use crate::codec::{decode_command, MAX_DATAGRAM, MONITOR_MESSAGE_ID};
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
    /// The simulated joint positions at the end (rad).
    pub final_q: Vec<f64>,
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
    mut sim: SimRobot,
    config: &SimFriConfig,
    mut link: Option<PhaseLink>,
) -> std::io::Result<SimFriReport> {
    let mut phase = link.as_ref().map_or(0, |l| l.phase.load(Ordering::Acquire));
    let socket = UdpSocket::bind(config.bind)?;
    let n = sim.dof();
    let period = Duration::from_micros(config.send_period_ms.max(1) as u64 * 1000);
    let mut state = RobotState::new(n);
    let mut buf = vec![0u8; MAX_DATAGRAM + 1];
    let mut session = SessionState::MonitoringWait;
    let mut window: VecDeque<bool> = VecDeque::with_capacity(101);
    let mut report = SimFriReport::default();
    let mut tau = vec![0.0; n];
    let mut q_cmd: Option<Vec<f64>> = None;
    let position_mode = config.client_command_mode == ClientCommandMode::Position;
    let mut client_seq = 0u32;
    let mut held_q: Option<Vec<f64>> = None;
    let (mut in_state_s, mut cycle) = (0.0, 0u64);
    let mut linger = 0u32;
    let dt = config.send_period_ms as f64 * 1e-3;
    let start = Instant::now();
    loop {
        let deadline = start + period * (cycle as u32 + 1);
        let _ = sim.read(&mut state);
        let commanding = matches!(
            session,
            SessionState::CommandingWait | SessionState::CommandingActive
        );
        if commanding && held_q.is_none() {
            held_q = Some(state.q.clone());
        }
        let jv = |v: &[f64]| Some(JointValues { value: v.to_vec() });
        let misses = window.iter().filter(|m| **m).count();
        let msg = FriMonitoringMessage {
            header: MessageHeader {
                message_identifier: MONITOR_MESSAGE_ID,
                sequence_counter: cycle as u32,
                reflected_sequence_counter: client_seq,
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
                measured_torque: jv(&tau),
                commanded_joint_position: jv(held_q.as_deref().unwrap_or(&state.q)),
                commanded_torque: jv(&tau),
                external_torque: jv(&state.tau_external),
                timestamp: None,
            }),
            connection_info: Some(ConnectionInfo {
                session_state: session as i32,
                quality: quality(misses) as i32,
                send_period: Some(config.send_period_ms),
                receive_multiplier: Some(config.receive_multiplier),
            }),
            ipo_data: Some(MessageIpoData {
                joint_position: if commanding {
                    held_q.as_deref().and_then(jv)
                } else {
                    None
                },
                client_command_mode: Some(config.client_command_mode as i32),
                overlay_type: Some(1),
                tracking_performance: Some(if session == SessionState::CommandingActive {
                    1.0
                } else {
                    0.0
                }),
            }),
            end_of_message_data: None,
        };
        let active_cycle = report.active_cycles;
        let bytes = if session == SessionState::CommandingActive
            && config.inject.malformed_at == Some(active_cycle)
        {
            vec![0xff, 0x01, 0x02]
        } else {
            msg.encode_to_vec()
        };
        socket.send_to(&bytes, config.client)?;
        // wait for the reply to this message, up to 90 % of the period
        let expects_reply = (cycle + 1) % config.receive_multiplier.max(1) as u64 == 0;
        let reply_by = Instant::now() + period.mul_f64(0.9);
        let mut got = false;
        // at least one look at the socket: a reply already there came in time even if this
        // thread was preempted past the window (the real controller is not)
        let mut first = true;
        while expects_reply && (first || Instant::now() < reply_by) {
            first = false;
            let now = Instant::now();
            socket.set_read_timeout(Some(
                reply_by
                    .saturating_duration_since(now)
                    .max(Duration::from_micros(10)),
            ))?;
            let Ok((len, _)) = socket.recv_from(&mut buf) else {
                break;
            };
            let Ok(c) = decode_command(&buf[..len], n) else {
                continue;
            };
            if config
                .inject
                .drop_replies_after
                .is_some_and(|k| session == SessionState::CommandingActive && active_cycle >= k)
            {
                continue;
            }
            let delayed = config
                .inject
                .delay_replies
                .filter(|(k, _)| session == SessionState::CommandingActive && active_cycle >= *k);
            if let Some((_, d)) = delayed {
                if Instant::now() + d > reply_by {
                    report.late += 1;
                    break;
                }
            }
            client_seq = c.sequence_counter;
            if c.reflected_sequence_counter == cycle as u32 {
                if session == SessionState::CommandingActive {
                    if let (false, Some(t)) = (position_mode, c.joint_torque) {
                        tau.copy_from_slice(&t);
                    }
                    if let (true, Some(q)) = (position_mode, c.joint_position) {
                        q_cmd
                            .get_or_insert_with(|| vec![0.0; n])
                            .copy_from_slice(&q);
                    }
                }
                got = true;
                break;
            }
        }
        if expects_reply {
            window.push_back(!got);
            if window.len() > 100 {
                window.pop_front();
            }
        }
        let misses = window.iter().filter(|m| **m).count();
        if let Some(l) = link.as_mut() {
            let now = l.phase.load(Ordering::Acquire);
            if now != phase {
                snapshot(&sim, &mut report);
                (l.mount)(now, &mut sim);
                phase = now;
            }
        }
        if session == SessionState::CommandingActive {
            report.active_cycles += 1;
            if expects_reply && !got {
                report.missed += 1;
                if report.missed_cycles.len() < 100 {
                    report.missed_cycles.push(active_cycle);
                }
            }
            // the robot applies the client torque (plus its own gravity compensation) for a
            // period, or moves to the commanded position (held over a missed reply)
            let stepped = match (position_mode, &q_cmd) {
                (false, _) => sim.command(&tau),
                (true, Some(q)) => sim.command_position(q),
                (true, None) => {
                    let q = sim.q().to_vec();
                    sim.command_position(&q)
                }
            };
            if stepped.is_err() {
                report.ended = "the simulation faulted".into();
                break;
            }
        }
        in_state_s += dt;
        cycle += 1;
        let good = quality(misses) >= ConnectionQuality::Good;
        session = match session {
            SessionState::MonitoringWait if good && in_state_s > 0.02 => {
                SessionState::MonitoringReady
            }
            SessionState::MonitoringReady if !good => SessionState::MonitoringWait,
            SessionState::MonitoringReady if in_state_s > config.monitoring_s => {
                SessionState::CommandingWait
            }
            SessionState::CommandingWait
                if in_state_s > config.monitoring_s + config.commanding_wait_s =>
            {
                SessionState::CommandingActive
            }
            SessionState::CommandingWait if !good => {
                report.ended = format!("connection quality dropped below GOOD before commanding ({misses} missed replies in the last 100 cycles)");
                SessionState::MonitoringWait
            }
            SessionState::CommandingActive if !good => {
                report.ended = format!("connection quality dropped below GOOD ({misses} missed replies in the last 100 cycles)");
                SessionState::MonitoringWait
            }
            s => s,
        };
        let done_active = report.active_cycles as f64 * dt >= config.active_s;
        // after a drop, stay in MONITORING_WAIT for a few cycles (the client sees the drop), then close
        if !report.ended.is_empty() {
            linger += 1;
        }
        let dropped = linger > 10;
        // a client that never answers: give up after 2 s of monitoring
        let silent = session == SessionState::MonitoringWait
            && in_state_s > 2.0
            && report.active_cycles == 0;
        if done_active || dropped || silent {
            if report.ended.is_empty() {
                report.ended = if silent {
                    "no client answered".into()
                } else {
                    "session closed after its active time".into()
                };
            }
            // close the session: one IDLE message
            let mut idle = msg;
            idle.header.sequence_counter = cycle as u32;
            if let Some(ci) = idle.connection_info.as_mut() {
                ci.session_state = SessionState::Idle as i32;
            }
            let _ = socket.send_to(&idle.encode_to_vec(), config.client);
            break;
        }
        let now = Instant::now();
        if now < deadline {
            std::thread::sleep(deadline - now);
        }
    }
    report.final_q = sim.q().to_vec();
    if link.is_some() {
        snapshot(&sim, &mut report);
    }
    Ok(report)
}
