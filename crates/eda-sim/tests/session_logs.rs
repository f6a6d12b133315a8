//! A run loses nothing of what the robot did: the approach before phase 0 and the hold after
//! the last phase are logged (the task log's columns) and streamed beside the task's log.

use eda::robot::Fault;
use eda_sim::TaskSpec;
use eda_task::TaskOptions;

use crate::common;

/// Rows of a CSV file without its header.
fn csv_rows(path: &std::path::Path) -> usize {
    std::fs::read_to_string(path).unwrap().lines().count() - 1
}

#[test]
fn the_approach_and_the_hold_are_logged_beside_the_task_log() {
    let mut spec = TaskSpec::from_file(common::task_path("task1_submovements.toml")).unwrap();
    let mut q =
        eda_sim::task::start_configuration(&mut eda_sim::prepare(spec.clone()).unwrap()).unwrap();
    q[1] += 0.1;
    q[3] += 0.15;
    spec.robot.initial_q_rad = Some(q.clone());
    spec.robot.approach_hold_s = 0.2;
    let dir = std::env::temp_dir().join(format!("eda-side-logs-{}", std::process::id()));
    let log_path = dir.join("log.csv");
    let options = TaskOptions {
        log_path: Some(log_path.clone()),
        hold_s: 0.3,
        ..TaskOptions::scaled(0.2)
    };
    let run = eda_sim::prepare(spec.clone())
        .and_then(|t| eda_sim::run_task(&t, &options))
        .unwrap();
    assert!(run.fault.is_none(), "{:?}", run.fault);
    let plan = run.approach.expect("an approach");
    let approach = run.approach_log.as_ref().expect("the approach's log");
    let hold = run.hold_log.as_ref().expect("the hold's log");
    let period = spec.control_period_s;
    let ticks = ((plan.duration_s + plan.hold_s) / period).round() as usize;
    assert_eq!(approach.rows(), ticks);
    assert_eq!(hold.rows(), (0.3 / period).round() as usize);
    assert_eq!(approach.layout, run.log.layout);
    // it starts where the arm stood and ends where phase 0 starts
    let q0 = approach.find(eda::log::Quantity::JointPosition(0)).unwrap();
    assert_eq!(&approach.row(0)[q0..q0 + 7], &q[..]);
    let last = approach.row(approach.rows() - 1);
    let first = run.log.row(0);
    let gap = (0..7)
        .map(|i| (last[q0 + i] - first[q0 + i]).abs())
        .fold(0.0, f64::max);
    assert!(gap < 2e-3, "{gap}");
    // the robot's time runs on from the approach into phase 0 and from the last phase into
    // the hold
    assert!(
        (first[0] - last[0] - period).abs() < 1e-9,
        "{} {}",
        last[0],
        first[0]
    );
    let end = run.log.row(run.log.rows() - 1)[0];
    assert!((hold.row(0)[0] - end - period).abs() < 1e-9);
    // streamed beside the task's log, every row
    assert_eq!(
        csv_rows(&dir.join(eda_task::runner::APPROACH_LOG)),
        approach.rows()
    );
    assert_eq!(csv_rows(&dir.join(eda_task::runner::HOLD_LOG)), hold.rows());
    // a run with neither removes the earlier run's
    spec.robot.initial_q_rad = None;
    let again = TaskOptions {
        log_path: Some(log_path),
        ..TaskOptions::scaled(0.2)
    };
    let run = eda_sim::prepare(spec.clone())
        .and_then(|t| eda_sim::run_task(&t, &again))
        .unwrap();
    assert!(run.approach_log.is_none() && run.hold_log.is_none());
    assert!(!dir.join(eda_task::runner::APPROACH_LOG).exists());
    assert!(!dir.join(eda_task::runner::HOLD_LOG).exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_approach_that_cannot_reach_phase_0_is_refused_by_check_as_by_run() {
    let mut spec = TaskSpec::from_file(common::task_path("task1_submovements.toml")).unwrap();
    let mut q =
        eda_sim::task::start_configuration(&mut eda_sim::prepare(spec.clone()).unwrap()).unwrap();
    q[1] += 0.1;
    spec.robot.initial_q_rad = Some(q);
    // no impedance holds an arm against gravity and friction within a micrometre
    spec.phases[0].max_start_jump_m = 1e-6;
    let checked = eda_sim::prepare(spec.clone())
        .and_then(|mut t| eda_sim::check_task(&mut t))
        .map(|_| ())
        .unwrap_err()
        .to_string();
    // the run moved the arm (the approach): it ends damped, refused, its approach kept
    let ran = eda_sim::prepare(spec.clone())
        .and_then(|t| eda_sim::run_task(&t, &TaskOptions::default()))
        .unwrap();
    assert!(
        matches!(ran.fault, Some((Fault::PhaseRefused { phase: 0 }, _))),
        "{:?}",
        ran.fault
    );
    assert_eq!(ran.refusal.as_deref(), Some(checked.as_str()));
    assert!(
        checked.contains("robot.approach: the approach"),
        "{checked}"
    );
    assert!(ran.approach_log.is_some_and(|l| l.rows() > 0) && ran.log.rows() == 0);
    // within a millimetre it starts
    spec.phases[0].max_start_jump_m = 1e-3;
    eda_sim::prepare(spec.clone())
        .and_then(|mut t| eda_sim::check_task(&mut t))
        .unwrap();
}

/// A later phase that cannot start where the previous one left the arm (no bridge, its first
/// reference 0.3 m away: `eda_testing::FAR_PHASE_TOML`) ends the run as a fault does: the
/// robot damped, the phases that ran logged and measured, the refusal's reason kept.
#[test]
fn a_later_phase_refused_at_its_start_ends_the_run_with_what_ran() {
    let mut spec = TaskSpec::from_file(common::task_path("task1_submovements.toml")).unwrap();
    let text = eda_testing::FAR_PHASE_TOML;
    let far = TaskSpec::from_toml(text, "far.toml").unwrap().phases[0].clone();
    spec.phases.push(far);
    spec.checks.clear();
    // check sees phase 0 only: phase 1 starts where phase 0 ends
    // one prepared task, checked (its settle kept) and then run
    let mut task = eda_sim::prepare(spec.clone()).unwrap();
    eda_sim::check_task(&mut task).unwrap();
    let run = eda_sim::run_task(&task, &TaskOptions::default()).unwrap();
    let Some((Fault::PhaseRefused { phase: 1 }, t)) = run.fault else {
        panic!("{:?}", run.fault);
    };
    let why = run.refusal.as_deref().unwrap();
    assert!(why.contains("phases[1].max_start_jump_m"), "{why}");
    assert_eq!(run.phases.len(), 1);
    assert_eq!(run.log.rows(), 6000);
    assert!((t - run.log.row(5999)[0]).abs() < 1e-12);
    assert!(run.phases[0].metrics.contains_key("tracking_rms_m"));
    let line = run.fault_line().unwrap();
    assert!(
        line.starts_with("phase 1 was refused at its start at t = "),
        "{line}"
    );
}
