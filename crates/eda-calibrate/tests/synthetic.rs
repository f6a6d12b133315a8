//! Synthetic ground truth: logs of a simulated arm whose rotors are lighter (×0.6), whose
//! joints 1–4 have 2 N·m·s/rad of viscous friction and which carries an unmodelled 1.2 kg,
//! recorded every 15 ms of a 3 ms loop with measurement noise; fitted from the model's values.

use eda_calibrate::{fit, FitOptions, Measurement, Param};
use eda_sim::TaskSpec;
use eda_task::TaskOptions;

/// A joint-space task that moves joints 1–4 (and 5–7 a little) out and back.
fn task(period_s: f64) -> TaskSpec {
    let text = format!(
        r#"
name = "excite"
control_period_s = {period_s}
[robot]
initial_q_rad = [0.0, 0.6, 0.0, -1.4, 0.0, 0.9, 0.0]
[[phases]]
name = "move"
duration_s = 4.0
[[phases.joint_impedance]]
stiffness = 80.0
damping = 6.0
moves = [
  {{ start_s = 0.2, duration_s = 1.2, amplitude_rad = [0.5, 0.3, -0.5, 0.5, 0.4, -0.4, 0.5] }},
  {{ start_s = 1.6, duration_s = 1.2, amplitude_rad = [-0.5, -0.3, 0.5, -0.5, -0.4, 0.4, -0.5] }},
  {{ start_s = 3.0, duration_s = 0.9, amplitude_rad = [0.3, -0.2, 0.3, 0.3, 0.2, 0.2, -0.3] }},
]
"#
    );
    TaskSpec::from_toml(&text, "excite.toml").unwrap()
}

/// The log of a run of `truth` (it must not fault), as a measurement of `model`.
fn logged(truth: &TaskSpec, model: TaskSpec) -> Measurement {
    let run = eda_sim::prepare(truth.clone())
        .and_then(|t| eda_sim::run_task(&t, &TaskOptions::default()))
        .unwrap();
    assert!(run.fault.is_none(), "{:?}", run.fault);
    Measurement::from_log(model, &run.log).unwrap()
}

#[test]
fn the_excited_parameters_are_recovered_within_10_percent() {
    let n = 7;
    let mut truth = task(0.003);
    let sim = &mut truth.environment.sim;
    sim.armature_scale = Some(vec![0.6; n]);
    sim.joint_viscous_friction = Some(vec![2.0, 2.0, 2.0, 2.0, 0.0, 0.0, 0.0]);
    sim.payload = Some(eda_sim::scene::Payload {
        mass_kg: 1.2,
        com_m: [0.0; 3],
    });
    sim.q_noise_rad = 1e-5;
    let run = eda_sim::prepare(truth.clone())
        .and_then(|t| eda_sim::run_task(&t, &TaskOptions::default()))
        .unwrap();
    assert!(run.fault.is_none(), "{:?}", run.fault);
    // the log every 15 ms (every fifth row)
    let mut log = run.log.clone();
    let w = log.layout.names().len();
    log.data = log.data.chunks(w).step_by(5).flatten().copied().collect();
    let m = Measurement::from_log(task(0.003), &log).unwrap();
    let mut params: Vec<Param> = Param::group("armature", n).unwrap();
    params.extend(Param::group("viscous", n).unwrap());
    params.extend(Param::group("payload", n).unwrap());
    let start = std::time::Instant::now();
    let f = fit(
        &[m],
        &params,
        &FitOptions {
            max_iterations: 20,
            ..FitOptions::default()
        },
    )
    .unwrap();
    eprintln!(
        "fit in {:.2} s, {} iterations; RMS {:.2e} → {:.2e} rad",
        start.elapsed().as_secs_f64(),
        f.iterations,
        f.rms_before[0],
        f.rms_after[0]
    );
    let want = |p: &Param| match p {
        Param::Armature(_) => 0.6,
        Param::Viscous(i) if *i < 4 => 2.0,
        Param::Viscous(_) => 0.0,
        Param::PayloadMass => 1.2,
        _ => 0.0,
    };
    for (k, p) in params.iter().enumerate() {
        eprintln!(
            "{:28} {:8.4} ± {:.1e} (truth {}){}",
            p.name(),
            f.values[k],
            f.std[k],
            want(p),
            if f.excited[k] { "" } else { "  not excited" }
        );
    }
    let mut checked = 0;
    for (k, p) in params.iter().enumerate() {
        let truth = want(p);
        if f.excited[k] && truth != 0.0 {
            assert!(
                (f.values[k] / truth - 1.0).abs() < 0.10,
                "{}: {} vs {truth}",
                p.name(),
                f.values[k]
            );
            checked += 1;
        }
    }
    // the large joints' rotors, their friction and the payload are among the excited ones
    for p in [
        Param::Armature(0),
        Param::Armature(1),
        Param::Armature(3),
        Param::Viscous(0),
        Param::Viscous(1),
        Param::PayloadMass,
    ] {
        let k = params.iter().position(|q| *q == p).unwrap();
        assert!(f.excited[k], "{} not excited", p.name());
    }
    assert!(checked >= 6, "{checked}");
    assert!(f.rms_after[0] < 0.1 * f.rms_before[0]);
    // a held-out run (other moves): the fitted simulator predicts it to the noise, the model's
    // values do not
    let mut other = task(0.003);
    other.phases[0].joint_impedance[0].moves.truncate(1);
    other.phases[0].joint_impedance[0].moves[0].amplitude_rad =
        Some(vec![-0.4, 0.2, 0.4, -0.3, 0.3, 0.3, -0.4]);
    let mut other_truth = other.clone();
    other_truth.environment.sim = truth.environment.sim.clone();
    let held_out = eda_sim::prepare(other_truth.clone())
        .and_then(|t| eda_sim::run_task(&t, &TaskOptions::default()))
        .unwrap();
    let v = Measurement::from_log(other, &held_out.log).unwrap();
    let rms = |r: Vec<f64>| (r.iter().map(|x| x * x).sum::<f64>() / r.len() as f64).sqrt();
    let (before, after) = (
        rms(v.residuals(&[], &[])),
        rms(v.residuals(&params, &f.values)),
    );
    eprintln!(
        "held out: RMS joint error with the model's values {before:.2e}, fitted {after:.2e} rad"
    );
    assert!(after < 3e-5 && after < 0.01 * before, "{after} vs {before}");
    let (tool_before, _) = v.tool_error(&[], &[]).unwrap();
    let (tool_after, tool_max) = v.tool_error(&params, &f.values).unwrap();
    // the issue's measure (within 5 %): the fitted arm's held-out tool error against the true
    // arm's (the noise's share); measured 9.80e-6 against 9.78e-6 m
    let truth_values: Vec<f64> = params.iter().map(want).collect();
    let (tool_truth, _) = v.tool_error(&params, &truth_values).unwrap();
    eprintln!("held out: tool RMS error {tool_before:.2e} m with the model's values, {tool_after:.2e} m fitted (max {tool_max:.2e}), {tool_truth:.2e} m with the true values");
    assert!(tool_after < 1e-4 && tool_after < 0.01 * tool_before);
    assert!(
        (tool_after / tool_truth - 1.0).abs() < 0.01,
        "{tool_after} vs {tool_truth}"
    );
}

#[test]
fn a_torque_loop_lag_is_recovered_within_10_percent() {
    let mut truth = task(0.003);
    truth.environment.sim.torque_lag_s = 0.008;
    let m = logged(&truth, task(0.003));
    let params = Param::group("lag", 7).unwrap();
    // told once per iteration, the cost never growing
    let told = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
    let seen = told.clone();
    let f = fit(
        &[m],
        &params,
        &FitOptions {
            max_iterations: 30,
            progress: Some(eda_calibrate::OnProgress(std::sync::Arc::new(move |p| {
                seen.lock().unwrap().push((p.iteration, p.cost));
            }))),
            ..FitOptions::default()
        },
    )
    .unwrap();
    let told = told.lock().unwrap();
    assert_eq!(told.len(), f.iterations);
    assert!(told.iter().enumerate().all(|(k, (i, _))| *i == k + 1));
    assert!(told.windows(2).all(|w| w[1].1 <= w[0].1), "{told:?}");
    eprintln!(
        "torque lag {:.5} ± {:.1e} s (truth 0.008); RMS {:.2e} → {:.2e} rad",
        f.values[0], f.std[0], f.rms_before[0], f.rms_after[0]
    );
    assert!(f.excited[0]);
    assert!((f.values[0] / 0.008 - 1.0).abs() < 0.10, "{}", f.values[0]);
}

/// The payload's centre of mass: 1.5 kg 12 cm beyond the flange (and a little off its axis)
/// comes back with its mass from the excitation task, which turns the wrist (1e-5 rad of
/// measurement noise).
#[test]
fn a_payloads_mass_and_centre_of_mass_are_recovered() {
    let n = 7;
    let mut truth = task(0.003);
    truth.environment.sim.payload = Some(eda_sim::scene::Payload {
        mass_kg: 1.5,
        com_m: [0.03, -0.02, 0.12],
    });
    truth.environment.sim.q_noise_rad = 1e-5;
    let m = logged(&truth, task(0.003));
    let mut params = Param::group("payload", n).unwrap();
    params.extend(Param::group("payload_com", n).unwrap());
    let f = fit(
        &[m],
        &params,
        &FitOptions {
            max_iterations: 30,
            ..FitOptions::default()
        },
    )
    .unwrap();
    let want = [1.5, 0.03, -0.02, 0.12];
    for (k, p) in params.iter().enumerate() {
        eprintln!(
            "{:18} {:9.5} ± {:.1e} (truth {})",
            p.name(),
            f.values[k],
            f.std[k],
            want[k]
        );
    }
    // measured: within 1e-5 kg and 1e-5 m (standard uncertainties 1.4e-6 to 4.5e-6)
    assert!((f.values[0] - 1.5).abs() < 3e-5, "{}", f.values[0]);
    for k in 1..4 {
        assert!((f.values[k] - want[k]).abs() < 3e-5, "{}", f.values[k]);
        assert!(f.excited[k]);
    }
}

/// Stribeck friction on the four large joints, fitted with the Coulomb level: both come back
/// from the excitation task (its moves start and stop, so the joints pass through rest; 1e-5
/// rad of measurement noise).
#[test]
fn stribeck_and_coulomb_friction_are_recovered() {
    let n = 7;
    let mut truth = task(0.003);
    truth.environment.sim.joint_coulomb_friction = Some(vec![0.8, 0.8, 0.8, 0.8, 0.3, 0.3, 0.3]);
    truth.environment.sim.joint_stribeck_friction = Some(vec![1.5, 1.5, 1.5, 1.5, 0.0, 0.0, 0.0]);
    truth.environment.sim.q_noise_rad = 1e-5;
    let m = logged(&truth, task(0.003));
    let mut params = Param::group("coulomb", n).unwrap();
    params.extend(Param::group("stribeck", n).unwrap());
    let f = fit(
        &[m],
        &params,
        &FitOptions {
            max_iterations: 30,
            ..FitOptions::default()
        },
    )
    .unwrap();
    for (k, p) in params.iter().enumerate() {
        eprintln!(
            "{:28} {:9.5} ± {:.1e}{}",
            p.name(),
            f.values[k],
            f.std[k],
            if f.excited[k] { "" } else { "  not excited" }
        );
    }
    // measured: Coulomb within 3e-5 N·m (uncertainties ~2e-5), Stribeck within 9.2e-4 N·m
    // (uncertainties ~1.8e-4)
    for i in 0..4 {
        assert!(
            (f.values[i] - 0.8).abs() < 1e-4,
            "coulomb {i}: {}",
            f.values[i]
        );
        assert!(
            (f.values[n + i] - 1.5).abs() < 1.5e-3,
            "stribeck {i}: {}",
            f.values[n + i]
        );
    }
}

/// A constant offset of the torque loop on four joints (a sensor's zero, say) comes back from
/// the excitation task (1e-5 rad of measurement noise).
#[test]
fn a_torque_offset_is_recovered() {
    let n = 7;
    let offset = [0.5, -0.3, 0.2, 0.4, 0.0, 0.0, 0.1];
    let mut truth = task(0.003);
    truth.environment.sim.joint_torque_offset = Some(offset.to_vec());
    truth.environment.sim.q_noise_rad = 1e-5;
    let m = logged(&truth, task(0.003));
    let params = Param::group("offset", n).unwrap();
    let f = fit(&[m], &params, &FitOptions::default()).unwrap();
    for (k, p) in params.iter().enumerate() {
        eprintln!(
            "{:24} {:9.5} ± {:.1e} (truth {})",
            p.name(),
            f.values[k],
            f.std[k],
            offset[k]
        );
        // measured: within 3e-5 N·m (uncertainties 2.2e-5)
        assert!((f.values[k] - offset[k]).abs() < 1e-4, "{}", f.values[k]);
        assert!(f.excited[k], "{}", p.name());
    }
}

/// Joint elasticity between rotor and link (5 000 N·m/rad on every joint, its damping
/// unmodelled) comes back as one compliance from the excitation task, from a rigid model's
/// prior (1e-5 rad of measurement noise; 16 substeps resolve the springs: the wrist's link is
/// light).
#[test]
fn a_joints_elasticity_is_recovered() {
    let n = 7;
    let with_substeps = || {
        let mut t = task(0.003);
        t.environment.sim.substeps = 16;
        t
    };
    let mut truth = with_substeps();
    truth.environment.sim.joint_elasticity_nm_per_rad = Some(vec![5000.0; n]);
    truth.environment.sim.q_noise_rad = 1e-5;
    let m = logged(&truth, with_substeps());
    let params = Param::group("elasticity_all", n).unwrap();
    let f = fit(&[m], &params, &FitOptions::default()).unwrap();
    let stiffness = 1.0 / f.values[0];
    eprintln!(
        "compliance {:.4e} ± {:.1e} rad/(N·m): {stiffness:.0} N·m/rad (truth 5000); RMS {:.2e} → {:.2e} rad",
        f.values[0], f.std[0], f.rms_before[0], f.rms_after[0]
    );
    assert!(f.excited[0]);
    // measured: 5000 to five digits (uncertainty 5e-5 of the compliance)
    assert!((stiffness / 5000.0 - 1.0).abs() < 5e-4, "{stiffness}");
}

/// Position-dependent friction (the Coulomb level's cosine and sine terms in the joint's
/// angle) comes back from the excitation task on the joints it moves, the Coulomb level known
/// (1e-5 rad of measurement noise). Joint 7, which this version of the task leaves at rest
/// at q = 0, shows what a task cannot tell: there the cosine term is the Coulomb level at
/// rest (it is supported, 0.18 ± 0.02 against 0.2 measured), and the sine term has no effect
/// at all: it is flagged, not supported, and stays at its prior.
#[test]
fn position_dependent_friction_is_recovered_where_the_task_moves_the_joint() {
    let n = 7;
    let with_coulomb = || {
        let mut t = task(0.003);
        t.environment.sim.joint_coulomb_friction = Some(vec![1.0, 1.0, 1.0, 1.0, 0.3, 0.3, 0.3]);
        // joint 7 left at rest
        for m in &mut t.phases[0].joint_impedance[0].moves {
            if let Some(a) = m.amplitude_rad.as_mut() {
                a[6] = 0.0;
            }
        }
        t
    };
    let cos = [0.4, -0.3, 0.0, 0.5, 0.0, 0.0, 0.2];
    let sin = [0.0, 0.5, -0.4, 0.3, 0.0, 0.0, 0.1];
    let mut truth = with_coulomb();
    truth.environment.sim.joint_coulomb_friction_cos = Some(cos.to_vec());
    truth.environment.sim.joint_coulomb_friction_sin = Some(sin.to_vec());
    truth.environment.sim.q_noise_rad = 1e-5;
    let m = logged(&truth, with_coulomb());
    let params = Param::group("coulomb_position", n).unwrap();
    let f = fit(&[m], &params, &FitOptions::default()).unwrap();
    let truth_of = |k: usize| if k < n { cos[k] } else { sin[k - n] };
    for (k, p) in params.iter().enumerate() {
        eprintln!(
            "{:32} {:9.5} ± {:.1e} (truth {:5.2}){}",
            p.name(),
            f.values[k],
            f.std[k],
            truth_of(k),
            if f.excited[k] { "" } else { "  not supported" }
        );
    }
    for k in [0, 1, 2, 3, n, n + 1, n + 2, n + 3] {
        assert!(f.excited[k], "{}", params[k].name());
        assert!(
            (f.values[k] - truth_of(k)).abs() < 1e-3,
            "{}: {}",
            params[k].name(),
            f.values[k]
        );
    }
    let sine = n + 6;
    assert!(!f.excited[sine], "{} supported", params[sine].name());
    assert!(f.values[sine].abs() < 0.01, "{}", f.values[sine]);
}
