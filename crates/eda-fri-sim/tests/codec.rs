#![allow(missing_docs)]
//! eda-fri's allocation-free codec against prost's, on the hand-written reference messages:
//! the same bytes for the same message, the same accept/reject decisions and values on random
//! and mutated datagrams.

use eda_fri::{
    decode_command, decode_monitoring, encode_command, Command, FriError, COMMAND_MESSAGE_ID,
};
use eda_fri_sim::messages::*;
use prost::Message;

#[path = "../../eda-fri/tests/wire_rules.rs"]
mod wire_rules;
use wire_rules::*;

#[test]
fn prost_encodes_the_reference_message_to_the_documented_bytes() {
    assert_eq!(
        full_monitoring(&Q, &TAU).encode_to_vec(),
        monitoring_bytes(4, 42, &Q)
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
                2 => {
                    f64::from_bits(next() >> 2) * if next().is_multiple_of(2) { 1.0 } else { -1.0 }
                }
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
