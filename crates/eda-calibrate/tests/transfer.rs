//! Calibration that transfers to a run it has not seen. The "true" arm has structure the
//! default groups lack: lighter rotors (×0.5), Stribeck friction on the four large joints, and
//! a redundant arm's elbow that drifts, since the task holds the flange's position only (a
//! 4-D null space under 1 N·m·s/rad of joint damping). Fitted on submovements, judged on a
//! circle (held out) by the tool's position error against the measured one.

use eda_calibrate::{fit, FitOptions, Measurement, Param, Weights};
use eda_sim::TaskSpec;
use eda_task::TaskOptions;

/// A position-only task on the flange: `terms` after the constant start.
fn task(name: &str, terms: &str) -> TaskSpec {
    let text = format!(
        r#"
name = "{name}"
control_period_s = 0.002
[robot]
home_q_rad = [0.0, 0.4, 0.0, -1.8, 0.0, -0.63, 0.0]
settle_s = 1.0
[environment.sim]
viscous_friction = 0.5
coulomb_friction = 0.5
[[phases]]
name = "move"
duration_s = 3.0
joint_damping = 1.0
[[phases.position]]
frame = "flange"
stiffness = 800.0
damping = 80.0
trajectory = [
  {{ type = "constant", position_m = [0.5735, 0.0, 0.5048] }},
  {terms}
]
"#
    );
    TaskSpec::from_toml(&text, &format!("{name}.toml")).unwrap()
}

fn train() -> TaskSpec {
    task(
        "train",
        r#"{ type = "submovement", amplitude_m = [0.0, 0.25, 0.0], start_s = 0.2, duration_s = 1.0 },
  { type = "submovement", amplitude_m = [0.0, -0.25, -0.1], start_s = 1.5, duration_s = 1.0 },"#,
    )
}

fn held_out() -> TaskSpec {
    task(
        "circle",
        r#"{ type = "oscillation", radius_m = 0.06, omega_rad_s = 4.0, plane = "yz" },"#,
    )
}

/// The true arm's log of `spec`.
fn measured(spec: TaskSpec) -> Measurement {
    measured_with(spec, |sim| {
        sim.joint_stribeck_friction = Some(vec![1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0]);
    })
}

/// The log of `spec` on an arm with rotors ×0.5, `more` and 1e-5 rad of noise.
fn measured_with(spec: TaskSpec, more: impl Fn(&mut eda_sim::SimSpec)) -> Measurement {
    let mut truth = spec.clone();
    let sim = &mut truth.environment.sim;
    sim.armature_scale = Some(vec![0.5; 7]);
    more(sim);
    sim.q_noise_rad = 1e-5;
    let run = eda_sim::prepare(truth)
        .and_then(|t| eda_sim::run_task(&t, &TaskOptions::default()))
        .unwrap();
    assert!(run.fault.is_none(), "{:?}", run.fault);
    Measurement::from_log(spec, &run.log).unwrap()
}

fn groups(names: &[&str]) -> Vec<Param> {
    names
        .iter()
        .flat_map(|g| Param::group(g, 7).unwrap())
        .collect()
}

#[test]
fn the_default_fit_does_not_make_a_held_out_run_worse_and_the_matching_groups_predict_it() {
    let (m, v) = (measured(train()), measured(held_out()));
    let (before, _) = v.tool_error(&[], &[]).unwrap();
    let held = |params: &[Param], options: &FitOptions| {
        let f = fit(std::slice::from_ref(&m), params, options).unwrap();
        let (after, _) = v.tool_error(params, &f.values).unwrap();
        (f, after)
    };
    // the default: the controlled frame's path, the documented priors
    let default = groups(&["armature", "viscous", "payload"]);
    let (f, after) = held(&default, &FitOptions::default());
    eprintln!(
        "default fit ({} of {} supported, {} iterations): held-out tool RMS {:.3} → {:.3} mm",
        f.supported(),
        f.params.len(),
        f.iterations,
        before * 1e3,
        after * 1e3
    );
    assert!(after <= before, "{after} vs {before}");
    // every joint compared, no prior: the fit the command made before
    let joints = FitOptions {
        weights: Weights {
            all_joints: true,
            ..Weights::default()
        },
        prior_width: None,
        ..FitOptions::default()
    };
    let (g, joint_after) = held(&default, &joints);
    eprintln!(
        "every joint, no prior ({} iterations): held-out tool RMS {:.3} → {:.3} mm",
        g.iterations,
        before * 1e3,
        joint_after * 1e3
    );
    // the groups the true arm has: one rotor scale, Stribeck friction
    let matching = groups(&["armature_all", "stribeck"]);
    let (h, matched) = held(&matching, &FitOptions::default());
    let truth: Vec<f64> = matching
        .iter()
        .map(|p| match p {
            Param::ArmatureAll => 0.5,
            Param::Stribeck(i) if *i < 4 => 1.0,
            _ => 0.0,
        })
        .collect();
    let (floor, _) = v.tool_error(&matching, &truth).unwrap();
    eprintln!(
        "matching groups ({} of {} supported): held-out tool RMS {:.4} mm, the true values' {:.4} mm; rotor scale {:.4}",
        h.supported(),
        h.params.len(),
        matched * 1e3,
        floor * 1e3,
        h.values[0]
    );
    assert!((matched / floor - 1.0).abs() < 0.05, "{matched} vs {floor}");
}

/// `--params auto` keeps, of the documented order, only groups that help every held-out log:
/// here no more than the true arm's two (one rotor scale, Stribeck friction), the rotors first.
#[test]
fn auto_keeps_no_more_groups_than_the_true_arm_has() {
    let ms = [measured(train()), measured(held_out())];
    let options = FitOptions {
        max_iterations: 10,
        ..FitOptions::default()
    };
    let start = std::time::Instant::now();
    let choice = eda_calibrate::choose_groups(&ms, 7, &options, 2).unwrap();
    let (kept, folds) = (choice.kept, choice.folds);
    eprintln!(
        "kept {kept:?} in {:.1} s; folds {folds:?}",
        start.elapsed().as_secs_f64()
    );
    for t in &choice.trials {
        eprintln!(
            "  {:?}: {:.4} mm, worse {}, kept {}",
            t.groups,
            t.mean_after * 1e3,
            t.worse,
            t.kept
        );
    }
    // every group of the order was tried
    assert!(choice.trials.len() >= eda_calibrate::AUTO_ORDER.len());
    // measured: armature, stribeck, lag and delay forward; lag dropped, the rotors tied, and
    // delay dropped on the way back
    let mut kept = kept;
    kept.sort_unstable();
    assert_eq!(kept, ["armature_all", "stribeck"]);
    assert!(!folds.iter().any(eda_calibrate::Fold::worse));
}

/// Another controller's log without virtual positions, on a clock that starts 150 ms after
/// phase 0's first tick: its path says so (it used to be fitted without complaint), and the
/// same log on the right clock passes.
#[test]
fn a_logs_offset_clock_is_found_from_its_path() {
    let spec = train();
    let mut truth = spec.clone();
    truth.environment.sim.armature_scale = Some(vec![0.5; 7]);
    let run = eda_sim::prepare(truth)
        .and_then(|t| eda_sim::run_task(&t, &TaskOptions::default()))
        .unwrap();
    let (t, q0) = (
        run.log.find(eda::log::Quantity::Time).unwrap(),
        run.log.find(eda::log::Quantity::JointPosition(0)).unwrap(),
    );
    let first = run.log.row(0)[t];
    let csv = |late_s: f64| {
        let mut text = String::from("t,q1,q2,q3,q4,q5,q6,q7\n");
        for k in (0..run.log.rows()).step_by(5) {
            let r = run.log.row(k);
            let at = r[t] - first - late_s;
            if at >= 0.0 {
                let q: Vec<String> = r[q0..q0 + 7].iter().map(f64::to_string).collect();
                text += &format!("{at},{}\n", q.join(","));
            }
        }
        Measurement::from_external_csv(spec.clone(), &text, "run.csv").unwrap()
    };
    let on_time = csv(0.0);
    on_time.check_clock().unwrap();
    // without virtual positions the arm's tracking error is the task's path against the log,
    // the same whatever plant is replayed: even one that faults part way (a 0.1 s torque
    // delay diverges), whose own virtual path stops at its fault
    let delayed = on_time.replay(&[Param::TorqueDelay], &[0.1]).unwrap();
    assert!(delayed.fault.is_some(), "the delayed arm should fault");
    let model = on_time.replay(&[], &[]).unwrap().tracking_rms();
    assert!(
        model.is_finite() && model == delayed.tracking_rms(),
        "{model} vs {}",
        delayed.tracking_rms()
    );
    let e = csv(0.15).check_clock().unwrap_err();
    // measured: 162 ms (the model's heavier rotors lag the true arm's path a little)
    let ms: f64 = e
        .split("task's ")
        .nth(1)
        .and_then(|r| r.split(" ms later").next())
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("{e}"));
    assert!(
        (140.0..=180.0).contains(&ms) && e.contains("clock is offset"),
        "{e}"
    );
}

/// The same study on an arm whose joints are elastic (5 000 N·m/rad between rotor and link,
/// ten substeps a period to resolve them): the default groups lack the springs and do not make
/// the held-out circle worse; the matching groups (one rotor scale, one compliance) predict it.
#[test]
fn with_elastic_joints_the_default_fit_does_not_hurt_and_the_matching_groups_predict() {
    let elastic = |mut spec: TaskSpec| {
        spec.environment.sim.substeps = 10;
        spec
    };
    let springs = |sim: &mut eda_sim::SimSpec| {
        sim.joint_elasticity_nm_per_rad = Some(vec![5000.0; 7]);
    };
    let m = measured_with(elastic(train()), springs);
    let v = measured_with(elastic(held_out()), springs);
    let (before, _) = v.tool_error(&[], &[]).unwrap();
    let held = |params: &[Param]| {
        let f = fit(std::slice::from_ref(&m), params, &FitOptions::default()).unwrap();
        let (after, _) = v.tool_error(params, &f.values).unwrap();
        (f, after)
    };
    let (f, after) = held(&groups(&["armature", "viscous", "payload"]));
    eprintln!(
        "elastic arm, default fit ({} of {} supported): held-out tool RMS {:.3} → {:.3} mm",
        f.supported(),
        f.params.len(),
        before * 1e3,
        after * 1e3
    );
    assert!(after <= before, "{after} vs {before}");
    let matching = groups(&["armature_all", "elasticity_all"]);
    let (h, matched) = held(&matching);
    let (floor, _) = v.tool_error(&matching, &[0.5, 1.0 / 5000.0]).unwrap();
    eprintln!(
        "elastic arm, matching groups: held-out tool RMS {:.4} mm, the true values' {:.4} mm; rotor scale {:.4}, {:.0} N·m/rad",
        matched * 1e3,
        floor * 1e3,
        h.values[0],
        1.0 / h.values[1]
    );
    assert!((matched / floor - 1.0).abs() < 0.05, "{matched} vs {floor}");
}
