//! Task files run over FCI (`run_task_over_fci_sim`, the CLI's code path for `franka-sim`):
//! eda's FCI client, franka-rs underneath, against the simulated Franka controller on
//! loopback in real time, compared with the direct simulation; and the controller's reflexes.
#![allow(missing_docs)]

use eda::robot::Fault;
use eda_franka::task::FciOptions;
use eda_franka_sim::task::{run_task_over_fci_sim, FciSimTaskRun};
use eda_franka_sim::{Injection, LOST_COMMANDS_IN_A_ROW};
use eda_sim::TaskSpec;
use eda_task::{TaskOptions, TaskRun};

fn spec(name: &str) -> TaskSpec {
    TaskSpec::from_file(
        std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../tasks/franka"))
            .join(name),
    )
    .unwrap()
}

/// Real-time sessions share two cores: one at a time.
static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn over_fci(spec: &TaskSpec, start_q: Option<&[f64]>, inject: Injection) -> FciSimTaskRun {
    over_fci_with(spec, start_q, inject, &TaskOptions::default())
}

fn over_fci_with(
    spec: &TaskSpec,
    start_q: Option<&[f64]>,
    inject: Injection,
    options: &TaskOptions,
) -> FciSimTaskRun {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    run_task_over_fci_sim(
        eda_sim::prepare(spec.clone()).unwrap(),
        start_q,
        &inject,
        options,
        FciOptions {
            realtime: franka::RealtimeConfig::Ignore,
            recover: false,
        },
    )
    .unwrap()
}

fn direct(spec: &TaskSpec) -> TaskRun {
    eda_sim::prepare(spec.clone())
        .and_then(|t| eda_sim::run_task(&t, &TaskOptions::default()))
        .unwrap()
}

#[test]
fn task1_over_fci_matches_the_direct_simulation() {
    let s = spec("task1_submovements.toml");
    let d = direct(&s);
    let o = over_fci(&s, None, Injection::default());
    let robot = o.robot_side.as_ref().expect("the controller's report");
    assert!(
        o.run.fault.is_none(),
        "{:?}: {:?} {robot:?}",
        o.run.fault,
        o.motion
    );
    assert_eq!((robot.motions, robot.reflexes.len()), (1, 0), "{robot:?}");
    // one command per state, the motion finished by the client
    assert_eq!(o.motion.states, o.motion.commands, "{:?}", o.motion);
    assert!(
        o.motion.ended.as_deref().unwrap_or("").contains("finished"),
        "{:?}",
        o.motion
    );
    let rows = o.run.log.rows() as u64;
    assert!(
        robot.motion_cycles >= rows,
        "{} cycles, {rows} rows",
        robot.motion_cycles
    );
    // a loaded machine may miss a command now and then; the robot held the last torque
    assert!(robot.lost_commands < rows / 100 + 5, "{robot:?}");
    for (f, dd) in o.run.phases.iter().zip(&d.phases) {
        for k in ["tracking_rms_m", "tracking_final_m"] {
            let (x, y) = (f.metrics[k], dd.metrics[k]);
            eprintln!("{k}: FCI {x:.6}, direct {y:.6}");
            // the state's f32 positions, a period of delay and the rate limiter
            assert!(
                (x - y).abs() <= 0.05 * y + 2e-4,
                "{k}: FCI {x} vs direct {y}"
            );
        }
    }
    for c in &s.checks {
        let r = eda_task::CheckRecord::evaluate(c, &o.run.phases, o.run.completed_phases());
        assert!(r.passed, "{r:?}");
    }
}

/// Task 3 on the FR3 over FCI: the table, the pen's contact and the ink are the simulated
/// controller's; the client's phases tell it which tool is mounted, and the ink it drew comes
/// back with the run. The drawing and the erasing match the direct simulation.
#[test]
fn task3_over_fci_draws_and_erases_on_the_controller_s_table() {
    let s = spec("task3_draw_erase.toml");
    let d = direct(&s);
    let o = over_fci(&s, None, Injection::default());
    let robot = o.robot_side.as_ref().expect("the controller's report");
    assert!(o.run.fault.is_none(), "{:?}: {robot:?}", o.run.fault);
    assert_eq!((robot.motions, robot.reflexes.len()), (1, 0), "{robot:?}");
    for (phase, k) in [
        ("draw", "ink_to_demo_mean_mm"),
        ("erase", "ink_erased_fraction"),
    ] {
        let metric = |r: &TaskRun| r.phases.iter().find(|p| p.name == phase).unwrap().metrics[k];
        let (x, y) = (metric(&o.run), metric(&d));
        eprintln!("{phase} {k}: FCI {x:.5}, direct {y:.5}");
        // measured: 2.2932 against 2.2930 mm, 1.0 against 1.0
        assert!(
            (x - y).abs() <= 0.01 * y,
            "{phase} {k}: FCI {x} vs direct {y}"
        );
    }
    // the contact checks cannot be evaluated over FCI (the client's log has no contact);
    // the ink checks pass
    for c in &s.checks {
        let r = eda_task::CheckRecord::evaluate(c, &o.run.phases, o.run.completed_phases());
        match c.metric.as_str() {
            "contact_fraction" | "contact_force_mean_n" => {
                assert!(!r.evaluated && !r.passed, "{r:?}")
            }
            _ => assert!(r.passed, "{r:?}"),
        }
    }
}

#[test]
fn lost_commands_stop_the_motion_with_fcis_communication_reflex() {
    let s = spec("task1_submovements.toml");
    let o = over_fci(
        &s,
        None,
        Injection {
            drop_commands_after: Some(500),
        },
    );
    let robot = o.robot_side.as_ref().unwrap();
    let Some((fault, t)) = o.run.fault else {
        panic!("no fault: {:?}", o.motion)
    };
    assert_eq!(fault, Fault::Communication, "{:?}", o.motion);
    // 500 cycles of the motion, then LOST_COMMANDS_IN_A_ROW lost ones
    assert!((0.49..0.56).contains(&t), "{t}");
    assert_eq!(robot.reflexes.len(), 1, "{robot:?}");
    assert!(
        robot.reflexes[0].starts_with("communication_constraints_violation: 20 commands lost"),
        "{robot:?}"
    );
    assert_eq!(LOST_COMMANDS_IN_A_ROW, 20);
    let ended = o.motion.ended.as_deref().unwrap();
    assert!(
        ended.contains("communication_constraints_violation"),
        "{ended}"
    );
    // the log is kept up to the fault
    assert!(o.run.log.rows() > 400, "{}", o.run.log.rows());
}

#[test]
fn a_joint_past_its_velocity_limit_is_a_reflex_that_names_the_joint() {
    // joint 7 asked for 9.4 rad/s; its limit is 5.26 rad/s
    let s = TaskSpec::from_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/tasks/fr3-fast-wrist.toml"
    ))
    .unwrap();
    let o = over_fci(&s, None, Injection::default());
    let robot = o.robot_side.as_ref().unwrap();
    let Some((fault, t)) = o.run.fault else {
        panic!("no fault: {:?}", o.motion)
    };
    match fault {
        Fault::VelocityLimit { joint, qd } => {
            assert_eq!(joint, 6, "{fault:?}");
            // the last state the client read, a millisecond before the reflex's
            assert!(qd < -5.0, "{qd}");
        }
        other => panic!("{other:?}: {:?} {robot:?}", o.motion),
    }
    // eda check predicts the stop at 0.348 s (the client's guard, at the same limit)
    assert!((0.33..0.37).contains(&t), "{t}");
    assert_eq!(robot.reflexes.len(), 1, "{robot:?}");
    assert!(
        robot.reflexes[0].starts_with("joint_velocity_violation: joint 7 at -5.2"),
        "{robot:?}"
    );
    let ended = o.motion.ended.as_deref().unwrap();
    assert!(
        ended.contains("joint_velocity_violation") && ended.contains("joint 7"),
        "{ended}"
    );
}

#[test]
fn ctrl_c_ramps_down_keeps_the_log_and_finishes_the_motion() {
    let s = spec("task1_submovements.toml");
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let flag = stop.clone();
    let pull = std::thread::spawn(move || {
        std::thread::sleep(std::time::Duration::from_millis(1500));
        flag.store(true, std::sync::atomic::Ordering::Relaxed);
    });
    let options = TaskOptions {
        stop: Some(stop),
        ..TaskOptions::default()
    };
    let o = over_fci_with(&s, None, Injection::default(), &options);
    pull.join().unwrap();
    let robot = o.robot_side.as_ref().unwrap();
    assert_eq!(
        o.run.fault.map(|f| f.0),
        Some(Fault::Interrupted),
        "{:?}",
        o.motion
    );
    assert!(robot.reflexes.is_empty(), "{robot:?}");
    assert!(
        o.motion.ended.as_deref().unwrap_or("").contains("finished"),
        "{:?}",
        o.motion
    );
    assert!(o.run.log.rows() > 500, "{}", o.run.log.rows());
}
