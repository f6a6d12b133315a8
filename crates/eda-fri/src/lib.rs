//! # eda-fri: the KUKA Fast Robot Interface wire protocol
//!
//! The FRI 1.x messages (`FRIMonitoringMessage` from the robot, `FRICommandMessage` to it) as
//! proto2 structs written by hand for prost from the documented field tables (no protoc, no code
//! from KUKA's SDK), with the encodings that KUKA's own encoder produces: joint values unpacked,
//! Cartesian vectors packed, required fields always present. [`codec`] builds command datagrams
//! and decodes monitoring datagrams, rejecting anything malformed with an error, never a panic.
//!
//! [`FriRobot`] is the UDP client behind eda's `Robot` trait; [`sim_robot::serve`] is the robot
//! side around eda's simulator, so that clients are tested over the real protocol on loopback.
//! [`task::run_task_over_fri`] runs a task file's phases over one session, torque- or
//! position-actuated (paper Sec. V), with the same phase runner as the simulator.

mod client;
pub mod codec;
pub mod messages;
pub mod realtime;
pub mod sim_robot;
pub mod task;
mod wire;

pub use client::{FriConfig, FriRobot, SessionReport};

pub use codec::{
    decode_command, decode_monitoring, encode_command, Command, DecodedCommand, FriError, JointVec,
    Monitoring, COMMAND_MESSAGE_ID, MAX_DATAGRAM, MAX_JOINTS, MONITOR_MESSAGE_ID,
};
pub use messages::{ClientCommandMode, ConnectionQuality, SessionState};
