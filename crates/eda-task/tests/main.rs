#![allow(missing_docs)]
//! The task layer on its own, without a simulator: the phase runner on a robot written here,
//! the World hooks, the run record, and the errors of parsing.

use eda::log::Quantity;
use eda::robot::{Fault, Robot, RobotState};
use eda_task::build::build_model;
use eda_task::record::task_run;
use eda_task::runner::{guarded, run_phases, settle, PhasesRun, World};
use eda_task::schema::PhaseSpec;
use eda_task::{Backend, RunRecord, TaskCache, TaskOptions};

/// A task for a real robot: these tests run tasks on robots written here.
type TaskSpec = eda_task::TaskSpec<eda_task::NoEnvironment>;
type PreparedTask = eda_task::PreparedTask<eda_task::NoEnvironment>;

/// A robot whose joints are ideal dampers: q̇ = τ / b, integrated exactly over each period.
/// Joint-space impedances on it settle at their virtual position, which makes every figure
/// predictable without a simulator.
struct Dampers {
    q: Vec<f64>,
    t: f64,
    period: f64,
    b: f64,
    /// Fault at this tick (a dropped link, say).
    fault_at: Option<usize>,
    ticks: usize,
}

impl Dampers {
    fn at(q: &[f64]) -> Self {
        Self {
            q: q.to_vec(),
            t: 0.0,
            period: 0.002,
            b: 5.0,
            fault_at: None,
            ticks: 0,
        }
    }
}

impl Robot for Dampers {
    fn dof(&self) -> usize {
        self.q.len()
    }
    fn period_s(&self) -> f64 {
        self.period
    }
    fn read(&mut self, state: &mut RobotState) -> Result<(), Fault> {
        state.time_s = self.t;
        state.q.copy_from_slice(&self.q);
        Ok(())
    }
    fn command(&mut self, tau: &[f64]) -> Result<(), Fault> {
        if self.fault_at == Some(self.ticks) {
            return Err(Fault::Communication);
        }
        for (q, t) in self.q.iter_mut().zip(tau) {
            *q += t / self.b * self.period;
        }
        self.t += self.period;
        self.ticks += 1;
        Ok(())
    }
}

/// Records every hook call, as (hook, phase index).
#[derive(Default)]
struct Recorder {
    calls: Vec<(&'static str, usize)>,
    tools: Vec<Option<String>>,
}

impl World<Dampers> for Recorder {
    fn begin_phase(&mut self, _robot: &mut Dampers, index: usize, phase: &PhaseSpec) {
        self.calls.push(("begin", index));
        self.tools.push(phase.tool.clone());
    }
    fn end_phase(&mut self, _robot: &Dampers, index: usize) {
        self.calls.push(("end", index));
    }
    fn finish(&mut self, run: &mut PhasesRun) {
        self.calls.push(("finish", run.phases.len()));
        run.phases[0].metrics.insert("world_figure".into(), 1.0);
    }
}

const Q0: [f64; 7] = [0.0, 0.5, 0.0, -1.5, 0.0, 1.0, 0.0];

/// Two joint-space phases: joint 1 moves 0.2 rad, then joint 4 moves −0.1 rad, each with a
/// joint impedance stiff against the dampers.
fn two_phases() -> TaskSpec {
    let text = r#"
name = "two-phases"
control_period_s = 0.002
[robot]
initial_q_rad = [0.0, 0.5, 0.0, -1.5, 0.0, 1.0, 0.0]
tools = [{ name = "pen", offset_m = [0.0, 0.0, 0.2] }]
[[phases]]
name = "first"
duration_s = 1.0
tool = "pen"
[[phases.joint_impedance]]
stiffness = 100.0
damping = 1.0
moves = [{ start_s = 0.1, duration_s = 0.5, amplitude_rad = [0.2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0] }]
[[phases]]
name = "second"
duration_s = 0.5
[[phases.joint_impedance]]
stiffness = 100.0
damping = 1.0
moves = [{ start_s = 0.0, duration_s = 0.3, amplitude_rad = [0.0, 0.0, 0.0, -0.1, 0.0, 0.0, 0.0] }]
"#;
    TaskSpec::from_toml(text, "two-phases.toml").unwrap()
}

fn run_on(spec: &TaskSpec, robot: Dampers, world: &mut Recorder) -> PhasesRun {
    let task = PreparedTask::new(spec.clone(), Backend::Simulator).unwrap();
    let mut robot = guarded(&task, robot).unwrap();
    let mut cache = task.cache().clone();
    run_phases(
        &task,
        &mut robot,
        &Q0,
        &TaskOptions::default(),
        world,
        &mut cache,
    )
    .unwrap()
}

/// `spec` on dampers of `b` N·m·s/rad with a real robot's world (`()`): the run or its error.
fn run_plain(spec: &TaskSpec, b: f64) -> Result<PhasesRun, eda_task::TaskError> {
    let task = PreparedTask::new(spec.clone(), Backend::Simulator)?;
    let mut dampers = Dampers::at(&Q0);
    dampers.b = b;
    let mut robot = guarded(&task, dampers)?;
    let (options, mut cache) = (TaskOptions::default(), task.cache().clone());
    run_phases(&task, &mut robot, &Q0, &options, &mut (), &mut cache)
}

#[test]
fn phases_run_in_order_on_any_robot_with_the_world_hooks_at_their_points() {
    let spec = two_phases();
    let mut world = Recorder::default();
    let run = run_on(&spec, Dampers::at(&Q0), &mut world);
    assert!(run.fault.is_none());
    assert_eq!(
        world.calls,
        [
            ("begin", 0),
            ("end", 0),
            ("begin", 1),
            ("end", 1),
            ("finish", 2)
        ]
    );
    assert_eq!(world.tools, [Some("pen".to_owned()), None]);
    // 1 s and 0.5 s at 2 ms, the phase index in its column
    assert_eq!(run.log.rows(), 750);
    assert_eq!(
        (run.phases[0].rows, run.phases[1].rows),
        ((0, 500), (500, 750))
    );
    let phase = run.log.values(Quantity::Phase);
    assert!(phase[..500].iter().all(|&p| p == 0.0) && phase[500..].iter().all(|&p| p == 1.0));
    assert!(run.phases[0].span_s.0 == 0.0 && (run.phases[0].span_s.1 - 1.0).abs() < 1e-9);
    assert!((run.phases[1].span_s.1 - 1.5).abs() < 1e-9);
    assert_eq!(run.phases[0].metrics["world_figure"], 1.0);
    // the second phase starts from where the first left the arm: joint 1 stays moved
    let q1 = run.log.values(Quantity::JointPosition(0));
    let q4 = run.log.values(Quantity::JointPosition(3));
    assert!((q1[499] - 0.2).abs() < 2e-3, "{}", q1[499]);
    assert!((q1[749] - 0.2).abs() < 2e-3, "{}", q1[749]);
    assert!((q4[749] - (-1.6)).abs() < 2e-3, "{}", q4[749]);
    // every tick's torque is in the log and within the model's limits
    assert!(run.phases[0].metrics["torque_max_nm"] > 1.0);
}

#[test]
fn a_fault_stops_the_run_and_keeps_the_log_up_to_it() {
    let spec = two_phases();
    let mut robot = Dampers::at(&Q0);
    robot.fault_at = Some(600);
    let mut world = Recorder::default();
    let run = run_on(&spec, robot, &mut world);
    assert_eq!(run.fault.map(|f| f.0), Some(Fault::Communication));
    assert_eq!(run.log.rows(), 601, "the faulting tick is logged");
    assert_eq!(run.phases.len(), 2);
    assert_eq!(world.calls.last(), Some(&("finish", 2)));
}

#[test]
fn a_phase_that_starts_away_from_the_robot_is_refused_unless_bridged() {
    let text = r#"
name = "jump"
[robot]
initial_q_rad = [0.0, 0.5, 0.0, -1.5, 0.0, 1.0, 0.0]
approach = "refuse"
[[phases]]
name = "reach"
duration_s = 1.2
[[phases.position]]
frame = "flange"
stiffness = 300.0
damping = 30.0
trajectory = [{ type = "constant", position_m = [0.4, 0.3, 0.5] }]
"#;
    let spec = TaskSpec::from_toml(text, "jump.toml").unwrap();
    // on slow dampers (b = 50 N·m·s/rad), with a real robot's world
    let run = |spec: &TaskSpec| run_plain(spec, 50.0);
    let err = run(&spec).unwrap_err().to_string();
    assert!(
        err.contains("jump.toml") && err.contains("phases[0].max_start_jump_m"),
        "{err}"
    );
    let mut bridged = spec.clone();
    bridged.phases[0].bridge_s = Some(1.0);
    let run = run(&bridged).unwrap();
    // the bridge starts the virtual position at the flange (no jump in the first row) and
    // ends it at the phase's own, which the arm then follows
    assert!(run.fault.is_none(), "{:?}", run.fault);
    assert_eq!(run.log.rows(), 600);
    let row = run.log.row(0);
    let p = |signal, axis| {
        let q = Quantity::Spatial {
            signal,
            element: 0,
            axis,
        };
        row[run.log.find(q).unwrap()]
    };
    use eda::log::{Axis, Spatial};
    let jump: f64 = Axis::ALL
        .iter()
        .map(|&a| (p(Spatial::Position, a) - p(Spatial::VirtualPosition, a)).powi(2))
        .sum::<f64>()
        .sqrt();
    assert!(jump < 1e-9, "{jump}");
    let m = &run.phases[0].metrics;
    let end = [m["p0_final_x_m"], m["p0_final_y_m"], m["p0_final_z_m"]];
    assert_eq!(end, [0.4, 0.3, 0.5]);
    assert!(m["tracking_final_m"] < 0.6 * m["tracking_max_m"], "{m:?}");
}

#[test]
fn settling_on_a_robot_without_world_ends_at_its_last_measured_configuration() {
    let mut spec = two_phases();
    spec.robot.initial_q_rad = None;
    spec.robot.home_q_rad = Some(Q0.to_vec());
    spec.robot.settle_s = 0.1;
    let task = PreparedTask::new(spec, Backend::Simulator).unwrap();
    let mut robot = Dampers::at(&Q0);
    let q = settle(&task, &mut robot, &mut (), &mut TaskCache::default()).unwrap();
    // the settle's joint impedances are dropped (only phase 0's other elements hold): the
    // dampers stay where they are
    assert_eq!(q, Q0.to_vec());
    assert_eq!(robot.ticks, 50);
}

#[test]
fn the_run_record_names_what_ran_and_survives_json() {
    let spec = two_phases();
    let model = build_model(&spec).unwrap();
    let run = run_on(&spec, Dampers::at(&Q0), &mut Recorder::default());
    let run = task_run(&spec, &model, Q0.to_vec(), run);
    let record = run.record(&spec, 0.5);
    assert_eq!(record.outcome.task, "two-phases");
    assert_eq!(record.outcome.status, eda_task::Status::Completed);
    assert_eq!(record.phases.len(), 2);
    assert_eq!(record.outcome.phases.len(), 2);
    assert_eq!(record.phases[1].rows, (500, 750));
    assert!(record.outcome.phases[0]
        .metrics
        .contains_key("torque_max_nm"));
    // the outcome (metrics.json) is the one typed record, and reads back
    let text = serde_json::to_string_pretty(&record.outcome).unwrap();
    let value: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(value["status"], "completed");
    assert_eq!(
        value["phases"][1]["span_s"][0].as_f64(),
        Some(record.phases[1].span_s.0)
    );
    let outcome: eda_task::Outcome = serde_json::from_str(&text).unwrap();
    assert_eq!(outcome, record.outcome);
    assert_eq!(record.table_height_m, None);
    let back: RunRecord = serde_json::from_str(&serde_json::to_string(&record).unwrap()).unwrap();
    assert_eq!(back, record);
    // one replay frame every 20 ms: body origins, the base and the tip
    assert_eq!(run.replay.stride, 10);
    assert_eq!(run.replay.frames.len(), 75);
    assert_eq!(
        run.replay.frames[0].len(),
        1 + 7 + 1 + 1,
        "base, 7 bodies, tip, pen"
    );
    assert_eq!(run.replay.names[run.replay.tip], "flange");
    assert_eq!(run.replay.names.last().map(String::as_str), Some("pen"));
    assert_eq!(
        record.phases[0].tool.as_ref().map(|t| t.0.as_str()),
        Some("pen")
    );
}

#[test]
fn an_unknown_key_is_named_with_its_line_and_the_key_meant_where_it_stands() {
    let text = "name = \"t\"\n[robot]\nsettle = 1.0\n[[phases]]\nname = \"p\"\nduration_s = 1.0\n";
    let err = TaskSpec::from_toml(text, "t.toml").unwrap_err().to_string();
    assert!(err.starts_with("t.toml:3:"), "{err}");
    // the suggestion comes from the keys valid in [robot], not from the whole schema
    assert!(err.contains("did you mean `settle_s`"), "{err}");
    let text =
        "name = \"t\"\n[robot]\n[[phases]]\nname = \"p\"\nduration_s = 1.0\nbridge_lift = 0.1\n";
    let err = TaskSpec::from_toml(text, "t.toml").unwrap_err().to_string();
    assert!(err.contains("did you mean `bridge_lift_m`"), "{err}");
    // a misspelt field inside an inline table of an array spread over lines: its own line and
    // column, the field named as written, the field meant suggested
    let text = "name = \"t\"\n[robot]\n[[phases]]\nname = \"p\"\nduration_s = 1.0\n[[phases.position]]\nframe = \"flange\"\nstiffness = 1.0\ndamping = 1.0\ntrajectory = [\n  { type = \"constant\", position_m = [0.5, 0.0, 0.5] },\n  { type = \"submovement\", from_m = [0.5, 0.0, 0.5], to_m = [0.5, 0.1, 0.5], start_s = 0.5, duraton_s = 2.0 },\n]\n";
    let err = TaskSpec::from_toml(text, "t.toml").unwrap_err().to_string();
    let column = text.lines().nth(11).unwrap().find("duraton_s").unwrap() + 1;
    assert!(
        err.starts_with(&format!("t.toml:12:{column}: unknown field `duraton_s`")),
        "{err}"
    );
    assert!(err.contains("did you mean `duration_s`"), "{err}");
}

/// The q̇ estimate goes on across a phase boundary: the first tick of a phase sees the arm's
/// velocity, not zero (the torque side is eda-sim's test on the simulated arm).
#[test]
fn the_velocity_estimate_is_continuous_across_phases() {
    let text = r#"
name = "moving-boundary"
control_period_s = 0.002
[robot]
initial_q_rad = [0.0, 0.5, 0.0, -1.5, 0.0, 1.0, 0.0]
[[phases]]
name = "first"
duration_s = 0.5
[[phases.joint_impedance]]
stiffness = 100.0
damping = 1.0
moves = [{ start_s = 0.1, duration_s = 1.0, amplitude_rad = [0.4, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0] }]
[[phases]]
name = "second"
duration_s = 0.5
[[phases.joint_impedance]]
stiffness = 100.0
damping = 1.0
"#;
    let spec = TaskSpec::from_toml(text, "boundary.toml").unwrap();
    let run = run_on(&spec, Dampers::at(&Q0), &mut Recorder::default());
    let k = run.phases[1].rows.0;
    let qd = run.log.values(Quantity::JointVelocity(0));
    // joint 1 is moving when the second phase starts; its estimate changes there no more than
    // from one tick to the next before (a restart at zero would drop it by all of it)
    assert!(qd[k - 1] > 0.05, "{}", qd[k - 1]);
    let (at, before) = ((qd[k] - qd[k - 1]).abs(), (qd[k - 1] - qd[k - 2]).abs());
    assert!(
        at <= 2.0 * before + 1e-12,
        "{at} at the boundary, {before} before"
    );
}

/// A pure damper needs no trajectory (its p0 holds where the frame starts); a stiff element
/// without one is refused by key; the start bounds are settable and named in the message.
#[test]
fn a_pure_damper_needs_no_trajectory_and_start_bounds_are_settable() {
    let text = r#"
name = "damper"
[robot]
initial_q_rad = [0.0, 0.5, 0.0, -1.5, 0.0, 1.0, 0.0]
[[phases]]
name = "slow"
duration_s = 0.2
[[phases.position]]
frame = "flange"
stiffness = 0.0
damping = 20.0
"#;
    let spec = TaskSpec::from_toml(text, "damper.toml").unwrap();
    let run = run_on(&spec, Dampers::at(&Q0), &mut Recorder::default());
    assert!(run.fault.is_none());
    // at rest it stays at rest: no pull toward a made-up p0
    assert!(run.phases[0].metrics["torque_max_nm"] < 1e-9);
    assert!(run.phases[0].metrics["tracking_max_m"] < 1e-12);
    let stiff = TaskSpec::from_toml(
        &text.replace("stiffness = 0.0", "stiffness = 300.0"),
        "damper.toml",
    )
    .unwrap();
    let err = check(stiff).unwrap_err().to_string();
    assert!(
        err.contains("phases[0].position[0].trajectory") && err.contains("pure damper"),
        "{err}"
    );
    // an orientation reference far from the measured one: refused at the default 0.35 rad,
    // accepted with the bound widened
    let jump = r#"
name = "jump"
[robot]
initial_q_rad = [0.0, 0.5, 0.0, -1.5, 0.0, 1.0, 0.0]
approach = "refuse"
[[phases]]
name = "p"
duration_s = 0.1
[[phases.orientation]]
frame = "flange"
stiffness = 10.0
damping = 1.0
rpy_rad = [0.0, 0.0, 0.5]
"#;
    let spec = TaskSpec::from_toml(jump, "jump.toml").unwrap();
    let try_run = |spec: &TaskSpec| run_plain(spec, 5.0);
    let err = try_run(&spec).unwrap_err().to_string();
    assert!(
        err.contains("(max_start_angle_rad)") && err.contains("in orientation"),
        "{err}"
    );
    let mut wide = spec.clone();
    wide.phases[0].max_start_angle_rad = 3.2;
    assert!(try_run(&wide).is_ok());
}

#[test]
fn metrics_over_a_window_of_a_phase_sit_beside_the_whole_phase() {
    let mut spec = two_phases();
    // joint 1's move runs from 0.1 s to 0.6 s: the torque peaks inside it, not after
    spec.phases[0].metrics_window_s = Some([0.7, 1.0]);
    let run = run_on(&spec, Dampers::at(&Q0), &mut Recorder::default());
    let m = &run.phases[0].metrics;
    let (whole, late) = (m["torque_max_nm"], m["window_torque_max_nm"]);
    eprintln!("torque max: phase {whole:.4}, window [0.7, 1.0] s {late:.4}");
    assert!(late < 0.5 * whole, "{late} vs {whole}");
    // the window's figure is the one of its rows: recompute from the log
    let p = &run.phases[0];
    let t0 = p.span_s.0;
    let tau1 = run.log.find(eda::log::Quantity::JointTorque(0)).unwrap();
    let max = (p.rows.0..p.rows.1)
        .filter(|&k| (0.7 - 1e-9..=1.0 + 1e-9).contains(&(run.log.row(k)[0] - t0)))
        .flat_map(|k| run.log.row(k)[tau1..tau1 + 7].to_vec())
        .fold(0.0f64, |a, x| a.max(x.abs()));
    assert_eq!(late, max);
    // the torque rate and the controller's work, recomputed from the log
    let (t, n) = (run.log.values(eda::log::Quantity::Time), 7);
    let qd1 = run.log.find(eda::log::Quantity::JointVelocity(0)).unwrap();
    let (mut rate, mut work) = (0.0f64, 0.0);
    for k in p.rows.0 + 1..p.rows.1 {
        let (r, r0, dt) = (run.log.row(k), run.log.row(k - 1), t[k] - t[k - 1]);
        for i in 0..n {
            rate = rate.max((r[tau1 + i] - r0[tau1 + i]).abs() / dt);
            work += r[tau1 + i] * r[qd1 + i] * dt;
        }
    }
    assert!(
        (m["torque_rate_max_nm_s"] - rate).abs() <= 1e-9 * rate,
        "{rate}"
    );
    assert!(
        (m["work_j"] - work).abs() <= 1e-9 * work.abs().max(1e-9),
        "{work}"
    );
    assert!(rate > 0.0 && work != 0.0);
    assert!(!run.phases[1].metrics.contains_key("window_torque_max_nm"));
    // a window outside the phase is refused by key
    spec.phases[0].metrics_window_s = Some([0.5, 2.0]);
    let err = check(spec).unwrap_err().to_string();
    assert!(err.contains("phases[0].metrics_window_s"), "{err}");
}

/// What every back end checks before it runs: the task prepared (returns its error).
fn check(spec: TaskSpec) -> Result<PreparedTask, eda_task::TaskError> {
    PreparedTask::new(spec, Backend::Simulator)
}

#[test]
fn the_docs_table_of_metrics_is_the_declared_list() {
    let docs = include_str!("../../../docs/task-files.md");
    let start = "<!-- metrics table: generated from eda_task::metrics::markdown_table() -->\n";
    let (_, rest) = docs
        .split_once(start)
        .expect("the docs mark the metrics table");
    let (table, _) = rest.split_once("<!-- end of metrics table -->").unwrap();
    assert_eq!(
        table,
        eda_task::metrics::markdown_table(),
        "docs/task-files.md's metrics table is not METRICS: paste markdown_table()'s output"
    );
    // every name ends in its unit's suffix, and each is declared once
    let names: std::collections::BTreeSet<_> =
        eda_task::metrics::METRICS.iter().map(|m| m.name).collect();
    assert_eq!(names.len(), eda_task::metrics::METRICS.len());
    for m in eda_task::metrics::METRICS {
        let named = eda_task::metrics::lookup(m.name).unwrap();
        assert!(!named.windowed && named.metric == m);
        let window = eda_task::metrics::lookup(&format!("window_{}", m.name));
        assert_eq!(window.is_some(), m.windowed(), "{}", m.name);
    }
}

/// A task for a real robot has no world's section: `environment`, a tool's `contact` and a
/// calibration file are refused, each naming its key.
#[test]
fn a_real_robots_task_refuses_a_simulated_worlds_keys() {
    let base = "name = \"t\"\n[robot]\ninitial_q_rad = [0.0, 0.5, 0.0, -1.5, 0.0, 1.0, 0.0]\n";
    let phase = "[[phases]]\nname = \"rest\"\nduration_s = 1.0\njoint_damping = 1.0\n";
    let cases = [
        (
            format!("{base}{phase}[environment.table]\nheight_m = 0.1\n"),
            "`environment` describes a simulated world",
        ),
        (
            format!(
                "{base}[[robot.tools]]\nname = \"pen\"\ncontact = {{ kind = \"pen\" }}\n{phase}"
            ),
            "a tool's `contact` is its geometry in a simulated world",
        ),
    ];
    for (text, expected) in cases {
        let e = TaskSpec::from_toml(&text, "t.toml")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("t.toml:") && e.contains(expected), "{e}");
    }
    // an empty section and a tool without contact are a real robot's
    let plain = format!("{base}[environment]\n[[robot.tools]]\nname = \"pen\"\n{phase}");
    check(TaskSpec::from_toml(&plain, "t.toml").unwrap()).unwrap();
    let dir = std::env::temp_dir().join(format!("eda-task-real-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("cal.toml"),
        "[environment.sim]\ntorque_lag_s = 0.002\n",
    )
    .unwrap();
    let task = dir.join("t.toml");
    std::fs::write(&task, format!("{base}calibration = \"cal.toml\"\n{phase}")).unwrap();
    let e = TaskSpec::from_file(&task).unwrap_err().to_string();
    assert!(
        e.contains("robot.calibration: a calibration file fits the simulated arm"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
