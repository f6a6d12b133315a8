//! The redundant arm's elbow under a task that controls only the hand's pose.

use eda::log::Quantity;
use eda_sim::TaskSpec;
use eda_task::schema::{Gain, NullSpaceSpec, TermSpec};
use eda_task::TaskOptions;

/// How far the elbow (link 4's origin) moves over 10 s (five turns) of a circle the hand draws,
/// from 3 s on (the virtual pose is the same at both times).
fn elbow_drift(spec: &TaskSpec) -> f64 {
    let run = eda_sim::prepare(spec.clone())
        .and_then(|t| eda_sim::run_task(&t, &TaskOptions::default()))
        .unwrap();
    assert!(run.fault.is_none(), "{:?}", run.fault);
    let model = eda_task::build::build_model(spec).unwrap();
    let elbow = model.frame_id("iiwa_link_4").unwrap();
    let t = run.log.values(Quantity::Time);
    let q0 = run.log.find(Quantity::JointPosition(0)).unwrap();
    let at = |time: f64| {
        let k = t.iter().position(|x| *x >= t[0] + time - 1e-9).unwrap();
        let q = &run.log.row(k)[q0..q0 + 7];
        let mut data = eda::Data::new(&model);
        eda::kinematics::forward_kinematics(&model, &mut data, q);
        eda::kinematics::frame_pose(&model, &data, elbow).translation
    };
    let hand = (hand_at(&run, 13.0) - hand_at(&run, 3.0)).norm();
    eprintln!("  (the hand: {hand:.4} m)");
    (at(13.0) - at(3.0)).norm()
}

fn hand_at(run: &eda_task::TaskRun, time: f64) -> nalgebra::Vector3<f64> {
    let t = run.log.values(Quantity::Time);
    let k = t.iter().position(|x| *x >= t[0] + time - 1e-9).unwrap();
    let p = run
        .log
        .find(Quantity::Spatial {
            signal: eda::log::Spatial::Position,
            element: 0,
            axis: eda::log::Axis::X,
        })
        .unwrap();
    let r = run.log.row(k);
    nalgebra::Vector3::new(r[p], r[p + 1], r[p + 2])
}

/// Paper task 2's arm and gains drawing a 10 cm circle in the yz plane, one turn per 2 s.
fn circling(null_space: Option<(f64, f64)>) -> TaskSpec {
    let mut spec = TaskSpec::from_file(
        std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../tasks"))
            .join("task2_rhythmic.toml"),
    )
    .unwrap();
    let p = &mut spec.phases[0];
    p.position[0].trajectory.truncate(1);
    p.position[0].trajectory.push(TermSpec::Oscillation {
        radius_m: 0.1,
        radius2_m: None,
        omega_rad_s: std::f64::consts::PI,
        plane: eda_task::schema::PlaneSpec::Yz,
        phase_rad: 0.0,
        start_s: 0.0,
        stop_s: None,
        ramp_s: 1.0,
        allow_step: false,
    });
    p.duration_s = 13.1;
    p.null_space = null_space.map(|(k, b)| NullSpaceSpec {
        frame: "flange".into(),
        stiffness: Gain::Scalar(k),
        damping: Gain::Scalar(b),
        posture_q_rad: None,
    });
    spec.checks.clear();
    spec
}

#[test]
fn a_null_space_posture_impedance_holds_the_elbow() {
    let bare = elbow_drift(&circling(None));
    // K_n = 20 N·m/rad, B_n = 10 N·m·s/rad: measured 4.8 mm (B_n = 2: 9.0 mm)
    let with = elbow_drift(&circling(Some((20.0, 10.0))));
    eprintln!("elbow drift over 10 s: joint damping alone {bare:.4} m, with the null-space posture {with:.4} m");
    // with joint damping alone the elbow folds toward joint 2's limit (reached at 13.2 s)
    assert!(bare > 0.3, "{bare}");
    assert!(with < 0.01, "{with}");
}
