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
            j("a", "b").replace("j_b", "j_b2")
        ),
        &["child of two joints"],
    );
    // negative mass, with the file and the line
    expect_err("<robot>\n<link name=\"w\"/>\n<link name=\"a\"><inertial><mass value=\"-1\"/><inertia ixx=\"1\" iyy=\"1\" izz=\"1\"/></inertial></link>\n</robot>", &["bad.urdf:3", "link 'a'", "mass -1 kg"]);
    // zero mass with an inertia
    expect_err("<robot>\n<link name=\"a\"><inertial><mass value=\"0\"/><inertia ixx=\"1\" iyy=\"1\" izz=\"1\"/></inertial></link>\n</robot>", &["bad.urdf:2", "zero mass with a non-zero inertia"]);
    // a joint named twice
    expect_err(
        &format!(
            "<robot>{}{}{}{}{}</robot>",
            link("w"),
            link("a"),
            link("b"),
            j("w", "a"),
            j("a", "b").replace("j_b", "j_a")
        ),
        &["joint 'j_a' is defined twice"],
    );
    // a revolute joint without <limit>
    expect_err(&format!("<robot>{}{}<joint name=\"r\" type=\"revolute\"><parent link=\"a\"/><child link=\"b\"/></joint></robot>", link("a"), link("b")), &["joint 'r'", "needs <limit"]);
    // elements nested 100 000 deep do not overflow the stack
    let deep = format!(
        "<robot>{}{}</robot>",
        "<a>".repeat(100_000),
        "</a>".repeat(100_000)
    );
    expect_err(&deep, &["bad.urdf:1", "nested 257 deep"]);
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

/// A description laid out as common arm descriptions are: a massless `world` and `base`, a
/// rotated fixed joint with `<axis xyz="0 0 0"/>`, a massless flange and tool frame, and a
/// gripper with a finger on a prismatic joint and a second finger that mimics it. The fixed
/// mounting joint carries `<limit effort="0" velocity="0"/>` and `<dynamics>` as real
/// descriptions do (they mean nothing on a fixed joint).
const WILD: &str = r#"<robot name="wild">
  <link name="world"/>
  <link name="base"><inertial><mass value="0"/><inertia ixx="0" iyy="0" izz="0" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="world_base" type="fixed"><parent link="world"/><child link="base"/><origin rpy="0 0 1.5708"/><axis xyz="0 0 0"/><limit effort="0" velocity="0" lower="0" upper="0"/><dynamics damping="0" friction="-1"/></joint>
  <link name="l1"><inertial><mass value="2"/><inertia ixx="0.02" iyy="0.02" izz="0.01"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><origin xyz="0 0 0.2"/><axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="50" velocity="2"/></joint>
  <link name="l2"><inertial><origin xyz="0 0 0.15"/><mass value="1.5"/><inertia ixx="0.02" iyy="0.02" izz="0.005"/></inertial></link>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0 0 0.1" rpy="1.5708 0 0"/><axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="50" velocity="2"/></joint>
  <link name="flange"><inertial><mass value="0.0"/><inertia ixx="0" iyy="0" izz="0"/></inertial></link>
  <joint name="l2_flange" type="fixed"><parent link="l2"/><child link="flange"/><origin xyz="0 0 0.3"/><axis xyz="0 0 0"/></joint>
  <link name="tool0"/>
  <joint name="flange_tool0" type="fixed"><parent link="flange"/><child link="tool0"/><origin xyz="0 0 0.05" rpy="3.1416 0 0"/></joint>
  <link name="finger_left"><inertial><mass value="0.1"/><inertia ixx="1e-4" iyy="1e-4" izz="1e-4"/></inertial></link>
  <joint name="finger_left_joint" type="prismatic"><parent link="flange"/><child link="finger_left"/><axis xyz="0 1 0"/><limit lower="0" upper="0.04" effort="20" velocity="0.1"/></joint>
  <link name="finger_right"><inertial><mass value="0.1"/><inertia ixx="1e-4" iyy="1e-4" izz="1e-4"/></inertial></link>
  <joint name="finger_right_joint" type="prismatic"><parent link="flange"/><child link="finger_right"/><axis xyz="0 -1 0"/><limit lower="0" upper="0.04" effort="20" velocity="0.1"/><mimic joint="finger_left_joint"/></joint>
</robot>"#;

#[test]
fn urdfs_as_they_are_in_the_wild_load() {
    // the arm's chain to its tool frame: the fingers (one mimicking the other) are locked
    let options = UrdfOptions {
        tip: Some("tool0".into()),
        ..Default::default()
    };
    let m = Model::from_urdf_str(WILD, "wild.urdf", &options).unwrap();
    assert_eq!(m.dof(), 2);
    assert_eq!(m.frame(m.tip()).name, "tool0");
    for f in ["world", "base", "flange", "tool0", "finger_right"] {
        m.frame_id(f).unwrap();
    }
    // the massless links add nothing; the locked fingers' mass is merged into the last body
    assert!((m.total_mass() - 3.7).abs() < 1e-12, "{}", m.total_mass());
    // a mimic joint on the chain is refused with a reason
    let on_chain = UrdfOptions {
        tip: Some("finger_right".into()),
        ..Default::default()
    };
    let msg = Model::from_urdf_str(WILD, "wild.urdf", &on_chain)
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("wild.urdf:") && msg.contains("mimics 'finger_left_joint'"),
        "{msg}"
    );
}

/// A chain of 20 000 joints loads (line numbers are found by binary search, not by scanning
/// the text from its start for every element: 4 000 joints once took 1.1 s).
#[test]
fn a_long_chain_loads() {
    let mut text = String::from("<robot name=\"c\">\n");
    let n = 20_000;
    for i in 0..=n {
        text.push_str(&format!("<link name=\"l{i}\"><inertial><mass value=\"1\"/><inertia ixx=\"0.01\" iyy=\"0.01\" izz=\"0.01\"/></inertial></link>\n"));
    }
    for i in 0..n {
        text.push_str(&format!("<joint name=\"j{i}\" type=\"revolute\"><parent link=\"l{i}\"/><child link=\"l{}\"/><origin xyz=\"0 0 0.1\"/><axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"10\" velocity=\"1\"/></joint>\n", i + 1));
    }
    text.push_str("</robot>\n");
    let m = Model::from_urdf_str(&text, "chain.urdf", &UrdfOptions::default()).unwrap();
    assert_eq!(m.dof(), n);
    // an error deep in the file names its line
    let bad = text.replace(
        "<joint name=\"j19999\" type=\"revolute\">",
        "<joint name=\"j19999\" type=\"screw\">",
    );
    let msg = Model::from_urdf_str(&bad, "chain.urdf", &UrdfOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        msg.starts_with(&format!("chain.urdf:{}:", 2 * n + 2)),
        "{msg}"
    );
}

/// A URDF's `<visual>`s are kept for drawing, each in the frame of the body its link moves
/// with (through a fixed joint too); STL meshes beside the file are read (binary and ASCII),
/// a missing one says why; bad shapes are refused with their line. The dynamics do not change.
#[test]
fn visuals_are_kept_in_their_bodies_frames_and_meshes_are_read() {
    use eda::model::Shape;
    let dir = std::env::temp_dir().join(format!("eda-visuals-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("meshes")).unwrap();
    // one triangle in binary, two in ASCII
    let mut binary = vec![0u8; 80];
    binary.extend(1u32.to_le_bytes());
    for v in [
        0.0f32, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0,
    ] {
        binary.extend(v.to_le_bytes());
    }
    binary.extend([0u8; 2]);
    std::fs::write(dir.join("meshes/one.stl"), &binary).unwrap();
    std::fs::write(
        dir.join("two.STL"),
        "solid two\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nfacet normal 0 0 1\nouter loop\nvertex 1 0 0\nvertex 1 1 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid two\n",
    )
    .unwrap();
    let urdf = TREE
        .replace(
            r#"<link name="base"/>"#,
            r#"<link name="base"><visual><geometry><box size="0.2 0.2 0.1"/></geometry></visual></link>
  <link name="mount"><visual><origin xyz="0 0 0.05"/><geometry><sphere radius="0.03"/></geometry></visual></link>
  <joint name="fixed_mount" type="fixed"><parent link="l1"/><child link="mount"/><origin xyz="0 0.1 0.2" rpy="0 0 1.5707963267948966"/></joint>"#,
        )
        .replace(
            r#"<link name="l1">"#,
            r#"<link name="l1"><visual><origin xyz="0 0 0.2"/><geometry><cylinder radius="0.05" length="0.4"/></geometry></visual>
    <visual><geometry><mesh filename="package://tree_description/meshes/one.stl" scale="0.001 0.001 0.001"/></geometry></visual>"#,
        )
        .replace(
            r#"<link name="l2">"#,
            r#"<link name="l2"><visual><geometry><mesh filename="two.STL"/></geometry></visual>
    <visual><geometry><mesh filename="meshes/absent.stl"/></geometry></visual>"#,
        );
    let path = dir.join("tree.urdf");
    std::fs::write(&path, &urdf).unwrap();
    let model = Model::from_urdf_file(&path, &UrdfOptions::default()).unwrap();
    let v = model.visuals();
    assert_eq!(v.len(), 6, "{v:#?}");
    let find = |link: &str, k: usize| v.iter().filter(|x| x.link == link).nth(k).unwrap();
    assert_eq!(find("base", 0).body, None);
    assert!(matches!(find("base", 0).shape, Shape::Box { size } if size == [0.2, 0.2, 0.1]));
    let l1 = find("l1", 0);
    assert_eq!(l1.body, Some(0));
    assert!((l1.origin.translation - nalgebra::Vector3::new(0.0, 0.0, 0.2)).norm() < 1e-15);
    // the fixed link's sphere: its joint's placement, then its own origin, in l1's body
    let mount = find("mount", 0);
    assert_eq!(mount.body, Some(0));
    assert!(
        (mount.origin.translation - nalgebra::Vector3::new(0.0, 0.1, 0.25)).norm() < 1e-12,
        "{:?}",
        mount.origin.translation
    );
    match &find("l1", 1).shape {
        Shape::Mesh {
            triangles,
            missing,
            scale,
            ..
        } => {
            assert_eq!((triangles.len(), missing), (1, &None));
            assert_eq!(scale, &[0.001; 3]);
            assert_eq!(triangles[0], [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0]);
        }
        other => panic!("{other:?}"),
    }
    match (&find("l2", 0).shape, &find("l2", 1).shape) {
        (
            Shape::Mesh { triangles, .. },
            Shape::Mesh {
                triangles: none,
                missing: Some(why),
                ..
            },
        ) => {
            assert_eq!(triangles.len(), 2);
            assert!(
                none.is_empty() && why.contains("absent.stl not found"),
                "{why}"
            );
        }
        other => panic!("{other:?}"),
    }
    // the dynamics are the model's without its looks
    let plain = tree_model(None);
    let q = [0.3, -0.4, 0.05, 0.01, 0.02];
    let (mut a, mut b) = (eda::Data::new(&model), eda::Data::new(&plain));
    eda::dynamics::mass_matrix(&model, &mut a, &q);
    eda::dynamics::mass_matrix(&plain, &mut b, &q);
    assert_eq!(a.mass_matrix, b.mass_matrix);
    // bad shapes name their line
    expect_err(
        &TREE.replace(
            r#"<link name="l2">"#,
            "<link name=\"l2\"><visual><geometry><box size=\"0.1 0 0.1\"/></geometry></visual>",
        ),
        &["bad.urdf:", "link 'l2'", "<box> size 0 must be positive"],
    );
    expect_err(
        &TREE.replace(
            r#"<link name="l2">"#,
            "<link name=\"l2\"><visual><geometry><capsule radius=\"0.1\" length=\"1\"/></geometry></visual>",
        ),
        &["<capsule> is not a box, cylinder, sphere or mesh"],
    );
    let _ = std::fs::remove_dir_all(&dir);
}
