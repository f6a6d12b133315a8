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
//! GOOD or better (`SimFriConfig::min_commanding_quality`): below it the session drops from
//! COMMANDING_ACTIVE to MONITORING_WAIT and the run is over.

use std::net::{SocketAddr, UdpSocket};
use std::sync::atomic::AtomicUsize;
use std::sync::Arc;
use std::time::{Duration, Instant};

use eda::run::Log;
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
    /// From active cycle `.0`, lose `.1` monitoring messages in the network (not sent; those
    /// cycles get no reply and count as missed): a dropout burst.
    pub lose_monitoring: Option<(u64, u64)>,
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
    /// The lowest connection quality at which commanding goes on (KUKA's application sets
    /// it; default GOOD): below it the session drops out of COMMANDING_ACTIVE.
    pub min_commanding_quality: ConnectionQuality,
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
            min_commanding_quality: ConnectionQuality::Good,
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

pub(crate) fn snapshot(sim: &SimRobot, report: &mut SimFriReport) {
    if let Some(c) = sim.canvas() {
        report.ink_after_phase.push((c.ink_cells(), c.ink_points()));
    }
}

pub(crate) fn quality(misses: usize) -> ConnectionQuality {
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
    let mut s = crate::session::Session::new(sim, config, link);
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
        let lost = s.session == SessionState::CommandingActive
            && config
                .inject
                .lose_monitoring
                .is_some_and(|(a, n)| (a..a + n).contains(&active_cycle));
        if !lost {
            socket.send_to(&bytes, config.client)?;
        }
        let expects_reply = (s.cycle + 1) % config.receive_multiplier.max(1) as u64 == 0;
        let got = expects_reply && !lost && s.await_reply(&socket, period, active_cycle)?;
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
