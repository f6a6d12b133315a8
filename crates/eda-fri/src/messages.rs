//! FRI 1.14–1.16 messages, field numbers and labels as documented (shared/docs/fri-protocol.md
//! §1.3); FRI 2.x messages decode with this schema (new fields are skipped). The IO and
//! transformation parts are left out: eda does not use them, and prost skips them on decoding.
#![allow(missing_docs)]

/// Joint values: encoded **unpacked**, one tag per value (what KUKA's encoder writes).
#[derive(Clone, PartialEq, prost::Message)]
pub struct JointValues {
    #[prost(double, repeated, packed = "false", tag = "1")]
    pub value: Vec<f64>,
}

#[derive(Clone, PartialEq, prost::Message)]
pub struct TimeStamp {
    #[prost(uint32, required, tag = "1")]
    pub sec: u32,
    #[prost(uint32, required, tag = "2")]
    pub nanosec: u32,
}

/// A Cartesian vector: encoded **packed**.
#[derive(Clone, PartialEq, prost::Message)]
pub struct CartesianVector {
    #[prost(double, repeated, packed = "true", tag = "1")]
    pub element: Vec<f64>,
}

#[derive(Clone, PartialEq, prost::Message)]
pub struct Checksum {
    #[prost(int32, optional, tag = "1")]
    pub crc32: Option<i32>,
}

#[derive(Clone, PartialEq, prost::Message)]
pub struct MessageHeader {
    #[prost(uint32, required, tag = "1")]
    pub message_identifier: u32,
    #[prost(uint32, required, tag = "2")]
    pub sequence_counter: u32,
    #[prost(uint32, required, tag = "3")]
    pub reflected_sequence_counter: u32,
}

#[derive(Clone, PartialEq, prost::Message)]
pub struct ConnectionInfo {
    #[prost(enumeration = "SessionState", required, tag = "1")]
    pub session_state: i32,
    #[prost(enumeration = "ConnectionQuality", required, tag = "2")]
    pub quality: i32,
    #[prost(uint32, optional, tag = "3")]
    pub send_period: Option<u32>,
    #[prost(uint32, optional, tag = "4")]
    pub receive_multiplier: Option<u32>,
}

#[derive(Clone, PartialEq, prost::Message)]
pub struct RobotInfo {
    #[prost(int32, optional, tag = "1")]
    pub number_of_joints: Option<i32>,
    #[prost(int32, optional, tag = "2")]
    pub safety_state: Option<i32>,
    #[prost(int32, repeated, packed = "false", tag = "5")]
    pub drive_state: Vec<i32>,
    #[prost(int32, optional, tag = "6")]
    pub operation_mode: Option<i32>,
    #[prost(int32, optional, tag = "7")]
    pub control_mode: Option<i32>,
}

#[derive(Clone, PartialEq, prost::Message)]
pub struct MessageMonitorData {
    #[prost(message, optional, tag = "1")]
    pub measured_joint_position: Option<JointValues>,
    #[prost(message, optional, tag = "2")]
    pub measured_torque: Option<JointValues>,
    /// Removed in FRI 2.x.
    #[prost(message, optional, tag = "3")]
    pub commanded_joint_position: Option<JointValues>,
    #[prost(message, optional, tag = "4")]
    pub commanded_torque: Option<JointValues>,
    #[prost(message, optional, tag = "5")]
    pub external_torque: Option<JointValues>,
    #[prost(message, optional, tag = "15")]
    pub timestamp: Option<TimeStamp>,
}

#[derive(Clone, PartialEq, prost::Message)]
pub struct MessageIpoData {
    #[prost(message, optional, tag = "1")]
    pub joint_position: Option<JointValues>,
    #[prost(enumeration = "ClientCommandMode", optional, tag = "10")]
    pub client_command_mode: Option<i32>,
    #[prost(int32, optional, tag = "11")]
    pub overlay_type: Option<i32>,
    #[prost(double, optional, tag = "12")]
    pub tracking_performance: Option<f64>,
}

#[derive(Clone, PartialEq, prost::Message)]
pub struct MessageCommandData {
    #[prost(message, optional, tag = "1")]
    pub joint_position: Option<JointValues>,
    #[prost(message, optional, tag = "2")]
    pub cartesian_wrench_feed_forward: Option<CartesianVector>,
    #[prost(message, optional, tag = "3")]
    pub joint_torque: Option<JointValues>,
}

#[derive(Clone, PartialEq, prost::Message)]
pub struct MessageEndOf {
    #[prost(int32, optional, tag = "1")]
    pub message_length: Option<i32>,
    #[prost(message, optional, tag = "2")]
    pub message_checksum: Option<Checksum>,
}

/// Robot → client.
#[derive(Clone, PartialEq, prost::Message)]
pub struct FriMonitoringMessage {
    #[prost(message, required, tag = "1")]
    pub header: MessageHeader,
    #[prost(message, optional, tag = "2")]
    pub robot_info: Option<RobotInfo>,
    #[prost(message, optional, tag = "3")]
    pub monitor_data: Option<MessageMonitorData>,
    #[prost(message, optional, tag = "4")]
    pub connection_info: Option<ConnectionInfo>,
    #[prost(message, optional, tag = "5")]
    pub ipo_data: Option<MessageIpoData>,
    #[prost(message, optional, tag = "15")]
    pub end_of_message_data: Option<MessageEndOf>,
}

/// Client → robot.
#[derive(Clone, PartialEq, prost::Message)]
pub struct FriCommandMessage {
    #[prost(message, required, tag = "1")]
    pub header: MessageHeader,
    #[prost(message, optional, tag = "2")]
    pub command_data: Option<MessageCommandData>,
    #[prost(message, optional, tag = "15")]
    pub end_of_message_data: Option<MessageEndOf>,
}

/// FRISessionState.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, prost::Enumeration)]
#[repr(i32)]
pub enum SessionState {
    Idle = 0,
    MonitoringWait = 1,
    MonitoringReady = 2,
    CommandingWait = 3,
    CommandingActive = 4,
}

/// FRIConnectionQuality.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, prost::Enumeration)]
#[repr(i32)]
pub enum ConnectionQuality {
    Poor = 0,
    Fair = 1,
    Good = 2,
    Excellent = 3,
}

/// ClientCommandMode (CARTESIAN_POSE = 4 exists in 2.x only).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, prost::Enumeration)]
#[repr(i32)]
pub enum ClientCommandMode {
    NoCommandMode = 0,
    Position = 1,
    Wrench = 2,
    Torque = 3,
    CartesianPose = 4,
}
