//! `eda model`: the built-in arm, a URDF, states and tools, bad input.

use super::{eda, tmp};

#[test]
fn model_summary_of_the_builtin_iiwa() {
    let (code, out, _) = eda(&["model"]);
    assert_eq!(code, 0);
    assert!(
        out.contains("7 degrees of freedom") && out.contains("total mass 30.6100 kg"),
        "{out}"
    );
    assert!(out.contains("flange"));
    assert!(
        out.contains("dynamics: the revolute-chain path (7 revolute"),
        "{out}"
    );
}

#[test]
fn the_model_says_which_dynamics_path_it_takes() {
    let models = super::tasks_dir().join("../models");
    for (file, chain) in [
        ("panda.urdf", true),
        ("ur5.urdf", true),
        ("planar2.urdf", false),
    ] {
        let urdf = models.join(file);
        let (code, out, err) = eda(&["model", urdf.to_str().unwrap()]);
        assert_eq!(code, 0, "{err}");
        let path = if chain {
            "the revolute-chain path"
        } else {
            "the general path"
        };
        assert!(out.contains(&format!("dynamics: {path}")), "{file}: {out}");
        let (_, json, _) = eda(&["model", urdf.to_str().unwrap(), "--json"]);
        let doc: serde_json::Value = serde_json::from_str(&json).unwrap();
        assert_eq!(doc["revolute_chain"], chain, "{file}");
    }
}

#[test]
fn model_json_with_states_and_a_tool() {
    let states = tmp(
        "states.json",
        r#"[{"q": [0, 1.5707963267948966, 0, 0, 0, 0, 0]}, {"q": [0.1,0.2,0.3,0.4,0.5,0.6,0.7], "qd": [1,1,1,1,1,1,1], "tau": [1,2,3,4,5,6,7]}]"#,
    );
    let (code, out, err) = eda(&[
        "model",
        "--tool",
        "pen=0,0,0.2",
        "--states",
        states.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["dof"], 7);
    let s0 = &v["states"][0];
    let g2 = s0["gravity"][1].as_f64().unwrap();
    assert!((g2.abs() - 80.6).abs() < 0.05);
    // the pen is 0.2 m beyond the flange: at q2 = 90° it points along +x
    let pen = &s0["frames"][1];
    assert_eq!(pen["frame"], "pen");
    let x = pen["pose"]["position_m"][0].as_f64().unwrap();
    assert!((x - (1.306 - 0.36 + 0.2)).abs() < 1e-9, "{x}");
    assert_eq!(s0["mass_matrix"].as_array().unwrap().len(), 7);
    assert_eq!(pen["jacobian"].as_array().unwrap().len(), 6);
    assert_eq!(v["states"][1]["aba"].as_array().unwrap().len(), 7);
}

#[test]
fn model_bad_input_exits_2_with_a_clear_message() {
    let (code, _, err) = eda(&["model", "/nonexistent/robot.urdf"]);
    assert_eq!(code, 2);
    assert!(err.contains("/nonexistent/robot.urdf"), "{err}");
    let bad = tmp("bad.urdf", "<robot>\n<link name=\"a\"/>\n<joint name=\"j\" type=\"fixed\"><parent link=\"b\"/><child link=\"a\"/></joint>\n</robot>");
    let (code, _, err) = eda(&["model", bad.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(
        err.contains("bad.urdf:3") && err.contains("parent link 'b'"),
        "{err}"
    );
    let states = tmp("short.json", r#"[{"q": [0, 1]}]"#);
    let (code, _, err) = eda(&["model", "--states", states.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(
        err.contains("state 0: q has 2 entries, expected 7"),
        "{err}"
    );
    let (code, _, err) = eda(&["model", "--tool", "pen=0,0"]);
    assert_eq!(code, 2);
    assert!(err.contains("expected 3"), "{err}");
}

#[test]
fn model_loads_a_urdf_and_selects_a_chain() {
    let urdf = concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/planar2.urdf");
    let (code, out, err) = eda(&["model", urdf, "--tip", "link2"]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("2 degrees of freedom") && out.contains("tip: link2"),
        "{out}"
    );
}

/// `eda model --q` prints the tip's pose in a task file's keys: the position, roll-pitch-yaw
/// and quaternion it prints are the library's forward kinematics at that q, on the built-in
/// iiwa and on a URDF (the UR5's default tip is its tool0).
#[test]
fn model_prints_a_pose_in_the_task_files_keys() {
    use eda::kinematics::{forward_kinematics, frame_pose};
    let ur5 = concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/ur5.urdf");
    let cases: [(Option<&str>, &str, Vec<f64>); 2] = [
        (None, "flange", vec![0.1, 0.5, -0.2, -1.5, 0.3, 1.0, 0.2]),
        (Some(ur5), "tool0", vec![0.2, -1.2, 1.4, -1.7, -1.5, 0.4]),
    ];
    for (urdf, tip, q) in cases {
        let qs: Vec<String> = q.iter().map(f64::to_string).collect();
        let qs = qs.join(",");
        let mut args = vec!["model"];
        args.extend(urdf);
        args.extend(["--q", qs.as_str()]);
        let (code, out, err) = eda(&args);
        assert_eq!(code, 0, "{err}");
        assert!(out.contains(&format!("tip: {tip}")), "{out}");
        let values = |key: &str| -> Vec<f64> {
            let line = out
                .lines()
                .find(|l| l.trim_start().starts_with(key))
                .unwrap();
            let inner = line.split('[').nth(1).unwrap().trim_end_matches(']');
            inner
                .split(',')
                .map(|x| x.trim().parse().unwrap())
                .collect()
        };
        let model = match urdf {
            None => eda::Model::iiwa14(),
            Some(u) => eda::Model::from_urdf_file(u, &Default::default()).unwrap(),
        };
        let mut data = eda::Data::new(&model);
        forward_kinematics(&model, &mut data, &q);
        let x = frame_pose(&model, &data, model.tip());
        let p = values("position_m");
        for i in 0..3 {
            assert!((p[i] - x.translation[i]).abs() < 1e-6, "{p:?}");
        }
        let rpy = values("rpy_rad");
        let from_rpy = eda::spatial::so3::from_rpy(rpy[0], rpy[1], rpy[2]);
        assert!((from_rpy.matrix() - x.rotation.matrix()).abs().max() < 5e-6);
        let w = values("quaternion");
        let u = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            w[0], w[1], w[2], w[3],
        ));
        let r = u.to_rotation_matrix();
        assert!((r.matrix() - x.rotation.matrix()).abs().max() < 5e-6);
    }
}
