//! Joint limits: a barrier keeps a joint inside its limit while a task pushes past it; the
//! policy decides whether a joint past its limit stops the run.

use eda::log::Quantity;
use eda_sim::TaskSpec;
use eda_task::TaskOptions;

/// A joint impedance whose reference takes joint 4 0.3 rad past its lower limit (−2.0944 rad),
/// with `limits` as the task's `[robot.joint_limits]`.
fn push_past(limits: &str) -> Result<eda_task::TaskRun, eda_task::TaskError> {
    let text = format!(
        r#"
name = "push"
[robot]
initial_q_rad = [0.0, 0.7, 0.0, -1.5, 0.0, 0.94, 0.0]
joint_limits = {{ {limits} }}
[[phases]]
name = "push"
duration_s = 4.0
[[phases.joint_impedance]]
stiffness = 100.0
damping = 5.0
moves = [{{ start_s = 0.5, duration_s = 2.5, amplitude_rad = [0.0, 0.0, 0.0, -0.9, 0.0, 0.0, 0.0] }}]
"#
    );
    let spec = TaskSpec::from_toml(&text, "push.toml").unwrap();
    eda_sim::prepare(spec.clone()).and_then(|t| eda_sim::run_task(&t, &TaskOptions::default()))
}

fn lowest_q4(run: &eda_task::TaskRun) -> f64 {
    run.log
        .values(Quantity::JointPosition(3))
        .iter()
        .fold(f64::INFINITY, |a, &b| a.min(b))
}

#[test]
fn a_barrier_keeps_a_joint_inside_its_limit_while_the_task_pushes_past_it() {
    let limit = -2.0944;
    // no barrier: the task is refused before it runs, the move named (the run would stop at
    // the limit)
    let bare = push_past("").unwrap_err().to_string();
    assert!(
        bare.contains("moves[0].amplitude_rad") && bare.contains("joint 4 at -2.4000 rad"),
        "{bare}"
    );
    // a barrier 0.15 rad wide: the joint stops short of the limit, the run completes
    let held = push_past("barrier_zone_rad = 0.15, barrier_stiffness_nm = 10.0").unwrap();
    assert!(held.fault.is_none(), "{:?}", held.fault);
    let low = lowest_q4(&held);
    eprintln!("with the barrier joint 4 reaches {low:.4} rad (limit {limit})");
    assert!(low > limit + 0.01 && low < limit + 0.15, "{low}");
    // policy "warn" without a barrier: the run goes on past the limit, counting the ticks
    let warned = push_past("policy = \"warn\"").unwrap();
    assert!(warned.fault.is_none(), "{:?}", warned.fault);
    let ticks = warned.phases[0].metrics["joint_limit_excursions"];
    assert!(lowest_q4(&warned) < limit && ticks > 100.0, "{ticks}");
}
