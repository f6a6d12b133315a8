#![allow(missing_docs)]
//! Decoding a full 7-joint monitoring message and encoding a torque command: eda's
//! allocation-free codec and prost's (the same schema) side by side.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use eda_fri::{decode_monitoring, encode_command, Command, COMMAND_MESSAGE_ID, MAX_DATAGRAM};
use prost::Message;

use eda_fri_sim::messages::*;

const Q: [f64; 7] = [0.1, -0.5, 0.25, -1.5, 0.05, 1.0, -0.3];
const TAU: [f64; 7] = [1.5, -20.0, 3.25, 10.0, -0.5, 0.125, 0.0];

fn monitoring() -> Vec<u8> {
    full_monitoring(&Q, &TAU).encode_to_vec()
}

fn bench(c: &mut Criterion) {
    let bytes = monitoring();
    assert_eq!(bytes.len(), 466);
    c.bench_function("fri decode monitoring (466 B), eda", |b| {
        b.iter(|| decode_monitoring(black_box(&bytes), 7).unwrap())
    });
    c.bench_function("fri decode monitoring (466 B), prost", |b| {
        b.iter(|| FriMonitoringMessage::decode(black_box(&bytes[..])).unwrap())
    });
    let mut out = [0u8; MAX_DATAGRAM];
    c.bench_function("fri encode torque command (143 B), eda", |b| {
        b.iter(|| {
            let cmd = Command {
                sequence_counter: black_box(5),
                reflected_sequence_counter: 77,
                joint_position: Some(&Q),
                joint_torque: Some(black_box(&TAU)),
                wrench: None,
            };
            encode_command(&cmd, &mut out).unwrap()
        })
    });
    let mut buf = Vec::with_capacity(MAX_DATAGRAM);
    c.bench_function("fri encode torque command (143 B), prost", |b| {
        b.iter(|| {
            let msg = FriCommandMessage {
                header: MessageHeader {
                    message_identifier: COMMAND_MESSAGE_ID,
                    sequence_counter: black_box(5),
                    reflected_sequence_counter: 77,
                },
                command_data: Some(MessageCommandData {
                    joint_position: Some(JointValues { value: Q.to_vec() }),
                    cartesian_wrench_feed_forward: None,
                    joint_torque: Some(JointValues {
                        value: black_box(&TAU).to_vec(),
                    }),
                }),
                end_of_message_data: None,
            };
            buf.clear();
            msg.encode(&mut buf).unwrap();
            buf.len()
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
