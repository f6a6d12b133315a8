//! The drive settings of `[environment.sim]` are simulated or refused, never ignored: a
//! position-actuated arm has no torque command to delay, and the ideal position source has
//! no torque loop to lag.

use eda_sim::TaskSpec;
use eda_task::TaskOptions;

fn hold(actuation: &str, sim: &str) -> TaskSpec {
    let text = format!(
        r#"
name = "hold"
actuation = "{actuation}"
[robot]
initial_q_rad = [0.0, 0.7, 0.0, -1.5, 0.0, 0.94, 0.0]
[environment.sim]
{sim}
[[phases]]
name = "hold"
duration_s = 0.2
[[phases.joint_impedance]]
stiffness = 100.0
damping = 5.0
moves = [{{ start_s = 0.0, duration_s = 0.2, amplitude_rad = [0.0, 0.1, 0.0, 0.0, 0.0, 0.0, 0.0] }}]
"#
    );
    TaskSpec::from_toml(&text, "hold.toml").unwrap()
}

/// The message of `check_task`'s refusal, after asserting that `run_task` refuses too.
fn refusal(spec: &TaskSpec) -> String {
    let run =
        eda_sim::prepare(spec.clone()).and_then(|t| eda_sim::run_task(&t, &TaskOptions::default()));
    assert!(run.is_err(), "the run was not refused");
    match eda_sim::prepare(spec.clone()).and_then(|mut t| eda_sim::check_task(&mut t)) {
        Ok(_) => panic!("check accepted what run refuses"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn position_actuation_refuses_a_torque_delay_and_the_ideal_source_a_torque_lag() {
    let servo = "position_servo = { stiffness_nm_per_rad = 3000.0, damping_nms_per_rad = 30.0 }";
    for actuation in ["position", "position_admittance"] {
        let e = refusal(&hold(actuation, "torque_delay_s = 0.002"));
        assert!(e.contains("environment.sim.torque_delay_s"), "{e}");
        let e = refusal(&hold(
            actuation,
            &format!("torque_delay_s = 0.002\n{servo}"),
        ));
        assert!(e.contains("environment.sim.torque_delay_s"), "{e}");
        let e = refusal(&hold(actuation, "torque_lag_s = 0.002"));
        assert!(e.contains("environment.sim.torque_lag_s"), "{e}");
    }
    // the servo's torque goes through the drives' torque loop, so its lag is simulated: a
    // lagging servo holds the arm differently from a prompt one
    let run = |sim: &str| {
        let spec = hold("position", sim);
        // one prepared task, checked (its settle kept) and then run
        let mut task = eda_sim::prepare(spec.clone()).unwrap();
        eda_sim::check_task(&mut task).unwrap();
        let run = eda_sim::run_task(&task, &TaskOptions::default()).unwrap();
        assert!(run.fault.is_none(), "{:?}", run.fault);
        run.log
            .values(eda::log::Quantity::JointPosition(1))
            .to_vec()
    };
    let prompt = run(servo);
    let lagging = run(&format!("torque_lag_s = 0.005\n{servo}"));
    let most = prompt
        .iter()
        .zip(&lagging)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    eprintln!("joint 2 differs by up to {most:.3e} rad with a 5 ms lag");
    assert!(most > 1e-5, "{most}");
    // torque actuation simulates both
    for sim in ["torque_delay_s = 0.002", "torque_lag_s = 0.002"] {
        let spec = hold("torque", sim);
        eda_sim::prepare(spec.clone())
            .and_then(|mut t| eda_sim::check_task(&mut t))
            .unwrap();
    }
}
