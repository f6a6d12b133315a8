//! A tiny protobuf writer, independent of prost and of eda-fri's own, following the wire format
//! rules; the monitoring message built with it; the test values. Shared by eda-fri's golden
//! tests and eda-fri-sim's differential tests (by `#[path]`).
#![allow(dead_code)]

use eda_fri::{encode_command, Command, FriError, MAX_DATAGRAM, MONITOR_MESSAGE_ID};

pub fn varint(mut v: u64, out: &mut Vec<u8>) {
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
pub fn key(field: u32, wire: u32, out: &mut Vec<u8>) {
    varint(((field << 3) | wire) as u64, out);
}
pub fn uint(field: u32, v: u64, out: &mut Vec<u8>) {
    key(field, 0, out);
    varint(v, out);
}
pub fn double(field: u32, v: f64, out: &mut Vec<u8>) {
    key(field, 1, out);
    out.extend_from_slice(&v.to_le_bytes());
}
pub fn nested(field: u32, body: &[u8], out: &mut Vec<u8>) {
    key(field, 2, out);
    varint(body.len() as u64, out);
    out.extend_from_slice(body);
}
/// JointValues: unpacked doubles under field 1.
pub fn joint_values(v: &[f64]) -> Vec<u8> {
    let mut b = Vec::new();
    for x in v {
        double(1, *x, &mut b);
    }
    b
}
pub fn header(id: u32, seq: u32, refl: u32) -> Vec<u8> {
    let mut b = Vec::new();
    uint(1, id as u64, &mut b);
    uint(2, seq as u64, &mut b);
    uint(3, refl as u64, &mut b);
    b
}

/// The encoder's bytes, through a buffer of the datagram size.
pub fn encode(cmd: &Command) -> Result<Vec<u8>, FriError> {
    let mut buf = [0u8; MAX_DATAGRAM];
    let len = encode_command(cmd, &mut buf)?;
    Ok(buf[..len].to_vec())
}

pub const Q: [f64; 7] = [0.1, -0.5, 0.25, -1.5, 0.05, 1.0, -0.3];
pub const TAU: [f64; 7] = [1.5, -20.0, 3.25, 10.0, -0.5, 0.125, 0.0];

/// A full monitoring message, by hand (a TORQUE-mode session).
pub fn monitoring_bytes(state: i32, seq: u32, q: &[f64]) -> Vec<u8> {
    monitoring_bytes_in(state, seq, q, 3)
}

/// [`monitoring_bytes`] in client command mode `mode` (1 POSITION, 3 TORQUE).
pub fn monitoring_bytes_in(state: i32, seq: u32, q: &[f64], mode: u64) -> Vec<u8> {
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
    uint(10, mode, &mut ipo);
    uint(11, 1, &mut ipo);
    double(12, 1.0, &mut ipo);
    nested(5, &ipo, &mut m);
    m
}
