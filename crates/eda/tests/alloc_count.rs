//! Proves that the algorithms allocate nothing once `Data` is built.

use eda::dynamics::{forward_dynamics, gravity_torques, inverse_dynamics, mass_matrix};
use eda::kinematics::{forward_kinematics, frame_jacobian, frame_pose};
use eda::{Data, Model};

use eda_testing::allocations_in;

#[test]
fn algorithms_allocate_nothing_after_data_is_built() {
    let model = Model::iiwa14();
    let mut data = Data::new(&model);
    let mut jac = eda::Jacobian::zeros(7);
    let tip = model.tip();
    let q = [0.1, 0.5, -0.3, -1.2, 0.4, 0.8, -0.2];
    let qd = [0.3; 7];
    let tau = [1.0; 7];
    let n = allocations_in(|| {
        for _ in 0..10 {
            forward_kinematics(&model, &mut data, &q);
            let _ = frame_pose(&model, &data, tip);
            frame_jacobian(&model, &data, tip, &mut jac);
            inverse_dynamics(&model, &mut data, &q, &qd, &qd);
            gravity_torques(&model, &mut data, &q);
            mass_matrix(&model, &mut data, &q);
            forward_dynamics(&model, &mut data, &q, &qd, &tau);
        }
    });
    assert_eq!(n, 0, "{n} heap allocations in the algorithms");
    // The counter works: a Vec allocates.
    assert!(allocations_in(|| drop(std::hint::black_box(vec![1u8; 16]))) > 0);
}

#[test]
fn evaluating_a_virtual_trajectory_allocates_nothing() {
    use eda::primitives::{Basis, Oscillation, Plane, Primitive, Submovement, VirtualTrajectory};
    use nalgebra::Vector3;
    let mut x0 = VirtualTrajectory::new();
    x0.add(
        Submovement::from_to(
            Vector3::zeros(),
            Vector3::new(0.1, 0.2, 0.0),
            0.5,
            2.0,
            Basis::MinimumJerk,
        )
        .unwrap(),
    );
    x0.add(
        Submovement::displacement(Vector3::new(0.0, 0.1, -0.1), 1.5, 2.0, Basis::MinimumJerk)
            .unwrap(),
    );
    x0.add(
        Oscillation::circle(Plane::axes(1, 2).unwrap(), 0.03, 3.0 * std::f64::consts::PI).unwrap(),
    );
    let mut acc = Vector3::zeros();
    let n = allocations_in(|| {
        for k in 0..1000 {
            acc += x0.eval(k as f64 * 0.004).position;
        }
    });
    assert_eq!(n, 0);
    assert!(acc.norm() > 0.0);
}

/// Streaming a log to its file as a run goes (rows written and flushed every 10 rows) allocates
/// nothing once the header is out; the file then holds exactly what `Log::write_csv` writes.
#[test]
fn streaming_a_log_allocates_nothing_after_its_header() {
    use eda::log::{Axis, Log, LogLayout, LogStream, Quantity};
    let quantities = [
        Quantity::Time,
        Quantity::JointPosition(0),
        Quantity::ContactForce(Axis::Z),
    ];
    let mut log = Log {
        layout: LogLayout::from_quantities(&quantities),
        data: Vec::with_capacity(3 * 2000),
    };
    let path = std::env::temp_dir().join(format!("eda-stream-{}.csv", std::process::id()));
    let mut stream = LogStream::create(&path, 10).unwrap();
    let push = |log: &mut Log, stream: &mut LogStream, k: usize| {
        let t = k as f64 * 1e-3;
        log.data
            .extend_from_slice(&[t, (t * 3.0).sin(), 1.0 / (1.0 + t)]);
        stream.append(log);
    };
    for k in 0..10 {
        push(&mut log, &mut stream, k);
    }
    let n = allocations_in(|| {
        for k in 10..2000 {
            push(&mut log, &mut stream, k);
        }
    });
    assert_eq!(n, 0, "{n} allocations while streaming");
    stream.finish(&log).unwrap();
    let mut whole = Vec::new();
    log.write_csv(&mut whole).unwrap();
    assert_eq!(std::fs::read(&path).unwrap(), whole);
    let _ = std::fs::remove_file(&path);
}

#[test]
fn a_controller_with_the_newer_elements_steps_without_allocating() {
    use eda::control::{Controller, DampingMode, JointLimitBarrier, OrientationReference};
    use nalgebra::{DMatrix, DVector, Matrix3, Rotation3, Vector3};
    let model = Model::iiwa14();
    let flange = model.frame_id("flange").unwrap();
    let joints = model.joints();
    let barrier = JointLimitBarrier::new(
        joints.iter().map(|j| j.lower).collect(),
        joints.iter().map(|j| j.upper).collect(),
        0.1,
        10.0,
        2.0,
    )
    .unwrap();
    let mut c = Controller::new(model.clone());
    c.add_joint_damping(DMatrix::identity(7, 7)).unwrap();
    c.add_position(
        flange,
        Matrix3::identity() * 800.0,
        Matrix3::identity() * 80.0,
        DampingMode::VelocityError,
        eda::primitives::VirtualTrajectory::starting_at(Vector3::new(0.5, 0.0, 0.5)),
    )
    .unwrap();
    c.add_orientation(
        flange,
        Matrix3::identity() * 50.0,
        Matrix3::identity() * 5.0,
        DampingMode::Absolute,
        OrientationReference::Constant(Rotation3::identity()),
    )
    .unwrap();
    c.add_null_space_posture(
        flange,
        DMatrix::identity(7, 7) * 20.0,
        DMatrix::identity(7, 7) * 10.0,
        DVector::from_column_slice(&[0.0, 0.5, 0.0, -1.2, 0.0, 1.0, 0.0]),
    )
    .unwrap();
    c.add_joint_limit_barrier(barrier);
    // joint 4 inside the barrier's zone, so that every branch runs
    let q = [0.1, 0.5, -0.3, -2.05, 0.4, 0.8, -0.2];
    let qd = [0.3, -0.1, 0.2, -0.4, 0.1, 0.0, 0.2];
    c.step(0.0, &q, &qd);
    let n = allocations_in(|| {
        for k in 0..10 {
            std::hint::black_box(c.step(k as f64 * 1e-3, &q, &qd));
        }
    });
    assert_eq!(n, 0, "{n} heap allocations per 10 steps");
}
