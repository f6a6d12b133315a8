//! Building command datagrams and decoding monitoring datagrams, with validation.

use std::fmt;
use std::ops::Deref;

use crate::protocol::{ClientCommandMode, ConnectionQuality, SessionState};
use crate::wire::{varint_len, Reader, Wire, Writer};

/// `header.messageIdentifier` of an LBR monitoring message.
pub const MONITOR_MESSAGE_ID: u32 = 0x24_5142;
/// `header.messageIdentifier` of a command to an LBR.
pub const COMMAND_MESSAGE_ID: u32 = 0x3_4001;
/// The largest datagram either side sends (the SDK's buffer size, bytes).
pub const MAX_DATAGRAM: usize = 1500;
/// The most joints a message may carry (an LBR has 7; the fixed-size vectors hold this many).
pub const MAX_JOINTS: usize = 12;

/// Why a datagram was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum FriError {
    /// Longer than [`MAX_DATAGRAM`].
    #[error("datagram of {0} bytes exceeds the {MAX_DATAGRAM}-byte FRI limit")]
    Oversized(usize),
    /// Not a valid protobuf message (truncated, bad tag, bad length).
    #[error("malformed FRI message: {0}")]
    Malformed(String),
    /// The header names another message type.
    #[error("message identifier {got:#x}, expected {expected:#x}")]
    WrongIdentifier {
        /// What came.
        got: u32,
        /// What was expected.
        expected: u32,
    },
    /// A joint vector of the wrong length.
    #[error("{field} has {got} joint values, expected {expected}")]
    WrongJointCount {
        /// The field.
        field: &'static str,
        /// Its length.
        got: usize,
        /// The robot's joints.
        expected: usize,
    },
    /// A NaN or infinite value.
    #[error("{field}[{index}] is not finite")]
    NonFinite {
        /// The field.
        field: &'static str,
        /// Its index.
        index: usize,
    },
    /// A field the client needs is absent.
    #[error("missing {0}")]
    Missing(&'static str),
    /// More joints than [`MAX_JOINTS`] were asked for.
    #[error("{0} joints exceed the supported {MAX_JOINTS}")]
    TooManyJoints(usize),
    /// An enum value this schema does not know.
    #[error("unknown {field} value {value}")]
    UnknownEnum {
        /// The field.
        field: &'static str,
        /// The raw value.
        value: i32,
    },
}

/// Joint values in a fixed-size array (no allocation); derefs to the slice of its values.
#[derive(Clone, Copy, PartialEq)]
pub struct JointVec {
    /// Values seen on the wire (may exceed [`MAX_JOINTS`] before validation).
    len: usize,
    values: [f64; MAX_JOINTS],
}

impl JointVec {
    const EMPTY: Self = Self {
        len: 0,
        values: [0.0; MAX_JOINTS],
    };

    fn push(&mut self, x: f64) {
        if let Some(slot) = self.values.get_mut(self.len) {
            *slot = x;
        }
        self.len += 1;
    }

    /// Check the count and finiteness (the values are complete only when the count fits).
    fn validate(self, field: &'static str, n: usize) -> Result<Self, FriError> {
        if self.len != n {
            return Err(FriError::WrongJointCount {
                field,
                got: self.len,
                expected: n,
            });
        }
        if let Some(index) = self.iter().position(|x| !x.is_finite()) {
            return Err(FriError::NonFinite { field, index });
        }
        Ok(self)
    }
}

impl Deref for JointVec {
    type Target = [f64];
    fn deref(&self) -> &[f64] {
        &self.values[..self.len.min(MAX_JOINTS)]
    }
}

impl fmt::Debug for JointVec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_list().entries(self.iter()).finish()
    }
}

/// What a client needs from one monitoring message (fixed size: decoding allocates nothing).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Monitoring {
    /// The robot's sequence counter (to reflect).
    pub sequence_counter: u32,
    /// The client counter the robot reflects.
    pub reflected_sequence_counter: u32,
    /// Session state.
    pub session_state: SessionState,
    /// Connection quality.
    pub quality: ConnectionQuality,
    /// Send period (ms), when reported.
    pub send_period_ms: Option<u32>,
    /// One reply every this many messages (default 1).
    pub receive_multiplier: u32,
    /// Measured joint positions (rad).
    pub measured_q: JointVec,
    /// Measured joint torques (N·m), when present.
    pub measured_torque: Option<JointVec>,
    /// External joint torques (N·m), when present.
    pub external_torque: Option<JointVec>,
    /// Commanded joint positions (rad; FRI 1.x only).
    pub commanded_q: Option<JointVec>,
    /// Commanded joint torques (N·m), when present.
    pub commanded_torque: Option<JointVec>,
    /// The interpolator's joint positions (rad; commanding states only).
    pub ipo_q: Option<JointVec>,
    /// The command mode the robot application expects.
    pub client_command_mode: Option<ClientCommandMode>,
    /// Robot time stamp (s, ns), when present.
    pub timestamp: Option<(u32, u32)>,
}

/// The monitoring message's fields as parsed, before validation (proto2 merge semantics: a
/// repeated message field merges, repeated values append, the last scalar wins).
#[derive(Default)]
struct RawMonitoring {
    id: u32,
    seq: u32,
    reflected: u32,
    has_info: bool,
    session_state: i32,
    quality: i32,
    send_period: Option<u32>,
    receive_multiplier: Option<u32>,
    has_data: bool,
    measured_q: Option<JointVec>,
    measured_torque: Option<JointVec>,
    commanded_q: Option<JointVec>,
    commanded_torque: Option<JointVec>,
    external_torque: Option<JointVec>,
    timestamp: Option<(u32, u32)>,
    ipo_q: Option<JointVec>,
    client_command_mode: Option<i32>,
}

type Parsed = Result<(), &'static str>;

fn header(mut r: Reader, id: &mut u32, seq: &mut u32, reflected: &mut u32) -> Parsed {
    while !r.is_empty() {
        match r.key()? {
            (1, w) => *id = r.scalar(w)? as u32,
            (2, w) => *seq = r.scalar(w)? as u32,
            (3, w) => *reflected = r.scalar(w)? as u32,
            (f, w) => r.skip(f, w)?,
        }
    }
    Ok(())
}

/// A JointValues message (field 1: repeated double), merged into `slot`.
fn joint_values(r: &mut Reader, wire: Wire, slot: &mut Option<JointVec>) -> Parsed {
    let mut m = r.message(wire)?;
    let v = slot.get_or_insert(JointVec::EMPTY);
    while !m.is_empty() {
        match m.key()? {
            (1, w) => m.repeated_double(w, |x| v.push(x))?,
            (f, w) => m.skip(f, w)?,
        }
    }
    Ok(())
}

fn robot_info(mut r: Reader) -> Parsed {
    while !r.is_empty() {
        match r.key()? {
            (1 | 2 | 6 | 7, w) => drop(r.scalar(w)?),
            (5, w) => r.repeated_varint(w)?,
            (f, w) => r.skip(f, w)?,
        }
    }
    Ok(())
}

fn monitor_data(mut r: Reader, m: &mut RawMonitoring) -> Parsed {
    m.has_data = true;
    while !r.is_empty() {
        match r.key()? {
            (1, w) => joint_values(&mut r, w, &mut m.measured_q)?,
            (2, w) => joint_values(&mut r, w, &mut m.measured_torque)?,
            (3, w) => joint_values(&mut r, w, &mut m.commanded_q)?,
            (4, w) => joint_values(&mut r, w, &mut m.commanded_torque)?,
            (5, w) => joint_values(&mut r, w, &mut m.external_torque)?,
            (15, w) => {
                let mut t = r.message(w)?;
                let ts = m.timestamp.get_or_insert((0, 0));
                while !t.is_empty() {
                    match t.key()? {
                        (1, w) => ts.0 = t.scalar(w)? as u32,
                        (2, w) => ts.1 = t.scalar(w)? as u32,
                        (f, w) => t.skip(f, w)?,
                    }
                }
            }
            (f, w) => r.skip(f, w)?,
        }
    }
    Ok(())
}

fn connection_info(mut r: Reader, m: &mut RawMonitoring) -> Parsed {
    m.has_info = true;
    while !r.is_empty() {
        match r.key()? {
            (1, w) => m.session_state = r.scalar(w)? as i32,
            (2, w) => m.quality = r.scalar(w)? as i32,
            (3, w) => m.send_period = Some(r.scalar(w)? as u32),
            (4, w) => m.receive_multiplier = Some(r.scalar(w)? as u32),
            (f, w) => r.skip(f, w)?,
        }
    }
    Ok(())
}

fn ipo_data(mut r: Reader, m: &mut RawMonitoring) -> Parsed {
    while !r.is_empty() {
        match r.key()? {
            (1, w) => joint_values(&mut r, w, &mut m.ipo_q)?,
            (10, w) => m.client_command_mode = Some(r.scalar(w)? as i32),
            (11, w) => drop(r.scalar(w)?),
            (12, Wire::Fixed64) => drop(r.double()?),
            (12, _) => return Err("wrong wire type for a double field"),
            (f, w) => r.skip(f, w)?,
        }
    }
    Ok(())
}

fn end_of_message(mut r: Reader) -> Parsed {
    while !r.is_empty() {
        match r.key()? {
            (1, w) => drop(r.scalar(w)?),
            (2, w) => {
                let mut c = r.message(w)?;
                while !c.is_empty() {
                    match c.key()? {
                        (1, w) => drop(c.scalar(w)?),
                        (f, w) => c.skip(f, w)?,
                    }
                }
            }
            (f, w) => r.skip(f, w)?,
        }
    }
    Ok(())
}

fn parse_monitoring(bytes: &[u8], m: &mut RawMonitoring) -> Parsed {
    let mut r = Reader::new(bytes);
    while !r.is_empty() {
        match r.key()? {
            (1, w) => header(r.message(w)?, &mut m.id, &mut m.seq, &mut m.reflected)?,
            (2, w) => robot_info(r.message(w)?)?,
            (3, w) => monitor_data(r.message(w)?, m)?,
            (4, w) => connection_info(r.message(w)?, m)?,
            (5, w) => ipo_data(r.message(w)?, m)?,
            (15, w) => end_of_message(r.message(w)?)?,
            (f, w) => r.skip(f, w)?,
        }
    }
    Ok(())
}

fn check_size(bytes: &[u8]) -> Result<(), FriError> {
    if bytes.len() > MAX_DATAGRAM {
        return Err(FriError::Oversized(bytes.len()));
    }
    if bytes.is_empty() {
        return Err(FriError::Malformed("empty datagram".into()));
    }
    Ok(())
}

fn optional_joints(
    field: &'static str,
    v: Option<JointVec>,
    n: usize,
) -> Result<Option<JointVec>, FriError> {
    v.map(|v| v.validate(field, n)).transpose()
}

/// Decode a monitoring datagram from a robot with `n_joints` joints, allocating nothing (the
/// error path aside). Never panics: anything truncated, oversized, of another message type, with
/// a wrong joint count or non-finite values is an error. Fields of FRI 2.x that this schema does
/// not know are skipped.
pub fn decode_monitoring(bytes: &[u8], n_joints: usize) -> Result<Monitoring, FriError> {
    check_size(bytes)?;
    if n_joints > MAX_JOINTS {
        return Err(FriError::TooManyJoints(n_joints));
    }
    let mut m = RawMonitoring::default();
    parse_monitoring(bytes, &mut m).map_err(|e| FriError::Malformed(e.into()))?;
    if m.id != MONITOR_MESSAGE_ID {
        return Err(FriError::WrongIdentifier {
            got: m.id,
            expected: MONITOR_MESSAGE_ID,
        });
    }
    if !m.has_info {
        return Err(FriError::Missing("connectionInfo"));
    }
    let session_state =
        SessionState::try_from(m.session_state).map_err(|_| FriError::UnknownEnum {
            field: "sessionState",
            value: m.session_state,
        })?;
    let quality = ConnectionQuality::try_from(m.quality).map_err(|_| FriError::UnknownEnum {
        field: "quality",
        value: m.quality,
    })?;
    if !m.has_data {
        return Err(FriError::Missing("monitorData"));
    }
    let measured_q = optional_joints("measuredJointPosition", m.measured_q, n_joints)?
        .ok_or(FriError::Missing("monitorData.measuredJointPosition"))?;
    let client_command_mode = match m.client_command_mode {
        None => None,
        Some(v) => Some(
            ClientCommandMode::try_from(v).map_err(|_| FriError::UnknownEnum {
                field: "clientCommandMode",
                value: v,
            })?,
        ),
    };
    Ok(Monitoring {
        sequence_counter: m.seq,
        reflected_sequence_counter: m.reflected,
        session_state,
        quality,
        send_period_ms: m.send_period,
        receive_multiplier: m.receive_multiplier.unwrap_or(1).max(1),
        measured_q,
        measured_torque: optional_joints("measuredTorque", m.measured_torque, n_joints)?,
        external_torque: optional_joints("externalTorque", m.external_torque, n_joints)?,
        commanded_q: optional_joints("commandedJointPosition", m.commanded_q, n_joints)?,
        commanded_torque: optional_joints("commandedTorque", m.commanded_torque, n_joints)?,
        ipo_q: optional_joints("ipoData.jointPosition", m.ipo_q, n_joints)?,
        client_command_mode,
        timestamp: m.timestamp,
    })
}

/// One command message: the counters, and what to command.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Command<'a> {
    /// The client's sequence counter.
    pub sequence_counter: u32,
    /// The sequence counter of the monitoring message answered.
    pub reflected_sequence_counter: u32,
    /// Joint positions (rad).
    pub joint_position: Option<&'a [f64]>,
    /// Joint torques (N·m), without gravity.
    pub joint_torque: Option<&'a [f64]>,
    /// Cartesian wrench feed-forward [Fx, Fy, Fz (N), τA, τB, τC (N·m)].
    pub wrench: Option<&'a [f64; 6]>,
}

/// Body length of a length-delimited field with a body of `body` bytes, key included.
fn field_len(field: u32, body: usize) -> usize {
    varint_len(u64::from(field) << 3) + varint_len(body as u64) + body
}

/// Encode a command into `out`, returning its length; allocates nothing. The bytes are what
/// KUKA's encoder writes: the header's three required fields always, joint values unpacked, the
/// wrench packed. Non-finite values are refused, and so is a message that does not fit.
pub fn encode_command(cmd: &Command, out: &mut [u8]) -> Result<usize, FriError> {
    for (field, v) in [
        ("jointPosition", cmd.joint_position),
        ("jointTorque", cmd.joint_torque),
        ("cartesianWrenchFeedForward", cmd.wrench.map(|w| &w[..])),
    ] {
        if let Some(index) = v.and_then(|v| v.iter().position(|x| !x.is_finite())) {
            return Err(FriError::NonFinite { field, index });
        }
    }
    let header_len = 3
        + varint_len(u64::from(COMMAND_MESSAGE_ID))
        + varint_len(u64::from(cmd.sequence_counter))
        + varint_len(u64::from(cmd.reflected_sequence_counter));
    // JointValues: one key (1 byte) and 8 bytes per value; CartesianVector: one packed field
    let joints_len = |v: &[f64]| 9 * v.len();
    let wrench_body = field_len(1, 48);
    let data_len = cmd
        .joint_position
        .map_or(0, |v| field_len(1, joints_len(v)))
        + cmd.wrench.map_or(0, |_| field_len(2, wrench_body))
        + cmd.joint_torque.map_or(0, |v| field_len(3, joints_len(v)));
    let has_data =
        cmd.joint_position.is_some() || cmd.joint_torque.is_some() || cmd.wrench.is_some();
    let total = field_len(1, header_len) + if has_data { field_len(2, data_len) } else { 0 };
    if total > MAX_DATAGRAM.min(out.len()) {
        return Err(FriError::Oversized(total));
    }
    let mut w = Writer::new(out);
    let joints = |w: &mut Writer, field: u32, v: &[f64]| {
        w.begin(field, joints_len(v))?;
        v.iter().try_for_each(|x| w.double(1, *x))
    };
    let written = (|| {
        w.begin(1, header_len)?;
        w.uint(1, u64::from(COMMAND_MESSAGE_ID))?;
        w.uint(2, u64::from(cmd.sequence_counter))?;
        w.uint(3, u64::from(cmd.reflected_sequence_counter))?;
        if has_data {
            w.begin(2, data_len)?;
            if let Some(v) = cmd.joint_position {
                joints(&mut w, 1, v)?;
            }
            if let Some(v) = cmd.wrench {
                w.begin(2, wrench_body)?;
                w.begin(1, 48)?;
                v.iter().try_for_each(|x| w.raw_double(*x))?;
            }
            if let Some(v) = cmd.joint_torque {
                joints(&mut w, 3, v)?;
            }
        }
        Ok(w.len())
    })();
    debug_assert_eq!(written, Ok(total), "size computed before writing");
    written.map_err(|crate::wire::Full| FriError::Oversized(total))
}

/// A command as the robot side reads it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DecodedCommand {
    /// The client's sequence counter.
    pub sequence_counter: u32,
    /// The robot sequence counter the client reflects.
    pub reflected_sequence_counter: u32,
    /// Joint positions (rad), when sent.
    pub joint_position: Option<JointVec>,
    /// Joint torques (N·m), when sent.
    pub joint_torque: Option<JointVec>,
    /// Cartesian wrench feed-forward, when sent.
    pub wrench: Option<[f64; 6]>,
}

/// Decode a command datagram (the robot side, e.g. a simulated FRI robot), allocating nothing
/// (the error path aside), with the same checks as [`decode_monitoring`].
pub fn decode_command(bytes: &[u8], n_joints: usize) -> Result<DecodedCommand, FriError> {
    check_size(bytes)?;
    if n_joints > MAX_JOINTS {
        return Err(FriError::TooManyJoints(n_joints));
    }
    let (mut id, mut seq, mut reflected) = (0, 0, 0);
    let (mut q, mut tau, mut wrench) = (None, None, None::<JointVec>);
    let parsed = (|| {
        let mut r = Reader::new(bytes);
        while !r.is_empty() {
            match r.key()? {
                (1, w) => header(r.message(w)?, &mut id, &mut seq, &mut reflected)?,
                (2, w) => {
                    let mut d = r.message(w)?;
                    while !d.is_empty() {
                        match d.key()? {
                            (1, w) => joint_values(&mut d, w, &mut q)?,
                            (2, w) => joint_values(&mut d, w, &mut wrench)?,
                            (3, w) => joint_values(&mut d, w, &mut tau)?,
                            (f, w) => d.skip(f, w)?,
                        }
                    }
                }
                (15, w) => end_of_message(r.message(w)?)?,
                (f, w) => r.skip(f, w)?,
            }
        }
        Ok(())
    })();
    parsed.map_err(|e: &str| FriError::Malformed(e.into()))?;
    if id != COMMAND_MESSAGE_ID {
        return Err(FriError::WrongIdentifier {
            got: id,
            expected: COMMAND_MESSAGE_ID,
        });
    }
    let wrench = optional_joints("cartesianWrenchFeedForward", wrench, 6)?
        .map(|w| <[f64; 6]>::try_from(&w[..]).expect("six values"));
    Ok(DecodedCommand {
        sequence_counter: seq,
        reflected_sequence_counter: reflected,
        joint_position: optional_joints("jointPosition", q, n_joints)?,
        joint_torque: optional_joints("jointTorque", tau, n_joints)?,
        wrench,
    })
}
