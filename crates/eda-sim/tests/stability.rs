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

