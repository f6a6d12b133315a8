//! Zero heap allocations per control step and per simulator step.

use eda::primitives::{Basis, Oscillation, Plane, Submovement, VirtualTrajectory};
use eda::robot::{Robot, RobotState};
use eda_sim::{SimConfig, SimRobot, SimSpec, Table, Tool};
use nalgebra::Vector3;

use crate::common::pen_rig;

use eda_testing::allocations_in as count;

#[test]
fn control_and_simulator_steps_allocate_nothing() {
    let q0 = [0.0, 0.7, 0.0, -1.5, 0.0, 0.94, 0.0];
    let (model, pen, x, mut c) = pen_rig(&q0, |x| {
        let mut x0 = VirtualTrajectory::starting_at(x.translation - Vector3::z() * 0.01);
        x0.add(
            Submovement::displacement(Vector3::new(0.05, 0.02, 0.0), 0.1, 1.0, Basis::MinimumJerk)
                .unwrap(),
        );
        x0.add(Oscillation::circle(Plane::axes(0, 1).unwrap(), 0.01, 6.0).unwrap());
        x0
    });
    let table = Table {
        height_m: x.translation.z,
        ..Default::default()
    };
    let mut sim = SimRobot::new(
        model,
        &q0,
        SimConfig {
            table: Some(table),
            spec: SimSpec {
                substeps: 2,
                ..Default::default()
            },
            ..Default::default()
        },
    )
    .unwrap();
    sim.set_tool(
        pen,
        Tool::Eraser {
            length_m: 0.05,
            width_m: 0.02,
            points_x: 3,
            points_y: 2,
        },
    );
    sim.set_canvas(Default::default()).unwrap();
    let mut state = RobotState::new(7);
    let qd = [0.1; 7];
    // warm up once (nothing lazily allocated later)
    sim.read(&mut state).unwrap();
    let _ = c.step(0.0, &state.q, &qd);
    let mut tau = [0.0; 7];
    let n_control = count(|| {
        for k in 0..200 {
            let t = c.step(k as f64 * 1e-3, &state.q, &qd);
            tau.copy_from_slice(t);
        }
    });
    assert_eq!(n_control, 0, "allocations in Controller::step");
    let n_sim = count(|| {
        for _ in 0..200 {
            sim.read(&mut state).unwrap();
            sim.command(&tau).unwrap();
        }
    });
    assert_eq!(
        n_sim, 0,
        "allocations in SimRobot read/command with contact and canvas"
    );
    assert!(sim.contact_force().z > 0.0, "the eraser was pressed");
}
