//! The simulated arm's own parameters, beside the controller's model: per-joint rotor inertia
//! and friction (Stribeck too), an unmodelled payload, the torque loop's delay.

use eda::log::{Axis, Quantity, Spatial};
use eda_sim::TaskSpec;
use eda_task::TaskOptions;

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
    eda_sim::prepare(spec.clone())
        .and_then(|t| eda_sim::run_task(&t, &TaskOptions::default()))
        .unwrap()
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
    let e = eda_sim::prepare(spec.clone())
        .and_then(|t| eda_sim::run_task(&t, &TaskOptions::default()))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("environment.sim") && e.contains("armature_scale"),
        "{e}"
    );
}

fn robot(spec: eda_sim::scene::SimSpec) -> eda_sim::SimRobot {
    let config = eda_sim::SimConfig {
        period_s: 0.001,
        table: None,
        spec,
    };
    let q0 = [0.1, 0.7, -0.2, -1.5, 0.3, 0.94, 0.0];
    eda_sim::SimRobot::new(eda::Model::iiwa14(), &q0, config).unwrap()
}

fn command(k: usize) -> [f64; 7] {
    let t = k as f64 * 0.001;
    std::array::from_fn(|i| 3.0 * (7.0 * t + i as f64).sin())
}

/// A delay of exactly one period is the commands shifted by one period (bit for bit, over two
/// substeps a period); half a period moves the arm between no delay and a whole period.
#[test]
fn a_torque_delay_of_one_period_shifts_the_commands_by_one_period() {
    use eda::robot::Robot;
    let spec = |delay: f64| eda_sim::scene::SimSpec {
        substeps: 2,
        torque_delay_s: delay,
        ..Default::default()
    };
    let (mut delayed, mut shifted) = (robot(spec(0.001)), robot(spec(0.0)));
    let (mut half, mut none) = (robot(spec(0.0005)), robot(spec(0.0)));
    for k in 0..400 {
        delayed.command(&command(k)).unwrap();
        shifted
            .command(&if k == 0 { [0.0; 7] } else { command(k - 1) })
            .unwrap();
        half.command(&command(k)).unwrap();
        none.command(&command(k)).unwrap();
    }
    assert_eq!(delayed.q(), shifted.q());
    assert_eq!(delayed.qd(), shifted.qd());
    // half a period: between the two, on every joint
    for i in 0..7 {
        let (a, b, c) = (none.q()[i], half.q()[i], delayed.q()[i]);
        assert!(
            (a.min(c) < b && b < a.max(c)) || a == c,
            "joint {i}: {a} {b} {c}"
        );
    }
}

/// Stribeck friction holds a joint that Coulomb friction alone lets go: 4 N·m against 0.5 N·m
/// of Coulomb friction turns joint 1 by 0.078 rad in 0.5 s; with 5 N·m more at rest it creeps
/// 0.006 rad (the regularised sign lets it creep).
#[test]
fn stribeck_friction_holds_a_joint_at_rest() {
    use eda::robot::Robot;
    let spec = |stribeck: Option<Vec<f64>>| eda_sim::scene::SimSpec {
        coulomb_friction: 0.5,
        joint_stribeck_friction: stribeck,
        ..Default::default()
    };
    let mut free = robot(spec(None));
    let mut held = robot(spec(Some(vec![5.0; 7])));
    let push = [4.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    for _ in 0..500 {
        free.command(&push).unwrap();
        held.command(&push).unwrap();
    }
    let (moved_free, moved_held) = (free.q()[0] - 0.1, held.q()[0] - 0.1);
    eprintln!("joint 1 after 0.5 s at 4 N·m: {moved_free:.4} rad (Coulomb), {moved_held:.5} rad (Stribeck)");
    assert!(moved_free > 0.05, "{moved_free}");
    assert!(moved_held.abs() < 0.01, "{moved_held}");
}

/// Position-dependent friction: joint 1's Coulomb level 0.5 + 1.0 sin q is 1.43 N·m at
/// q = 1.2 rad, and nothing at q = −1.2 rad (0.5 − 0.93, held at 0). Pushed by 1 N·m for
/// 0.5 s, the joint is held at +1.2 and moves at −1.2 exactly as a joint without friction.
#[test]
fn friction_that_depends_on_the_joints_angle() {
    use eda::robot::Robot;
    let at = |q1: f64, spec: eda_sim::scene::SimSpec| {
        let config = eda_sim::SimConfig {
            period_s: 0.001,
            table: None,
            spec,
        };
        let q0 = [q1, 0.7, -0.2, -1.5, 0.3, 0.94, 0.0];
        eda_sim::SimRobot::new(eda::Model::iiwa14(), &q0, config).unwrap()
    };
    let rippled = || eda_sim::scene::SimSpec {
        joint_coulomb_friction: Some(vec![0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
        joint_coulomb_friction_sin: Some(vec![1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
        ..Default::default()
    };
    let push = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let moved = |q1: f64, spec: eda_sim::scene::SimSpec| {
        let mut r = at(q1, spec);
        for _ in 0..500 {
            r.command(&push).unwrap();
        }
        r.q()[0] - q1
    };
    let (held, free_there) = (moved(1.2, rippled()), moved(-1.2, rippled()));
    let frictionless = moved(-1.2, eda_sim::scene::SimSpec::default());
    eprintln!("joint 1 after 0.5 s at 1 N·m: {held:.5} rad at +1.2, {free_there:.6} at -1.2 (frictionless {frictionless:.6})");
    assert!(frictionless > 0.02, "{frictionless}");
    assert!(held.abs() < 0.2 * frictionless, "{held}");
    assert!(
        (free_there - frictionless).abs() < 1e-12,
        "{free_there} {frictionless}"
    );
}

/// Rotor inertias given in kg·m² (`joint_armature`) instead of the model's: the model's own
/// values change nothing, and 0.6 × them is `armature_scale = 0.6`, bit for bit (on the held
/// arm sagging under a payload, where the rotors matter).
#[test]
fn absolute_rotor_inertias_equal_their_scales() {
    let own: Vec<f64> = eda::Model::iiwa14()
        .joints()
        .iter()
        .map(|j| j.armature)
        .collect();
    let list = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:?}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let sag = |extra: &str| {
        hold(&format!("payload = {{ mass_kg = 1.2 }}\n{extra}"))
            .log
            .data
    };
    let plain = sag("");
    assert!(plain == sag(&format!("joint_armature = [{}]", list(&own))));
    let lighter: Vec<f64> = own.iter().map(|a| a * 0.6).collect();
    let scaled = sag("armature_scale = [0.6, 0.6, 0.6, 0.6, 0.6, 0.6, 0.6]");
    assert!(scaled == sag(&format!("joint_armature = [{}]", list(&lighter))));
    assert!(scaled != plain, "the rotors matter here");
}

/// The drives' torque sensors read what the drives apply: a step command through an 8 ms lag
/// reads 1 − e^(−1/8) of it after one 1 ms period, and one period late through a 1 ms delay.
#[test]
fn measured_torque_is_the_applied_one() {
    use eda::robot::{Robot, RobotState};
    let spec = |lag: f64, delay: f64| eda_sim::scene::SimSpec {
        torque_lag_s: lag,
        torque_delay_s: delay,
        gravity_compensation: false,
        ..Default::default()
    };
    let step = [10.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let mut state = RobotState::new(7);
    let mut lagged = robot(spec(0.008, 0.0));
    lagged.command(&step).unwrap();
    lagged.read(&mut state).unwrap();
    let want = 10.0 * (1.0 - (-1.0f64 / 8.0).exp());
    assert!(
        (state.tau_measured[0] - want).abs() < 1e-12,
        "{}",
        state.tau_measured[0]
    );
    let mut delayed = robot(spec(0.0, 0.001));
    delayed.command(&step).unwrap();
    delayed.read(&mut state).unwrap();
    assert_eq!(state.tau_measured[0], 0.0);
    delayed.command(&step).unwrap();
    delayed.read(&mut state).unwrap();
    assert_eq!(state.tau_measured[0], 10.0);
}

/// Elastic joints: stiff springs are the rigid arm (the rotors then move with the links), a
/// softer spring lets the links sag under their weight, and a spring the physics step cannot
/// resolve, or a damper without its spring, is refused.
#[test]
fn elastic_joints_approach_the_rigid_arm_and_sag_under_gravity() {
    use eda::robot::Robot;
    let elastic = |k: f64, substeps: usize| eda_sim::scene::SimSpec {
        substeps,
        joint_elasticity_nm_per_rad: Some(vec![k; 7]),
        joint_elasticity_damping_nms_per_rad: Some(vec![0.05 * k.sqrt(); 7]),
        ..Default::default()
    };
    let (mut rigid, mut stiff) = (
        robot(eda_sim::scene::SimSpec {
            substeps: 32,
            ..Default::default()
        }),
        robot(elastic(2e4, 32)),
    );
    for k in 0..500 {
        rigid.command(&command(k)).unwrap();
        stiff.command(&command(k)).unwrap();
    }
    let gap = rigid
        .q()
        .iter()
        .zip(stiff.q())
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let moved = rigid
        .q()
        .iter()
        .zip([0.1, 0.7, -0.2, -1.5, 0.3, 0.94, 0.0])
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    // measured: 1.9e-3 rad apart after 0.5 s of 3 N·m sines that moved the arm 0.18 rad
    eprintln!("stiff elastic vs rigid: {gap:.2e} rad apart, the arm moved {moved:.3} rad");
    assert!(gap < 0.02 * moved, "{gap} vs {moved}");
    // at rest under the compensation the encoders hold, the links hang g/K below them
    let mut soft = robot(elastic(3000.0, 8));
    let q0 = soft.q().to_vec();
    for _ in 0..200 {
        soft.command(&[0.0; 7]).unwrap();
    }
    let drift = soft
        .q()
        .iter()
        .zip(&q0)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    // the compensation, computed at the encoders, meets the weight at the sagging links: with
    // no controller holding them the rotors settle a little (measured: 2.0e-3 rad at 3 000
    // N·m/rad); a rigid arm's would not move at all
    assert!(
        (1e-4..5e-3).contains(&drift),
        "the encoders moved {drift} rad at rest"
    );
    // refused: a spring too stiff for the step, a damper without its spring
    let config = |spec| eda_sim::SimConfig {
        period_s: 0.001,
        table: None,
        spec,
    };
    let q0 = [0.1, 0.7, -0.2, -1.5, 0.3, 0.94, 0.0];
    let e = eda_sim::SimRobot::new(eda::Model::iiwa14(), &q0, config(elastic(1e6, 1)))
        .unwrap_err()
        .to_string();
    assert!(e.contains("raise substeps"), "{e}");
    let e = eda_sim::SimRobot::new(
        eda::Model::iiwa14(),
        &q0,
        config(eda_sim::scene::SimSpec {
            joint_elasticity_damping_nms_per_rad: Some(vec![1.0; 7]),
            ..Default::default()
        }),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("a damper without its spring"), "{e}");
}

/// On elastic joints the arm's mechanical energy counts the rotors and the springs: left to
/// itself (no command, no compensation, friction or damper) the links fall and swing on
/// their springs, and kinetic + spring + gravity energy stays what it was, while the links'
/// kinetic energy alone comes and goes.
#[test]
fn an_elastic_arm_left_to_itself_keeps_its_energy() {
    use eda::robot::Robot;
    let mut arm = robot(eda_sim::scene::SimSpec {
        substeps: 16,
        gravity_compensation: false,
        joint_elasticity_nm_per_rad: Some(vec![5000.0; 7]),
        ..Default::default()
    });
    let e0 = arm.mechanical_energy();
    let (mut drift, mut kinetic) = (0.0f64, 0.0f64);
    for _ in 0..300 {
        arm.command(&[0.0; 7]).unwrap();
        drift = drift.max((arm.mechanical_energy() - e0).abs());
        kinetic = kinetic.max(arm.kinetic_energy());
    }
    eprintln!("over 0.3 s: kinetic energy up to {kinetic:.4} J, the total within {drift:.2e} J");
    assert!(kinetic > 1.0, "{kinetic}");
    // measured: 23.5 J of kinetic energy, the total within 5.3e-3 J (semi-implicit Euler)
    assert!(drift < 3e-4 * kinetic, "{drift} against {kinetic}");
}
