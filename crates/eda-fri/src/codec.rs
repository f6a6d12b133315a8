//! Building command datagrams and decoding monitoring datagrams, with validation.

use prost::Message;

use crate::messages::{
    CartesianVector, ClientCommandMode, ConnectionQuality, FriCommandMessage, FriMonitoringMessage,
    JointValues, MessageCommandData, MessageHeader, SessionState,
};

/// `header.messageIdentifier` of an LBR monitoring message.
pub const MONITOR_MESSAGE_ID: u32 = 0x24_5142;
/// `header.messageIdentifier` of a command to an LBR.
pub const COMMAND_MESSAGE_ID: u32 = 0x3_4001;
/// The largest datagram either side sends (the SDK's buffer size, bytes).
pub const MAX_DATAGRAM: usize = 1500;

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
    /// An enum value this schema does not know.
    #[error("unknown {field} value {value}")]
    UnknownEnum {
        /// The field.
        field: &'static str,
        /// The raw value.
        value: i32,
    },
}

/// What a client needs from one monitoring message.
#[derive(Clone, Debug, PartialEq)]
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
    pub measured_q: Vec<f64>,
    /// Measured joint torques (N·m), when present.
    pub measured_torque: Option<Vec<f64>>,
    /// External joint torques (N·m), when present.
    pub external_torque: Option<Vec<f64>>,
    /// Commanded joint positions (rad; FRI 1.x only).
    pub commanded_q: Option<Vec<f64>>,
    /// The interpolator's joint positions (rad; commanding states only).
    pub ipo_q: Option<Vec<f64>>,
    /// The command mode the robot application expects.
    pub client_command_mode: Option<ClientCommandMode>,
    /// Robot time stamp (s, ns), when present.
    pub timestamp: Option<(u32, u32)>,
}

fn joints(
    field: &'static str,
    v: Option<&JointValues>,
    n: usize,
) -> Result<Option<Vec<f64>>, FriError> {
    let Some(v) = v else { return Ok(None) };
    if v.value.len() != n {
        return Err(FriError::WrongJointCount {
            field,
            got: v.value.len(),
            expected: n,
        });
    }
    if let Some(index) = v.value.iter().position(|x| !x.is_finite()) {
        return Err(FriError::NonFinite { field, index });
    }
    Ok(Some(v.value.clone()))
}

/// Decode a monitoring datagram from a robot with `n_joints` joints. Never panics: anything
/// truncated, oversized, of another message type, with a wrong joint count or non-finite values
/// is an error. Fields of FRI 2.x that this schema does not know are skipped.
pub fn decode_monitoring(bytes: &[u8], n_joints: usize) -> Result<Monitoring, FriError> {
    if bytes.len() > MAX_DATAGRAM {
        return Err(FriError::Oversized(bytes.len()));
    }
    if bytes.is_empty() {
        return Err(FriError::Malformed("empty datagram".into()));
    }
    let m = FriMonitoringMessage::decode(bytes).map_err(|e| FriError::Malformed(e.to_string()))?;
    if m.header.message_identifier != MONITOR_MESSAGE_ID {
        return Err(FriError::WrongIdentifier {
            got: m.header.message_identifier,
            expected: MONITOR_MESSAGE_ID,
        });
    }
    let info = m
        .connection_info
        .as_ref()
        .ok_or(FriError::Missing("connectionInfo"))?;
    let session_state =
        SessionState::try_from(info.session_state).map_err(|_| FriError::UnknownEnum {
            field: "sessionState",
            value: info.session_state,
        })?;
    let quality = ConnectionQuality::try_from(info.quality).map_err(|_| FriError::UnknownEnum {
        field: "quality",
        value: info.quality,
    })?;
    let data = m
        .monitor_data
        .as_ref()
        .ok_or(FriError::Missing("monitorData"))?;
    let measured_q = joints(
        "measuredJointPosition",
        data.measured_joint_position.as_ref(),
        n_joints,
    )?
    .ok_or(FriError::Missing("monitorData.measuredJointPosition"))?;
    let ipo = m.ipo_data.as_ref();
    let client_command_mode = match ipo.and_then(|i| i.client_command_mode) {
        None => None,
        Some(v) => Some(
            ClientCommandMode::try_from(v).map_err(|_| FriError::UnknownEnum {
                field: "clientCommandMode",
                value: v,
            })?,
        ),
    };
    Ok(Monitoring {
        sequence_counter: m.header.sequence_counter,
        reflected_sequence_counter: m.header.reflected_sequence_counter,
        session_state,
        quality,
        send_period_ms: info.send_period,
        receive_multiplier: info.receive_multiplier.unwrap_or(1).max(1),
        measured_q,
        measured_torque: joints("measuredTorque", data.measured_torque.as_ref(), n_joints)?,
        external_torque: joints("externalTorque", data.external_torque.as_ref(), n_joints)?,
        commanded_q: joints(
            "commandedJointPosition",
            data.commanded_joint_position.as_ref(),
            n_joints,
        )?,
        ipo_q: joints(
            "ipoData.jointPosition",
            ipo.and_then(|i| i.joint_position.as_ref()),
            n_joints,
        )?,
        client_command_mode,
        timestamp: data.timestamp.as_ref().map(|t| (t.sec, t.nanosec)),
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

/// Encode a command into `out` (cleared first). Non-finite values are refused.
pub fn encode_command(cmd: &Command, out: &mut Vec<u8>) -> Result<(), FriError> {
    for (field, v) in [
        ("jointPosition", cmd.joint_position),
        ("jointTorque", cmd.joint_torque),
        ("cartesianWrenchFeedForward", cmd.wrench.map(|w| &w[..])),
    ] {
        if let Some(i) = v.and_then(|v| v.iter().position(|x| !x.is_finite())) {
            return Err(FriError::NonFinite { field, index: i });
        }
    }
    let has_data =
        cmd.joint_position.is_some() || cmd.joint_torque.is_some() || cmd.wrench.is_some();
    let msg = FriCommandMessage {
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
    out.clear();
    msg.encode(out)
        .map_err(|e| FriError::Malformed(e.to_string()))?;
    if out.len() > MAX_DATAGRAM {
        return Err(FriError::Oversized(out.len()));
    }
    Ok(())
}

/// A command as the robot side reads it.
#[derive(Clone, Debug, PartialEq)]
pub struct DecodedCommand {
    /// The client's counters.
    pub header: MessageHeader,
    /// Joint positions (rad), when sent.
    pub joint_position: Option<Vec<f64>>,
    /// Joint torques (N·m), when sent.
    pub joint_torque: Option<Vec<f64>>,
}

/// Decode a command datagram (the robot side, e.g. a simulated FRI robot).
pub fn decode_command(bytes: &[u8], n_joints: usize) -> Result<DecodedCommand, FriError> {
    if bytes.len() > MAX_DATAGRAM {
        return Err(FriError::Oversized(bytes.len()));
    }
    let m = FriCommandMessage::decode(bytes).map_err(|e| FriError::Malformed(e.to_string()))?;
    if m.header.message_identifier != COMMAND_MESSAGE_ID {
        return Err(FriError::WrongIdentifier {
            got: m.header.message_identifier,
            expected: COMMAND_MESSAGE_ID,
        });
    }
    let data = m.command_data.as_ref();
    Ok(DecodedCommand {
        joint_position: joints(
            "jointPosition",
            data.and_then(|d| d.joint_position.as_ref()),
            n_joints,
        )?,
        joint_torque: joints(
            "jointTorque",
            data.and_then(|d| d.joint_torque.as_ref()),
            n_joints,
        )?,
        header: m.header,
    })
}
