#![allow(missing_docs)]
//! Golden bytes built from the documented encoding rules and decoder rejections (the
//! differential tests against prost are in eda-fri-sim, which owns the reference messages).

use eda_fri::{
    decode_command, decode_monitoring, ClientCommandMode, Command, ConnectionQuality, FriError,
    SessionState, COMMAND_MESSAGE_ID, MONITOR_MESSAGE_ID,
};

mod client;
mod wire_rules;
use wire_rules::*;

#[test]
fn header_only_command_is_the_documented_10_bytes() {
    let out = encode(&Command {
        sequence_counter: 0,
        reflected_sequence_counter: 0,
        joint_position: None,
        joint_torque: None,
        wrench: None,
    })
    .unwrap();
    assert_eq!(
        out,
        [0x0a, 0x08, 0x08, 0x81, 0x80, 0x0d, 0x10, 0x00, 0x18, 0x00]
    );
}

#[test]
fn torque_command_matches_the_encoding_rules_byte_for_byte() {
    let mut expect = Vec::new();
    nested(1, &header(COMMAND_MESSAGE_ID, 5, 77), &mut expect);
    let mut data = Vec::new();
    nested(1, &joint_values(&Q), &mut data);
    nested(3, &joint_values(&TAU), &mut data);
    nested(2, &data, &mut expect);
    let out = encode(&Command {
        sequence_counter: 5,
        reflected_sequence_counter: 77,
        joint_position: Some(&Q),
        joint_torque: Some(&TAU),
        wrench: None,
    })
    .unwrap();
    assert_eq!(out, expect);
    assert_eq!(
        out.len(),
        143,
        "the documented size of a 7-joint torque command"
    );
    // joint values are unpacked: tag 0x09 before every double
    assert_eq!(&out[13..16], &[0x0a, 0x3f, 0x09]);
    let c = decode_command(&out, 7).unwrap();
    assert_eq!((c.sequence_counter, c.reflected_sequence_counter), (5, 77));
    assert_eq!(&*c.joint_position.unwrap(), &Q[..]);
    assert_eq!(&*c.joint_torque.unwrap(), &TAU[..]);
}

#[test]
fn wrench_is_packed() {
    let w = [1.0, 2.0, 3.0, 0.1, 0.2, 0.3];
    let out = encode(&Command {
        sequence_counter: 1,
        reflected_sequence_counter: 1,
        joint_position: None,
        joint_torque: None,
        wrench: Some(&w),
    })
    .unwrap();
    let mut vec = Vec::new();
    key(1, 2, &mut vec);
    varint(48, &mut vec);
    for x in w {
        vec.extend_from_slice(&x.to_le_bytes());
    }
    let mut data = Vec::new();
    nested(2, &vec, &mut data);
    let mut expect = Vec::new();
    nested(1, &header(COMMAND_MESSAGE_ID, 1, 1), &mut expect);
    nested(2, &data, &mut expect);
    assert_eq!(out, expect);
    // commandData (12 34), then the wrench as documented: 12 32 0a 30 <48 packed bytes>
    assert_eq!(&out[10..16], &[0x12, 0x34, 0x12, 0x32, 0x0a, 0x30]);
}

#[test]
fn full_monitoring_message_round_trips_and_decodes() {
    let bytes = monitoring_bytes(4, 42, &Q);
    eprintln!("full monitoring message: {} bytes", bytes.len());
    let m = decode_monitoring(&bytes, 7).unwrap();
    assert_eq!(m.session_state, SessionState::CommandingActive);
    assert_eq!(m.quality, ConnectionQuality::Excellent);
    assert_eq!(m.sequence_counter, 42);
    assert_eq!(&*m.measured_q, &Q[..]);
    assert_eq!(m.ipo_q.as_deref(), Some(&Q[..]));
    assert_eq!(m.client_command_mode, Some(ClientCommandMode::Torque));
    assert_eq!(m.timestamp, Some((1_765_000_000, 123_456_789)));
    // packed joint values (what proto3 encoders write) are accepted too
    let mut packed = Vec::new();
    nested(1, &header(MONITOR_MESSAGE_ID, 1, 0), &mut packed);
    let mut q = Vec::new();
    key(1, 2, &mut q);
    varint(56, &mut q);
    for x in Q {
        q.extend_from_slice(&x.to_le_bytes());
    }
    let mut data = Vec::new();
    nested(1, &q, &mut data);
    nested(3, &data, &mut packed);
    let mut info = Vec::new();
    uint(1, 1, &mut info);
    uint(2, 2, &mut info);
    nested(4, &info, &mut packed);
    assert_eq!(&*decode_monitoring(&packed, 7).unwrap().measured_q, &Q[..]);
    // an FRI 2.x field (monitorData.measuredCartesianPose = 9) is skipped
    let mut v2 = monitoring_bytes(2, 7, &Q);
    let mut extra = Vec::new();
    nested(9, &[0x0a, 0x01, b'x'], &mut extra);
    v2.extend_from_slice(&{
        let mut d = Vec::new();
        nested(3, &extra, &mut d);
        d
    });
    assert_eq!(
        decode_monitoring(&v2, 7).unwrap().session_state,
        SessionState::MonitoringReady
    );
}

#[test]
fn the_decoder_rejects_bad_datagrams() {
    let good = monitoring_bytes(2, 1, &Q);
    assert!(
        matches!(
            decode_monitoring(&good[..good.len() - 5], 7),
            Err(FriError::Malformed(_))
        ),
        "truncated"
    );
    assert_eq!(
        decode_monitoring(&vec![0u8; 1501], 7),
        Err(FriError::Oversized(1501))
    );
    assert!(decode_monitoring(&[], 7).is_err());
    let mut wrong_id = Vec::new();
    nested(1, &header(COMMAND_MESSAGE_ID, 1, 1), &mut wrong_id);
    assert!(matches!(
        decode_monitoring(&wrong_id, 7),
        Err(FriError::WrongIdentifier { .. })
    ));
    assert!(matches!(
        decode_monitoring(&monitoring_bytes(2, 1, &Q[..6]), 7),
        Err(FriError::WrongJointCount {
            got: 6,
            expected: 7,
            ..
        })
    ));
    let mut nan = Q;
    nan[2] = f64::NAN;
    assert_eq!(
        decode_monitoring(&monitoring_bytes(2, 1, &nan), 7),
        Err(FriError::NonFinite {
            field: "measuredJointPosition",
            index: 2
        })
    );
    assert!(matches!(
        decode_monitoring(&monitoring_bytes(9, 1, &Q), 7),
        Err(FriError::UnknownEnum {
            field: "sessionState",
            value: 9
        })
    ));
    assert!(
        encode(&Command {
            sequence_counter: 0,
            reflected_sequence_counter: 0,
            joint_position: Some(&Q),
            joint_torque: Some(&nan),
            wrench: None
        })
        .is_err(),
        "NaN torque is never sent"
    );
}
