//! FriRobot against the simulated FRI robot over UDP on loopback, at the paper's 3 ms period.

use std::net::SocketAddr;

use eda::control::{Guarded, Limits};
use eda::robot::Fault;
use eda::run::{run, Log, RunOptions, VelocitySource};
use eda_fri::sim_robot::{serve, Injection, SimFriConfig, SimFriReport};
use eda_fri::{FriConfig, FriRobot};
use eda_sim::runner::{log_metrics, phase_controller, prepare, run_task, simulator, TaskOptions};
use eda_sim::task::TaskSpec;

fn spec(name: &str) -> TaskSpec {
    let mut s = TaskSpec::from_file(
        std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../tasks")).join(name),
    )
    .unwrap();
    s.control_period_s = 0.003;
    s
}

struct Outcome {
    log: Log,
    fault: Option<Fault>,
    robot: SimFriReport,
    bad_datagrams: u64,
}

/// Real-time sessions share two cores: one at a time.
static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// Run phase 0 of a task through FRI for `duration_s`, the robot side serving `active_s`.
fn over_fri(spec: &TaskSpec, duration_s: f64, active_s: f64, inject: Injection) -> Outcome {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let (model, q0) = prepare(spec).unwrap();
    let sim = simulator(spec, &model, &q0).unwrap();
    let client = FriRobot::bind(FriConfig {
        bind: "127.0.0.1:0".parse().unwrap(),
        connect_timeout_s: 5.0,
        ..Default::default()
    })
    .unwrap();
    let client_addr: SocketAddr = client.local_addr().unwrap();
    let config = SimFriConfig {
        client: client_addr,
        bind: "127.0.0.1:0".parse().unwrap(),
        send_period_ms: 3,
        receive_multiplier: 1,
        monitoring_s: 0.1,
        commanding_wait_s: 0.03,
        active_s,
        inject,
    };
    let server = std::thread::spawn(move || serve(sim, &config).unwrap());
    let mut c = phase_controller(spec, &model, 0, &q0).unwrap();
    let mut robot = Guarded::new(client, Limits::from_model(&model)).unwrap();
    let mut log = Log::for_run(&c, &robot);
    let out = run(
        &mut robot,
        &mut c,
        &RunOptions {
            duration_s,
            phase: 0,
            velocity: VelocitySource::FiniteDifference { alpha: 1.0 },
        },
        &mut log,
    )
    .unwrap();
    let bad = robot.inner().report().bad_datagrams;
    drop(robot); // the client goes away; the robot side notices and closes
    let report = server.join().unwrap();
    Outcome {
        log,
        fault: out.fault,
        robot: report,
        bad_datagrams: bad,
    }
}

#[test]
fn task1_over_fri_matches_the_direct_simulation() {
    let s = spec("task1_submovements.toml");
    let direct = run_task(&s, &TaskOptions::default()).unwrap();
    let d = &direct.phases[0].metrics;
    let o = over_fri(
        &s,
        s.phases[0].duration_s,
        s.phases[0].duration_s + 1.0,
        Injection::default(),
    );
    assert!(
        o.fault.is_none(),
        "{:?}; robot side: {:?}, {} rows",
        o.fault,
        o.robot,
        o.log.rows()
    );
    assert_eq!(
        o.log.rows(),
        direct.log.rows(),
        "every control period commanded"
    );
    let m = log_metrics(&o.log, 0, o.log.rows(), false);
    eprintln!(
        "direct {:?}\nfri {:?}\nrobot side {:?}",
        d, m, o.robot.ended
    );
    for k in ["tracking_rms_m", "tracking_final_m", "tracking_max_m"] {
        assert!(
            (m[k] - d[k]).abs() <= 0.05 * d[k] + 2e-4,
            "{k}: FRI {} vs direct {}",
            m[k],
            d[k]
        );
    }
    // loopback on a shared 2-core machine: a few replies may come later than 90 % of the period
    assert!(
        o.robot.missed <= 20,
        "missed replies: {} of {}",
        o.robot.missed,
        o.robot.active_cycles
    );
}

#[test]
fn task2_over_fri_matches_the_direct_simulation() {
    let mut s = spec("task2_rhythmic.toml");
    s.phases[0].duration_s = 4.0;
    let direct = run_task(&s, &TaskOptions::default()).unwrap();
    let d = &direct.phases[0].metrics;
    let o = over_fri(&s, 4.0, 5.0, Injection::default());
    assert!(o.fault.is_none(), "{:?}", o.fault);
    let m = log_metrics(&o.log, 0, o.log.rows(), false);
    for k in ["tracking_rms_m", "tracking_final_m"] {
        assert!(
            (m[k] - d[k]).abs() <= 0.05 * d[k] + 2e-4,
            "{k}: FRI {} vs direct {}",
            m[k],
            d[k]
        );
    }
}

#[test]
fn dropped_replies_end_commanding_with_the_log_kept() {
    let s = spec("task1_submovements.toml");
    let o = over_fri(
        &s,
        5.0,
        6.0,
        Injection {
            drop_replies_after: Some(300),
            ..Default::default()
        },
    );
    assert_eq!(o.fault, Some(Fault::Communication));
    assert!(o.robot.ended.contains("quality"), "{}", o.robot.ended);
    // about 300 commanded cycles plus the few until quality fell below GOOD
    assert!(
        o.log.rows() > 295 && o.log.rows() < 320,
        "{} rows",
        o.log.rows()
    );
    assert!(o.log.data.iter().all(|x| x.is_finite()));
}

#[test]
fn a_malformed_datagram_is_ignored_and_the_run_goes_on() {
    let s = spec("task1_submovements.toml");
    let o = over_fri(
        &s,
        1.5,
        2.5,
        Injection {
            malformed_at: Some(200),
            ..Default::default()
        },
    );
    assert!(o.fault.is_none(), "{:?}", o.fault);
    assert_eq!(o.bad_datagrams, 1);
    assert_eq!(o.log.rows(), 500);
}

#[test]
fn the_robot_side_notices_a_client_that_stops() {
    // the client runs 1 s of a 5 s session, then goes away
    let s = spec("task1_submovements.toml");
    let o = over_fri(&s, 1.0, 5.0, Injection::default());
    assert!(o.fault.is_none());
    assert!(o.robot.ended.contains("quality"), "{}", o.robot.ended);
    assert!(o.robot.active_cycles < 400, "{}", o.robot.active_cycles);
}
