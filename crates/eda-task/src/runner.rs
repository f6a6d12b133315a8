//! The phase runner: a task's phases one after the other on any [`Robot`], each phase's
//! controller built from where the robot is, its start checked for continuity or bridged; the
//! settle that finds a simulated start; and the [`World`] hooks through which a simulator adds
//! what a real robot does not have.

use crate::environment::Environment;
use crate::prepared::PreparedTask;
use std::cell::RefCell;
use std::collections::BTreeMap;
use std::sync::atomic::Ordering;

use eda::control::{Controller, Guarded, Limits, PositionActuated, PositionActuation};
use eda::primitives::Primitive;
use eda::robot::{Fault, Robot};
use eda::run::{run, Log, LogStream, RunOptions};
use eda::Model;
use nalgebra::Vector3;

use crate::build::{build_controller, build_trajectory};
use crate::dmp_term::{DrawnPath, TaskCache};
use crate::error::{invalid, TaskError};
use crate::log_metrics::phase_metrics;
use crate::logs::{finish_stream, fit_log, last_state, open_stream, remove_side_logs};
pub use crate::logs::{APPROACH_LOG, HOLD_LOG};
pub use crate::options::{Notices, Progress, TaskOptions, STOP_DAMPING_NMS_PER_RAD};
pub use crate::outcome::{ApproachPlan, HoldResult, PhaseResult, PhasesRun};
use crate::schema::{Actuation, TaskSpec, TermSpec};
use crate::session::{approach, damp, run_hold};
pub use crate::session::{plan_approach, MAX_APPROACH_S};
pub use crate::world::World;

/// What [`run_phases`] does before phase `i`'s first tick, the robot at `q`: build the
/// phase's controller and check that its virtual trajectory starts near the robot (the
/// phase's `max_start_jump_m`, `max_start_angle_rad`, `max_start_joint_rad`) or bridge the jump
/// (`bridge_s`; a shortened run bridges over 0.5 s); refuse it when its sampled loop diverges
/// at q (`crate::stability`, with the back end's delay, when the back end checks each phase as
/// it starts). `eda check` runs it on the first phase. `approached`: phase 0 starts after an
/// approach (which a start too far is blamed on).
pub fn start_phase<E: Environment>(
    task: &PreparedTask<E>,
    i: usize,
    q: &[f64],
    options: &TaskOptions,
    paths: &mut Vec<DrawnPath>,
    cache: &mut TaskCache,
    approached: bool,
) -> Result<Controller, TaskError> {
    let (spec, model) = (task.spec(), task.model());
    let phase = &spec.phases[i];
    let mut c = build_controller(spec, model, i, phase, q, paths, cache)?;
    // a shortened run cuts phases short, so later phases may start away from where they
    // expect: bridge them instead of refusing
    let bridge = phase.bridge_s.or((options.time_scale < 1.0).then_some(0.5));
    match bridge {
        Some(b) => {
            let (dp, _, _) = c.mismatch(0.0, q);
            if dp > phase.max_start_jump_m {
                c.bridge_from(0.0, q, b, Vector3::new(0.0, 0.0, phase.bridge_lift_m))
                    .map_err(|e| invalid(spec, format!("phases[{i}].bridge_s"), e))?;
            }
        }
        None => {
            let (dp, da, dq) = (
                phase.max_start_jump_m,
                phase.max_start_angle_rad,
                phase.max_start_joint_rad,
            );
            if let Err(e) = c.check_continuity(0.0, q, dp, da, dq) {
                // after an approach or a settle the jump is theirs: they did not bring the
                // arm there
                return Err(if i == 0 && approached {
                    invalid(
                        spec,
                        "robot.approach".into(),
                        format!("the approach with phase 0's gains did not bring the arm to phase 0's start ({e}); stiffen phase 0's impedance, lengthen robot.approach_hold_s or widen phase 0's bounds"),
                    )
                } else if i == 0 && spec.robot.initial_q_rad.is_none() {
                    invalid(
                        spec,
                        "robot.settle_s".into(),
                        format!("the settle from robot.home_q_rad with phase 0's gains did not bring the arm to phase 0's start ({e}); check those gains, the home posture and environment.sim"),
                    )
                } else {
                    invalid(spec, format!("phases[{i}].max_start_jump_m"), e)
                });
            }
        }
    }
    let backend = task.backend();
    if backend.checks_at_phase_start() {
        crate::stability::refuse_unstable(spec, i, &mut c, q, backend.delay_periods())?;
    }
    Ok(c)
}

/// Run every phase of a task on `robot` from `start_q`: each phase's controller is built from
/// where the robot is, its start checked for continuity or bridged, and run for the phase's
/// duration; a fault stops the run with the log kept. The same code drives the simulator and a
/// robot over FRI; `world` adds what only the simulator has. `cache` is the task's own
/// ([`PreparedTask::cache_mut`]) or a clone of it.
pub fn run_phases<R: Robot, E: Environment, W: World<R>>(
    task: &PreparedTask<E>,
    robot: &mut Guarded<R>,
    start_q: &[f64],
    options: &TaskOptions,
    world: &mut W,
    cache: &mut TaskCache,
) -> Result<PhasesRun, TaskError> {
    let (spec, model) = (task.spec(), task.model());
    let n = model.dof();
    let mut run = PhasesRun::empty();
    let mut start_q = start_q.to_vec();
    remove_side_logs(options)?;
    if let Some(a) = approach(task, robot, &mut start_q, options, world, cache)? {
        run.approach = Some(a.plan);
        run.approach_log = Some(a.log);
        if a.fault.is_some() {
            run.fault = a.fault;
            return Ok(run);
        }
    }
    // opened once the first phase has started: a refused start writes nothing
    let mut stream: Option<RefCell<LogStream>> = None;
    let mut last_controller = None;
    for i in 0..spec.phases.len() {
        // the last tick of the previous phase: where the robot was, and its q̇ estimate
        let previous = last_state(&run.log, n);
        let q_now = match (world.configuration(robot.inner()), &previous) {
            (Some(q), _) => q,
            (None, Some((q, _))) => q.clone(),
            (None, None) => start_q.clone(),
        };
        let approached = i == 0 && run.approach.is_some();
        let started = start_phase(task, i, &q_now, options, &mut run.paths, cache, approached);
        let c = match started {
            Ok(c) => c,
            // the robot has moved (a phase or the approach ran): damp it and end the run
            // with what it did, as a fault would, instead of dropping it
            Err(e) if (i > 0 || approached) && !options.stop_before_phases => {
                damp(spec, model, robot, options.stop_ramp_s)?;
                let last = |l: &Log| l.rows().checked_sub(1).map(|k| l.row(k)[0]);
                let end_s = last(&run.log)
                    .or(run.approach_log.as_ref().and_then(last))
                    .unwrap_or(0.0);
                run.fault = Some((Fault::PhaseRefused { phase: i }, end_s));
                run.refusal = Some(e.to_string());
                break;
            }
            Err(e) => return Err(e),
        };
        if options.stop_before_phases {
            return Ok(run);
        }
        if let (None, Some(path)) = (&stream, &options.log_path) {
            stream = Some(RefCell::new(open_stream(spec, path, options)?));
        }
        let ticks = PhaseTicks {
            i,
            previous,
            stream: stream.as_ref(),
        };
        let (c, fault) = run_phase(spec, model, robot, options, world, c, ticks, &mut run)?;
        if fault.is_some() {
            run.fault = fault;
            break;
        }
        last_controller = Some(c);
    }
    if let Some(c) = last_controller.filter(|_| run.fault.is_none() && options.hold_s > 0.0) {
        let previous = last_state(&run.log, n);
        let (hold, hold_log) = run_hold(spec, model, robot, c, previous, options)?;
        run.hold = Some(hold);
        run.hold_log = Some(hold_log);
    }
    if let (Some(s), Some(path)) = (&stream, &options.log_path) {
        finish_stream(s, &run.log, path)?;
    }
    add_metrics(spec, options, &run.log, &mut run.phases);
    world.finish(&mut run);
    Ok(run)
}

/// Which phase [`run_phase`] runs, from where: the previous phase's last measured q and q̇
/// estimate, and the stream of the task's log.
struct PhaseTicks<'a> {
    i: usize,
    previous: Option<(Vec<f64>, Vec<f64>)>,
    stream: Option<&'a RefCell<LogStream>>,
}

/// Phase `ticks.i`'s ticks with its started controller `c`, appended to `result`'s log with
/// the phase's result; returns the controller and the fault that ended the phase, if any.
fn run_phase<R: Robot, E: Environment, W: World<R>>(
    spec: &TaskSpec<E>,
    model: &Model,
    robot: &mut Guarded<R>,
    options: &TaskOptions,
    world: &mut W,
    mut c: Controller,
    ticks: PhaseTicks<'_>,
    result: &mut PhasesRun,
) -> Result<(Controller, Option<(Fault, f64)>), TaskError> {
    let (i, phase) = (ticks.i, &spec.phases[ticks.i]);
    world.begin_phase(robot.inner_mut(), i, phase);
    fit_log(spec, options, i, &c, robot, &mut result.log)?;
    let row0 = result.log.rows();
    let excursions0 = robot.limit_excursions();
    if let Some(p) = &options.progress {
        p.ticks.reset();
        p.phase.store(i, Ordering::Relaxed);
    }
    // the q̇ estimate goes on from the previous phase's last tick: no kick at the boundary
    let opts = RunOptions {
        progress: options.progress.as_deref().map(|p| &p.ticks),
        stop: options.stop.as_deref(),
        stream: ticks.stream,
        watch: options.watch.as_deref(),
        continue_from: ticks.previous.as_ref().map(|(q, qd)| (&q[..], &qd[..])),
        ..RunOptions::new(
            phase.duration_s * options.time_scale,
            i,
            spec.velocity_filter_alpha,
        )
    };
    let out = run(robot, &mut c, &opts, &mut result.log)
        .map_err(|e| invalid(spec, format!("phases[{i}]"), e))?;
    if out.fault == Some(Fault::Interrupted) {
        damp(spec, model, robot, options.stop_ramp_s)?;
    }
    // what only the world knows now (its state is the phase's end); the figures after the
    // run, so that nothing heavy runs between two phases' ticks on a real robot
    world.end_phase(robot.inner(), i);
    result.paths_after_phase.push(result.paths.len());
    let span_s = span(&result.log, row0, robot.period_s(), out.end_time_s);
    let mut metrics = BTreeMap::new();
    if spec.robot.joint_limits.policy == eda::control::LimitPolicy::Warn {
        let ticks = robot.limit_excursions() - excursions0;
        metrics.insert(crate::metrics::JOINT_LIMIT_EXCURSIONS.key(), ticks as f64);
    }
    result.phases.push(PhaseResult {
        name: phase.name.clone(),
        span_s,
        rows: (row0, result.log.rows()),
        metrics,
    });
    Ok((c, out.fault.map(|f| (f, out.end_time_s))))
}

/// The robot time a phase's rows span (from its first tick to a period after its last).
fn span(log: &Log, row0: usize, period_s: f64, end_s: f64) -> (f64, f64) {
    if log.rows() > row0 {
        (log.row(row0)[0], log.row(log.rows() - 1)[0] + period_s)
    } else {
        (end_s, end_s)
    }
}

/// Each phase's metrics from the log (beside what the loop recorded, such as the joint-limit
/// excursions), and over its `metrics_window_s` as `window_…`.
fn add_metrics<E: Environment>(
    spec: &TaskSpec<E>,
    options: &TaskOptions,
    log: &Log,
    phases: &mut [PhaseResult],
) {
    for (p, spec_p) in phases.iter_mut().zip(&spec.phases) {
        p.metrics.extend(phase_metrics(log, p.rows.0, p.rows.1));
        if let Some(w) = spec_p.metrics_window_s {
            // rows whose phase time lies in the window (the phase's time runs scaled)
            let (from, to) = (w[0] * options.time_scale, w[1] * options.time_scale);
            let t0 = p.span_s.0;
            let inside = |k: &usize| {
                let t = log.row(*k)[0] - t0;
                t >= from - 1e-9 && t <= to + 1e-9
            };
            let rows: Vec<usize> = (p.rows.0..p.rows.1).filter(inside).collect();
            if let (Some(&a), Some(&b)) = (rows.first(), rows.last()) {
                for (k, v) in phase_metrics(log, a, b + 1) {
                    p.metrics.insert(format!("window_{k}"), v);
                }
            }
        }
    }
}

/// Settle `robot`, standing at the home posture, at the first virtual pose of phase 0 with
/// phase 0's own gains, for `robot.settle_s`; returns where it ends (the simulated start of a
/// task whose file gives no `initial_q_rad`).
pub fn settle<R: Robot, E: Environment, W: World<R>>(
    task: &PreparedTask<E>,
    robot: &mut R,
    world: &mut W,
    cache: &mut TaskCache,
) -> Result<Vec<f64>, TaskError> {
    let (spec, model) = (task.spec(), task.model());
    let home = task.start_guess().to_vec();
    let first = &spec.phases[0];
    // the same elements, every trajectory frozen at its value at t = 0
    // (the phase's own controller is built, and fully checked, when the phase starts)
    let mut frozen = first.clone();
    for (k, p) in frozen.position.iter_mut().enumerate() {
        if p.trajectory.is_empty() {
            continue; // a pure damper holds where it is
        }
        let x0 = build_trajectory(
            spec,
            &format!("phases[0].position[{k}]"),
            &p.trajectory,
            spec.control_period_s,
            &mut Vec::new(),
            cache,
        )?;
        let start = x0.eval(0.0).position;
        p.trajectory = vec![TermSpec::Constant {
            position_m: [start.x, start.y, start.z],
        }];
    }
    for o in &mut frozen.orientation {
        o.turn = None;
    }
    frozen.joint_impedance.clear();
    let mut c = build_controller(spec, model, 0, &frozen, &home, &mut Vec::new(), cache)?;
    world.begin_phase(robot, 0, first);
    let mut log = Log::for_run(&c, robot);
    let opts = RunOptions::new(spec.robot.settle_s, 0, spec.velocity_filter_alpha);
    let out = run(robot, &mut c, &opts, &mut log)
        .map_err(|e| invalid(spec, "robot.settle_s".into(), e))?;
    if let Some(f) = out.fault {
        return Err(invalid(
            spec,
            "robot.settle_s".into(),
            format!("settling from robot.home_q_rad with phase 0's gains faulted at t = {:.3} s: {f}; check those gains, the home posture and environment.sim (friction, substeps)", out.end_time_s),
        ));
    }
    Ok(match world.configuration(robot) {
        Some(q) => q,
        None => last_state(&log, model.dof()).map_or(home, |(q, _)| q),
    })
}

/// [`run_phases`] on `robot` guarded by the model's limits ([`guarded`]), the robot handed back
/// afterwards (a network robot's session report); nothing here parses or learns, so it may
/// start while the robot is already commanding (FRI, FCI).
pub fn run_guarded<R: Robot, E: Environment, W: World<R>>(
    task: &PreparedTask<E>,
    robot: R,
    start_q: &[f64],
    options: &TaskOptions,
    world: &mut W,
    cache: &mut TaskCache,
) -> Result<(PhasesRun, R), TaskError> {
    let mut robot = guarded(task, robot)?;
    let run = run_phases(task, &mut robot, start_q, options, world, cache)?;
    Ok((run, robot.into_inner()))
}

/// The robot's own limits guard every run: a fault stops it with the log kept.
pub fn guarded<R: Robot, E: Environment>(
    task: &PreparedTask<E>,
    robot: R,
) -> Result<Guarded<R>, TaskError> {
    let (spec, model) = (task.spec(), task.model());
    let limits = Limits {
        position_policy: spec.robot.joint_limits.policy,
        ..Limits::from_model(model)
    };
    Guarded::new(robot, limits).map_err(|e| invalid(spec, "robot".into(), e))
}

/// `robot` driven through positions as the task's `actuation` says (one semi-implicit model
/// step per period; the external torque added for `position_admittance`).
pub fn position_actuated<R: eda::robot::PositionRobot, E: Environment>(
    task: &PreparedTask<E>,
    robot: R,
) -> Result<PositionActuated<R>, TaskError> {
    let (spec, model) = (task.spec(), task.model());
    let map = PositionActuation::new(model, spec.control_period_s, 1)
        .map_err(|e| invalid(spec, "control_period_s".into(), e))?;
    let robot = PositionActuated::new(robot, map);
    Ok(match spec.actuation {
        Actuation::PositionAdmittance => robot.with_external_torque(),
        _ => robot,
    })
}
