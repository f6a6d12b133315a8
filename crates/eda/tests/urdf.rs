use eda::model::{LockedMass, UrdfOptions};
use eda::{Error, Model};

/// A Panda-like hand: two revolute joints, a prismatic joint with an odd axis, and two finger
/// joints branching off the hand.
pub const TREE: &str = r#"<?xml version="1.0"?>
<robot name="tree">
  <link name="base"/>
  <link name="l1"><inertial><origin xyz="0 0 0.2" rpy="0.1 0.2 0.3"/><mass value="3"/>
    <inertia ixx="0.05" iyy="0.04" izz="0.03" ixy="0.001" ixz="0.002" iyz="-0.001"/></inertial></link>
  <link name="l2"><inertial><origin xyz="0.1 0 0.15"/><mass value="2"/>
    <inertia ixx="0.02" iyy="0.02" izz="0.01"/></inertial></link>
  <link name="hand"><inertial><origin xyz="0 0 0.05"/><mass value="0.7"/>
    <inertia ixx="0.003" iyy="0.003" izz="0.002"/></inertial></link>
  <link name="finger_left"><inertial><origin xyz="0 0.01 0.02"/><mass value="0.1"/>
    <inertia ixx="0.0001" iyy="0.0001" izz="0.0001"/></inertial></link>
  <link name="finger_right"><inertial><origin xyz="0 -0.01 0.02"/><mass value="0.1"/>
    <inertia ixx="0.0001" iyy="0.0001" izz="0.0001"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="50" velocity="2"/></joint>
  <joint name="j2" type="continuous"><parent link="l1"/><child link="l2"/>
    <origin xyz="0 0 0.4" rpy="0.3 -0.2 0.5"/><axis xyz="0 1 1"/><limit effort="30" velocity="2"/></joint>
  <joint name="slide" type="prismatic"><parent link="l2"/><child link="hand"/>
    <origin xyz="0.1 0 0.3"/><axis xyz="1 0 -1"/><limit lower="-0.1" upper="0.2" effort="100" velocity="1"/></joint>
  <joint name="finger_joint1" type="prismatic"><parent link="hand"/><child link="finger_left"/>
    <origin xyz="0 0 0.06"/><axis xyz="0 1 0"/><limit lower="0" upper="0.04" effort="20" velocity="0.2"/></joint>
  <joint name="finger_joint2" type="prismatic"><parent link="hand"/><child link="finger_right"/>
    <origin xyz="0 0 0.06"/><axis xyz="0 -1 0"/><limit lower="0" upper="0.04" effort="20" velocity="0.2"/></joint>
</robot>"#;

pub fn tree_model(tip: Option<&str>) -> Model {
    let options = UrdfOptions {
        tip: tip.map(str::to_owned),
        ..Default::default()
    };
    Model::from_urdf_str(TREE, "tree.urdf", &options).unwrap()
}

#[test]
fn chain_selection_locks_the_fingers() {
    let full = tree_model(None);
    assert_eq!(full.dof(), 5);
    let chain = tree_model(Some("hand"));
    assert_eq!(chain.dof(), 3);
    assert!(
        (chain.total_mass() - full.total_mass()).abs() < 1e-12,
        "merged mass is kept"
    );
    let options = UrdfOptions {
        tip: Some("hand".into()),
        locked_mass: LockedMass::Drop,
        ..Default::default()
    };
    let dropped = Model::from_urdf_str(TREE, "tree.urdf", &options).unwrap();
    assert!((dropped.dropped_mass() - 0.2).abs() < 1e-12);
    assert!((dropped.total_mass() - (full.total_mass() - 0.2)).abs() < 1e-12);
    assert_eq!(chain.frame(chain.tip()).name, "hand");
    // The locked finger links remain usable frames.
    assert!(chain.frame_id("finger_left").is_ok());
}

fn load(text: &str) -> Result<Model, Error> {
    Model::from_urdf_str(text, "bad.urdf", &UrdfOptions::default())
}

fn expect_err(text: &str, needles: &[&str]) {
    let msg = load(text).map(|_| ()).unwrap_err().to_string();
    for n in needles {
        assert!(msg.contains(n), "message {msg:?} lacks {n:?}");
    }
}

#[test]
fn bad_urdfs_get_clear_errors() {
    let j = |parent: &str, child: &str| {
        format!(
            r#"<joint name="j_{child}" type="revolute"><parent link="{parent}"/><child link="{child}"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>"#
        )
    };
    let link = |name: &str| {
        format!(
            r#"<link name="{name}"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1"/></inertial></link>"#
        )
    };
    // missing parent link, with a suggestion
    expect_err(
        &format!(
            "<robot>{}{}{}</robot>",
            link("base"),
            link("arm"),
            j("bsae", "arm")
        ),
        &[
            "bad.urdf:1",
            "j_arm",
            "parent link 'bsae'",
            "did you mean 'base'",
        ],
    );
    // a loop: a → b → a
    expect_err(
        &format!(
            "<robot>{}{}{}{}</robot>",
            link("a"),
            link("b"),
            j("a", "b"),
            j("b", "a")
        ),
        &["loop"],
    );
    // two parents
    expect_err(
        &format!(
            "<robot>{}{}{}{}{}</robot>",
            link("w"),
            link("a"),
            link("b"),
            j("w", "b"),
            j("a", "b")
        ),
        &["child of two joints"],
    );
    // non-positive mass, with the line
    expect_err("<robot>\n<link name=\"w\"/>\n<link name=\"a\"><inertial><mass value=\"-1\"/><inertia ixx=\"1\" iyy=\"1\" izz=\"1\"/></inertial></link>\n</robot>", &["link 'a'", "non-positive mass", "line 3"]);
    // non-positive-definite inertia
    expect_err(
        r#"<robot><link name="a"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0.5"/></inertial></link></robot>"#,
        &["link 'a'", "not positive definite"],
    );
    // not XML, with its line
    expect_err(
        "<robot>\n<link name='a'>\n</robot>",
        &["bad.urdf:3", "not well-formed"],
    );
    // unsupported joint type
    expect_err(&format!("<robot>{}{}<joint name=\"f\" type=\"floating\"><parent link=\"a\"/><child link=\"b\"/></joint></robot>", link("a"), link("b")), &["'floating' is not supported"]);
    // malformed numbers
    expect_err(&format!("<robot>{}{}<joint name=\"f\" type=\"fixed\"><origin xyz=\"0 0\"/><parent link=\"a\"/><child link=\"b\"/></joint></robot>", link("a"), link("b")), &["xyz", "3 finite number"]);
}

#[test]
fn unknown_frame_and_tip_are_errors_with_hints() {
    let model = Model::iiwa14();
    let e = model.frame_id("flang").unwrap_err().to_string();
    assert!(
        e.contains("unknown frame 'flang'") && e.contains("did you mean 'flange'"),
        "{e}"
    );
    let options = UrdfOptions {
        tip: Some("iiwa_link_77".into()),
        ..Default::default()
    };
    let e = Model::from_urdf_str(eda::model::IIWA14_URDF, "iiwa14.urdf", &options)
        .unwrap_err()
        .to_string();
    assert!(e.contains("iiwa_link_77"), "{e}");
    let mut m = Model::iiwa14();
    assert!(
        m.add_frame("flange", "iiwa_link_7", eda::Pose::identity())
            .is_err(),
        "duplicate names are refused"
    );
}

#[test]
fn builtin_iiwa_has_the_datasheet_limits() {
    let m = Model::iiwa14();
    assert_eq!(m.dof(), 7);
    let effort: Vec<f64> = m.joints().iter().map(|j| j.effort_limit).collect();
    assert_eq!(effort, vec![320.0, 320.0, 176.0, 176.0, 110.0, 40.0, 40.0]);
    assert!((m.joints()[0].upper - 170f64.to_radians()).abs() < 1e-9);
    assert_eq!(m.frame(m.tip()).name, "flange");
}
