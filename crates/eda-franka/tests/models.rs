//! The Franka descriptions in `models/` against franka-rs's own model of the same file (its
//! native backend, libfranka's `Model` ported): the flange's pose and Jacobian, gravity and the
//! mass matrix at random states. Two independent implementations of the same rigid-body
//! figures; eda's armature is left out (franka-rs reads none).
#![allow(missing_docs)]

use eda::dynamics::{gravity_torques, mass_matrix};
use eda::kinematics::{forward_kinematics, frame_jacobian, frame_pose};
use eda::model::{Data, UrdfOptions};
use eda::Model;
use eda_testing::{repository, Rng};

/// eda's gravity, which franka-rs takes as an argument.
const GRAVITY: [f64; 3] = [0.0, 0.0, -eda::model::STANDARD_GRAVITY];

/// eda's and franka-rs's model of `file`; `rename` turns its link names into franka-rs's
/// (which looks for a flange named `link8`).
fn models(file: &str, tip: Option<&str>, rename: &str) -> (Model, franka::Model) {
    let path = repository().join("models").join(file);
    let text = std::fs::read_to_string(&path).unwrap();
    let options = UrdfOptions {
        tip: tip.map(str::to_owned),
        armature: false,
        ..Default::default()
    };
    let eda = Model::from_urdf_str(&text, file, &options).unwrap();
    let theirs = franka::Model::from_urdf(&text.replace(rename, "")).unwrap();
    (eda, theirs)
}

/// The largest difference between eda's and franka-rs's figures over `states` random
/// configurations: (flange pose, flange Jacobian, gravity, mass matrix).
fn largest_differences(file: &str, tip: Option<&str>, rename: &str, seed: u64) -> [f64; 4] {
    let (model, theirs) = models(file, tip, rename);
    assert_eq!(model.dof(), 7);
    let flange = model.frame_id(&format!("{rename}link8")).unwrap();
    let mut data = Data::new(&model);
    let mut jacobian = eda::model::Jacobian::zeros(7);
    let mut rng = Rng(seed);
    let mut worst = [0.0f64; 4];
    let identity = [
        1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0,
    ];
    for _ in 0..200 {
        let q = rng.config(&model);
        let q7: [f64; 7] = q.clone().try_into().unwrap();
        forward_kinematics(&model, &mut data, &q);
        let pose = frame_pose(&model, &data, flange);
        let mut homogeneous = nalgebra::Matrix4::identity();
        homogeneous
            .fixed_view_mut::<3, 3>(0, 0)
            .copy_from(pose.rotation.matrix());
        homogeneous
            .fixed_view_mut::<3, 1>(0, 3)
            .copy_from(&pose.translation);
        let their_pose = theirs.pose_q(franka::Frame::Flange, &q7, &identity, &identity);
        frame_jacobian(&model, &data, flange, &mut jacobian);
        let their_jacobian =
            theirs.zero_jacobian_q(franka::Frame::Flange, &q7, &identity, &identity);
        gravity_torques(&model, &mut data, &q);
        let their_gravity = theirs.gravity_q(&q7, 0.0, &[0.0; 3], &GRAVITY);
        mass_matrix(&model, &mut data, &q);
        let their_mass = theirs.mass_q(&q7, &[0.0; 9], 0.0, &[0.0; 3]);
        // column-major, as libfranka's
        for (k, their) in their_pose.iter().enumerate() {
            worst[0] = worst[0].max((homogeneous[(k % 4, k / 4)] - their).abs());
        }
        for (k, their) in their_jacobian.iter().enumerate() {
            worst[1] = worst[1].max((jacobian[(k % 6, k / 6)] - their).abs());
        }
        for (i, their) in their_gravity.iter().enumerate() {
            worst[2] = worst[2].max((data.gravity[i] - their).abs());
        }
        for (k, their) in their_mass.iter().enumerate() {
            worst[3] = worst[3].max((data.mass_matrix[(k % 7, k / 7)] - their).abs());
        }
    }
    worst
}

#[test]
fn fr3_matches_franka_rs_model_of_the_same_file() {
    let [pose, jacobian, gravity, mass] = largest_differences("fr3.urdf", None, "", 1);
    // measured over 200 states: pose 6e-16, Jacobian 4e-16, gravity 3e-14 N·m, M 3e-15 kg·m²
    assert!(pose < 1e-14 && jacobian < 1e-14, "{pose:e} {jacobian:e}");
    assert!(gravity < 1e-13 && mass < 1e-14, "{gravity:e} {mass:e}");
}

#[test]
fn panda_matches_franka_rs_model_of_the_same_file() {
    let [pose, jacobian, gravity, mass] = largest_differences("panda.urdf", None, "panda_", 2);
    // measured over 200 states: pose 6e-16, Jacobian 4e-16, gravity 3e-14 N·m, M 3e-15 kg·m²
    assert!(pose < 1e-14 && jacobian < 1e-14, "{pose:e} {jacobian:e}");
    assert!(gravity < 1e-13 && mass < 1e-14, "{gravity:e} {mass:e}");
}

/// The Panda with the Franka Hand: eda refuses the mimicking finger joint unless a tip is
/// named, then locks the fingers off the chain to the TCP and merges their mass into the hand;
/// its gravity then matches franka-rs's arm carrying the hand as libfranka's load.
#[test]
fn the_hand_s_mimic_fingers_are_locked_off_the_chain() {
    let path = repository().join("models/panda_hand.urdf");
    let text = std::fs::read_to_string(&path).unwrap();
    // without a tip, the mimicking finger is refused with its line
    let err = Model::from_urdf_str(&text, "panda_hand.urdf", &UrdfOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("panda_hand.urdf:")
            && err.contains("'panda_finger_joint2' mimics 'panda_finger_joint1'")
            && err.contains("--tip"),
        "{err}"
    );
    let options = |locked_mass| UrdfOptions {
        tip: Some("panda_hand_tcp".into()),
        locked_mass,
        armature: false,
    };
    let merged =
        Model::from_urdf_str(&text, "panda_hand.urdf", &options(Default::default())).unwrap();
    assert_eq!(merged.dof(), 7);
    assert_eq!(merged.frame(merged.tip()).name, "panda_hand_tcp");
    // the hand (0.73 kg) and two fingers (0.015 kg each) ride on joint 7
    let arm = Model::from_urdf_file(
        repository().join("models/panda.urdf"),
        &UrdfOptions {
            armature: false,
            ..Default::default()
        },
    )
    .unwrap();
    assert!(
        (merged.moving_mass() - arm.moving_mass() - (0.73 + 2.0 * 0.015)).abs() < 1e-12,
        "{} {}",
        merged.moving_mass(),
        arm.moving_mass()
    );
    let dropped = Model::from_urdf_str(
        &text,
        "panda_hand.urdf",
        &options(eda::model::LockedMass::Drop),
    )
    .unwrap();
    assert!((dropped.dropped_mass() - 2.0 * 0.015).abs() < 1e-12);
    // libfranka models a hand as the arm's load: its mass and centre of mass in the flange's
    // frame (franka-rs refuses the fingers' joints in a URDF). The hand's centre, turned
    // −45° about z with it, and the fingers' at 0.0584 m, merged:
    let (hand, finger) = (0.73, 0.015);
    let (c, s) = (
        (-std::f64::consts::FRAC_PI_4).cos(),
        (-std::f64::consts::FRAC_PI_4).sin(),
    );
    let hand_com = [-0.01 * c, -0.01 * s, 0.03];
    let m_total = hand + 2.0 * finger;
    let com = [
        hand * hand_com[0] / m_total,
        hand * hand_com[1] / m_total,
        (hand * hand_com[2] + 2.0 * finger * 0.0584) / m_total,
    ];
    let (arm_model, theirs) = models("panda.urdf", None, "panda_");
    drop(arm_model);
    let mut data = Data::new(&merged);
    let mut rng = Rng(3);
    let mut worst = 0.0f64;
    for _ in 0..50 {
        let q = rng.config(&merged);
        let q7: [f64; 7] = q.clone().try_into().unwrap();
        gravity_torques(&merged, &mut data, &q);
        let g = theirs.gravity_q(&q7, m_total, &com, &GRAVITY);
        for i in 0..7 {
            worst = worst.max((data.gravity[i] - g[i]).abs());
        }
    }
    // measured: 1.4e-14 N·m
    assert!(worst < 1e-13, "{worst:e}");
}
