//! A session's start and end around the phases: the approach from where the robot stands to
//! phase 0's first virtual pose, and the hold of the last phase's final impedance.

use eda::control::{Controller, Guarded};
use eda::robot::{Fault, Robot};
use eda::run::{run, Log, RunOptions};
use eda::Model;
use nalgebra::Vector3;

use crate::dmp_term::TaskCache;
use crate::load::{invalid, TaskError};
use crate::logs::{finish_stream, last_state, side_stream};
use crate::runner::{damp, TaskOptions, World};
use crate::schema::{Approach, TaskSpec};

/// The move from where the robot stands to phase 0's first virtual pose (`robot.approach`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ApproachPlan {
    /// How far the first virtual position is from the measured one (m).
    pub position_m: f64,
    /// How far the first orientation reference is (rad).
    pub angle_rad: f64,
    /// How far the first joint reference is (rad, the largest joint).
    pub joint_rad: f64,
    /// The minimum-jerk move's duration (s).
    pub duration_s: f64,
    /// The hold at the start before phase 0 (s).
    pub hold_s: f64,
}

/// The longest approach (s): a robot farther than this from its task's start is refused.
pub const MAX_APPROACH_S: f64 = 120.0;

/// Peak over mean speed of a minimum-jerk move (15/8).
const MINIMUM_JERK_PEAK: f64 = 1.875;

impl std::fmt::Display for ApproachPlan {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "approach: phase 0 starts {:.3} m, {:.3} rad (orientation), {:.3} rad (joints) away from the measured pose; a minimum-jerk move there over {:.2} s, then {:.2} s of hold",
            self.position_m, self.angle_rad, self.joint_rad, self.duration_s, self.hold_s
        )
    }
}

/// How the hold after the last phase ended.
#[derive(Clone, Debug, PartialEq)]
pub struct HoldResult {
    /// How long it held (s).
    pub duration_s: f64,
    /// Why it ended: the robot ended the session, `hold_s` elapsed, a stop, or a fault.
    pub ended: String,
}

/// The approach phase 0 needs from q (`robot.approach = "move"`, no `bridge_s` on phase 0,
/// a start beyond phase 0's bounds), or `None`; an approach longer than [`MAX_APPROACH_S`] is
/// refused. `c` is phase 0's controller built at q.
pub fn plan_approach(
    spec: &TaskSpec,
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

/// The file beside the task's log that the approach streams to.
pub const APPROACH_LOG: &str = "approach.csv";

/// The file beside the task's log that the hold streams to.
pub const HOLD_LOG: &str = "hold.csv";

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
fn run_approach<R: Robot>(
    spec: &TaskSpec,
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
pub(crate) fn run_hold<R: Robot>(
    spec: &TaskSpec,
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
pub(crate) fn approach<R: Robot, W: World<R>>(
    task: &crate::PreparedTask,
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
