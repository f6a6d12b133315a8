//! What the fuzz targets and the test suite's short passes feed their inputs through (shared:
//! `fuzz/fuzz_targets/*` and `crates/eda-cli/tests/fuzz.rs` include this file). Errors are
//! fine; a panic or an abort is a bug. Each returns whether the input got past its parser.
// each target uses one body
#![allow(dead_code)]

use eda_calibrate::{Measurement, Param};
use eda_sim::calibration::Calibrated;
use eda_sim::scene::SimSpec;
use eda_sim::TaskSpec;
use eda_tune::{Constraint, Objective, Vary};

/// The task the calibration logs and tune's keys are of: 0.2 s, so that a replay is quick.
pub const TASK: &str = r#"
name = "fuzz"
[robot]
initial_q_rad = [0.0, 0.5, 0.0, -1.5, 0.0, 1.0, 0.0]
[[phases]]
name = "rest"
duration_s = 0.2
joint_damping = 1.0
[[phases.position]]
frame = "flange"
stiffness = 800.0
damping = 80.0
trajectory = [{ type = "constant", position_m = [0.5, 0.0, 0.6] }, { type = "oscillation", plane = "xy", radius_m = 0.01, omega_rad_s = 3.0, ramp_s = 0.1 }]
"#;

/// [`TASK`] parsed.
pub fn task() -> TaskSpec {
    TaskSpec::from_toml(TASK, "fuzz.toml").expect("the fuzz task parses")
}

/// A calibration log of `spec`: read as eda's own log (a `t_s,` header) or another
/// controller's CSV, checked against the task's virtual trajectory, and replayed with the
/// model's values and with rotor scales.
pub fn calibration_log(spec: &TaskSpec, text: &str) -> bool {
    let m = if text.starts_with("t_s,") {
        eda::log::Log::from_csv_str(text, "fuzz.csv")
            .ok()
            .and_then(|log| Measurement::from_log(spec.clone(), &log).ok())
    } else {
        Measurement::from_external_csv(spec.clone(), text, "fuzz.csv").ok()
    };
    let Some(m) = m else {
        return false;
    };
    let _ = m.check_virtual();
    let _ = m.residuals(&[], &[]);
    if let Ok(params) = Param::group("armature", m.n) {
        let values = vec![0.5; params.len()];
        let _ = m.residuals(&params, &values);
        let _ = m.tool_error(&params, &values);
    }
    true
}

/// A calibration file: parsed (ranges, the fit's end), applied to a simulated arm's settings,
/// which are then validated for a 7-joint arm.
pub fn calibration_file(text: &str) -> bool {
    let Ok(c) = Calibrated::parse(text, "fuzz.toml") else {
        return false;
    };
    let mut sim = SimSpec::default();
    c.apply(&mut sim);
    let _ = sim.validate();
    let _ = sim.check_joints(7);
    true
}

/// A tune argument: an objective, a constraint, or a varied key with its range; a varied key
/// is set at its range's ends and middle on the task (as TOML), which is then parsed and
/// validated as a candidate is.
pub fn tune_argument(task: &toml::Value, arg: &str) -> bool {
    let _ = Objective::parse(arg);
    let _ = Constraint::parse(arg);
    let Ok(v) = Vary::parse(arg) else {
        return false;
    };
    for u in [0.0, 0.5, 1.0] {
        let mut value = task.clone();
        if v.key.set(&mut value, v.at(u)).is_err() {
            continue;
        }
        let Ok(text) = toml::to_string(&value) else {
            continue;
        };
        if let Ok(spec) = TaskSpec::from_toml(&text, "fuzz.toml") {
            let _ = eda_task::validate::validate(&spec);
        }
    }
    true
}
