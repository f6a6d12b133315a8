//! What a client is told ([`FriConfig`]) and what it reports of its session
//! ([`SessionReport`]), shared by the session's walk (`client.rs`) and its socket (`link.rs`).

use std::net::SocketAddr;

#[cfg(doc)]
use eda::robot::{PositionRobot, Robot};

use crate::protocol::ClientCommandMode;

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
