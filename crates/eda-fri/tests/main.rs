#![allow(missing_docs)]
//! Golden bytes built from the documented encoding rules, decoder rejections, and fuzzing.

use eda_fri::messages::*;
use eda_fri::{
    decode_command, decode_monitoring, encode_command, Command, FriError, COMMAND_MESSAGE_ID,
    MONITOR_MESSAGE_ID,
};
use prost::Message;

// A tiny protobuf writer, independent of prost, following the wire format rules.
fn varint(mut v: u64, out: &mut Vec<u8>) {
    loop {
        let b = (v & 0x7f) as u8;
        v >>= 7;
        if v == 0 {
            out.push(b);
            return;
        }
        out.push(b | 0x80);
    }
}
fn key(field: u32, wire: u32, out: &mut Vec<u8>) {
    varint(((field << 3) | wire) as u64, out);
}
fn uint(field: u32, v: u64, out: &mut Vec<u8>) {
    key(field, 0, out);
    varint(v, out);
}
fn double(field: u32, v: f64, out: &mut Vec<u8>) {
    key(field, 1, out);
    out.extend_from_slice(&v.to_le_bytes());
}
fn nested(field: u32, body: &[u8], out: &mut Vec<u8>) {
    key(field, 2, out);
    varint(body.len() as u64, out);
    out.extend_from_slice(body);
}
/// JointValues: unpacked doubles under field 1.
fn joint_values(v: &[f64]) -> Vec<u8> {
    let mut b = Vec::new();
    for x in v {
        double(1, *x, &mut b);
    }
    b
}
fn header(id: u32, seq: u32, refl: u32) -> Vec<u8> {
    let mut b = Vec::new();
    uint(1, id as u64, &mut b);
    uint(2, seq as u64, &mut b);
    uint(3, refl as u64, &mut b);
    b
}

const Q: [f64; 7] = [0.1, -0.5, 0.25, -1.5, 0.05, 1.0, -0.3];
const TAU: [f64; 7] = [1.5, -20.0, 3.25, 10.0, -0.5, 0.125, 0.0];

#[test]
fn header_only_command_is_the_documented_10_bytes() {
    let mut out = Vec::new();
    encode_command(
        &Command {
            sequence_counter: 0,
            reflected_sequence_counter: 0,
            joint_position: None,
            joint_torque: None,
            wrench: None,
        },
        &mut out,
    )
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
    let mut out = Vec::new();
    encode_command(
        &Command {
            sequence_counter: 5,
            reflected_sequence_counter: 77,
            joint_position: Some(&Q),
            joint_torque: Some(&TAU),
            wrench: None,
        },
        &mut out,
    )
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
    assert_eq!(
        (
            c.header.sequence_counter,
            c.header.reflected_sequence_counter
        ),
        (5, 77)
    );
    assert_eq!(c.joint_position.unwrap(), Q.to_vec());
    assert_eq!(c.joint_torque.unwrap(), TAU.to_vec());
}

#[test]
fn wrench_is_packed() {
    let w = [1.0, 2.0, 3.0, 0.1, 0.2, 0.3];
    let mut out = Vec::new();
    encode_command(
        &Command {
            sequence_counter: 1,
            reflected_sequence_counter: 1,
            joint_position: None,
            joint_torque: None,
            wrench: Some(&w),
        },
        &mut out,
    )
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

/// A full monitoring message, by hand.
fn monitoring_bytes(state: i32, seq: u32, q: &[f64]) -> Vec<u8> {
    let mut m = Vec::new();
    nested(1, &header(MONITOR_MESSAGE_ID, seq, 3), &mut m);
    let mut robot = Vec::new();
    uint(1, 7, &mut robot);
    uint(2, 0, &mut robot);
    for _ in 0..7 {
        uint(5, 2, &mut robot);
    }
    uint(6, 2, &mut robot);
    uint(7, 2, &mut robot);
    nested(2, &robot, &mut m);
    let mut data = Vec::new();
    nested(1, &joint_values(q), &mut data);
    nested(2, &joint_values(&TAU), &mut data);
    nested(3, &joint_values(q), &mut data);
    nested(4, &joint_values(&TAU), &mut data);
    nested(5, &joint_values(&[0.0; 7]), &mut data);
    let mut ts = Vec::new();
    uint(1, 1_765_000_000, &mut ts);
    uint(2, 123_456_789, &mut ts);
    nested(15, &ts, &mut data);
    nested(3, &data, &mut m);
    let mut info = Vec::new();
    uint(1, state as u64, &mut info);
    uint(2, 3, &mut info);
    uint(3, 1, &mut info);
    uint(4, 1, &mut info);
    nested(4, &info, &mut m);
    let mut ipo = Vec::new();
    nested(1, &joint_values(q), &mut ipo);
    uint(10, 3, &mut ipo);
    uint(11, 1, &mut ipo);
    double(12, 1.0, &mut ipo);
    nested(5, &ipo, &mut m);
    m
}

#[test]
fn full_monitoring_message_round_trips_and_decodes() {
    let bytes = monitoring_bytes(4, 42, &Q);
    // prost encodes the same struct to the same bytes
    let jv = |v: &[f64]| Some(JointValues { value: v.to_vec() });
    let msg = FriMonitoringMessage {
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
            measured_joint_position: jv(&Q),
            measured_torque: jv(&TAU),
            commanded_joint_position: jv(&Q),
            commanded_torque: jv(&TAU),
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
            joint_position: jv(&Q),
            client_command_mode: Some(3),
            overlay_type: Some(1),
            tracking_performance: Some(1.0),
        }),
        end_of_message_data: None,
    };
    assert_eq!(msg.encode_to_vec(), bytes);
    eprintln!("full monitoring message: {} bytes", bytes.len());
    let m = decode_monitoring(&bytes, 7).unwrap();
    assert_eq!(m.session_state, SessionState::CommandingActive);
    assert_eq!(m.quality, ConnectionQuality::Excellent);
    assert_eq!(m.sequence_counter, 42);
    assert_eq!(m.measured_q, Q.to_vec());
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
    assert_eq!(
        decode_monitoring(&packed, 7).unwrap().measured_q,
        Q.to_vec()
    );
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
    let mut out = Vec::new();
    assert!(
        encode_command(
            &Command {
                sequence_counter: 0,
                reflected_sequence_counter: 0,
                joint_position: Some(&Q),
                joint_torque: Some(&nan),
                wrench: None
            },
            &mut out
        )
        .is_err(),
        "NaN torque is never sent"
    );
}

#[test]
fn random_and_mutated_datagrams_never_panic() {
    let mut s = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        s
    };
    let good = monitoring_bytes(4, 9, &Q);
    let (mut ok, mut err) = (0, 0);
    for i in 0..40_000 {
        let bytes: Vec<u8> = if i % 2 == 0 {
            let len = (next() % 600) as usize;
            (0..len).map(|_| next() as u8).collect()
        } else {
            let mut b = good.clone();
            for _ in 0..1 + next() % 4 {
                let k = (next() as usize) % b.len();
                match next() % 3 {
                    0 => b[k] = next() as u8,
                    1 => {
                        b.truncate(k);
                    }
                    _ => b.insert(k, next() as u8),
                }
                if b.is_empty() {
                    break;
                }
            }
            b
        };
        match std::panic::catch_unwind(|| decode_monitoring(&bytes, 7)) {
            Ok(Ok(m)) => {
                ok += 1;
                assert!(m.measured_q.iter().all(|x| x.is_finite()));
            }
            Ok(Err(_)) => err += 1,
            Err(_) => panic!("decoder panicked on {bytes:02x?}"),
        }
    }
    assert!(err > 30_000 && ok > 0, "ok {ok}, err {err}");
}
