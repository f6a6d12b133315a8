//! A session's start and end around the phases: the approach from where the robot stands to
//! phase 0's first virtual pose, and the hold of the last phase's final impedance.

use crate::environment::Environment;
use crate::prepared::PreparedTask;
use eda::control::{Controller, Guarded};
use eda::robot::{Fault, Robot};
use eda::run::{run, Log, RunOptions};
use eda::Model;
use nalgebra::Vector3;

use crate::dmp_term::TaskCache;
use crate::error::{invalid, TaskError};
use crate::logs::{finish_stream, last_state, side_stream, APPROACH_LOG, HOLD_LOG};
use crate::options::{TaskOptions, STOP_DAMPING_NMS_PER_RAD};
use crate::outcome::{ApproachPlan, HoldResult};
use crate::schema::{Approach, TaskSpec};
use crate::world::World;

/// The longest approach (s): a robot farther than this from its task's start is refused.
pub const MAX_APPROACH_S: f64 = 120.0;

/// Peak over mean speed of a minimum-jerk move (15/8).
const MINIMUM_JERK_PEAK: f64 = 1.875;

/// The approach phase 0 needs from q (`robot.approach = "move"`, no `bridge_s` on phase 0,
/// a start beyond phase 0's bounds), or `None`; an approach longer than [`MAX_APPROACH_S`] is
/// refused. `c` is phase 0's controller built at q.
pub fn plan_approach<E: Environment>(
    spec: &TaskSpec<E>,
    c: &mut Controller,
    q: &[f64],
) -> Result<Option<ApproachPlan>, TaskError> {
    let p = &spec.phases[0];
    if spec.robot.approach == Approach::Refuse || p.bridge_s.is_some() {
        return Ok(None);
    }
    let (dp, da, dq) = c.mismatch(0.0, q);
    if dp <= p.max_start_jump_m && da <= p.max_start_angle_rad && dq <= p.max_start_joint_rad {
        return Ok(None);
    }
    let r = &spec.robot;
    let duration_s = (MINIMUM_JERK_PEAK
        * (dp / r.approach_speed_m_s).max(da.max(dq) / r.approach_speed_rad_s))
    .max(0.5);
    let plan = ApproachPlan {
        position_m: dp,
        angle_rad: da,
        joint_rad: dq,
        duration_s,
        hold_s: r.approach_hold_s,
    };
    if duration_s > MAX_APPROACH_S {
        return Err(invalid(
            spec,
            "robot.approach".into(),
            format!("{plan}: longer than {MAX_APPROACH_S} s; bring the robot nearer phase 0's start, raise approach_speed_m_s / approach_speed_rad_s, or set approach = \"refuse\""),
        ));
    }
    Ok(Some(plan))
}

/// An approach that ran: its plan, the fault that stopped it (with its robot time), and its
/// log (the task log's columns; streamed to [`APPROACH_LOG`] beside the task's log).
#[derive(Debug)]
pub(crate) struct ApproachRun {
    pub plan: ApproachPlan,
    pub fault: Option<(Fault, f64)>,
    pub log: Log,
}

/// Run the approach on `robot` with phase 0's controller `c` (built at q): every reference
/// held at its start, bridged from q over the plan's duration, then held. Returns the fault
/// that ended it, if any, with its time, and its log.
fn run_approach<R: Robot, E: Environment>(
    spec: &TaskSpec<E>,
    model: &Model,
    robot: &mut Guarded<R>,
    mut c: Controller,
    plan: &ApproachPlan,
    q: &[f64],
    options: &TaskOptions,
) -> Result<ApproachRun, TaskError> {
    let key = || "robot.approach".to_owned();
    c.freeze_at(0.0);
    let lift = Vector3::new(0.0, 0.0, spec.phases[0].bridge_lift_m);
    c.bridge_from(0.0, q, plan.duration_s, lift)
        .map_err(|e| invalid(spec, key(), e))?;
    let mut log = Log::for_run(&c, robot);
    let stream = side_stream(spec, options, APPROACH_LOG)?;
    let opts = RunOptions {
        stop: options.stop.as_deref(),
        stream: stream.as_ref().map(|(s, _)| s),
        watch: options.watch.as_deref(),
        ..RunOptions::new(plan.duration_s + plan.hold_s, 0, spec.velocity_filter_alpha)
    };
    let out = run(robot, &mut c, &opts, &mut log).map_err(|e| invalid(spec, key(), e))?;
    if let Some((s, path)) = &stream {
        finish_stream(s, &log, path)?;
    }
    if out.fault == Some(Fault::Interrupted) {
        damp(spec, model, robot, options.stop_ramp_s)?;
    }
    Ok(ApproachRun {
        plan: *plan,
        fault: out.fault.map(|f| (f, out.end_time_s)),
        log,
    })
}

/// After the last phase: its controller `c`, every reference held where it ended, for up to
/// `options.hold_s`, the q̇ estimate continued from `previous`. Its log (the task log's
/// columns) is returned and streamed to [`HOLD_LOG`] beside the task's log.
pub(crate) fn run_hold<R: Robot, E: Environment>(
    spec: &TaskSpec<E>,
    model: &Model,
    robot: &mut Guarded<R>,
    mut c: Controller,
    previous: Option<(Vec<f64>, Vec<f64>)>,
    options: &TaskOptions,
) -> Result<(HoldResult, Log), TaskError> {
    let last = spec.phases.len() - 1;
    c.freeze_at(spec.phases[last].duration_s * options.time_scale);
    let mut log = Log::for_run(&c, robot);
    let stream = side_stream(spec, options, HOLD_LOG)?;
    let opts = RunOptions {
        stop: options.stop.as_deref(),
        stream: stream.as_ref().map(|(s, _)| s),
        watch: options.watch.as_deref(),
        continue_from: previous.as_ref().map(|(q, qd)| (&q[..], &qd[..])),
        ..RunOptions::new(options.hold_s, last, spec.velocity_filter_alpha)
    };
    let out = run(robot, &mut c, &opts, &mut log).map_err(|e| invalid(spec, "hold".into(), e))?;
    if let Some((s, path)) = &stream {
        finish_stream(s, &log, path)?;
    }
    let held = log.rows() as f64 * robot.period_s();
    let ended = match out.fault {
        None => format!("hold_s ({} s) elapsed", options.hold_s),
        Some(Fault::Stopped) => "the robot ended the session".into(),
        Some(Fault::Interrupted) => {
            damp(spec, model, robot, options.stop_ramp_s)?;
            "stopped from outside".into()
        }
        Some(f) => format!("fault: {f}"),
    };
    Ok((
        HoldResult {
            duration_s: held,
            ended,
        },
        log,
    ))
}

/// The approach before phase 0, when it needs one: planned from where the robot stands
/// (`start_q`, updated to where the approach ends), announced, run.
pub(crate) fn approach<R: Robot, E: Environment, W: World<R>>(
    task: &PreparedTask<E>,
    robot: &mut Guarded<R>,
    start_q: &mut Vec<f64>,
    options: &TaskOptions,
    world: &mut W,
    cache: &mut TaskCache,
) -> Result<Option<ApproachRun>, TaskError> {
    let (spec, model) = (task.spec(), task.model());
    if let Some(q) = world.configuration(robot.inner()) {
        *start_q = q;
    }
    let mut c = crate::build::phase_controller(spec, model, 0, start_q, cache)?;
    let Some(plan) = plan_approach(spec, &mut c, start_q)? else {
        return Ok(None);
    };
    if let Some(n) = &options.notices {
        (n.0)(&plan.to_string());
    }
    let backend = task.backend();
    if backend.checks_at_phase_start() {
        crate::stability::refuse_unstable(spec, 0, &mut c, start_q, backend.delay_periods())?;
    }
    world.begin_phase(robot.inner_mut(), 0, &spec.phases[0]);
    let ran = run_approach(spec, model, robot, c, &plan, start_q, options)?;
    let end = last_state(&ran.log, model.dof()).map(|(q, _)| q);
    if let Some(q) = world.configuration(robot.inner()).or(end) {
        *start_q = q;
    }
    Ok(Some(ran))
}

/// After a stop from outside: joint damping alone for `ramp_s` (the robot keeps being
/// answered, and slows), not logged.
pub(crate) fn damp<R: Robot, E: Environment>(
    spec: &TaskSpec<E>,
    model: &Model,
    robot: &mut Guarded<R>,
    ramp_s: f64,
) -> Result<(), TaskError> {
    if ramp_s.is_nan() || ramp_s <= 0.0 {
        return Ok(());
    }
    let mut c = Controller::new(model.clone());
    let b = nalgebra::DMatrix::identity(model.dof(), model.dof()) * STOP_DAMPING_NMS_PER_RAD;
    c.add_joint_damping(b)
        .map_err(|e| invalid(spec, "stop".into(), e))?;
    let mut scratch = Log::for_run(&c, robot);
    let opts = RunOptions::new(ramp_s, 0, spec.velocity_filter_alpha);
    run(robot, &mut c, &opts, &mut scratch).map_err(|e| invalid(spec, "stop".into(), e))?;
    Ok(())
}
