//! Task-file goals: orientations as rpy, matrices and quaternions; absolute joint goals;
//! sampled terms on their own clock.

use eda::spatial::so3;
use eda_task::build::{build_model, phase_controller};
use eda_task::{Backend, TaskCache};

/// A task for a real robot: these tests run tasks on robots written here.
type TaskSpec = eda_task::TaskSpec<eda_task::NoEnvironment>;
type PreparedTask = eda_task::PreparedTask<eda_task::NoEnvironment>;

const Q0: [f64; 7] = [0.0, 0.5, 0.0, -1.5, 0.0, 1.0, 0.0];

fn task(phase_body: &str) -> String {
    format!(
        r#"
name = "goals"
[robot]
initial_q_rad = [0.0, 0.5, 0.0, -1.5, 0.0, 1.0, 0.0]
[[phases]]
name = "p"
duration_s = 3.0
{phase_body}
"#
    )
}

/// R0 of the orientation element of a task whose orientation element has `goal`.
fn goal(goal: &str) -> Result<nalgebra::Rotation3<f64>, String> {
    let text = task(&format!(
        "[[phases.orientation]]\nframe = \"flange\"\nstiffness = 10.0\ndamping = 1.0\n{goal}\n"
    ));
    let mut spec = TaskSpec::from_toml(&text, "goals.toml").map_err(|e| e.to_string())?;
    spec.phases[0].max_start_angle_rad = 4.0;
    let model = build_model(&spec).map_err(|e| e.to_string())?;
    let mut c = phase_controller(&spec, &model, 0, &Q0, &mut TaskCache::default())
        .map_err(|e| e.to_string())?;
    // the element's moment at a known pose gives R0 back: K_r R Log(Rᵀ R0) with K_r = 10
    let mut data = eda::Data::new(&model);
    eda::kinematics::forward_kinematics(&model, &mut data, &Q0);
    let r = eda::kinematics::frame_pose(&model, &data, model.frame_id("flange").unwrap()).rotation;
    c.step(0.0, &Q0, &[0.0; 7]);
    let e = c.readings()[0].wrench / 10.0;
    Ok(r * so3::exp(&(r.inverse() * e)))
}

#[test]
fn an_orientation_goal_is_the_same_as_rpy_matrix_or_quaternion() {
    let (roll, pitch, yaw) = (0.3, -0.2, 1.1);
    let want = so3::from_rpy(roll, pitch, yaw);
    let close = |r: nalgebra::Rotation3<f64>, tol: f64| so3::angle(&(r.inverse() * want)) < tol;
    assert!(close(
        goal(&format!("rpy_rad = [{roll}, {pitch}, {yaw}]")).unwrap(),
        1e-9
    ));
    let q = nalgebra::UnitQuaternion::from_rotation_matrix(&want);
    let quat = format!("quaternion = [{}, {}, {}, {}]", q.w, q.i, q.j, q.k);
    assert!(close(goal(&quat).unwrap(), 1e-9));
    // a matrix and a quaternion rounded to four decimals are made exact
    let m = want.matrix();
    let rows: Vec<String> = (0..3)
        .map(|i| format!("[{:.4}, {:.4}, {:.4}]", m[(i, 0)], m[(i, 1)], m[(i, 2)]))
        .collect();
    let r = goal(&format!("matrix = [{}]", rows.join(", "))).unwrap();
    assert!(close(r, 2e-4));
    assert!((r.matrix().transpose() * r.matrix() - nalgebra::Matrix3::identity()).amax() < 1e-12);
    let quat4 = format!(
        "quaternion = [{:.4}, {:.4}, {:.4}, {:.4}]",
        q.w, q.i, q.j, q.k
    );
    assert!(close(goal(&quat4).unwrap(), 2e-4));
    // beyond the tolerance, or two at once, refused by key
    let err = goal("matrix = [[1.0, 0.01, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]").unwrap_err();
    assert!(
        err.contains("orientation[0].matrix") && err.contains("within 0.001"),
        "{err}"
    );
    let err = goal("quaternion = [0.9, 0.0, 0.0, 0.0]").unwrap_err();
    assert!(
        err.contains("orientation[0].quaternion") && err.contains("norm"),
        "{err}"
    );
    let err = goal("rpy_rad = [0.0, 0.0, 0.0]\nquaternion = [1.0, 0.0, 0.0, 0.0]").unwrap_err();
    assert!(err.contains("give one of"), "{err}");
    // a turn's goal as a quaternion
    let turn = format!(
        "turn = {{ to_quaternion = [{}, {}, {}, {}], start_s = 0.0, duration_s = 1.0 }}",
        q.w, q.i, q.j, q.k
    );
    let text = task(&format!(
        "[[phases.orientation]]\nframe = \"flange\"\nstiffness = 10.0\ndamping = 1.0\n{turn}\n"
    ));
    let spec = TaskSpec::from_toml(&text, "goals.toml").unwrap();
    check(spec).unwrap();
    let err = TaskSpec::from_toml(&text.replace("to_quaternion", "to_matrix"), "goals.toml");
    assert!(err.is_err() || check(err.unwrap()).is_err());
}

#[test]
fn an_absolute_joint_goal_is_reached_when_its_move_ends() {
    let body = r#"
[[phases.joint_impedance]]
stiffness = 50.0
damping = 5.0
moves = [
  { start_s = 0.0, duration_s = 1.0, amplitude_rad = [0.2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0] },
  { start_s = 0.5, duration_s = 2.0, to_rad = [-0.3, 0.6, 0.1, -1.2, 0.0, 0.8, 0.5] },
]
"#;
    let spec = TaskSpec::from_toml(&task(body), "goals.toml").unwrap();
    let model = build_model(&spec).unwrap();
    let mut c = phase_controller(&spec, &model, 0, &Q0, &mut TaskCache::default()).unwrap();
    let goal = [-0.3, 0.6, 0.1, -1.2, 0.0, 0.8, 0.5];
    let (_, _, dq) = c.mismatch(2.5, &goal);
    assert!(dq < 1e-12, "{dq}");
    let (_, _, dq) = c.mismatch(1.5, &goal);
    assert!(dq > 0.1, "not there yet at 1.5 s: {dq}");
    // outside the joint limits, or both forms at once: refused by key
    let bad = task(&body.replace("-1.2, 0.0, 0.8, 0.5", "-1.2, 0.0, 0.8, 9.0"));
    let err = check(TaskSpec::from_toml(&bad, "goals.toml").unwrap()).unwrap_err();
    assert!(err.to_string().contains("moves[1].to_rad"), "{err}");
    let both = task(&body.replace(
        "to_rad",
        "amplitude_rad = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], to_rad",
    ));
    let err = check(TaskSpec::from_toml(&both, "goals.toml").unwrap()).unwrap_err();
    assert!(err.to_string().contains("one of them"), "{err}");
}

#[test]
fn a_sampled_term_plays_on_its_first_row_or_on_its_own_clock() {
    let dir = std::env::temp_dir().join(format!("eda-goals-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("path.csv");
    // a recording whose clock reads 2 s to 3 s
    let mut text = String::from("t,x,y,z\n");
    for k in 0..=10 {
        let t = 2.0 + k as f64 * 0.1;
        text.push_str(&format!("{t},{},0.0,0.4\n", 0.5 + 0.01 * k as f64));
    }
    std::fs::write(&csv, text).unwrap();
    let reference_at = |times: &str, t: f64| {
        let body = format!(
            "[[phases.position]]\nframe = \"flange\"\nstiffness = 100.0\ndamping = 10.0\ntrajectory = [{{ type = \"sampled\", file = {:?}{times} }}]\n",
            csv.display().to_string()
        );
        let mut spec = TaskSpec::from_toml(&task(&body), "goals.toml").unwrap();
        spec.phases[0].max_start_jump_m = 10.0;
        let model = build_model(&spec).unwrap();
        let mut c = phase_controller(&spec, &model, 0, &Q0, &mut TaskCache::default()).unwrap();
        c.step(t, &Q0, &[0.0; 7]);
        c.readings()[0].reference.x
    };
    // by default the first row plays at start_s = 0
    assert!((reference_at("", 0.0) - 0.5).abs() < 1e-12);
    assert!((reference_at("", 1.0) - 0.6).abs() < 1e-12);
    // on its own clock the row at 2 s plays at 2 s of the phase (held at the first row before)
    let own = ", times = \"as_in_file\"";
    assert!((reference_at(own, 1.0) - 0.5).abs() < 1e-12);
    assert!((reference_at(own, 2.5) - 0.55).abs() < 1e-9);
    assert!((reference_at(own, 3.0) - 0.6).abs() < 1e-12);
    std::fs::remove_dir_all(&dir).ok();
}

/// What every back end checks before it runs: the task prepared (returns its error).
fn check(spec: TaskSpec) -> Result<PreparedTask, eda_task::TaskError> {
    PreparedTask::new(spec, Backend::Simulator)
}
