//! A full 7-joint monitoring message (every field FRI 1.x sends in COMMANDING_ACTIVE), shared by
//! the tests and the codec bench.
#![allow(dead_code)]

use eda_fri::messages::*;
use eda_fri::MONITOR_MESSAGE_ID;

/// Sequence 42, reflecting 3, COMMANDING_ACTIVE, EXCELLENT, 1 ms, torque mode.
pub fn full_monitoring(q: &[f64], tau: &[f64]) -> FriMonitoringMessage {
    let jv = |v: &[f64]| Some(JointValues { value: v.to_vec() });
    FriMonitoringMessage {
        header: MessageHeader {
            message_identifier: MONITOR_MESSAGE_ID,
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
