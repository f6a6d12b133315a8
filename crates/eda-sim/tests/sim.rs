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

use crate::common::{pen_rig, run as run_file};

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
            watch: None,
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
            watch: None,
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
            watch: None,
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
            watch: None,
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

/// The robot time is the tick index times the period at every tick (a running sum of 1 ms
/// periods read 2.4999999999998357 s at 2.5 s), also after the period changes; the task log's
/// time column is then exact.
#[test]
fn the_time_is_exact_at_every_tick() {
    let model = Model::iiwa14();
    let q = [0.0, 0.6, 0.0, -1.4, 0.0, 1.14, 0.0];
    let mut sim = SimRobot::new(model, &q, SimConfig::default()).unwrap();
    let mut state = RobotState::new(7);
    for k in 1..=2500u32 {
        sim.read(&mut state).unwrap();
        sim.command(&[0.0; 7]).unwrap();
        assert_eq!(sim.time_s(), f64::from(k) * 0.001, "tick {k}");
    }
    sim.set_period(0.004).unwrap();
    for k in 1..=250u32 {
        sim.command(&[0.0; 7]).unwrap();
        assert_eq!(sim.time_s(), 2.5 + f64::from(k) * 0.004, "tick {k} at 4 ms");
    }
    // the task's log: row k at (k0 + k) · 1 ms exactly, where k0 is its first tick
    let run = run_file("task1_submovements.toml", 0.5);
    let t = run.log.values(Quantity::Time);
    let k0 = (t[0] / 0.001).round();
    for (k, &tk) in t.iter().enumerate() {
        assert_eq!(tk, (k0 + k as f64) * 0.001, "row {k}");
    }
    assert!(t.contains(&2.5), "2.5 s reads 2.5");
}

/// A simulated robot that keeps its poses to itself: the controller computes its own.
struct Private(SimRobot);

impl Robot for Private {
    fn dof(&self) -> usize {
        self.0.dof()
    }
    fn period_s(&self) -> f64 {
        self.0.period_s()
    }
    fn read(&mut self, state: &mut RobotState) -> Result<(), Fault> {
        self.0.read(state)
    }
    fn command(&mut self, tau: &[f64]) -> Result<(), Fault> {
        self.0.command(tau)
    }
    fn signal_quantities(&self) -> &[Quantity] {
        self.0.signal_quantities()
    }
    fn signals(&self) -> &[f64] {
        self.0.signals()
    }
}

/// A robot that offers poses 0.01 rad off the q it reads: a run that takes them differs.
struct Skewed {
    sim: SimRobot,
    model: Model,
    data: Data,
    q: Vec<f64>,
}

impl Robot for Skewed {
    fn dof(&self) -> usize {
        self.sim.dof()
    }
    fn period_s(&self) -> f64 {
        self.sim.period_s()
    }
    fn read(&mut self, state: &mut RobotState) -> Result<(), Fault> {
        self.sim.read(state)?;
        self.q.copy_from_slice(&state.q);
        let off: Vec<f64> = state.q.iter().map(|q| q + 0.01).collect();
        forward_kinematics(&self.model, &mut self.data, &off);
        Ok(())
    }
    fn command(&mut self, tau: &[f64]) -> Result<(), Fault> {
        self.sim.command(tau)
    }
    fn body_poses(&self) -> Option<eda::robot::BodyPoses<'_>> {
        Some(eda::robot::BodyPoses {
            model: &self.model,
            q: &self.q,
            poses: &self.data.body_pose,
        })
    }
}

#[test]
fn the_controller_takes_the_plants_poses_and_the_log_is_the_same() {
    let model = Model::iiwa14();
    let kick = [0.05, 0.7, -0.03, -1.45, 0.02, 0.9, 0.1];
    for noise in [0.0, 1e-4] {
        let mut config = SimConfig::default();
        config.spec.q_noise_rad = noise;
        let mut logs = Vec::new();
        for share in [true, false] {
            let mut c = holding(&model, &HOME, "flange", 800.0);
            let mut sim = SimRobot::new(model.clone(), &kick, config.clone()).unwrap();
            let mut log = Log::for_run(&c, &sim);
            let options = RunOptions::new(0.5, 0, 1.0);
            if share {
                run(&mut sim, &mut c, &options, &mut log).unwrap();
                // the plant's poses at the q it reads, there to share
                let b = sim.body_poses().expect("the plant's poses");
                assert_eq!(b.q, sim.q());
            } else {
                run(&mut Private(sim), &mut c, &options, &mut log).unwrap();
            }
            logs.push(log.data);
        }
        assert_eq!(logs[0].len(), logs[1].len());
        let same = logs[0]
            .iter()
            .zip(&logs[1])
            .all(|(a, b)| a.to_bits() == b.to_bits());
        assert!(same, "noise {noise}: the logs differ");
    }
    // the run does take a robot's poses: wrong ones change the torques
    let mut c = holding(&model, &HOME, "flange", 800.0);
    let sim = SimRobot::new(model.clone(), &kick, SimConfig::default()).unwrap();
    let mut skewed = Skewed {
        sim,
        data: Data::new(&model),
        model: model.clone(),
        q: vec![0.0; 7],
    };
    let mut log = Log::for_run(&c, &skewed);
    let options = RunOptions::new(0.01, 0, 1.0);
    run(&mut skewed, &mut c, &options, &mut log).unwrap();
    let mut c2 = holding(&model, &HOME, "flange", 800.0);
    c2.step(0.0, &kick, &[0.0; 7]);
    let tau = log.find(Quantity::JointTorque(0)).unwrap();
    assert_ne!(
        log.row(0)[tau..tau + 7],
        c2.last_torque()[..],
        "the skewed poses were not taken"
    );
}
