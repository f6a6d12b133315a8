use eda_sim::runner::{run_task, TaskOptions, TaskRun};
use eda_sim::task::TaskSpec;

pub fn task_path(name: &str) -> std::path::PathBuf {
    std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../tasks")).join(name)
}

pub fn run(name: &str, time_scale: f64) -> TaskRun {
    let spec = TaskSpec::from_file(task_path(name)).unwrap();
    let r = run_task(&spec, &TaskOptions { time_scale }).unwrap();
    for p in &r.phases {
        eprintln!("{name} / {}: {:?}", p.name, p.metrics);
    }
    r
}

/// The iiwa14 with a pen 0.2 m beyond the flange at `q`, and task 3's drawing controller on it
/// (joint damping 1 N·m·s/rad, K_p = 400 N/m with B_p = 40 N·s/m on the velocity error,
/// K_r = 50 N·m/rad with B_r = 5 N·m·s/rad holding the pen's orientation at `q`) following the
/// virtual trajectory `x0(pen pose at q)`. Returns the model, the pen frame, its pose at `q` and
/// the controller.
pub fn pen_rig(
    q: &[f64],
    x0: impl FnOnce(&eda::Pose) -> eda::primitives::VirtualTrajectory<3>,
) -> (
    eda::Model,
    eda::FrameId,
    eda::Pose,
    eda::control::Controller,
) {
    use eda::control::{Controller, DampingMode, OrientationReference};
    use nalgebra::{DMatrix, Matrix3, Vector3};
    let mut model = eda::Model::iiwa14();
    let pen = model
        .add_frame(
            "pen",
            "flange",
            eda::Pose::from_translation(Vector3::new(0.0, 0.0, 0.2)),
        )
        .unwrap();
    let mut data = eda::Data::new(&model);
    eda::kinematics::forward_kinematics(&model, &mut data, q);
    let x = eda::kinematics::frame_pose(&model, &data, pen);
    let mut c = Controller::new(model.clone());
    c.add_joint_damping(DMatrix::identity(7, 7)).unwrap();
    c.add_position(
        pen,
        Matrix3::identity() * 400.0,
        Matrix3::identity() * 40.0,
        DampingMode::VelocityError,
        x0(&x),
    )
    .unwrap();
    c.add_orientation(
        pen,
        Matrix3::identity() * 50.0,
        Matrix3::identity() * 5.0,
        DampingMode::Absolute,
        OrientationReference::Constant(x.rotation),
    )
    .unwrap();
    (model, pen, x, c)
}
