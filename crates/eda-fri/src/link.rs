//! The client's UDP link: the socket and the robot's address, the datagram buffers, the two
//! sequence counters, the receive multiplier, and the timing of the last reply. It knows the
//! wire, not the session: [`crate::FriRobot`] decides what to send.

use std::net::{SocketAddr, UdpSocket};
use std::time::{Duration, Instant};

use eda::robot::Fault;

use crate::codec::{
    decode_monitoring, encode_command, Command, FriError, Monitoring, MAX_DATAGRAM,
};
use crate::config::{FriConfig, SessionReport};

/// Why the link failed: the words for the session's report, and the fault.
pub(crate) type LinkError = (&'static str, Fault);

/// The words of a receive that timed out.
pub(crate) const TIMEOUT: &str = "receive timeout";

#[derive(Debug)]
pub(crate) struct Link {
    socket: UdpSocket,
    peer: Option<SocketAddr>,
    buf: Vec<u8>,
    out: Vec<u8>,
    received_at: Instant,
    pub(crate) latency: Option<Duration>,
    pub(crate) compute: Option<Duration>,
    sequence: u32,
    reflected: u32,
    receive_multiplier: u32,
    since_reply: u32,
    bad_in_a_row: u32,
}

impl Link {
    /// Bind the socket (blocking unless `busy_poll`).
    pub(crate) fn bind(config: &FriConfig) -> std::io::Result<Self> {
        let socket = UdpSocket::bind(config.bind)?;
        socket.set_nonblocking(config.busy_poll)?;
        Ok(Self {
            socket,
            peer: None,
            buf: vec![0; MAX_DATAGRAM + 1],
            out: vec![0; MAX_DATAGRAM],
            received_at: Instant::now(),
            latency: None,
            compute: None,
            sequence: 0,
            reflected: 0,
            receive_multiplier: 1,
            since_reply: 0,
            bad_in_a_row: 0,
        })
    }

    pub(crate) fn local_addr(&self) -> std::io::Result<SocketAddr> {
        self.socket.local_addr()
    }

    /// Send a command with `q` and `tau` to the robot, reflecting its last counter; only every
    /// receive-multiplier-th call sends (the robot expects a reply that often). Whether it
    /// sent.
    pub(crate) fn send(
        &mut self,
        q: Option<&[f64]>,
        tau: Option<&[f64]>,
    ) -> Result<bool, LinkError> {
        self.since_reply += 1;
        if self.since_reply < self.receive_multiplier {
            return Ok(false);
        }
        self.since_reply = 0;
        let cmd = Command {
            sequence_counter: self.sequence,
            reflected_sequence_counter: self.reflected,
            joint_position: q,
            joint_torque: tau,
            wrench: None,
        };
        let len = match encode_command(&cmd, &mut self.out) {
            Ok(len) => len,
            Err(FriError::NonFinite { index, .. }) => {
                return Err((
                    "refused to encode a non-finite command",
                    Fault::NonFinite { joint: index },
                ))
            }
            Err(_) => return Err(("the command does not fit a datagram", Fault::Communication)),
        };
        let Some(peer) = self.peer else {
            return Ok(false);
        };
        self.compute = Some(self.received_at.elapsed());
        if self.socket.send_to(&self.out[..len], peer).is_err() {
            return Err(("sending failed", Fault::Communication));
        }
        self.latency = Some(self.received_at.elapsed());
        self.sequence = self.sequence.wrapping_add(1);
        Ok(true)
    }

    /// Wait until `deadline` for one valid monitoring message (malformed or foreign datagrams
    /// are counted in `report` and skipped, up to the configured limit in a row); the robot
    /// that sent it is the one replied to.
    pub(crate) fn receive(
        &mut self,
        deadline: Instant,
        config: &FriConfig,
        report: &mut SessionReport,
    ) -> Result<Monitoring, LinkError> {
        loop {
            let now = Instant::now();
            if now >= deadline {
                return Err((TIMEOUT, Fault::Communication));
            }
            if !config.busy_poll {
                let _ = self
                    .socket
                    .set_read_timeout(Some((deadline - now).max(Duration::from_micros(50))));
            }
            let (len, from) = match self.socket.recv_from(&mut self.buf) {
                Ok(x) => x,
                Err(e)
                    if matches!(
                        e.kind(),
                        std::io::ErrorKind::WouldBlock
                            | std::io::ErrorKind::TimedOut
                            // a signal (Ctrl-C) woke the wait: the caller checks its stop flag
                            | std::io::ErrorKind::Interrupted
                    ) =>
                {
                    continue
                }
                Err(_) => return Err(("receive failed", Fault::Communication)),
            };
            self.received_at = Instant::now();
            let m = match decode_monitoring(&self.buf[..len], config.joints) {
                Ok(m) => m,
                Err(_) => {
                    report.bad_datagrams += 1;
                    self.bad_in_a_row += 1;
                    if self.bad_in_a_row > config.max_bad_datagrams {
                        return Err(("too many malformed datagrams", Fault::Communication));
                    }
                    continue;
                }
            };
            self.bad_in_a_row = 0;
            report.received += 1;
            self.peer = Some(from);
            self.reflected = m.sequence_counter;
            self.receive_multiplier = m.receive_multiplier;
            return Ok(m);
        }
    }
}
