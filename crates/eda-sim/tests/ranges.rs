//! Every numeric key of a task file in the simulated world has a documented range (the task's
//! own and its scene's), and a value outside it is refused naming the key.

use eda_sim::{PreparedTask, Scene, TaskSpec};
use eda_task::ranges::{all, walk};
use eda_task::Backend;

fn lookup(key: &str) -> Option<&'static eda_task::ranges::KeyRange> {
    eda_task::ranges::lookup::<Scene>(key)
}

/// A task file that gives every optional numeric key (it parses; it need not validate).
const EVERY_KEY: &str = r#"
name = "every-key"
control_period_s = 0.001
velocity_filter_alpha = 0.5
[robot]
initial_q_rad = [0.0, 0.5, 0.0, -1.5, 0.0, 1.0, 0.0]
home_q_rad = [0.0, 0.5, 0.0, -1.5, 0.0, 1.0, 0.0]
settle_s = 1.0
approach_speed_m_s = 0.1
approach_speed_rad_s = 0.2
approach_hold_s = 0.5
joint_limits = { barrier_zone_rad = 0.1, barrier_stiffness_nm = 10.0, barrier_damping_nms_per_rad = 1.0 }
[[robot.tools]]
name = "eraser"
parent = "flange"
offset_m = [0.0, 0.0, 0.2]
rpy_rad = [0.0, 0.0, 0.0]
contact = { kind = "eraser", length_m = 0.1, width_m = 0.05, points_x = 5, points_y = 3 }
[environment.table]
height_m = 0.1
stiffness_n_per_m = 1e4
damping_n_s_per_m = 10.0
friction = 0.2
friction_velocity_m_s = 0.01
[environment.canvas]
origin_m = [0.3, -0.3]
size_m = [0.6, 0.6]
resolution_m = 0.001
pen_radius_m = 0.002
threshold_n = 1.0
[environment.sim]
substeps = 2
viscous_friction = 0.5
coulomb_friction = 0.5
coulomb_velocity_rad_s = 0.01
q_noise_rad = 1e-5
seed = 3
armature_scale = [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
joint_armature = [0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1]
joint_viscous_friction = [0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5]
joint_coulomb_friction = [0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5]
joint_stribeck_friction = [0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5]
joint_coulomb_friction_cos = [0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
joint_coulomb_friction_sin = [0.0, 0.1, 0.0, 0.0, 0.0, 0.0, 0.0]
stribeck_velocity_rad_s = 0.05
payload = { mass_kg = 1.0, com_m = [0.0, 0.0, 0.05] }
torque_lag_s = 0.001
torque_delay_s = 0.001
joint_torque_offset = [0.1, 0.0, 0.0, 0.0, 0.0, 0.0, -0.1]
joint_elasticity_nm_per_rad = [5000.0, 5000.0, 5000.0, 5000.0, 5000.0, 5000.0, 5000.0]
joint_elasticity_damping_nms_per_rad = [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
position_servo = { stiffness_nm_per_rad = 1e4, damping_nms_per_rad = 100.0 }
[[phases]]
name = "all"
duration_s = 2.0
tool = "eraser"
max_start_jump_m = 0.04
max_start_angle_rad = 0.3
max_start_joint_rad = 0.3
bridge_s = 0.5
bridge_lift_m = 0.02
joint_damping = [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
metrics_window_s = [0.5, 1.5]
null_space = { frame = "flange", stiffness = 10.0, damping = 5.0, posture_q_rad = [0.0, 0.5, 0.0, -1.5, 0.0, 1.0, 0.0] }
[[phases.joint_impedance]]
stiffness = [[10.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], [0.0, 10.0, 0.0, 0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 10.0, 0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 10.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0, 10.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0, 0.0, 10.0, 0.0], [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 10.0]]
damping_ratio = 0.7
moves = [{ start_s = 0.0, duration_s = 1.0, amplitude_rad = [0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0] }, { start_s = 1.0, duration_s = 1.0, to_rad = [0.1, 0.5, 0.0, -1.5, 0.0, 1.0, 0.0] }]
[[phases.joint_impedance]]
stiffness = 10.0
damping = [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
[[phases.position]]
frame = "eraser"
stiffness = [800.0, 800.0, 400.0]
damping_ratio = 0.7
trajectory = [
  { type = "constant", position_m = [0.5, 0.0, 0.3] },
  { type = "submovement", from_m = [0.5, 0.0, 0.3], to_m = [0.5, 0.1, 0.3], start_s = 0.0, duration_s = 1.0 },
  { type = "submovement", amplitude_m = [0.0, 0.1, 0.0], start_s = 0.5, duration_s = 1.0 },
  { type = "oscillation", plane = "xy", radius_m = 0.02, radius2_m = 0.01, omega_rad_s = 6.0, phase_rad = 0.5, start_s = 0.0, stop_s = 1.5, ramp_s = 0.2 },
  { type = "dmp", demo = "g.csv", size_m = 0.2, centre_m = [0.5, 0.0, 0.1], samples = 500, duration_s = 2.0, smooth_window_s = 0.05, start_s = 0.0, dmp = { n_basis = 50, alpha_z = 1000.0, beta_z = 250.0, alpha_s = 1.0, ridge = 1e-9, min_scaling_ratio = 0.01 } },
  { type = "sampled", file = "p.csv", speed = 1.0, start_s = 0.0 },
]
[[phases.position]]
frame = "flange"
stiffness = [[800.0, 0.0, 0.0], [0.0, 800.0, 0.0], [0.0, 0.0, 800.0]]
damping = 80.0
trajectory = [{ type = "constant", position_m = [0.5, 0.0, 0.3] }]
[[phases.orientation]]
frame = "flange"
stiffness = 50.0
damping = [5.0, 5.0, 5.0]
rpy_rad = [3.14, 0.0, 0.0]
turn = { to_rpy_rad = [3.14, 0.0, 0.5], start_s = 0.0, duration_s = 1.0 }
[[phases.orientation]]
frame = "flange"
stiffness = 50.0
damping_ratio = 0.7
matrix = [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]]
turn = { to_matrix = [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]], start_s = 0.0, duration_s = 1.0 }
[[phases.orientation]]
frame = "flange"
stiffness = 50.0
damping = 5.0
quaternion = [0.0, 1.0, 0.0, 0.0]
turn = { to_quaternion = [0.0, 1.0, 0.0, 0.0], start_s = 0.0, duration_s = 1.0 }
[[checks]]
claim = "c"
phase = "all"
metric = "tracking_rms_m"
min = 0.0
max = 1.0
"#;

/// The numeric keys of `spec`, indices left out.
fn patterns(spec: &TaskSpec) -> Vec<String> {
    let value = toml::Value::try_from(spec).unwrap();
    let mut out = Vec::new();
    walk(
        &value,
        &mut String::new(),
        &mut String::new(),
        &mut |_, p, _| out.push(p.to_owned()),
    );
    out
}

#[test]
fn every_numeric_key_of_a_task_file_has_a_range() {
    let spec = TaskSpec::from_toml(EVERY_KEY, "every.toml").unwrap();
    let mut keys = patterns(&spec);
    // the iiwa's tasks and the FR3's (tasks/franka)
    let tasks = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../tasks"));
    let files = std::fs::read_dir(tasks)
        .unwrap()
        .chain(std::fs::read_dir(tasks.join("franka")).unwrap())
        .map(|f| f.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"));
    for f in files {
        keys.extend(patterns(&TaskSpec::from_file(f).unwrap()));
    }
    keys.sort();
    keys.dedup();
    let missing: Vec<_> = keys.iter().filter(|k| lookup(k).is_none()).collect();
    assert!(missing.is_empty(), "keys without a range: {missing:?}");
    // and every entry is a key a file can give (no stale entry)
    for r in all::<Scene>() {
        assert!(
            keys.iter().any(|k| k == r.key),
            "{} is no task file's key",
            r.key
        );
        assert!(r.min < r.max, "{}", r.key);
    }
}

/// Values that every earlier check let through (finite, of the right sign) and no arm has.
#[test]
fn a_value_outside_its_range_is_refused_naming_the_key() {
    let good = r#"
name = "t"
[robot]
initial_q_rad = [0.0, 0.5, 0.0, -1.5, 0.0, 1.0, 0.0]
[environment.sim]
q_noise_rad = 0.0
viscous_friction = 0.0
[[phases]]
name = "hold"
duration_s = 1.0
joint_damping = 1.0
bridge_lift_m = 0.0
[[phases.position]]
frame = "flange"
stiffness = 800.0
damping = 80.0
trajectory = [{ type = "constant", position_m = [0.5, 0.0, 0.6] }, { type = "oscillation", plane = "xy", radius_m = 0.0, omega_rad_s = 1.0 }, { type = "submovement", amplitude_m = [0.0, 0.0, 0.0], start_s = 0.0, duration_s = 1.0 }]
"#;
    PreparedTask::new(
        TaskSpec::from_toml(good, "t.toml").unwrap(),
        Backend::Simulator,
    )
    .unwrap();
    let cases = [
        (
            "q_noise_rad = 0.0",
            "q_noise_rad = 1e300",
            "environment.sim.q_noise_rad",
            "0 to 0.1 rad",
        ),
        (
            "viscous_friction = 0.0",
            "viscous_friction = 1e300",
            "environment.sim.viscous_friction",
            "0 to 1000 N·m·s/rad",
        ),
        (
            "radius_m = 0.0",
            "radius_m = 1e300",
            "phases[0].position[0].trajectory[1].radius_m",
            "0 to 1000 m",
        ),
        (
            "omega_rad_s = 1.0",
            "omega_rad_s = 1e300",
            "phases[0].position[0].trajectory[1].omega_rad_s",
            "-1000 to 1000 rad/s",
        ),
        (
            "start_s = 0.0, duration_s = 1.0",
            "start_s = 0.0, duration_s = 1e300",
            "phases[0].position[0].trajectory[2].duration_s",
            "0 to 600 s",
        ),
        (
            "bridge_lift_m = 0.0",
            "bridge_lift_m = 1e300",
            "phases[0].bridge_lift_m",
            "0 to 1 m",
        ),
    ];
    for (from, to, key, range) in cases {
        let text = good.replacen(from, to, 1);
        assert_ne!(text, good);
        let spec = TaskSpec::from_toml(&text, "t.toml").unwrap();
        let e = PreparedTask::new(spec, Backend::Simulator)
            .unwrap_err()
            .to_string();
        assert!(e.starts_with(&format!("t.toml: {key}: ")), "{to}: {e}");
        assert!(e.contains(range) && e.contains("1e300"), "{to}: {e}");
    }
    // two phases of one name
    let twice =
        good.to_owned() + "[[phases]]\nname = \"hold\"\nduration_s = 1.0\njoint_damping = 1.0\n";
    let e = PreparedTask::new(
        TaskSpec::from_toml(&twice, "t.toml").unwrap(),
        Backend::Simulator,
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("phases[1].name") && e.contains("phases[0]'s name"),
        "{e}"
    );
}

#[test]
fn the_docs_table_of_ranges_is_the_declared_list() {
    let docs = include_str!("../../../docs/task-files.md");
    let start =
        "<!-- ranges table: generated from eda_task::ranges::markdown_table::<Scene>() -->\n";
    let (_, rest) = docs
        .split_once(start)
        .expect("the docs mark the ranges table");
    let (table, _) = rest.split_once("<!-- end of ranges table -->").unwrap();
    assert_eq!(
        table,
        eda_task::ranges::markdown_table::<Scene>(),
        "docs/task-files.md's ranges table is not RANGES: paste markdown_table()'s output"
    );
}
