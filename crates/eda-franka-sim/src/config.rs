//! What the simulated Franka controller is configured with and what it reports.

use std::net::SocketAddr;
use std::time::Duration;

pub use eda_sim::robot_side::Stop;

/// FCI's rule for lost commands: this many in a row stop the motion with the
/// `communication_constraints_violation` reflex (libfranka's troubleshooting notes; the robot
/// holds the last command meanwhile).
pub const LOST_COMMANDS_IN_A_ROW: u32 = 20;

/// FCI's limit on the rate of the commanded torque (N·m/s per joint): faster changes stop the
/// motion with `controller_torque_discontinuity` (libfranka's `kMaxTorqueRate`).
pub const MAX_TORQUE_RATE_NM_S: f64 = 1000.0;

/// The collision thresholds the controller starts with (N·m per joint, upper nominal), until a
/// client sets its own with SetCollisionBehavior: libfranka's examples' values.
pub const DEFAULT_COLLISION_NM: [f64; 7] = [20.0; 7];

/// Faults to inject, for tests.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Injection {
    /// From this many cycles of a motion on, ignore every command (as if the client died or
    /// the network dropped them): lost packets.
    pub drop_commands_after: Option<u64>,
}

/// How the simulated controller runs.
#[derive(Clone, Debug, PartialEq)]
pub struct SimFciConfig {
    /// Where the command connection listens (FCI's TCP port is 1337; port 0: any).
    pub bind: SocketAddr,
    /// The robot description GetRobotModel serves (the URDF of the simulated arm).
    pub urdf: String,
    /// Serve this many client connections, then return (none: until stopped).
    pub sessions: Option<usize>,
    /// Give up when no client connects within this long (none: wait until stopped).
    pub accept_timeout: Option<Duration>,
    /// Injected faults.
    pub inject: Injection,
    /// When set, the controller ends its connection at the next cycle and returns: SIGINT or
    /// SIGTERM to `eda sim-robot --fci`.
    pub stop: Stop,
}

impl SimFciConfig {
    /// One connection on loopback (any port), serving `urdf`, no injected faults.
    pub fn loopback(urdf: String) -> Self {
        Self {
            bind: "127.0.0.1:0".parse().expect("valid address"),
            urdf,
            sessions: Some(1),
            accept_timeout: Some(Duration::from_secs(10)),
            inject: Injection::default(),
            stop: Stop::default(),
        }
    }
}

/// What the simulated controller saw.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SimFciReport {
    /// Client connections served.
    pub sessions: usize,
    /// Torque-control motions started.
    pub motions: usize,
    /// Cycles (ms) inside motions.
    pub motion_cycles: u64,
    /// Commands lost inside motions (none came for a state within the cycle).
    pub lost_commands: u64,
    /// Each reflex that stopped a motion: FCI's error name, the joint and the value, named.
    pub reflexes: Vec<String>,
    /// Automatic error recoveries that cleared a reflex.
    pub recoveries: usize,
    /// Commands the controller refused, and why.
    pub refused: Vec<String>,
    /// How the last connection ended.
    pub ended: String,
    /// The simulated joint positions at the end (rad).
    pub final_q: Vec<f64>,
    /// With a phase link and a canvas: the ink (cells, world x, y points in m) at the end of
    /// each phase.
    pub ink_after_phase: Vec<(usize, Vec<[f64; 2]>)>,
}

impl eda_sim::robot_side::InkReport for SimFciReport {
    fn ink_after_phase(&self) -> &[(usize, Vec<[f64; 2]>)] {
        &self.ink_after_phase
    }
}
