//! The simulated robot against a client that behaves like KUKA's FRI SDK example clients: it
//! binds its own port, connects its socket to the controller's address (so that datagrams
//! from any other address or port are dropped), mirrors the interpolator while commanding
//! waits, and overlays a torque sine (TORQUE mode) or a joint sine (POSITION mode).
#![allow(missing_docs)]

use std::net::{SocketAddr, UdpSocket};
use std::time::Duration;

use eda::dynamics::gravity_torques;
use eda::{Data, Model};
use eda_fri::{
    decode_monitoring, encode_command, ClientCommandMode, Command, SessionState, MAX_DATAGRAM,
};
use eda_fri_sim::{serve, JointImpedance, SimFriConfig, SimFriReport};
use eda_sim::{SimConfig, SimRobot};

const HOME: [f64; 7] = [0.0, 0.5, 0.0, -1.2, 0.0, 0.8, 0.0];

/// What the overlay commands in COMMANDING_ACTIVE at time t (s since it began), given the
/// interpolator's position: (joint position, torque, wrench).
type Overlay = dyn Fn(f64, &[f64]) -> (Vec<f64>, Option<Vec<f64>>, Option<[f64; 6]>);

/// What the client saw of one session.
#[derive(Debug, Default)]
struct Seen {
    /// (robot time stamp in s, measured q) of every COMMANDING_ACTIVE message.
    active: Vec<(f64, Vec<f64>)>,
    /// Measured and commanded torque, commanded joint position of the active messages.
    measured_torque: Vec<Vec<f64>>,
    commanded_torque: Vec<Vec<f64>>,
    commanded_q: Vec<Vec<f64>>,
    /// The session left COMMANDING_ACTIVE after being in it.
    left_commanding: bool,
}

/// Real-time sessions share two cores: one at a time.
static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// Serve `sim` at `period_ms` to a KUKA-like client running `overlay`; both sides' views.
fn session(
    sim: impl Fn() -> SimRobot,
    period_ms: u32,
    mode: ClientCommandMode,
    active_s: f64,
    overlay: &Overlay,
) -> (Seen, SimFriReport) {
    session_with(
        sim,
        period_ms,
        mode,
        active_s,
        overlay,
        JointImpedance::default(),
    )
}

/// [`session`] with the robot application's joint impedance under a TORQUE overlay.
fn session_with(
    sim: impl Fn() -> SimRobot,
    period_ms: u32,
    mode: ClientCommandMode,
    active_s: f64,
    overlay: &Overlay,
    impedance: JointImpedance,
) -> (Seen, SimFriReport) {
    // a session the shared machine dropped (a stalled thread: replies late) is not the robot's
    // behaviour under test: run it again, at most twice
    for _ in 0..2 {
        let (seen, report) =
            one_session(sim(), period_ms, mode, active_s, overlay, impedance.clone());
        if !report.ended.contains("connection quality dropped") {
            return (seen, report);
        }
        eprintln!("retrying a session the machine dropped: {}", report.ended);
    }
    one_session(sim(), period_ms, mode, active_s, overlay, impedance)
}

fn one_session(
    sim: SimRobot,
    period_ms: u32,
    mode: ClientCommandMode,
    active_s: f64,
    overlay: &Overlay,
    joint_impedance: JointImpedance,
) -> (Seen, SimFriReport) {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let client = UdpSocket::bind("127.0.0.1:0").unwrap();
    // the controller's own port, fixed before the session as on a robot
    let controller: SocketAddr = UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap();
    let config = SimFriConfig {
        bind: controller,
        client_command_mode: mode,
        joint_impedance,
        ..SimFriConfig::loopback(client.local_addr().unwrap(), period_ms, active_s)
    };
    let server = std::thread::spawn(move || serve(sim, &config).unwrap());
    // KUKA's client connects to HOST:PORT: the kernel drops datagrams from anyone else
    client.connect(controller).unwrap();
    client
        .set_read_timeout(Some(Duration::from_secs(3)))
        .unwrap();
    let mut seen = Seen::default();
    let (mut buf, mut out) = ([0u8; MAX_DATAGRAM], [0u8; MAX_DATAGRAM]);
    let (mut seq, mut t0) = (0u32, None);
    while let Ok(len) = client.recv(&mut buf) {
        let Ok(m) = decode_monitoring(&buf[..len], 7) else {
            continue;
        };
        let ipo = m.ipo_q.unwrap_or(m.measured_q);
        let (sec, ns) = m.timestamp.expect("every message has a time stamp");
        let stamp = f64::from(sec) + f64::from(ns) * 1e-9;
        let zeros = [0.0; 7];
        let (q, tau, wrench) = match m.session_state {
            SessionState::Idle => break,
            SessionState::CommandingWait => (
                Some(ipo.to_vec()),
                (mode == ClientCommandMode::Torque).then(|| zeros.to_vec()),
                None,
            ),
            SessionState::CommandingActive => {
                let t = stamp - *t0.get_or_insert(stamp);
                seen.active.push((t, m.measured_q.to_vec()));
                seen.measured_torque
                    .push(m.measured_torque.unwrap().to_vec());
                seen.commanded_torque
                    .push(m.commanded_torque.map(|v| v.to_vec()).unwrap_or_default());
                seen.commanded_q.push(m.commanded_q.unwrap().to_vec());
                let (q, tau, wrench) = overlay(t, &ipo);
                (Some(q), tau, wrench)
            }
            _ => {
                seen.left_commanding |= !seen.active.is_empty();
                (None, None, None)
            }
        };
        seq += 1;
        let cmd = Command {
            sequence_counter: seq,
            reflected_sequence_counter: m.sequence_counter,
            joint_position: q.as_deref(),
            joint_torque: tau.as_deref(),
            wrench: wrench.as_ref(),
        };
        let n = encode_command(&cmd, &mut out).unwrap();
        client.send(&out[..n]).unwrap();
    }
    (seen, server.join().unwrap())
}

fn arm() -> SimRobot {
    SimRobot::new(Model::iiwa14(), &HOME, SimConfig::default()).unwrap()
}

/// The torque sine of KUKA's torque-overlay example on joint 7 (0.5 N·m at 0.5 Hz).
fn torque_sine(t: f64, ipo: &[f64]) -> (Vec<f64>, Option<Vec<f64>>, Option<[f64; 6]>) {
    let mut tau = vec![0.0; 7];
    tau[6] = 0.5 * (std::f64::consts::PI * t).sin();
    (ipo.to_vec(), Some(tau), None)
}

#[test]
fn the_robot_time_follows_its_own_period_and_a_connected_client_is_answered() {
    let (fast, fast_report) = session(arm, 1, ClientCommandMode::Torque, 1.0, &torque_sine);
    let (slow, slow_report) = session(arm, 5, ClientCommandMode::Torque, 1.0, &torque_sine);
    // a client that accepts only the controller's address and port got the whole session
    assert!(
        fast.active.len() >= 990,
        "{} active cycles",
        fast.active.len()
    );
    assert!(
        slow.active.len() >= 195,
        "{} active cycles",
        slow.active.len()
    );
    // a few late replies on a shared machine, never enough to drop the session (retried then)
    assert!(fast_report.missed <= 20 && slow_report.missed <= 4);
    // time stamps advance by the period
    let dt: Vec<f64> = slow.active.windows(2).map(|w| w[1].0 - w[0].0).collect();
    assert!(
        dt.iter().all(|d| (d - 0.005).abs() < 1e-6),
        "{:?}",
        &dt[..5]
    );
    // the same torque sine moves joint 7 the same way at 1 ms and at 5 ms: compare at the 5 ms
    // stamps (the 5 ms client holds each torque five times longer: a lag of half a period)
    let mut worst = 0.0f64;
    for (t, q) in &slow.active {
        let k = (t / 0.001).round() as usize;
        if let Some((tf, qf)) = fast.active.get(k) {
            assert!((tf - t).abs() < 1e-6);
            worst = worst.max((qf[6] - q[6]).abs());
        }
    }
    let swing = fast
        .active
        .iter()
        .map(|(_, q)| (q[6] - HOME[6]).abs())
        .fold(0.0, f64::max);
    eprintln!("joint 7 swings {swing:.4} rad; 1 ms and 5 ms differ by at most {worst:.2e} rad");
    assert!(swing > 0.05, "the sine moves the wrist: {swing}");
    assert!(worst < 1e-3, "{worst}");
}

#[test]
fn monitoring_carries_the_measured_torque_the_command_and_a_joint_sine_in_position_mode() {
    let model = Model::iiwa14();
    let mut data = Data::new(&model);
    let sine = |t: f64, _: &[f64]| {
        let mut q = HOME.to_vec();
        q[3] += 0.1 * (2.0 * std::f64::consts::PI * t).sin();
        (q, None, None)
    };
    let (seen, report) = session(arm, 2, ClientCommandMode::Position, 1.0, &sine);
    assert!(report.limit.is_none(), "{:?}", report.limit);
    assert!(seen.active.len() > 400);
    for k in 1..seen.active.len() {
        let (t, q) = &seen.active[k];
        // commandedJointPosition echoes what the client sent the cycle before
        let sent = HOME[3] + 0.1 * (2.0 * std::f64::consts::PI * seen.active[k - 1].0).sin();
        assert!((seen.commanded_q[k][3] - sent).abs() < 1e-12, "at {t}");
        // the ideal position-controlled arm is where the client put it
        assert!((q[3] - sent).abs() < 1e-12);
    }
    // in TORQUE mode, measuredTorque is the command plus the gravity compensation at q
    let (seen, _) = session(arm, 1, ClientCommandMode::Torque, 0.3, &torque_sine);
    for k in 1..seen.active.len() {
        let q = &seen.active[k].1;
        gravity_torques(&model, &mut data, q);
        for j in 0..7 {
            let expected = seen.commanded_torque[k][j] + data.gravity[j];
            assert!(
                (seen.measured_torque[k][j] - expected).abs() < 1e-9,
                "joint {j}: {} vs {expected}",
                seen.measured_torque[k][j]
            );
        }
    }
    assert!(
        seen.measured_torque[5][1].abs() > 10.0,
        "gravity at joint 2"
    );
}

/// KUKA's SDK torque-overlay example at its defaults (15 N·m at 0.25 Hz on joint 4, the
/// interpolator's position sent with the torque): under the application's joint impedance at
/// stiffness 0 nothing holds the arm, and joint 4 runs past its velocity limit within
/// seconds; under a joint impedance of 500 N·m/rad (damping ratio 0.7), as KUKA's controller
/// adds it, the arm deflects by about 15/500 = 0.03 rad and the session runs to its end.
#[test]
fn the_applications_joint_impedance_holds_kukas_torque_sine_example() {
    let sine = |t: f64, ipo: &[f64]| {
        let mut tau = vec![0.0; 7];
        tau[3] = 15.0 * (2.0 * std::f64::consts::PI * 0.25 * t).sin();
        (ipo.to_vec(), Some(tau), None)
    };
    let (_, free) = session(arm, 1, ClientCommandMode::Torque, 6.0, &sine);
    let limit = free.limit.clone().expect("nothing held the arm");
    assert!(
        limit.contains("joint 4") && limit.contains("velocity"),
        "{limit}"
    );
    let stiff = JointImpedance {
        stiffness_nm_per_rad: vec![500.0],
        damping_ratio: vec![0.7],
    };
    let (seen, held) = session_with(arm, 1, ClientCommandMode::Torque, 6.0, &sine, stiff);
    assert!(held.limit.is_none(), "{:?}", held.limit);
    let deflection = seen
        .active
        .iter()
        .map(|(_, q)| (q[3] - HOME[3]).abs())
        .fold(0.0, f64::max);
    // measured: 0.03000 rad (the sine is slow: the spring alone, 15/500)
    assert!((0.0295..0.0305).contains(&deflection), "{deflection}");
    // at the largest deflection (the arm at rest there, so no damping) the drives apply the
    // client's torque, the spring's and the gravity compensation
    let k = (0..seen.active.len())
        .max_by(|&a, &b| {
            let d = |i: usize| (seen.active[i].1[3] - HOME[3]).abs();
            d(a).total_cmp(&d(b))
        })
        .unwrap();
    let model = Model::iiwa14();
    let mut data = Data::new(&model);
    gravity_torques(&model, &mut data, &seen.active[k].1);
    let spring = 500.0 * (HOME[3] - seen.active[k].1[3]);
    let expected = seen.commanded_torque[k][3] + spring + data.gravity[3];
    assert!(
        // measured: 0.005 N·m
        (seen.measured_torque[k][3] - expected).abs() < 0.05,
        "measured {} expected {expected} (spring {spring})",
        seen.measured_torque[k][3]
    );
    // a value out of KUKA's range is refused
    let bad = JointImpedance {
        stiffness_nm_per_rad: vec![500.0],
        damping_ratio: vec![0.0],
    };
    assert!(bad.gains(&[1.0; 7]).unwrap_err().contains("0.1 to 1"));
}

#[test]
fn a_joint_past_its_limit_stops_the_robot_and_ends_the_session() {
    // a slow joint sine on joint 4 that reaches past its ±2.0944 rad (at most 0.96 rad/s)
    let sine = |t: f64, _: &[f64]| {
        let mut q = HOME.to_vec();
        q[3] -= 1.2 * (0.8 * t).sin();
        (q, None, None)
    };
    let (seen, report) = session(arm, 1, ClientCommandMode::Position, 2.5, &sine);
    let limit = report.limit.clone().expect("a limit stopped the robot");
    assert!(
        limit.contains("joint 4") && limit.contains("position limits"),
        "{limit}"
    );
    assert!(
        seen.left_commanding,
        "the client saw the session leave COMMANDING_ACTIVE"
    );
    assert!(report.ended.contains("braked"), "{}", report.ended);
    // it stopped just past the limit, not at the sine's far end
    assert!(
        (report.final_q[3] + 2.0944).abs() < 0.01,
        "{:?}",
        report.final_q
    );
    // the same sine five times faster passes the velocity limit (1.31 rad/s) first
    let fast = |t: f64, _: &[f64]| {
        let mut q = HOME.to_vec();
        q[3] -= 1.2 * (4.0 * t).sin();
        (q, None, None)
    };
    let (_, report) = session(arm, 1, ClientCommandMode::Position, 2.0, &fast);
    let limit = report.limit.expect("the velocity limit stopped the robot");
    assert!(
        limit.contains("joint 4") && limit.contains("velocity limit"),
        "{limit}"
    );
    // a torque above the effort limit: stopped before it is applied
    let shove = |_: f64, ipo: &[f64]| {
        let mut tau = vec![0.0; 7];
        tau[6] = 500.0;
        (ipo.to_vec(), Some(tau), None)
    };
    let (_, report) = session(arm, 1, ClientCommandMode::Torque, 1.0, &shove);
    let limit = report.limit.expect("the torque limit stopped the robot");
    assert!(
        limit.contains("joint 7") && limit.contains("torque limit"),
        "{limit}"
    );
    assert!((report.final_q[6] - HOME[6]).abs() < 1e-9, "not applied");
}

#[test]
fn a_wrench_is_refused_with_a_reason() {
    let push = |_: f64, ipo: &[f64]| (ipo.to_vec(), None, Some([0.0, 0.0, 5.0, 0.0, 0.0, 0.0]));
    let (seen, report) = session(arm, 1, ClientCommandMode::Torque, 1.0, &push);
    assert!(
        report.ended.contains("Cartesian wrench"),
        "{}",
        report.ended
    );
    assert!(seen.active.len() < 5 && seen.left_commanding);
    // a robot application in WRENCH mode is not simulated at all
    let config = SimFriConfig {
        client_command_mode: ClientCommandMode::Wrench,
        ..SimFriConfig::loopback("127.0.0.1:9".parse().unwrap(), 1, 1.0)
    };
    let err = serve(arm(), &config).unwrap_err();
    assert!(err.to_string().contains("not simulated"), "{err}");
}
