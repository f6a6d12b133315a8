//! What a simulated FRI session is configured with (the faults to inject, the phase link to a
//! client's task) and what it reports, and the connection-quality policy's grades; shared by
//! [`crate::robot`], which serves the session, and the session's states.

use std::net::SocketAddr;
use std::time::Duration;

use eda::run::Log;
pub use eda_sim::robot_side::{PhaseLink, Stop};
use eda_sim::SimRobot;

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
    /// TORQUE mode: the joint impedance controller the robot application runs under the
    /// overlay (KUKA's `JointImpedanceControlMode`; robot/kuka's application: stiffness 0).
    pub joint_impedance: JointImpedance,
    /// Injected faults.
    pub inject: Injection,
    /// When set, the session ends at the next cycle as at its end (one IDLE message), and
    /// the report says so: SIGINT or SIGTERM to `eda sim-robot`.
    pub stop: Stop,
}

/// The robot application's joint impedance under a TORQUE overlay, as KUKA's controller adds
/// it to the client's torque: τ = τ_client + K (q_client − q) − D q̇, with q_client the joint
/// position the client sends with its torque, and D = 2 ζ √(K m) per joint, where m is the
/// joint's inertia (the mass matrix's diagonal, armature included) where the session starts:
/// KUKA's damping is a damping ratio (Lehr's, 0.1 to 1), not a damping.
#[derive(Clone, Debug, PartialEq)]
pub struct JointImpedance {
    /// Stiffness per joint (N·m/rad, at least 0), or one for every joint; default 0.
    pub stiffness_nm_per_rad: Vec<f64>,
    /// Damping ratio per joint (0.1 to 1), or one for every joint; default 0.7 (KUKA's), which
    /// has no effect at stiffness 0.
    pub damping_ratio: Vec<f64>,
}

impl Default for JointImpedance {
    fn default() -> Self {
        Self {
            stiffness_nm_per_rad: vec![0.0],
            damping_ratio: vec![0.7],
        }
    }
}

impl JointImpedance {
    /// Stiffness and damping (N·m·s/rad) per joint for an arm of `n` joints whose inertia
    /// about each joint is `inertia`, or why the values are refused.
    pub fn gains(&self, inertia: &[f64]) -> Result<(Vec<f64>, Vec<f64>), String> {
        let n = inertia.len();
        let per_joint = |v: &[f64], what: &str| -> Result<Vec<f64>, String> {
            match v.len() {
                1 => Ok(vec![v[0]; n]),
                k if k == n => Ok(v.to_vec()),
                k => Err(format!(
                    "{k} joint {what} values for an arm of {n} joints (give 1 or {n})"
                )),
            }
        };
        let k = per_joint(&self.stiffness_nm_per_rad, "stiffness")?;
        let zeta = per_joint(&self.damping_ratio, "damping ratio")?;
        if let Some(s) = k
            .iter()
            .find(|s| !(s.is_finite() && **s >= 0.0 && **s <= 5000.0))
        {
            return Err(format!(
                "joint stiffness {s} N·m/rad: KUKA's joint impedance takes 0 to 5000"
            ));
        }
        if let Some(z) = zeta.iter().find(|z| !(**z >= 0.1 && **z <= 1.0)) {
            return Err(format!(
                "joint damping ratio {z}: KUKA's joint impedance takes 0.1 to 1"
            ));
        }
        let d = (0..n)
            .map(|i| 2.0 * zeta[i] * (k[i] * inertia[i]).sqrt())
            .collect();
        Ok((k, d))
    }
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
            joint_impedance: JointImpedance::default(),
            inject: Injection::default(),
            stop: Stop::default(),
        }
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

impl eda_sim::robot_side::InkReport for SimFriReport {
    fn ink_after_phase(&self) -> &[(usize, Vec<[f64; 2]>)] {
        &self.ink_after_phase
    }
}
