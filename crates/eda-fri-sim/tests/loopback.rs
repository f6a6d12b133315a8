//! Task files run over FRI (`run_task_over_fri_sim`, the CLI's code path for `fri-sim`) against the simulated FRI
//! robot on loopback, at the paper's 3 ms period, compared with the direct simulation.
#![allow(missing_docs)]

use std::time::Duration;

use eda::robot::Fault;
use eda_fri::task::ClientOptions;
use eda_fri_sim::task::{run_task_over_fri_sim, FriSimTaskRun};
use eda_fri_sim::Injection;
use eda_sim::TaskSpec;
use eda_task::{Actuation, TaskOptions, TaskRun};

fn spec(name: &str) -> TaskSpec {
    let mut s = TaskSpec::from_file(
        std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../tasks")).join(name),
    )
    .unwrap();
    s.control_period_s = 0.003;
    s
}

/// Real-time sessions share two cores: one at a time.
static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn over_fri(spec: &TaskSpec, inject: Injection) -> FriSimTaskRun {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    run_task_over_fri_sim(
        eda_sim::prepare(spec.clone()).unwrap(),
        &inject,
        &TaskOptions::default(),
        &ClientOptions::default(),
    )
    .unwrap()
}

fn direct(spec: &TaskSpec) -> TaskRun {
    eda_sim::prepare(spec.clone())
        .and_then(|t| eda_sim::run_task(&t, &TaskOptions::default()))
        .unwrap()
}

/// Every metric of every phase within 5 % + `abs` of the direct simulation's.
fn assert_same_metrics(fri: &TaskRun, direct: &TaskRun, keys: &[&str], abs: f64) {
    assert_eq!(fri.phases.len(), direct.phases.len());
    for (f, d) in fri.phases.iter().zip(&direct.phases) {
        for k in keys {
            let (Some(x), Some(y)) = (f.metrics.get(*k), d.metrics.get(*k)) else {
                panic!("phase {}: {k} missing: {:?}", f.name, f.metrics)
            };
            eprintln!("{} {k}: FRI {x:.5}, direct {y:.5}", f.name);
            assert!(
                (x - y).abs() <= 0.05 * y.abs() + abs,
                "phase {} {k}: FRI {x} vs direct {y}",
                f.name
            );
        }
    }
}

/// Run `s` over FRI without faults and compare `keys` with its direct simulation.
fn matches_direct(s: &TaskSpec, keys: &[&str]) -> FriSimTaskRun {
    let o = over_fri(s, Injection::default());
    assert!(
        o.run.fault.is_none(),
        "{:?}; robot side {:?}",
        o.run.fault,
        o.robot_side
    );
    assert_same_metrics(&o.run, &direct(s), keys, 2e-4);
    o
}

#[test]
fn task1_over_fri_matches_the_direct_simulation() {
    let s = spec("task1_submovements.toml");
    let d = direct(&s);
    let o = over_fri(&s, Injection::default());
    let robot = o.robot_side.as_ref().unwrap();
    assert!(
        o.run.fault.is_none(),
        "{:?}; robot side {robot:?}",
        o.run.fault
    );
    assert_eq!(
        o.run.log.rows(),
        d.log.rows(),
        "every control period commanded"
    );
    assert_same_metrics(
        &o.run,
        &d,
        &["tracking_rms_m", "tracking_final_m", "tracking_max_m"],
        2e-4,
    );
    // loopback on a shared 2-core machine: a few replies may come later than 90 % of the period
    assert!(
        robot.missed <= 20,
        "missed replies: {} of {}",
        robot.missed,
        robot.active_cycles
    );
}

#[test]
fn task2_over_fri_matches_the_direct_simulation() {
    let mut s = spec("task2_rhythmic.toml");
    s.phases[0].duration_s = 4.0;
    matches_direct(&s, &["tracking_rms_m", "tracking_final_m"]);
}

/// Drawing then erasing over FRI: the robot side mounts the pen, then the eraser, as the client
/// enters each phase; the ink figures come from its canvas.
#[test]
fn task3_over_fri_draws_and_erases_like_the_direct_simulation() {
    let s = spec("task3_draw_erase.toml");
    let d = direct(&s);
    let o = over_fri(&s, Injection::default());
    assert!(o.run.fault.is_none(), "{:?}", o.run.fault);
    assert_eq!(o.run.ink_after_phase.len(), 2);
    assert_same_metrics(
        &o.run,
        &d,
        // (the contact force is the simulator's own signal: not on the wire)
        &["tracking_rms_m", "tracking_max_m", "ink_cells"],
        5e-4,
    );
    let draw = &o.run.phases[0].metrics;
    let erase = &o.run.phases[1].metrics;
    let (dd, de) = (&d.phases[0].metrics, &d.phases[1].metrics);
    assert!(
        (draw["ink_to_demo_mean_mm"] - dd["ink_to_demo_mean_mm"]).abs() < 1.0,
        "ink {} vs {} mm",
        draw["ink_to_demo_mean_mm"],
        dd["ink_to_demo_mean_mm"]
    );
    assert!(
        (erase["ink_erased_fraction"] - de["ink_erased_fraction"]).abs() < 0.03,
        "erased {} vs {}",
        erase["ink_erased_fraction"],
        de["ink_erased_fraction"]
    );
}

/// Position-actuated (paper Sec. V) over FRI's POSITION client mode, against the same mode in
/// direct simulation.
#[test]
fn task1_position_actuated_over_fri_matches_the_direct_simulation() {
    let mut s = spec("task1_submovements.toml");
    s.actuation = Actuation::Position;
    matches_direct(&s, &["tracking_rms_m", "tracking_final_m"]);
}

#[test]
fn dropped_replies_end_commanding_with_the_log_kept() {
    let mut s = spec("task1_submovements.toml");
    s.phases[0].duration_s = 5.0;
    let o = over_fri(
        &s,
        Injection {
            drop_replies_after: Some(300),
            ..Default::default()
        },
    );
    assert_eq!(o.run.fault.map(|f| f.0), Some(Fault::Communication));
    let robot = o.robot_side.unwrap();
    assert!(robot.ended.contains("quality"), "{}", robot.ended);
    assert!(o
        .session
        .ended
        .as_deref()
        .unwrap()
        .contains("COMMANDING_ACTIVE"));
    // about 300 commanded cycles plus the few until quality fell below GOOD
    let rows = o.run.log.rows();
    assert!(rows > 295 && rows < 320, "{rows} rows");
    assert!(o.run.log.data.iter().all(|x| x.is_finite()));
}

#[test]
fn delayed_replies_end_commanding_and_small_delays_do_not() {
    let mut s = spec("task1_submovements.toml");
    s.phases[0].duration_s = 2.0;
    // 1 ms of latency in a 2.7 ms reply window: nothing is late. A loaded machine can pause
    // a process for longer than the window's slack (4 replies missed at 3 ms once, while other
    // tests ran): that part is tried once more, and says so
    let small = || {
        over_fri(
            &s,
            Injection {
                delay_replies: Some((100, Duration::from_millis(1))),
                ..Default::default()
            },
        )
    };
    let mut o = small();
    if o.run.fault.is_some() {
        eprintln!(
            "NOTICE: 1 ms of delay faulted once ({:?}); trying again",
            o.run.fault
        );
        o = small();
    }
    assert!(
        o.run.fault.is_none(),
        "{:?} {:?}",
        o.run.fault,
        o.robot_side
    );
    // 5 ms: every reply from cycle 300 on is late
    s.phases[0].duration_s = 5.0;
    let o = over_fri(
        &s,
        Injection {
            delay_replies: Some((300, Duration::from_millis(5))),
            ..Default::default()
        },
    );
    assert_eq!(o.run.fault.map(|f| f.0), Some(Fault::Communication));
    let robot = o.robot_side.unwrap();
    assert!(robot.late >= 3, "{robot:?}");
    assert!(robot.ended.contains("quality"), "{}", robot.ended);
    let rows = o.run.log.rows();
    assert!(rows > 295 && rows < 320, "{rows} rows");
}

#[test]
fn a_malformed_datagram_is_ignored_and_the_run_goes_on() {
    let mut s = spec("task1_submovements.toml");
    s.phases[0].duration_s = 1.5;
    let o = over_fri(
        &s,
        Injection {
            malformed_at: Some(200),
            ..Default::default()
        },
    );
    assert!(o.run.fault.is_none(), "{:?}", o.run.fault);
    assert_eq!(o.session.bad_datagrams, 1);
    assert_eq!(o.run.log.rows(), 500);
}

#[test]
fn the_robot_side_notices_a_client_that_stops() {
    // the client runs a 1 s task; the robot side would stay active 1 s longer
    let mut s = spec("task1_submovements.toml");
    s.phases[0].duration_s = 1.0;
    let o = over_fri(&s, Injection::default());
    assert!(o.run.fault.is_none());
    let robot = o.robot_side.unwrap();
    assert!(robot.ended.contains("quality"), "{}", robot.ended);
    assert!(robot.active_cycles < 450, "{}", robot.active_cycles);
}

#[test]
fn a_command_mode_mismatch_is_refused_before_commanding() {
    // the robot application in TORQUE mode, the run position-actuated: `eda::control` is never
    // asked for a command, and the error says why
    let mut s = spec("task1_submovements.toml");
    s.phases[0].duration_s = 0.5;
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let model = eda_task::build::build_model(&s).unwrap();
    let mut prepared = eda_sim::prepare(s.clone()).unwrap();
    let q0 = eda_sim::task::start_configuration(&mut prepared).unwrap();
    let sim = eda_sim::task::simulator(&prepared, &q0).unwrap();
    let mut client = eda_fri::FriRobot::bind(eda_fri::FriConfig {
        bind: "127.0.0.1:0".parse().unwrap(),
        joints: model.dof(),
        period_s: 0.003,
        command_mode: eda_fri::ClientCommandMode::Position,
        connect_timeout_s: 3.0,
        ..Default::default()
    })
    .unwrap();
    let config = eda_fri_sim::SimFriConfig::loopback(client.local_addr().unwrap(), 3, 0.5);
    let server = std::thread::spawn(move || eda_fri_sim::serve(sim, &config).unwrap());
    assert_eq!(client.wait_for_commanding(), Err(Fault::Communication));
    let why = client.report().ended.clone().unwrap();
    assert!(
        why.contains("expects Torque") && why.contains("Position"),
        "{why}"
    );
    drop(client);
    let robot = server.join().unwrap();
    assert_eq!(robot.active_cycles, 0);
}
