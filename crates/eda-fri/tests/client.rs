//! The client against a scripted robot side: monitoring messages built by hand (by the wire
//! rules, not by eda-fri's encoder) sent over loopback one at a time, each reply decoded and
//! held to what the protocol and `FriRobot`'s documentation say: the answers before
//! COMMANDING_ACTIVE, the torque passed through, the counters, the dropout policy, and every
//! way a session ends.

use std::net::{SocketAddr, UdpSocket};
use std::time::{Duration, Instant};

use eda::robot::{Fault, PositionRobot, Robot, RobotState};
use eda_fri::{
    decode_command, ClientCommandMode, DecodedCommand, FriConfig, FriRobot, SessionReport,
    SessionState, DROPOUT_DAMPING_NMS_PER_RAD, DROPOUT_RECOVERY_CYCLES,
};

use crate::wire_rules::{monitoring_bytes_in, Q};

/// One datagram of the robot side's script.
#[derive(Clone, Copy, Debug)]
enum Send {
    /// A monitoring message: session state, sequence counter, measured (and commanded and
    /// interpolator) position offset from `Q` by this much on every joint.
    Monitoring(SessionState, u32, f64),
    /// Bytes that are no FRI message.
    Garbage,
}

const TORQUE: u64 = 3;
const POSITION: u64 = 1;

fn q_at(offset: f64) -> [f64; 7] {
    Q.map(|q| q + offset)
}

/// A session: the robot side plays `script` in a thread (each datagram, then up to 100 ms for
/// the client's reply), while `client` drives a `FriRobot` bound on loopback. Returns what
/// `client` returned, the reply to each datagram (none: no reply), and the client's report.
fn session<T>(
    config: FriConfig,
    mode: u64,
    script: &[Send],
    client: impl FnOnce(&mut FriRobot) -> T,
) -> (T, Vec<Option<DecodedCommand>>, SessionReport) {
    let mut fri = FriRobot::bind(FriConfig {
        bind: "127.0.0.1:0".parse().unwrap(),
        ..config
    })
    .unwrap();
    let to: SocketAddr = fri.local_addr().unwrap();
    let robot = UdpSocket::bind("127.0.0.1:0").unwrap();
    robot
        .set_read_timeout(Some(Duration::from_millis(100)))
        .unwrap();
    std::thread::scope(|s| {
        let side = s.spawn(|| {
            let mut replies = Vec::new();
            let mut buf = [0u8; 2048];
            for step in script {
                let bytes = match *step {
                    Send::Monitoring(state, seq, dq) => {
                        monitoring_bytes_in(state as i32, seq, &q_at(dq), mode)
                    }
                    Send::Garbage => vec![0xff, 0x01, 0x02],
                };
                robot.send_to(&bytes, to).unwrap();
                replies.push(
                    robot
                        .recv_from(&mut buf)
                        .ok()
                        .map(|(n, _)| decode_command(&buf[..n], 7).expect("a valid command")),
                );
            }
            replies
        });
        let out = client(&mut fri);
        let replies = side.join().unwrap();
        (out, replies, fri.report().clone())
    })
}

fn config() -> FriConfig {
    FriConfig {
        connect_timeout_s: 2.0,
        ..FriConfig::default()
    }
}

fn reply(r: &Option<DecodedCommand>) -> &DecodedCommand {
    r.as_ref().expect("the client replied")
}

#[test]
fn the_client_answers_each_session_state_and_passes_the_torque_through() {
    use SessionState::*;
    let script = [
        Send::Monitoring(MonitoringWait, 11, 0.0),
        Send::Monitoring(MonitoringReady, 12, 0.0),
        Send::Monitoring(CommandingWait, 13, 0.0),
        Send::Monitoring(CommandingActive, 14, 0.0),
        Send::Monitoring(CommandingActive, 15, 0.01),
        Send::Monitoring(CommandingActive, 16, 0.02),
        Send::Monitoring(CommandingActive, 17, 0.03),
        Send::Monitoring(Idle, 18, 0.03),
    ];
    let taus = [[1.5; 7], [-2.25; 7], [0.125; 7]];
    let ((start, times, end), replies, report) = session(config(), TORQUE, &script, |fri| {
        let start = fri.wait_for_commanding().unwrap();
        let mut state = RobotState::new(7);
        let mut times = Vec::new();
        for tau in &taus {
            fri.read(&mut state).unwrap();
            times.push(state.time_s);
            assert_eq!(state.q, q_at(times.len() as f64 * 0.01));
            fri.command(tau).unwrap();
        }
        (start, times, fri.read(&mut state))
    });
    assert_eq!(start, Q, "controllers start from the measured position");
    // monitoring: the commanded position back, no torque
    for r in &replies[..2] {
        assert_eq!(&*reply(r).joint_position.unwrap(), &Q);
        assert!(reply(r).joint_torque.is_none());
    }
    // COMMANDING_WAIT: the interpolator's position and a dummy zero torque (TORQUE mode)
    assert_eq!(&*reply(&replies[2]).joint_position.unwrap(), &Q);
    assert_eq!(&*reply(&replies[2]).joint_torque.unwrap(), &[0.0; 7]);
    // the first active message: the measured position, zero torque
    assert_eq!(&*reply(&replies[3]).joint_torque.unwrap(), &[0.0; 7]);
    // then the controller's torque, bit for bit, with the measured position
    for (k, tau) in taus.iter().enumerate() {
        let r = reply(&replies[4 + k]);
        assert_eq!(&*r.joint_torque.unwrap(), tau);
        assert_eq!(&*r.joint_position.unwrap(), &q_at((k + 1) as f64 * 0.01));
    }
    // every reply reflects the robot's counter; the client's own counts up from 0
    for (k, r) in replies[..7].iter().enumerate() {
        assert_eq!(reply(r).reflected_sequence_counter, 11 + k as u32);
        assert_eq!(reply(r).sequence_counter, k as u32);
    }
    assert!(replies[7].is_none(), "nothing answers IDLE");
    assert_eq!(end, Err(Fault::Stopped));
    assert_eq!(
        report.ended.as_deref(),
        Some("the robot closed the session")
    );
    assert_eq!((report.received, report.sent), (8, 7));
    // the robot's time advances a send period a message
    for w in times.windows(2) {
        assert!((w[1] - w[0] - 0.001).abs() < 1e-12, "{times:?}");
    }
}

#[test]
fn lost_messages_bring_damping_alone_until_the_stream_is_back() {
    use SessionState::CommandingActive as Active;
    let mut script = vec![
        Send::Monitoring(SessionState::CommandingWait, 1, 0.0),
        Send::Monitoring(Active, 2, 0.0),
        Send::Monitoring(Active, 3, 0.0),
        // 4, 5 and 6 lost; the arm moved 2 mrad meanwhile
        Send::Monitoring(Active, 7, 0.002),
    ];
    let n = DROPOUT_RECOVERY_CYCLES;
    script.extend((0..n).map(|k| Send::Monitoring(Active, 8 + k, 0.002)));
    let tau = [4.0; 7];
    let ((signals, times), replies, report) = session(config(), TORQUE, &script, |fri| {
        fri.wait_for_commanding().unwrap();
        let mut state = RobotState::new(7);
        let (mut signals, mut times) = (Vec::new(), Vec::new());
        for _ in 0..n + 2 {
            fri.read(&mut state).unwrap();
            signals.push(fri.signals()[0]);
            times.push(state.time_s);
            fri.command(&tau).unwrap();
        }
        (signals, times)
    });
    let torque = |k: usize| reply(&replies[k]).joint_torque.unwrap();
    assert_eq!(&*torque(2), &tau, "before the gap");
    // over the gap: −b q̇, q̇ from the positions 4 periods apart
    let damping = -DROPOUT_DAMPING_NMS_PER_RAD * 0.002 / 0.004;
    for &x in torque(3).iter() {
        assert!((x - damping).abs() < 1e-9, "{x} vs {damping}");
    }
    // damping alone (zero: the arm stands) for the recovery, then the controller again
    for k in 4..3 + n as usize {
        assert!(torque(k).iter().all(|x| x.abs() < 1e-9), "message {k}");
    }
    assert_eq!(&*torque(3 + n as usize), &tau, "recovered");
    assert_eq!(signals[1], 1.0);
    assert_eq!(*signals.last().unwrap(), 0.0);
    assert!((times[1] - times[0] - 0.004).abs() < 1e-12, "{times:?}");
    assert_eq!((report.dropouts, report.lost_messages), (1, 3));
    assert_eq!(report.damping_only_cycles, u64::from(n));
}

#[test]
fn a_silent_robot_is_a_fault_after_the_timeout() {
    let script = [
        Send::Monitoring(SessionState::CommandingWait, 1, 0.0),
        Send::Monitoring(SessionState::CommandingActive, 2, 0.0),
    ];
    let ((fault, waited), _, report) = session(config(), TORQUE, &script, |fri| {
        fri.wait_for_commanding().unwrap();
        let t = Instant::now();
        let fault = fri.read(&mut RobotState::new(7));
        (fault, t.elapsed())
    });
    assert_eq!(fault, Err(Fault::Communication));
    assert_eq!(report.ended.as_deref(), Some("receive timeout"));
    // 20 periods of 1 ms, not the connection timeout
    assert!(waited >= Duration::from_millis(20), "{waited:?}");
    assert!(waited < Duration::from_millis(1000), "{waited:?}");
}

#[test]
fn leaving_commanding_active_ends_the_run() {
    let script = [
        Send::Monitoring(SessionState::CommandingWait, 1, 0.0),
        Send::Monitoring(SessionState::CommandingActive, 2, 0.0),
        Send::Monitoring(SessionState::MonitoringWait, 3, 0.0),
    ];
    let (fault, replies, report) = session(config(), TORQUE, &script, |fri| {
        fri.wait_for_commanding().unwrap();
        fri.read(&mut RobotState::new(7))
    });
    assert_eq!(fault, Err(Fault::Communication));
    let ended = report.ended.unwrap();
    assert!(ended.contains("connection quality"), "{ended}");
    assert!(replies[2].is_none());
}

#[test]
fn a_session_in_another_command_mode_is_refused_before_commanding() {
    let script = [
        Send::Monitoring(SessionState::MonitoringReady, 1, 0.0),
        Send::Monitoring(SessionState::CommandingWait, 2, 0.0),
    ];
    let position = FriConfig {
        command_mode: ClientCommandMode::Position,
        ..config()
    };
    let (out, replies, report) =
        session(position, TORQUE, &script, |fri| fri.wait_for_commanding());
    assert_eq!(out, Err(Fault::Communication));
    let ended = report.ended.unwrap();
    assert!(ended.contains("expects Torque commands"), "{ended}");
    assert!(replies[0].is_some() && replies[1].is_none());
}

#[test]
fn a_position_session_sends_positions_alone_and_refuses_a_torque() {
    let script = [
        Send::Monitoring(SessionState::CommandingWait, 1, 0.0),
        Send::Monitoring(SessionState::CommandingActive, 2, 0.0),
        Send::Monitoring(SessionState::CommandingActive, 3, 0.0),
        Send::Monitoring(SessionState::CommandingActive, 4, 0.0),
    ];
    let position = FriConfig {
        command_mode: ClientCommandMode::Position,
        ..config()
    };
    let target = q_at(0.05);
    let (torque, replies, report) = session(position, POSITION, &script, |fri| {
        fri.wait_for_commanding().unwrap();
        let mut state = RobotState::new(7);
        fri.read(&mut state).unwrap();
        fri.command_position(&target).unwrap();
        fri.read(&mut state).unwrap();
        fri.command(&[1.0; 7])
    });
    // COMMANDING_WAIT in POSITION mode: the interpolator's position, no torque
    assert!(reply(&replies[0]).joint_torque.is_none());
    assert_eq!(&*reply(&replies[2]).joint_position.unwrap(), &target);
    assert!(reply(&replies[2]).joint_torque.is_none());
    assert_eq!(torque, Err(Fault::Communication));
    assert!(replies[3].is_none(), "a refused torque sends nothing");
    let ended = report.ended.unwrap();
    assert!(
        ended.contains("torque command in a POSITION-mode session"),
        "{ended}"
    );
}

#[test]
fn a_non_finite_torque_is_refused_and_not_sent() {
    let script = [
        Send::Monitoring(SessionState::CommandingWait, 1, 0.0),
        Send::Monitoring(SessionState::CommandingActive, 2, 0.0),
        Send::Monitoring(SessionState::CommandingActive, 3, 0.0),
    ];
    let (out, replies, report) = session(config(), TORQUE, &script, |fri| {
        fri.wait_for_commanding().unwrap();
        fri.read(&mut RobotState::new(7)).unwrap();
        let mut tau = [0.0; 7];
        tau[4] = f64::NAN;
        fri.command(&tau)
    });
    assert_eq!(out, Err(Fault::NonFinite { joint: 4 }));
    assert!(replies[2].is_none());
    assert_eq!(
        report.ended.as_deref(),
        Some("refused to encode a non-finite command")
    );
}

#[test]
fn malformed_datagrams_are_skipped_up_to_the_limit() {
    use SessionState::*;
    let script = [
        Send::Garbage,
        Send::Garbage,
        Send::Monitoring(CommandingWait, 1, 0.0),
        Send::Monitoring(CommandingActive, 2, 0.0),
    ];
    let tolerant = FriConfig {
        max_bad_datagrams: 2,
        ..config()
    };
    let (out, replies, report) = session(tolerant.clone(), TORQUE, &script, |fri| {
        fri.wait_for_commanding()
    });
    assert_eq!(out, Ok(Q.to_vec()));
    assert!(replies[0].is_none() && replies[1].is_none() && replies[3].is_some());
    assert_eq!(report.bad_datagrams, 2);
    let script = [Send::Garbage, Send::Garbage, Send::Garbage];
    let (out, _, report) = session(tolerant, TORQUE, &script, |fri| fri.wait_for_commanding());
    assert_eq!(out, Err(Fault::Communication));
    assert_eq!(
        report.ended.as_deref(),
        Some("too many malformed datagrams")
    );
}
