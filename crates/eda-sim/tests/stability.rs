//! The stability check's predicted limits against where the simulated arm starts to diverge.

use eda::control::stability::{analyse, LoopTiming};
use eda::control::Controller;
use eda::log::Quantity;
use eda::run::{run, Log, RunOptions};
use eda::Model;
use eda_sim::{SimConfig, SimRobot, SimSpec};
use nalgebra::DMatrix;

const HOME: [f64; 7] = [0.0, 0.7, 0.0, -1.5, 0.0, 0.94, 0.0];

fn damper(model: &Model, b: f64) -> Controller {
    let mut c = Controller::new(model.clone());
    c.add_joint_damping(DMatrix::identity(7, 7) * b).unwrap();
    c
}

/// Whether joint damping `b` on every joint diverges in the simulator within 0.6 s after a
/// 0.05 rad/s kick of joint 7, at `period_s`, no friction, no torque limits.
fn diverges(model: &Model, b: f64, period_s: f64) -> bool {
    let mut c = damper(model, b);
    let config = SimConfig {
        period_s,
        spec: SimSpec {
            substeps: 12,
            torque_limits: false,
            viscous_friction: 0.0,
            coulomb_friction: 0.0,
            ..Default::default()
        },
        ..Default::default()
    };
    let mut sim = SimRobot::new(model.clone(), &HOME, config).unwrap();
    sim.set_state(&HOME, &[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.05]);
    let mut log = Log::for_run(&c, &sim);
    let out = run(&mut sim, &mut c, &RunOptions::new(0.6, 0, 1.0), &mut log).unwrap();
    if out.fault.is_some() {
        return true;
    }
    let qd7 = log.values(Quantity::JointVelocity(6));
    qd7[qd7.len() - 1].abs() > 0.05
}

/// The damping at which the simulation starts to diverge, by bisection to 1 %.
fn simulated_limit(model: &Model, period_s: f64, mut lo: f64, mut hi: f64) -> f64 {
    assert!(!diverges(model, lo, period_s) && diverges(model, hi, period_s));
    while hi / lo > 1.01 {
        let mid = (lo * hi).sqrt();
        if diverges(model, mid, period_s) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    lo
}

fn predicted_limit(model: &Model, period_s: f64) -> f64 {
    let timing = LoopTiming {
        period_s,
        delay_periods: 0,
        velocity_alpha: 1.0,
    };
    // the margin of B_q = 1 is the largest B_q
    let s = analyse(&mut damper(model, 1.0), &HOME, &timing).unwrap();
    s.worst().unwrap().margin
}

#[test]
fn predicted_damping_limit_matches_the_simulated_one_within_20_percent() {
    for (armature, period_s) in [(false, 0.003), (false, 0.001), (true, 0.003)] {
        let mut model = Model::iiwa14();
        if !armature {
            model.set_armature(&[0.0; 7]).unwrap();
        }
        let predicted = predicted_limit(&model, period_s);
        let simulated = simulated_limit(&model, period_s, predicted / 4.0, predicted * 4.0);
        eprintln!(
            "armature {armature}, {period_s} s: joint damping limit predicted {predicted:.3}, simulated {simulated:.3} N·m·s/rad"
        );
        assert!(
            (predicted / simulated - 1.0).abs() < 0.2,
            "predicted {predicted}, simulated {simulated}"
        );
    }
}

#[test]
fn the_issue_example_is_predicted_unstable() {
    // joint damping 4.5 N·m·s/rad at 3 ms on the bare wrist, armature off
    let mut model = Model::iiwa14();
    model.set_armature(&[0.0; 7]).unwrap();
    let timing = LoopTiming {
        period_s: 0.003,
        delay_periods: 0,
        velocity_alpha: 1.0,
    };
    let s = analyse(&mut damper(&model, 4.5), &HOME, &timing).unwrap();
    assert!(!s.is_stable(), "{s:?}");
    assert!(s.worst().unwrap().margin < 1.0);
    assert!(diverges(&model, 4.5, 0.003));
}

/// Overshoot (m) past a 5 cm step in x of the flange's position element with damping ratio
/// ζ and damping on the velocity alone (a step response: B (ẋ0 − ẋ) would kick with ẋ0),
/// K = 400 N/m, on the simulated arm (orientation held, the paper's joint damping).
fn step_overshoot(zeta: f64) -> f64 {
    let text = format!(
        r#"
name = "step"
[robot]
initial_q_rad = [0.0, 0.7, 0.0, -1.5, 0.0, 0.94, 0.0]
[environment.sim]
viscous_friction = 0.0
[[phases]]
name = "step"
duration_s = 2.0
joint_damping = 1.0
[[phases.position]]
frame = "flange"
stiffness = 400.0
damping_ratio = {zeta}
damping_mode = "absolute"
trajectory = [
  {{ type = "constant", position_m = [0.0, 0.0, 0.0] }},
  {{ type = "submovement", amplitude_m = [0.05, 0.0, 0.0], start_s = 0.1, duration_s = 0.01 }},
]
[[phases.orientation]]
frame = "flange"
stiffness = 50.0
damping = 5.0
"#
    );
    let mut spec = eda_sim::TaskSpec::from_toml(&text, "step.toml").unwrap();
    // the constant is the flange's start: read it from the model
    let model = eda_task::build::build_model(&spec).unwrap();
    let mut data = eda::Data::new(&model);
    eda::kinematics::forward_kinematics(&model, &mut data, &HOME);
    let p = eda::kinematics::frame_pose(&model, &data, model.frame_id("flange").unwrap());
    spec.phases[0].position[0].trajectory[0] = eda_task::schema::TermSpec::Constant {
        position_m: p.translation.into(),
    };
    let run = eda_sim::prepare(spec.clone())
        .and_then(|t| eda_sim::run_task(&t, &eda_task::TaskOptions::default()))
        .unwrap();
    assert!(run.fault.is_none());
    let x = run.log.values(Quantity::Spatial {
        signal: eda::log::Spatial::Position,
        element: 0,
        axis: eda::log::Axis::X,
    });
    let goal = p.translation.x + 0.05;
    x.iter().fold(0.0f64, |a, &v| a.max(v - goal))
}

#[test]
fn damping_ratio_one_steps_without_overshoot_on_the_arm() {
    let critical = step_overshoot(1.0);
    let light = step_overshoot(0.2);
    eprintln!("overshoot of a 5 cm step: ζ = 1 {critical:.5} m, ζ = 0.2 {light:.5} m");
    assert!(critical < 1e-3, "{critical}");
    assert!(light > 0.01, "{light}");
}

/// The stability check closes the loop through the world's arm: a calibrated arm with lighter
/// rotors leaves a stiff phase less margin than the model's, and the check says so before the
/// run (it used to check the model's arm, then the calibrated run diverged).
#[test]
fn the_stability_check_uses_the_calibrated_arms_rotors() {
    let margin = |spec: eda_sim::TaskSpec| {
        let task = eda_sim::prepare(spec).unwrap();
        let phases = task.stability(task.start_guess(), 1).unwrap();
        phases[0].worst.clone().unwrap().1
    };
    let spec =
        eda_sim::TaskSpec::from_file(crate::common::task_path("task1_submovements.toml")).unwrap();
    let model = margin(spec.clone());
    let mut light = spec.clone();
    light.environment.sim.armature_scale = Some(vec![0.3; 7]);
    let lighter = margin(light);
    let mut heavy = spec;
    heavy.environment.sim.armature_scale = Some(vec![3.0; 7]);
    let heavier = margin(heavy);
    eprintln!("margin with the model's rotors {model:.2}, ×0.3 {lighter:.2}, ×3 {heavier:.2}");
    assert!(
        lighter < 0.9 * model && heavier > 1.1 * model,
        "{lighter} {model} {heavier}"
    );
}
