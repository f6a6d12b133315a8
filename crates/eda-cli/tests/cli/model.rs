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
