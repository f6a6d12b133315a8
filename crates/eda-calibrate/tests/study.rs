//! The sensitivity study on a short free-space circle: the rotors' inertia moves the predicted
//! tracking error, a 2 ms torque lag's ±25 % does not (as the study's table says), and the
//! nominal run is the same for every factor.

use eda_calibrate::study::{sensitivity, Factor};
use eda_calibrate::Param;
use eda_sim::TaskSpec;

#[test]
fn rotor_inertia_matters_and_a_short_lag_does_not() {
    let text = r#"
name = "circle"
control_period_s = 0.001
[robot]
initial_q_rad = [0.0, 0.6, 0.0, -1.4, 0.0, 1.14, 0.0]
[[phases]]
name = "move"
duration_s = 2.5
joint_damping = 1.0
null_space = { frame = "flange", stiffness = 20.0, damping = 10.0 }
[[phases.position]]
frame = "flange"
stiffness = 1600.0
damping = 160.0
trajectory = [
  { type = "constant", position_m = [0.601, 0.0, 0.414] },
  { type = "oscillation", radius_m = 0.06, omega_rad_s = 2.0, plane = "xy", ramp_s = 0.5 },
]
[[phases.orientation]]
frame = "flange"
stiffness = 50.0
damping = 5.0
matrix = [[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]]
"#;
    let spec = TaskSpec::from_toml(text, "circle.toml").unwrap();
    let factors = vec![
        Factor::uniform("rotors", Param::group("armature", 7).unwrap(), 1.0),
        Factor::uniform("lag", vec![Param::TorqueLag], 0.002),
    ];
    let e = sensitivity(&spec, 7, &factors, 0.25).unwrap();
    eprintln!("{e:#?}");
    assert_eq!(e[0].tracking_nominal_m, e[1].tracking_nominal_m);
    let (rotors, lag) = (&e[0], &e[1]);
    // lighter rotors track better, heavier worse (measured −17.1 % / +14.7 %; the lag ±0.14 %)
    assert!(
        rotors.change[0] < -0.12 && rotors.change[1] > 0.10,
        "{rotors:?}"
    );
    assert!(lag.change.iter().all(|c| c.abs() < 0.005), "{lag:?}");
    assert!(
        rotors.shift_m[1] > 10.0 * lag.shift_m[1],
        "{rotors:?} {lag:?}"
    );
}
