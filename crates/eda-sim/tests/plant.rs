//! The simulated arm's own parameters, beside the controller's model: per-joint rotor inertia
//! and friction, and an unmodelled payload.

use eda::log::{Axis, Quantity, Spatial};
use eda_task::{TaskOptions, TaskSpec};

fn hold(sim: &str) -> eda_task::TaskRun {
    let text = format!(
        r#"
name = "hold"
control_period_s = 0.002
[robot]
initial_q_rad = [0.0, 0.7, 0.0, -1.5, 0.0, 0.94, 0.0]
[environment.sim]
viscous_friction = 0.5
{sim}
[[phases]]
name = "hold"
duration_s = 3.0
joint_damping = 1.0
[[phases.position]]
frame = "flange"
stiffness = 800.0
damping = 80.0
[[phases.orientation]]
frame = "flange"
stiffness = 50.0
damping = 5.0
"#
    );
    let mut spec = TaskSpec::from_toml(&text, "hold.toml").unwrap();
    // hold the flange where it starts
    let model = eda_task::build::build_model(&spec).unwrap();
    let mut data = eda::Data::new(&model);
    let q0 = spec.robot.initial_q_rad.clone().unwrap();
    eda::kinematics::forward_kinematics(&model, &mut data, &q0);
    let p = eda::kinematics::frame_pose(&model, &data, model.frame_id("flange").unwrap());
    spec.phases[0].position[0].trajectory = vec![eda_task::schema::TermSpec::Constant {
        position_m: p.translation.into(),
    }];
    eda_sim::run_task(&spec, &TaskOptions::default()).unwrap()
}

#[test]
fn per_joint_values_equal_to_the_scalars_change_nothing() {
    let a = hold("");
    let b = hold("joint_viscous_friction = [0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5]\narmature_scale = [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]");
    assert_eq!(a.log.data, b.log.data);
}

#[test]
fn an_unmodelled_payload_makes_the_held_arm_sag_by_its_weight_over_the_stiffness() {
    let run = hold("payload = { mass_kg = 1.2 }");
    let z = |s| {
        run.log.values(Quantity::Spatial {
            signal: s,
            element: 0,
            axis: Axis::Z,
        })
    };
    let (p, p0) = (z(Spatial::Position), z(Spatial::VirtualPosition));
    let sag = p0[p0.len() - 1] - p[p.len() - 1];
    let expected = 1.2 * 9.81 / 800.0;
    eprintln!("sag {sag:.5} m, m g / K_p = {expected:.5} m");
    // the orientation spring and the joint damping take a little of the load
    assert!(sag > 0.7 * expected && sag < 1.05 * expected, "{sag}");
    // a per-joint list of the wrong length is refused by key
    let spec = TaskSpec::from_toml(
        "name = \"x\"\n[robot]\ninitial_q_rad = [0.0, 0.7, 0.0, -1.5, 0.0, 0.94, 0.0]\n[environment.sim]\narmature_scale = [1.0]\n[[phases]]\nname = \"p\"\nduration_s = 0.1\njoint_damping = 1.0\n",
        "x.toml",
    )
    .unwrap();
    let e = eda_sim::run_task(&spec, &TaskOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("environment.sim") && e.contains("armature_scale"),
        "{e}"
    );
}
