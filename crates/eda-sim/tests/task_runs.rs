//! Whole task files in simulation: every file runs, position actuation, the task cache, the
//! settled start, ink distances, phase boundaries.

use eda::log::Quantity;
use eda::run::{run, Log, RunOptions, VelocitySource};

use crate::common::task_path;

const HOME: [f64; 7] = [0.0, 0.7, 0.0, -1.5, 0.0, 0.94, 0.0];

#[test]
fn every_task_file_runs() {
    // the iiwa's and the FR3's (tasks/franka)
    let mut files: Vec<_> = std::fs::read_dir(task_path(""))
        .unwrap()
        .chain(std::fs::read_dir(task_path("franka")).unwrap())
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 10);
    for f in files {
        let spec = eda_sim::TaskSpec::from_file(&f).unwrap();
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
    let spec = eda_sim::TaskSpec::from_file(task_path("task1_submovements.toml")).unwrap();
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
                watch: None,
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
    let mut spec = eda_sim::TaskSpec::from_file(task_path("task3_draw_erase.toml")).unwrap();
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
    let spec = eda_sim::TaskSpec::from_file(task_path("task3_draw_erase.toml")).unwrap();
    let mut task = eda_sim::prepare(spec.clone()).unwrap();
    assert_eq!(task.cache().len(), 1);
    let q0 = eda_sim::task::start_configuration(&mut task).unwrap();
    let mut cache = task.cache().clone();
    for phase in 0..2 {
        phase_controller(&spec, task.model(), phase, &q0, &mut cache).unwrap();
    }
    assert_eq!(cache.len(), 1);
    let mut word = eda_sim::TaskSpec::from_file(task_path("word_jpg.toml")).unwrap();
    let learned = |s: &eda_sim::TaskSpec| eda_sim::prepare(s.clone()).unwrap().cache().len();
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
    use eda_sim::PreparedTask;
    use eda_task::Backend;
    let spec = eda_sim::TaskSpec::from_file(task_path("task3_draw_erase.toml")).unwrap();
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
    let spec = eda_sim::TaskSpec::from_toml(text, "coast.toml").unwrap();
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

/// `eda_task::reach::frame_bounds` is an upper bound, on the iiwa (with a tool 0.2 m out), the
/// UR5 and the Panda: at random configurations the frame is never farther from the centre than
/// the radius, and at random joint velocities within the limits it never moves faster than
/// the speed bound (J q̇ against it); the radius is also not loose by more than the chain's
/// offsets (the arm stretched reaches within 40 % of it).
#[test]
fn frame_bounds_hold_at_random_states_of_three_arms() {
    use eda::kinematics::{forward_kinematics, frame_jacobian, frame_pose};
    use eda_task::reach::frame_bounds;
    let models = eda_testing::repository().join("models");
    let mut iiwa = eda::Model::iiwa14();
    let tip = iiwa.frame(iiwa.tip()).name.clone();
    let pen = iiwa
        .add_frame(
            "pen",
            &tip,
            eda::Pose::from_xyz_rpy([0.0, 0.0, 0.2], [0.0; 3]),
        )
        .unwrap();
    let ur5 = eda::Model::from_urdf_file(models.join("ur5.urdf"), &Default::default()).unwrap();
    let panda = eda::Model::from_urdf_file(models.join("panda.urdf"), &Default::default()).unwrap();
    let arms = [(iiwa, Some(pen)), (ur5, None), (panda, None)];
    let mut rng = eda_testing::Rng(7);
    for (model, frame) in &arms {
        let frame = frame.unwrap_or(model.tip());
        let b = frame_bounds(model, frame);
        let mut data = eda::Data::new(model);
        let mut jac = eda::Jacobian::zeros(model.dof());
        let mut farthest: f64 = 0.0;
        for _ in 0..2000 {
            let q = rng.config(model);
            forward_kinematics(model, &mut data, &q);
            let d = (frame_pose(model, &data, frame).translation - b.centre_m).norm();
            assert!(
                d <= b.radius_m + 1e-12,
                "{}: {d} > {}",
                model.name,
                b.radius_m
            );
            farthest = farthest.max(d);
            frame_jacobian(model, &data, frame, &mut jac);
            let qd: Vec<f64> = model
                .joints()
                .iter()
                .map(|j| j.velocity_limit * rng.uniform(-1.0, 1.0))
                .collect();
            let v = (0..model.dof())
                .map(|i| jac.fixed_view::<3, 1>(0, i) * qd[i])
                .fold(nalgebra::Vector3::zeros(), |a, x| a + x)
                .norm();
            assert!(
                v <= b.speed_m_s + 1e-12,
                "{}: {v} > {}",
                model.name,
                b.speed_m_s
            );
        }
        assert!(
            farthest > 0.6 * b.radius_m,
            "{}: {farthest} of {}",
            model.name,
            b.radius_m
        );
    }
}
