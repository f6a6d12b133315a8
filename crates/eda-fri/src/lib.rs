//! # eda-fri: the KUKA Fast Robot Interface, client side
//!
//! The FRI 1.x messages (`FRIMonitoringMessage` from the robot, `FRICommandMessage` to it) read
//! and written by an allocation-free protobuf codec ([`codec`], over fixed buffers) with the
//! encodings that KUKA's own encoder produces: joint values unpacked, Cartesian vectors packed,
//! required fields always present. Anything malformed is an error, never a panic; the codec is
//! held to prost's by differential tests in `eda-fri-sim`, which owns the reference messages.
//!
//! [`FriRobot`] is the UDP client behind eda's `Robot` trait; [`task::run_task_over_fri`] runs
//! a task file's phases over one session through `eda-task`'s runner, torque- or
//! position-actuated (paper Sec. V). Nothing here knows the simulator: `eda-fri-sim` is the
//! simulated robot side.

mod client;
pub mod codec;
mod config;
mod dropout;
mod link;
pub mod protocol;
pub mod realtime;
pub mod task;
mod wire;

pub use client::{FriConfig, FriRobot, SessionReport};
pub use dropout::{DROPOUT_DAMPING_NMS_PER_RAD, DROPOUT_RECOVERY_CYCLES};

pub use codec::{
    decode_command, decode_monitoring, encode_command, Command, DecodedCommand, FriError, JointVec,
    Monitoring, COMMAND_MESSAGE_ID, MAX_DATAGRAM, MAX_JOINTS, MONITOR_MESSAGE_ID,
};
pub use protocol::{ClientCommandMode, ConnectionQuality, SessionState};
