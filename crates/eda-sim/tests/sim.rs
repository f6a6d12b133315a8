//! The simulator's behaviour: determinism, armature and the 3 ms period, passivity, contact,
//! faults and allocations.

use eda::control::{Controller, DampingMode, Guarded, Limits, OrientationReference};
use eda::kinematics::{forward_kinematics, frame_pose};
use eda::log::{Axis, Quantity, Spatial};
use eda::primitives::VirtualTrajectory;
use eda::robot::{Fault, Robot, RobotState};
use eda::run::{run, Log, RunOptions, VelocitySource};
use eda::spatial::so3;
use eda::{Data, Model};
use eda_sim::{SimConfig, SimRobot, SimSpec, Table, Tool};
use nalgebra::{DMatrix, Matrix3, Vector3};

use crate::common::{pen_rig, run as run_file, task_path};

const HOME: [f64; 7] = [0.0, 0.7, 0.0, -1.5, 0.0, 0.94, 0.0];

/// The paper's controller holding the flange (or `frame`) at its pose at `q`.
fn holding(model: &Model, q: &[f64], frame: &str, kp: f64) -> Controller {
    let mut data = Data::new(model);
    forward_kinematics(model, &mut data, q);
    let f = model.frame_id(frame).unwrap();
    let x = frame_pose(model, &data, f);
    let mut c = Controller::new(model.clone());
    c.add_joint_damping(DMatrix::identity(7, 7)).unwrap();
    c.add_position(
        f,
        Matrix3::identity() * kp,
        Matrix3::identity() * (kp / 10.0),
        DampingMode::VelocityError,
        VirtualTrajectory::starting_at(x.translation),
    )
    .unwrap();
    c.add_orientation(
        f,
        Matrix3::identity() * 50.0,
        Matrix3::identity() * 5.0,
        DampingMode::Absolute,
        OrientationReference::Constant(x.rotation),
    )
    .unwrap();
    c
}

#[test]
fn same_input_gives_a_bit_identical_log() {
    let a = run_file("task2_rhythmic.toml", 0.3);
    let b = run_file("task2_rhythmic.toml", 0.3);
    assert_eq!(a.log.layout, b.log.layout);
    assert!(a
        .log
        .data
        .iter()
        .zip(&b.log.data)
        .all(|(x, y)| x.to_bits() == y.to_bits()));
    assert_eq!(a.log.data.len(), b.log.data.len());
}

/// Largest joint-7 speed when holding the pose at a 3 ms control period, from a small kick.
fn joint7_speed_at_3ms(armature: bool) -> f64 {
    let mut model = Model::iiwa14();
    if !armature {
        model.set_armature(&[0.0; 7]).unwrap();
    }
    let mut c = holding(&model, &HOME, "flange", 800.0);
    let config = SimConfig {
        period_s: 0.003,
        spec: SimSpec {
            substeps: 12,
            torque_limits: false,
            ..Default::default()
        },
        ..Default::default()
    };
    let mut sim = SimRobot::new(model, &HOME, config).unwrap();
    sim.set_state(&HOME, &[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.05]);
    let mut log = Log::for_run(&c, &sim);
    let out = run(
        &mut sim,
        &mut c,
        &RunOptions {
            duration_s: 2.0,
            phase: 0,
            velocity: VelocitySource::FiniteDifference { alpha: 1.0 },
            progress: None,
            stop: None,
            stream: None,
            continue_from: None,
        },
        &mut log,
    )
    .unwrap();
    let qd7 = log.values(Quantity::JointVelocity(6));
    if out.fault.is_some() {
        return f64::INFINITY;
    }
    qd7.iter().fold(0.0f64, |a, b| a.max(b.abs()))
}

#[test]
fn paper_gains_at_3_ms_are_stable_with_armature_and_not_without() {
    // Joint 7's link inertia is about 0.001 kg·m². With B_q = 1 and B_r = 5 N·m·s/rad sampled
    // every 3 ms, B·Δt/I ≫ 2 and the loop diverges; the rotor's reflected inertia (1.16 kg·m²)
    // brings it to 0.015 and it is stable.
    let with = joint7_speed_at_3ms(true);
    let without = joint7_speed_at_3ms(false);
    eprintln!("max |q̇7| over 2 s: with armature {with:.4} rad/s, without {without:.3e} rad/s");
    assert!(with < 0.1, "stable with armature: {with}");
    assert!(without > 100.0, "diverges without armature: {without}");
}

#[test]
fn constant_reference_without_contact_is_passive() {
    // Kinetic energy of the arm plus the springs' potential never increases (no gravity: the
    // built-in compensation cancels it; no friction).
    let model = Model::iiwa14();
    let mut c = holding(&model, &HOME, "flange", 800.0);
    let config = SimConfig {
        period_s: 0.001,
        spec: SimSpec {
            substeps: 4,
            ..Default::default()
        },
        ..Default::default()
    };
    let mut sim = SimRobot::new(model.clone(), &HOME, config).unwrap();
    let kick = [0.3, -0.2, 0.4, 0.3, -0.5, 0.6, 0.8];
    sim.set_state(&HOME, &kick);
    let mut data = Data::new(&model);
    forward_kinematics(&model, &mut data, &HOME);
    let x0 = frame_pose(&model, &data, model.frame_id("flange").unwrap());
    let mut energy = |sim: &mut SimRobot| {
        let q = sim.q().to_vec();
        forward_kinematics(&model, &mut data, &q);
        let x = frame_pose(&model, &data, model.frame_id("flange").unwrap());
        let dp = x.translation - x0.translation;
        let th = so3::log(&(x.rotation.inverse() * x0.rotation)).norm();
        sim.kinetic_energy() + 0.5 * 800.0 * dp.norm_squared() + 0.5 * 50.0 * th * th
    };
    let e0 = energy(&mut sim);
    let mut state = RobotState::new(7);
    let mut prev = e0;
    let mut est = eda::control::VelocityEstimator::new(7, 0.001, 1.0).unwrap();
    for k in 0..3000 {
        sim.read(&mut state).unwrap();
        let qd = if k == 0 {
            kick.to_vec()
        } else {
            est.update(&state.q).to_vec()
        };
        if k == 0 {
            est.update(&state.q);
        }
        let tau = c.step(k as f64 * 0.001, &state.q, &qd).to_vec();
        sim.command(&tau).unwrap();
        let e = energy(&mut sim);
        assert!(
            e <= prev + 1e-4 * e0,
            "energy rose at tick {k}: {prev} → {e} J"
        );
        prev = e.min(prev);
    }
    assert!(prev < 0.5 * e0, "the dampers dissipate: {e0} → {prev} J");
}

#[test]
fn pen_pressed_on_the_table_feels_kz_times_eps() {
    let eps = 0.02;
    let (model, pen, x, mut c) = pen_rig(&HOME, |x| {
        VirtualTrajectory::starting_at(x.translation - Vector3::z() * eps)
    });
    let table = Table {
        height_m: x.translation.z,
        ..Default::default()
    };
    let mut sim = SimRobot::new(
        model,
        &HOME,
        SimConfig {
            table: Some(table),
            ..Default::default()
        },
    )
    .unwrap();
    sim.set_tool(pen, Tool::Pen);
    let mut log = Log::for_run(&c, &sim);
    run(
        &mut sim,
        &mut c,
        &RunOptions {
            duration_s: 3.0,
            phase: 0,
            velocity: VelocitySource::FiniteDifference { alpha: 1.0 },
            progress: None,
            stop: None,
            stream: None,
            continue_from: None,
        },
        &mut log,
    )
    .unwrap();
    let f = sim.contact_force();
    // K_p,z ε less the table's own spring share: 400·(ε − δ) with δ = F/k_table
    let expect = 400.0 * eps / (1.0 + 400.0 / table.stiffness_n_per_m);
    assert!(
        (f.z - expect).abs() < 0.05 * expect,
        "normal force {} vs {expect}",
        f.z
    );
    assert!(f.x.abs() < 0.5 && f.y.abs() < 0.5);
}

/// A robot whose measured q turns NaN at 3 s.
struct NanAt3s(SimRobot);

impl Robot for NanAt3s {
    fn dof(&self) -> usize {
        7
    }
    fn period_s(&self) -> f64 {
        self.0.period_s()
    }
    fn read(&mut self, state: &mut RobotState) -> Result<(), Fault> {
        self.0.read(state)?;
        if state.time_s >= 3.0 - 1e-9 {
            state.q[3] = f64::NAN;
        }
        Ok(())
    }
    fn command(&mut self, tau: &[f64]) -> Result<(), Fault> {
        self.0.command(tau)
    }
}

#[test]
fn a_nan_state_stops_the_run_with_the_log_complete_up_to_it() {
    let model = Model::iiwa14();
    let mut c = holding(&model, &HOME, "flange", 800.0);
    let sim = SimRobot::new(model.clone(), &HOME, SimConfig::default()).unwrap();
    let mut robot = Guarded::new(NanAt3s(sim), Limits::from_model(&model)).unwrap();
    let mut log = Log::for_run(&c, &robot);
    let out = run(
        &mut robot,
        &mut c,
        &RunOptions {
            duration_s: 5.0,
            phase: 0,
            velocity: VelocitySource::FiniteDifference { alpha: 1.0 },
            progress: None,
            stop: None,
            stream: None,
            continue_from: None,
        },
        &mut log,
    )
    .unwrap();
    assert_eq!(out.fault, Some(Fault::NonFinite { joint: 3 }));
    assert_eq!(
        log.rows(),
        3000,
        "every tick before the fault is in the log"
    );
    assert!((log.row(log.rows() - 1)[0] - 2.999).abs() < 1e-9);
    assert!(log.data.iter().all(|x| x.is_finite()));
    // a NaN command is refused: zero torque goes out
    let sim = SimRobot::new(model.clone(), &HOME, SimConfig::default()).unwrap();
    let mut g = Guarded::new(sim, Limits::from_model(&model)).unwrap();
    assert_eq!(
        g.command(&[0.0, 0.0, f64::NAN, 0.0, 0.0, 0.0, 0.0]),
        Err(Fault::NonFinite { joint: 2 })
    );
    assert_eq!(g.last_sent(), &[0.0; 7]);
    assert!(
        g.fault().is_some() && g.command(&[0.0; 7]).is_err(),
        "a fault latches"
    );
}

#[test]
fn torque_limits_saturate_or_fault_and_the_rate_is_limited() {
    let model = Model::iiwa14();
    let sim = SimRobot::new(model.clone(), &HOME, SimConfig::default()).unwrap();
    let mut limits = Limits::from_model(&model);
    limits.torque_rate = Some(1000.0); // N·m/s → 1 N·m per 1 ms tick
    let mut g = Guarded::new(sim, limits.clone()).unwrap();
    g.command(&[500.0, -500.0, 0.0, 0.0, 0.0, 0.0, 0.0])
        .unwrap();
    assert_eq!(
        &g.last_sent()[..2],
        &[1.0, -1.0],
        "rate-limited against the last torque sent"
    );
    for _ in 0..400 {
        g.command(&[500.0, -500.0, 0.0, 0.0, 0.0, 0.0, 0.0])
            .unwrap();
    }
    assert_eq!(
        &g.last_sent()[..2],
        &[320.0, -320.0],
        "saturated at the effort limit"
    );
    assert!(g.saturations() > 0);
    limits.fault_on_effort = true;
    limits.torque_rate = None;
    let sim = SimRobot::new(model.clone(), &HOME, SimConfig::default()).unwrap();
    let mut g = Guarded::new(sim, limits).unwrap();
    assert_eq!(
        g.command(&[0.0, 0.0, 0.0, 0.0, 0.0, 50.0, 0.0]),
        Err(Fault::TorqueLimit {
            joint: 5,
            tau: 50.0
        })
    );
    assert_eq!(g.last_sent(), &[0.0; 7]);
}

#[test]
fn impossible_gains_are_refused_when_built() {
    let model = Model::iiwa14();
    let mut c = Controller::new(model.clone());
    let f = model.tip();
    let not_spd = Matrix3::new(100.0, 200.0, 0.0, 200.0, 100.0, 0.0, 0.0, 0.0, 100.0);
    let e = c
        .add_position(
            f,
            not_spd,
            Matrix3::identity(),
            DampingMode::VelocityError,
            VirtualTrajectory::starting_at(Vector3::zeros()),
        )
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("position stiffness") && e.contains("not positive semi-definite"),
        "{e}"
    );
    let asym = Matrix3::new(1.0, 2.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0);
    assert!(c
        .add_orientation(
            f,
            asym,
            Matrix3::identity(),
            DampingMode::Absolute,
            OrientationReference::Constant(nalgebra::Rotation3::identity())
        )
        .unwrap_err()
        .to_string()
        .contains("not symmetric"));
    assert!(
        c.add_joint_damping(DMatrix::identity(6, 6)).is_err(),
        "wrong size"
    );
    assert!(c
        .add_joint_damping(DMatrix::identity(7, 7) * f64::NAN)
        .is_err());
}

#[test]
fn unmodelled_payload_sags_and_matches_the_stiffness() {
    // The built-in compensation does not know 2 kg on the flange: it sags by about m g / K_p.
    let model = Model::iiwa14();
    let mut c = holding(&model, &HOME, "flange", 800.0);
    let mut sim = SimRobot::new(
        model.clone(),
        &HOME,
        SimConfig {
            spec: SimSpec {
                viscous_friction: 1.0,
                ..Default::default()
            },
            ..Default::default()
        },
    )
    .unwrap();
    sim.add_unmodelled_payload(
        model.tip(),
        eda::model::RigidInertia::from_com(2.0, Vector3::zeros(), Matrix3::identity() * 1e-3),
    )
    .unwrap();
    let mut log = Log::for_run(&c, &sim);
    run(
        &mut sim,
        &mut c,
        &RunOptions {
            duration_s: 6.0,
            phase: 0,
            velocity: VelocitySource::FiniteDifference { alpha: 1.0 },
            progress: None,
            stop: None,
            stream: None,
            continue_from: None,
        },
        &mut log,
    )
    .unwrap();
    let p = |signal| Quantity::Spatial {
        signal,
        element: 0,
        axis: Axis::Z,
    };
    let dz = log.values(p(Spatial::Position)).last().unwrap()
        - log.values(p(Spatial::VirtualPosition)).last().unwrap();
    let expect = -2.0 * 9.81 / 800.0;
    assert!(
        (dz - expect).abs() < 0.15 * expect.abs(),
        "sag {dz} m vs {expect} m"
    );
}

#[test]
fn every_task_file_runs() {
    let mut files: Vec<_> = std::fs::read_dir(task_path(""))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 4);
    for f in files {
        let spec = eda_task::TaskSpec::from_file(&f).unwrap();
        let r = eda_sim::prepare(spec.clone())
            .and_then(|t| eda_sim::run_task(&t, &eda_task::TaskOptions::scaled(0.2)))
            .unwrap_or_else(|e| panic!("{}: {e}", f.display()));
        assert!(r.fault.is_none(), "{}: {:?}", f.display(), r.fault);
        // every metric a run reports is one a check or a tuning may name, and one its
        // declaration says the phase reports; what it says and the run has not is a figure
        // over contact or over ink to erase (none at this speed)
        for (i, p) in r.phases.iter().enumerate() {
            use eda_task::metrics::{Needs, METRICS};
            for k in p.metrics.keys() {
                let named = eda_task::metrics::known_metric(k).unwrap();
                assert!(
                    named.metric.needs.met_by(&spec, i, true),
                    "{}: {k}",
                    f.display()
                );
            }
            for m in METRICS.iter().filter(|m| m.needs.met_by(&spec, i, true)) {
                let may_lack = m.name.starts_with("contact_force") || m.needs == Needs::EraserOnInk;
                assert!(
                    p.metrics.contains_key(m.name) || may_lack,
                    "{}: phase {} lacks {}",
                    f.display(),
                    p.name,
                    m.name
                );
            }
        }
        assert!(
            r.log.rows() > 0 && r.log.data.iter().all(|x| x.is_finite()),
            "{}",
            f.display()
        );
    }
}

#[test]
fn position_actuated_mode_reproduces_the_torque_mode_task() {
    use eda::control::{PositionActuated, PositionActuation};
    use eda_sim::task::simulator;
    use eda_sim::PositionServo;
    use eda_task::build::phase_controller;
    use eda_task::log_metrics::phase_metrics;
    use eda_task::{Actuation, TaskCache, TaskOptions};
    let spec = eda_task::TaskSpec::from_file(task_path("task1_submovements.toml")).unwrap();
    let direct = eda_sim::prepare(spec.clone())
        .and_then(|t| eda_sim::run_task(&t, &TaskOptions::default()))
        .unwrap();
    let d = &direct.phases[0].metrics;
    // phase 0 through positions: on an ideal position source or a drive-side servo, with the
    // model's velocity or the finite difference of the measured positions
    let through_positions = |servo: Option<PositionServo>, substeps: usize, fd: bool| {
        let mut spec = spec.clone();
        spec.environment.sim.position_servo = servo;
        if servo.is_some() {
            spec.environment.sim.substeps = 10;
        }
        let mut task_spec = eda_sim::prepare(spec.clone()).unwrap();
        let q0 = eda_sim::task::start_configuration(&mut task_spec).unwrap();
        let model = task_spec.model().clone();
        let sim = simulator(&task_spec, &q0).unwrap();
        let map = PositionActuation::new(&model, spec.control_period_s, substeps).unwrap();
        let mut robot = PositionActuated::new(sim, map);
        if fd {
            robot = robot.with_finite_difference_velocity();
        }
        let mut c = phase_controller(&spec, &model, 0, &q0, &mut TaskCache::default()).unwrap();
        let mut log = Log::for_run(&c, &robot);
        let out = run(
            &mut robot,
            &mut c,
            &RunOptions {
                duration_s: spec.phases[0].duration_s,
                phase: 0,
                velocity: VelocitySource::FiniteDifference { alpha: 1.0 },
                progress: None,
                stop: None,
                stream: None,
                continue_from: None,
            },
            &mut log,
        )
        .unwrap();
        (out.fault, phase_metrics(&log, 0, log.rows()))
    };
    let stiff = PositionServo {
        stiffness_nm_per_rad: 3e5,
        damping_nms_per_rad: 1000.0,
    };
    let (f_ideal, ideal) = through_positions(None, 1, false);
    let (f_fine, fine) = through_positions(None, 8, false);
    let (f_servo, servo) = through_positions(Some(stiff), 1, false);
    let (f_fd, fd) = through_positions(Some(stiff), 1, true);
    eprintln!(
        "task 1 tracking RMS / final (m): torque mode {:.4} / {:.4}; positions, ideal robot {:.4} / {:.4} (8 model substeps {:.4} / {:.4}); servo K = 3e5 {:.4} / {:.4}; servo with finite-difference velocity: {:?}, RMS {:.4}",
        d["tracking_rms_m"], d["tracking_final_m"], ideal["tracking_rms_m"], ideal["tracking_final_m"],
        fine["tracking_rms_m"], fine["tracking_final_m"], servo["tracking_rms_m"], servo["tracking_final_m"],
        f_fd, fd["tracking_rms_m"]
    );
    assert!(f_ideal.is_none() && f_fine.is_none() && f_servo.is_none());
    // (the torque-mode plant has joint friction; the ideal position robot and the model have none)
    for (what, m) in [("ideal", &ideal), ("fine", &fine), ("servo", &servo)] {
        assert!(
            (m["tracking_rms_m"] - d["tracking_rms_m"]).abs() < 0.2 * d["tracking_rms_m"],
            "{what}: rms {} vs {}",
            m["tracking_rms_m"],
            d["tracking_rms_m"]
        );
        assert!(
            m["tracking_final_m"] < 0.005,
            "{what}: final {}",
            m["tracking_final_m"]
        );
    }
    // extrapolating with the servo's lagging finite difference diverges
    assert!(
        f_fd.is_some() || fd["tracking_rms_m"] > 3.0 * d["tracking_rms_m"],
        "{f_fd:?} {}",
        fd["tracking_rms_m"]
    );
    // the same runs selected by the task file's `actuation = "position"` (and its servo)
    for (servo_config, manual) in [(None, &ideal), (Some(stiff), &servo)] {
        let mut by_file = spec.clone();
        by_file.actuation = Actuation::Position;
        by_file.environment.sim.position_servo = servo_config;
        if servo_config.is_some() {
            by_file.environment.sim.substeps = 10;
        }
        let r = eda_sim::prepare(by_file.clone())
            .and_then(|t| eda_sim::run_task(&t, &TaskOptions::default()))
            .unwrap();
        assert!(r.fault.is_none());
        let m = &r.phases[0].metrics;
        assert!(
            (m["tracking_rms_m"] - manual["tracking_rms_m"]).abs() < 1e-9,
            "{} vs {}",
            m["tracking_rms_m"],
            manual["tracking_rms_m"]
        );
    }
}

/// Drawing through a stiff position servo: the plain position mapping pushes the virtual
/// trajectory, 2 cm below the table, through it (hundreds of newtons); with the measured
/// external torque in the model (admittance) the pen presses with the impedance's K_p,z·ε ≈ 8 N
/// as in torque mode.
#[test]
fn position_admittance_restores_the_pen_force_on_a_stiff_servo() {
    use eda_task::{Actuation, TaskOptions};
    let mut spec = eda_task::TaskSpec::from_file(task_path("task3_draw_erase.toml")).unwrap();
    spec.phases.truncate(1);
    spec.checks.clear();
    spec.phases[0].duration_s = 2.0;
    spec.environment.sim.substeps = 10;
    spec.environment.sim.position_servo = Some(eda_sim::PositionServo {
        stiffness_nm_per_rad: 3e5,
        damping_nms_per_rad: 1000.0,
    });
    let force = |actuation| {
        let mut s = spec.clone();
        s.actuation = actuation;
        let r = eda_sim::prepare(s.clone())
            .and_then(|t| eda_sim::run_task(&t, &TaskOptions::default()))
            .unwrap();
        assert!(r.fault.is_none(), "{actuation:?}: {:?}", r.fault);
        let m = &r.phases[0].metrics;
        (m["contact_force_mean_n"], m["contact_fraction"])
    };
    let (torque, _) = force(Actuation::Torque);
    let (stiff, _) = force(Actuation::Position);
    let (admittance, contact) = force(Actuation::PositionAdmittance);
    eprintln!("pen force over 2 s of drawing: torque mode {torque:.1} N, position {stiff:.1} N, position with admittance {admittance:.1} N (contact {contact:.3})");
    assert!(stiff > 10.0 * torque, "{stiff} vs {torque}");
    assert!(
        (admittance - torque).abs() < 0.3 * torque,
        "{admittance} vs {torque}"
    );
    assert!(contact > 0.95);
}

/// The ink metric's nearest-segment search against brute force, on random walks with long
/// jumps (two paths), ink points near and far, in canvas-row order and shuffled.
#[test]
fn ink_to_path_distances_equal_brute_force() {
    use eda_sim::metrics::ink_vs_paths;
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut uniform = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let walk = |n: usize, start: [f64; 2], uniform: &mut dyn FnMut() -> f64| {
        let mut p = start;
        (0..n)
            .map(|k| {
                let step = if k % 97 == 0 {
                    0.05
                } else {
                    0.0003 + 0.003 * uniform()
                };
                let a = uniform() * std::f64::consts::TAU;
                p = [p[0] + step * a.cos(), p[1] + step * a.sin()];
                p
            })
            .collect::<Vec<_>>()
    };
    let a = walk(800, [0.6, 0.0], &mut uniform);
    let b = walk(300, [0.5, 0.1], &mut uniform);
    let seg = |p: &[f64; 2], s: &[[f64; 2]]| {
        s.windows(2)
            .map(|w| {
                let (ax, ay, bx, by) = (w[0][0], w[0][1], w[1][0], w[1][1]);
                let (dx, dy) = (bx - ax, by - ay);
                let t = (((p[0] - ax) * dx + (p[1] - ay) * dy) / (dx * dx + dy * dy).max(1e-30))
                    .clamp(0.0, 1.0);
                (ax + t * dx - p[0]).hypot(ay + t * dy - p[1])
            })
            .fold(f64::INFINITY, f64::min)
    };
    // ink: a grid of rows around the paths, then the same points shuffled, then far points
    let mut ink: Vec<[f64; 2]> = Vec::new();
    for j in 0..60 {
        for i in 0..60 {
            ink.push([0.45 + 0.004 * i as f64, -0.1 + 0.004 * j as f64]);
        }
    }
    let mut shuffled = ink.clone();
    for k in (1..shuffled.len()).rev() {
        shuffled.swap(k, (uniform() * (k + 1) as f64) as usize);
    }
    let far: Vec<[f64; 2]> = (0..200)
        .map(|_| [uniform() * 2.0 - 0.4, uniform() * 2.0 - 1.0])
        .collect();
    for pts in [&ink, &shuffled, &far] {
        let (mean, _) = ink_vs_paths(pts, &[&a, &b], 0.002);
        let brute = pts.iter().map(|p| seg(p, &a).min(seg(p, &b))).sum::<f64>() / pts.len() as f64;
        assert!((mean - brute).abs() <= 1e-12 * brute, "{mean} vs {brute}");
    }
}

/// The drawing and the erasing phase of task 3 use the same DMP term (the erasing one reversed):
/// a prepared cache holds it once, and both phases build from it.
#[test]
fn a_task_cache_learns_each_dmp_once() {
    use eda_task::build::phase_controller;
    let spec = eda_task::TaskSpec::from_file(task_path("task3_draw_erase.toml")).unwrap();
    let mut task = eda_sim::prepare(spec.clone()).unwrap();
    assert_eq!(task.cache().len(), 1);
    let q0 = eda_sim::task::start_configuration(&mut task).unwrap();
    let mut cache = task.cache().clone();
    for phase in 0..2 {
        phase_controller(&spec, task.model(), phase, &q0, &mut cache).unwrap();
    }
    assert_eq!(cache.len(), 1);
    let mut word = eda_task::TaskSpec::from_file(task_path("word_jpg.toml")).unwrap();
    let learned = |s: &eda_task::TaskSpec| eda_sim::prepare(s.clone()).unwrap().cache().len();
    assert_eq!(learned(&word), 3, "three letters");
    word.control_period_s *= 2.0;
    assert_eq!(learned(&word), 3);
    // a run from a prepared cache (a tuning sweep's) is the run without one, bit for bit
    let opts = eda_task::TaskOptions::default();
    let cached = eda_sim::task::run_task_cached(&mut task, &opts).unwrap();
    let plain = eda_sim::prepare(spec.clone())
        .and_then(|t| eda_sim::run_task(&t, &opts))
        .unwrap();
    assert_eq!(cached.log.data, plain.log.data);
    assert_eq!(cached.phases[0].metrics, plain.phases[0].metrics);
}

/// A cache keeps a settle's end for tasks whose settle inputs are the same: a variant of task 3
/// that changes only the erasing phase starts where its own settle would (the run bit for bit
/// the same), and a variant that changes the drawing phase, the home posture or the world
/// settles anew.
#[test]
fn a_settle_is_shared_only_by_tasks_with_its_inputs() {
    use eda_task::{Backend, PreparedTask};
    let spec = eda_task::TaskSpec::from_file(task_path("task3_draw_erase.toml")).unwrap();
    let mut task = eda_sim::prepare(spec.clone()).unwrap();
    let q = eda_sim::task::start_configuration(&mut task).unwrap();
    let cache = task.cache().clone();
    assert_eq!(cache.settled(&spec), Some(&q[..]));
    let mut erase = spec.clone();
    erase.phases[1].position[0].stiffness = eda_task::schema::Gain::Scalar(1200.0);
    erase.phases[1].duration_s = 0.5;
    erase.checks.clear();
    assert_eq!(cache.settled(&erase), Some(&q[..]), "only phase 1 differs");
    let opts = eda_task::TaskOptions::scaled(0.05);
    let mut shared =
        PreparedTask::with_cache(erase.clone(), Backend::Simulator, cache.clone()).unwrap();
    let shared = eda_sim::task::run_task_cached(&mut shared, &opts).unwrap();
    let fresh = eda_sim::prepare(erase.clone())
        .and_then(|t| eda_sim::run_task(&t, &opts))
        .unwrap();
    assert_eq!(shared.log.data, fresh.log.data);
    let mut draw = spec.clone();
    draw.phases[0].position[0].stiffness = eda_task::schema::Gain::Scalar(401.0);
    let mut home = spec.clone();
    home.robot.home_q_rad.as_mut().unwrap()[0] += 1e-9;
    let mut world = spec.clone();
    world.environment.sim.viscous_friction = 0.6;
    let mut period = spec.clone();
    period.control_period_s = 0.002;
    for other in [&draw, &home, &world, &period] {
        assert_eq!(cache.settled(other), None);
    }
    // the first phase's own settle, not the shared one
    let mut draw = PreparedTask::with_cache(draw, Backend::Simulator, cache).unwrap();
    let q_draw = eda_sim::task::start_configuration(&mut draw).unwrap();
    assert_ne!(q_draw, q);
    assert_eq!(draw.cache().settled(&spec), Some(&q[..]), "both kept");
}

/// Two phases of joint damping alone on an arm that is moving at their boundary: the torque
/// −B q̇ goes on smoothly into the second phase (its q̇ estimate continues the first's; a
/// restart at zero would drop the torque to zero for one tick).
#[test]
fn torque_is_continuous_across_a_phase_boundary() {
    use eda_task::runner::{guarded, run_phases};
    use eda_task::{TaskCache, TaskOptions};
    let text = r#"
name = "coast"
[robot]
initial_q_rad = [0.0, 0.7, 0.0, -1.5, 0.0, 0.94, 0.0]
[[phases]]
name = "one"
duration_s = 0.2
joint_damping = 3.0
[[phases]]
name = "two"
duration_s = 0.2
joint_damping = 3.0
"#;
    let spec = eda_task::TaskSpec::from_toml(text, "coast.toml").unwrap();
    let task = eda_sim::prepare(spec.clone()).unwrap();
    let mut sim = eda_sim::task::make_sim(&task, &HOME).unwrap();
    // the arm coasts: joint 1 turns at 1 rad/s, damped by 3 N·m·s/rad
    sim.set_state(&HOME, &[1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let mut robot = guarded(&task, sim).unwrap();
    let mut world = eda_sim::SimWorld::new(&spec, task.model());
    let run = run_phases(
        &task,
        &mut robot,
        &HOME,
        &TaskOptions::default(),
        &mut world,
        &mut TaskCache::default(),
    )
    .unwrap();
    let k = run.phases[1].rows.0;
    let tau = run.log.values(Quantity::JointTorque(0));
    assert!(tau[k - 1] < -0.5, "damping the turn: {}", tau[k - 1]);
    let (at, before) = ((tau[k] - tau[k - 1]).abs(), (tau[k - 1] - tau[k - 2]).abs());
    eprintln!("torque step at the boundary {at:.2e} N·m, one tick before {before:.2e} N·m");
    assert!(at <= 2.0 * before + 1e-9, "{at} vs {before}");
}
