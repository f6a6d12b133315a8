#![allow(missing_docs)]
//! Golden bytes built from the documented encoding rules, decoder rejections, and fuzzing.

use eda_fri::messages::*;
use eda_fri::{
    decode_command, decode_monitoring, encode_command, Command, FriError, COMMAND_MESSAGE_ID,
    MAX_DATAGRAM, MONITOR_MESSAGE_ID,
};
use prost::Message;

mod support;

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

/// The encoder's bytes, through a buffer of the datagram size.
fn encode(cmd: &Command) -> Result<Vec<u8>, FriError> {
    let mut buf = [0u8; MAX_DATAGRAM];
    let len = encode_command(cmd, &mut buf)?;
    Ok(buf[..len].to_vec())
}

const Q: [f64; 7] = [0.1, -0.5, 0.25, -1.5, 0.05, 1.0, -0.3];
const TAU: [f64; 7] = [1.5, -20.0, 3.25, 10.0, -0.5, 0.125, 0.0];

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
    let msg = support::full_monitoring(&Q, &TAU);
    assert_eq!(msg.encode_to_vec(), bytes);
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

/// xorshift64: a reproducible stream of test bytes.
fn rng(seed: u64) -> impl FnMut() -> u64 {
    let mut s = seed;
    move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        s
    }
}

/// Random bytes (even cases) or a valid message with 1–4 byte edits, truncations or insertions.
fn datagrams(good: Vec<u8>, seed: u64, count: usize) -> impl Iterator<Item = Vec<u8>> {
    let mut next = rng(seed);
    (0..count).map(move |i| {
        if i % 2 == 0 {
            let len = (next() % 600) as usize;
            (0..len).map(|_| next() as u8).collect()
        } else {
            let mut b = good.clone();
            for _ in 0..1 + next() % 4 {
                let k = (next() as usize) % b.len();
                match next() % 3 {
                    0 => b[k] = next() as u8,
                    1 => b.truncate(k),
                    _ => b.insert(k, next() as u8),
                }
                if b.is_empty() {
                    break;
                }
            }
            b
        }
    })
}

fn values(v: &Option<JointValues>) -> Option<&[f64]> {
    v.as_ref().map(|v| &v.value[..])
}

/// The allocation-free decoder against prost's, on 40 000 random and mutated datagrams: the
/// same accept/reject decision on structure, the same values when both accept, and validation
/// errors consistent with what prost parsed. Never a panic.
#[test]
fn monitoring_decoder_agrees_with_prost_on_random_and_mutated_datagrams() {
    let (mut ok, mut invalid, mut malformed) = (0, 0, 0);
    for bytes in datagrams(monitoring_bytes(4, 9, &Q), 0x9e37_79b9_7f4a_7c15, 40_000) {
        let hand = std::panic::catch_unwind(|| decode_monitoring(&bytes, 7))
            .unwrap_or_else(|_| panic!("decoder panicked on {bytes:02x?}"));
        if bytes.is_empty() {
            assert!(hand.is_err());
            continue;
        }
        let reference = FriMonitoringMessage::decode(&bytes[..]);
        match (&hand, &reference) {
            (Err(FriError::Malformed(_)), Err(_)) => malformed += 1,
            (Ok(m), Ok(p)) => {
                ok += 1;
                let d = p.monitor_data.as_ref().unwrap();
                assert_eq!(m.sequence_counter, p.header.sequence_counter);
                assert_eq!(
                    m.reflected_sequence_counter,
                    p.header.reflected_sequence_counter
                );
                let info = p.connection_info.as_ref().unwrap();
                assert_eq!(m.session_state as i32, info.session_state);
                assert_eq!(m.quality as i32, info.quality);
                assert_eq!(m.send_period_ms, info.send_period);
                assert_eq!(Some(&*m.measured_q), values(&d.measured_joint_position));
                assert_eq!(m.measured_torque.as_deref(), values(&d.measured_torque));
                assert_eq!(m.external_torque.as_deref(), values(&d.external_torque));
                assert_eq!(
                    m.commanded_q.as_deref(),
                    values(&d.commanded_joint_position)
                );
                let ipo = p.ipo_data.as_ref();
                assert_eq!(
                    m.ipo_q.as_deref(),
                    ipo.and_then(|i| values(&i.joint_position))
                );
                assert_eq!(
                    m.client_command_mode.map(|c| c as i32),
                    ipo.and_then(|i| i.client_command_mode)
                );
                assert_eq!(
                    m.timestamp,
                    d.timestamp.as_ref().map(|t| (t.sec, t.nanosec))
                );
                assert!(m.measured_q.iter().all(|x| x.is_finite()));
            }
            (Err(e), Ok(p)) if !matches!(e, FriError::Malformed(_)) => {
                invalid += 1;
                match e {
                    FriError::WrongIdentifier { got, .. } => {
                        assert_eq!(*got, p.header.message_identifier)
                    }
                    FriError::Missing("connectionInfo") => assert!(p.connection_info.is_none()),
                    FriError::Missing("monitorData") => assert!(p.monitor_data.is_none()),
                    FriError::WrongJointCount {
                        field: "measuredJointPosition",
                        got,
                        ..
                    } => assert_eq!(
                        values(&p.monitor_data.as_ref().unwrap().measured_joint_position)
                            .map(<[f64]>::len),
                        Some(*got)
                    ),
                    _ => {}
                }
            }
            _ => panic!("decoders disagree on {bytes:02x?}: eda {hand:?}, prost {reference:?}"),
        }
    }
    eprintln!("monitoring: {ok} accepted, {invalid} invalid, {malformed} malformed");
    assert!(ok > 1000 && invalid > 100 && malformed > 20_000);
}

#[test]
fn command_decoder_agrees_with_prost() {
    let good = encode(&Command {
        sequence_counter: 3,
        reflected_sequence_counter: 4,
        joint_position: Some(&Q),
        joint_torque: Some(&TAU),
        wrench: Some(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]),
    })
    .unwrap();
    let (mut ok, mut rejected) = (0, 0);
    for bytes in datagrams(good, 0x1234_5678_9abc_def1, 20_000) {
        let hand = std::panic::catch_unwind(|| decode_command(&bytes, 7))
            .unwrap_or_else(|_| panic!("decoder panicked on {bytes:02x?}"));
        if bytes.is_empty() {
            continue;
        }
        match (&hand, FriCommandMessage::decode(&bytes[..])) {
            (Err(FriError::Malformed(_)), Err(_)) => rejected += 1,
            (Err(e), Ok(_)) if !matches!(e, FriError::Malformed(_)) => rejected += 1,
            (Ok(c), Ok(p)) => {
                ok += 1;
                let d = p.command_data.as_ref();
                assert_eq!(c.sequence_counter, p.header.sequence_counter);
                assert_eq!(
                    c.joint_position.as_deref(),
                    d.and_then(|d| values(&d.joint_position))
                );
                assert_eq!(
                    c.joint_torque.as_deref(),
                    d.and_then(|d| values(&d.joint_torque))
                );
                assert_eq!(
                    c.wrench.as_ref().map(|w| &w[..]),
                    d.and_then(|d| d.cartesian_wrench_feed_forward.as_ref())
                        .map(|w| &w.element[..])
                );
            }
            (h, p) => panic!("decoders disagree on {bytes:02x?}: eda {h:?}, prost {p:?}"),
        }
    }
    assert!(ok > 500 && rejected > 5000, "ok {ok}, rejected {rejected}");
}

/// The hand-written encoder writes exactly prost's bytes, for random counters and values.
#[test]
fn encoder_agrees_with_prost() {
    let mut next = rng(42);
    for _ in 0..5000 {
        let mut vals = [[0.0f64; 7]; 3];
        for v in vals.iter_mut().flatten() {
            *v = match next() % 4 {
                0 => 0.0,
                1 => -0.0,
                2 => f64::from_bits(next() >> 2) * if next() % 2 == 0 { 1.0 } else { -1.0 },
                _ => (next() % 2000) as f64 * 1e-3 - 1.0,
            };
        }
        let counter = |x: u64| match x % 3 {
            0 => x as u32 % 128,
            1 => x as u32 % 70_000,
            _ => x as u32,
        };
        let flags = next();
        let wrench: [f64; 6] = vals[2][..6].try_into().unwrap();
        let cmd = Command {
            sequence_counter: counter(next()),
            reflected_sequence_counter: counter(next()),
            joint_position: (flags & 1 != 0).then_some(&vals[0][..]),
            joint_torque: (flags & 2 != 0).then_some(&vals[1][..]),
            wrench: (flags & 4 != 0).then_some(&wrench),
        };
        let has_data = flags & 7 != 0;
        let reference = FriCommandMessage {
            header: MessageHeader {
                message_identifier: COMMAND_MESSAGE_ID,
                sequence_counter: cmd.sequence_counter,
                reflected_sequence_counter: cmd.reflected_sequence_counter,
            },
            command_data: has_data.then(|| MessageCommandData {
                joint_position: cmd
                    .joint_position
                    .map(|v| JointValues { value: v.to_vec() }),
                cartesian_wrench_feed_forward: cmd.wrench.map(|w| CartesianVector {
                    element: w.to_vec(),
                }),
                joint_torque: cmd.joint_torque.map(|v| JointValues { value: v.to_vec() }),
            }),
            end_of_message_data: None,
        };
        assert_eq!(encode(&cmd).unwrap(), reference.encode_to_vec(), "{cmd:?}");
    }
    // a buffer too small is an error, not a panic or a reallocation
    let mut small = [0u8; 20];
    assert!(matches!(
        encode_command(
            &Command {
                sequence_counter: 0,
                reflected_sequence_counter: 0,
                joint_position: Some(&Q),
                joint_torque: None,
                wrench: None,
            },
            &mut small
        ),
        Err(FriError::Oversized(_))
    ));
}
