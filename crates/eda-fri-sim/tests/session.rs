//! A session from start to end against the simulated FRI robot: the approach from a robot
//! standing elsewhere, the hold at the end until the robot side closes the session.
#![allow(missing_docs)]

use eda_fri::task::ClientOptions;
use eda_fri::ConnectionQuality;
use eda_fri::DROPOUT_RECOVERY_CYCLES;
use eda_fri_sim::task::{run_task_over_fri_sim_with, FriSimTaskRun, RobotSide};
use eda_fri_sim::Injection;
use eda_sim::TaskSpec;
use eda_task::TaskOptions;

fn spec(name: &str) -> TaskSpec {
    TaskSpec::from_file(
        std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../tasks")).join(name),
    )
    .unwrap()
}

/// Real-time sessions share two cores: one at a time.
static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn over_fri(spec: &TaskSpec, side: &RobotSide, options: &TaskOptions) -> FriSimTaskRun {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    run_task_over_fri_sim_with(
        eda_sim::prepare(spec.clone()).unwrap(),
        side,
        options,
        &ClientOptions::default(),
    )
    .unwrap()
}

fn from(q: &[f64]) -> RobotSide {
    RobotSide {
        start_q: Some(q.to_vec()),
        ..RobotSide::default()
    }
}

/// Where task 1 starts (settled in simulation).
fn task1_start(s: &TaskSpec) -> Vec<f64> {
    eda_sim::task::start_configuration(&mut eda_sim::prepare(s.clone()).unwrap()).unwrap()
}

#[test]
fn a_robot_standing_away_from_the_start_approaches_it_then_runs_the_task() {
    let mut s = spec("task1_submovements.toml");
    s.control_period_s = 0.003;
    s.robot.approach_speed_m_s = 0.25;
    s.robot.approach_speed_rad_s = 1.0;
    s.robot.approach_hold_s = 0.3;
    let mut q = task1_start(&s);
    for (qi, d) in q.iter_mut().zip([0.15, -0.1, 0.1, 0.15, 0.0, 0.1, 0.2]) {
        *qi += d;
    }
    let o = over_fri(&s, &from(&q), &TaskOptions::scaled(0.5));
    assert!(
        o.run.fault.is_none(),
        "{:?} / {:?}",
        o.run.fault,
        o.robot_side
    );
    let a = o.run.approach.expect("an approach");
    eprintln!("{a}");
    assert!(a.position_m > 0.05 && a.duration_s > 0.5, "{a:?}");
    // logged apart, every tick of it
    let log = o.run.approach_log.as_ref().expect("the approach's log");
    let ticks = ((a.duration_s + a.hold_s) / s.control_period_s).round() as usize;
    assert_eq!(log.rows(), ticks);
    // the task ran from its own start: phase 0 converged as it does from the settled start
    let p = &o.run.phases[0];
    assert!(p.metrics["tracking_final_m"] < 0.01, "{:?}", p.metrics);
    // refused instead when asked to (at full length: a shortened run bridges every phase)
    s.robot.approach = eda_task::schema::Approach::Refuse;
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let refused = run_task_over_fri_sim_with(
        eda_sim::prepare(s.clone()).unwrap(),
        &from(&q),
        &TaskOptions::default(),
        &ClientOptions::default(),
    );
    match refused {
        Ok(r) => panic!("not refused: {:?}", r.run.fault),
        Err(e) => assert!(e.to_string().contains("max_start_jump_m"), "{e}"),
    }
}

#[test]
fn the_hold_answers_until_the_robot_side_ends_the_session() {
    let mut s = spec("task1_submovements.toml");
    s.control_period_s = 0.003;
    // the robot side stays active 1 s past the task; the hold would last 5 s
    let options = TaskOptions {
        hold_s: 5.0,
        ..TaskOptions::scaled(0.2)
    };
    let o = over_fri(&s, &RobotSide::default(), &options);
    assert!(o.run.fault.is_none(), "{:?}", o.run.fault);
    let hold = o.run.hold.as_ref().expect("a hold");
    eprintln!(
        "hold {hold:?}; robot side: {:?}",
        o.robot_side.as_ref().map(|r| &r.ended)
    );
    assert_eq!(hold.ended, "the robot ended the session");
    assert!((hold.duration_s - 1.0).abs() < 0.1, "{hold:?}");
    let log = o.run.hold_log.as_ref().expect("the hold's log");
    assert_eq!(
        log.rows(),
        (hold.duration_s / s.control_period_s).round() as usize
    );
    let robot = o.robot_side.unwrap();
    assert!(robot.ended.contains("active time"), "{}", robot.ended);
    assert!(robot.missed <= 20, "{} missed", robot.missed);
    // the arm held the last virtual pose: the session's measured q barely moved in the hold
    assert!(robot.limit.is_none(), "{:?}", robot.limit);
}

/// Task 1 at 3 ms, shortened, with `lost` monitoring messages lost from active cycle 200.
fn with_burst(lost: u64, floor: ConnectionQuality) -> FriSimTaskRun {
    let mut s = spec("task1_submovements.toml");
    s.control_period_s = 0.003;
    let side = RobotSide {
        inject: Injection {
            lose_monitoring: Some((200, lost)),
            ..Injection::default()
        },
        min_commanding_quality: Some(floor),
        ..RobotSide::default()
    };
    over_fri(&s, &side, &TaskOptions::scaled(0.3))
}

fn dropout_rows(o: &FriSimTaskRun) -> usize {
    o.run
        .log
        .values(eda::log::Quantity::Dropout)
        .iter()
        .filter(|d| **d == 1.0)
        .count()
}

#[test]
fn a_dropout_burst_is_ridden_through_with_damping_and_counted() {
    // a KUKA controller keeps commanding at GOOD quality (up to 2 misses in 100 cycles): two
    // lost messages are ridden through
    let o = with_burst(2, ConnectionQuality::Good);
    assert!(
        o.run.fault.is_none(),
        "{:?} / {:?}",
        o.run.fault,
        o.robot_side
    );
    eprintln!("{:?}", o.session);
    assert_eq!((o.session.dropouts, o.session.lost_messages), (1, 2));
    let n = DROPOUT_RECOVERY_CYCLES as u64;
    assert_eq!(o.session.damping_only_cycles, n);
    assert_eq!(
        dropout_rows(&o),
        n as usize,
        "the damping-only ticks are logged"
    );
    assert!(o.run.phases[0].metrics["tracking_final_m"] < 0.02);
    // a robot application that allows FAIR: a burst of 8 is ridden through too
    let o = with_burst(8, ConnectionQuality::Fair);
    assert!(
        o.run.fault.is_none(),
        "{:?} / {:?}",
        o.run.fault,
        o.robot_side
    );
    assert_eq!((o.session.dropouts, o.session.lost_messages), (1, 8));
    assert_eq!(dropout_rows(&o), n as usize);
    // the same burst at the GOOD floor ends the session on the robot side, whatever the client
    let o = with_burst(8, ConnectionQuality::Good);
    assert!(o.run.fault.is_some());
    let robot = o.robot_side.unwrap();
    assert!(robot.ended.contains("below GOOD"), "{}", robot.ended);
}

#[test]
fn every_task_file_runs_over_the_simulated_fri_robot() {
    // shortened to about 1.5 s each; every third with receiveMultiplier 2, every third at 5 ms
    let dir = std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../tasks"));
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 7, "{files:?}");
    let (mut multiplied, mut at_5ms) = (0, 0);
    for (i, f) in files.iter().enumerate() {
        let mut s = TaskSpec::from_file(f).unwrap();
        let mut side = RobotSide::default();
        match i % 3 {
            0 => {
                side.receive_multiplier = Some(2);
                multiplied += 1;
            }
            1 => {
                s.control_period_s = 0.005;
                at_5ms += 1;
            }
            _ => {}
        }
        let total: f64 = s.phases.iter().map(|p| p.duration_s).sum();
        let o = over_fri(&s, &side, &TaskOptions::scaled((1.5 / total).min(1.0)));
        let name = f.file_name().unwrap().to_string_lossy();
        let robot = o.robot_side.as_ref().unwrap();
        eprintln!(
            "{name}: {} phases, {} rows, robot {} active cycles, {} missed",
            o.run.phases.len(),
            o.run.log.rows(),
            robot.active_cycles,
            robot.missed
        );
        assert!(
            o.run.fault.is_none(),
            "{name}: {:?}; robot side {robot:?}",
            o.run.fault
        );
        assert_eq!(o.run.phases.len(), s.phases.len(), "{name}");
        assert!(robot.limit.is_none(), "{name}: {:?}", robot.limit);
        assert!(robot.missed <= 20, "{name}: {} missed", robot.missed);
    }
    assert!(multiplied > 0 && at_5ms > 0);
}

/// A later phase refused at its start over FRI: the client damps the arm (the stop's joint
/// damping, answered every cycle) instead of going silent, then ends; the run keeps phase 0.
#[test]
fn a_phase_refused_at_its_start_damps_the_arm_before_the_session_ends() {
    let mut s = spec("task1_submovements.toml");
    s.control_period_s = 0.003;
    let text = eda_testing::FAR_PHASE_TOML;
    s.phases
        .push(TaskSpec::from_toml(text, "far.toml").unwrap().phases[0].clone());
    s.checks.clear();
    // at full length: a shortened run would bridge the jump
    let o = over_fri(&s, &RobotSide::default(), &TaskOptions::default());
    assert!(
        matches!(
            o.run.fault,
            Some((eda::robot::Fault::PhaseRefused { phase: 1 }, _))
        ),
        "{:?}",
        o.run.fault
    );
    assert!(
        o.run
            .refusal
            .as_deref()
            .is_some_and(|r| r.contains("phases[1].max_start_jump_m")),
        "{:?}",
        o.run.refusal
    );
    assert_eq!(o.run.phases.len(), 1);
    let robot = o.robot_side.unwrap();
    eprintln!(
        "robot side: {} ({} active cycles, {} missed)",
        robot.ended, robot.active_cycles, robot.missed
    );
    assert!(robot.limit.is_none(), "{:?}", robot.limit);
    // phase 0 (6 s) and the damping (0.2 s) answered: at 3 ms, about 2 067 active cycles
    let phase0 = (6.0 / 0.003) as u64;
    assert!(
        robot.active_cycles >= phase0 + 60,
        "{}",
        robot.active_cycles
    );
    assert!(robot.missed <= 20, "{} missed", robot.missed);
}
