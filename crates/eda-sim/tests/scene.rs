//! The simulated world's section of a task file: the calibration file's format and merge.

#[test]
fn a_calibration_file_written_from_a_sim_section_merges_back_into_it() {
    use eda_sim::calibration::Calibrated;
    use eda_sim::scene::{Payload, SimSpec};
    let fitted = SimSpec {
        armature_scale: Some(vec![0.5, 0.75, 1.0, 1.25, 1.5, 1.75, 2.0]),
        joint_viscous_friction: Some(vec![0.1; 7]),
        joint_stribeck_friction: Some(vec![0.3; 7]),
        stribeck_velocity_rad_s: 0.02,
        torque_lag_s: 0.003,
        payload: Some(Payload {
            mass_kg: 1.5,
            com_m: [0.0, 0.01, 0.05],
        }),
        ..SimSpec::default()
    };
    let text = Calibrated::of(&fitted).to_toml(None);
    assert!(text.starts_with("[environment.sim]"), "{text}");
    let mut sim = SimSpec::default();
    Calibrated::parse(&text, "cal.toml")
        .unwrap()
        .apply(&mut sim);
    assert_eq!(sim, fitted);
    // a key the file may not set is refused with its line
    let bad = format!("{text}substeps = 4\n");
    let e = Calibrated::parse(&bad, "cal.toml").unwrap_err().to_string();
    assert!(e.starts_with("cal.toml:") && e.contains("substeps"), "{e}");
}

/// A calibration file's own errors name it and its key: a value outside the key's physical
/// range, a fit that did not converge (unless accepted), a per-joint list of the wrong length
/// found when the model is built.
#[test]
fn a_calibration_files_errors_name_the_file_and_its_key() {
    use eda_sim::calibration::Calibrated;
    let dir = std::env::temp_dir().join(format!("eda-sim-cal-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let e = Calibrated::parse(
        "[environment.sim]\narmature_scale = [1, 1, 1, 20, 1, 1, 1]\n",
        "cal.toml",
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.starts_with(
            "cal.toml: environment.sim.armature_scale[3]: 20 is outside its range, 0 to 10"
        ),
        "{e}"
    );
    let unconverged = "[fit]\nended = \"iteration_limit\"\niterations = 30\n[environment.sim]\ntorque_lag_s = 0.002\n";
    let e = Calibrated::parse(unconverged, "cal.toml")
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("cal.toml: fit.ended:") && e.contains("did not converge"),
        "{e}"
    );
    let accepted = unconverged.replace("iterations = 30", "iterations = 30\naccept = true");
    Calibrated::parse(&accepted, "cal.toml").unwrap();
    // six entries for a seven-joint arm: found when the model is built, blamed on the file
    let cal = dir.join("six.toml");
    std::fs::write(
        &cal,
        "[environment.sim]\narmature_scale = [1, 1, 1, 1, 1, 1]\n",
    )
    .unwrap();
    let task = dir.join("t.toml");
    std::fs::write(
        &task,
        "name = \"t\"\n[robot]\ninitial_q_rad = [0.0, 0.5, 0.0, -1.5, 0.0, 1.0, 0.0]\ncalibration = \"six.toml\"\n[[phases]]\nname = \"rest\"\nduration_s = 1.0\njoint_damping = 1.0\n",
    )
    .unwrap();
    let spec = eda_sim::TaskSpec::from_file(&task).unwrap();
    let e = eda_sim::prepare(spec).unwrap_err().to_string();
    assert!(
        e.starts_with(&format!(
            "{}: environment.sim.armature_scale:",
            cal.display()
        )),
        "{e}"
    );
    assert!(e.contains("t.toml"), "{e}");
}

/// The scene is parsed in the task's one strict pass: an unknown key in it is named with its
/// line, and the key meant where it stands.
#[test]
fn an_unknown_key_of_the_scene_is_named_with_its_line() {
    // the simulator's section takes no period or table of its own
    let text = "name = \"t\"\n[robot]\n[environment.sim]\nperiod_s = 0.003\n[[phases]]\nname = \"p\"\nduration_s = 1.0\n";
    let err = eda_sim::TaskSpec::from_toml(text, "t.toml")
        .unwrap_err()
        .to_string();
    assert!(
        err.starts_with("t.toml:4:") && err.contains("unknown field `period_s`"),
        "{err}"
    );
    let text = "name = \"t\"\n[robot]\n[environment.table]\nheigth_m = 0.1\n[[phases]]\nname = \"p\"\nduration_s = 1.0\n";
    let err = eda_sim::TaskSpec::from_toml(text, "t.toml")
        .unwrap_err()
        .to_string();
    assert!(
        err.starts_with("t.toml:4:") && err.contains("did you mean `height_m`"),
        "{err}"
    );
}

/// A calibration file's `[fit]` table names how its fit ended in one of three words; another
/// is refused with its line.
#[test]
fn a_fit_that_ended_in_an_unknown_way_is_refused_with_its_line() {
    use eda_sim::calibration::Calibrated;
    let text = "[fit]\nended = \"done\"\niterations = 3\n[environment.sim]\ntorque_lag_s = 0.002\n";
    let e = Calibrated::parse(text, "cal.toml").unwrap_err().to_string();
    assert!(
        e.starts_with("cal.toml:2:") && e.contains("converged") && e.contains("iteration_limit"),
        "{e}"
    );
}
