//! FRI 1.14–1.16 messages, field numbers and labels as KUKA documents them (the message tables of
//! §1.3); FRI 2.x messages decode with this schema (new fields are skipped). The IO and
//! transformation parts are left out: eda does not use them, and prost skips them on decoding.
#![allow(missing_docs)]

pub use eda_fri::protocol::{ClientCommandMode, ConnectionQuality, SessionState};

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

/// A full 7-joint monitoring message: every field FRI 1.x sends in COMMANDING_ACTIVE, with
/// sequence 42 reflecting 3, EXCELLENT quality, a 1 ms period, torque mode (for tests and
/// benches of the codec).
pub fn full_monitoring(q: &[f64], tau: &[f64]) -> FriMonitoringMessage {
    let jv = |v: &[f64]| Some(JointValues { value: v.to_vec() });
    FriMonitoringMessage {
        header: MessageHeader {
            message_identifier: eda_fri::MONITOR_MESSAGE_ID,
            sequence_counter: 42,
            reflected_sequence_counter: 3,
        },
        robot_info: Some(RobotInfo {
            number_of_joints: Some(7),
            safety_state: Some(0),
            drive_state: vec![2; 7],
            operation_mode: Some(2),
            control_mode: Some(2),
        }),
        monitor_data: Some(MessageMonitorData {
            measured_joint_position: jv(q),
            measured_torque: jv(tau),
            commanded_joint_position: jv(q),
            commanded_torque: jv(tau),
            external_torque: jv(&[0.0; 7]),
            timestamp: Some(TimeStamp {
                sec: 1_765_000_000,
                nanosec: 123_456_789,
            }),
        }),
        connection_info: Some(ConnectionInfo {
            session_state: 4,
            quality: 3,
            send_period: Some(1),
            receive_multiplier: Some(1),
        }),
        ipo_data: Some(MessageIpoData {
            joint_position: jv(q),
            client_command_mode: Some(3),
            overlay_type: Some(1),
            tracking_performance: Some(1.0),
        }),
        end_of_message_data: None,
    }
}
