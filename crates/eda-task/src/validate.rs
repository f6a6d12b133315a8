//! What can be checked of a task without building anything: periods, durations, phases and
//! their tools, the scene's values.

use eda::dmp::MAX_BASIS;
use eda::Model;

use crate::environment::{Contact, Environment, WorldError};
use crate::error::{finite, invalid, num, TaskError};
use crate::schema::{CheckSpec, DmpTermSpec, PhaseSpec, TaskSpec, TermSpec};

/// The shortest and the longest control period (s) a task may ask for.
pub const CONTROL_PERIOD_RANGE_S: (f64, f64) = (1e-5, 0.1);

/// The most control ticks a run may have, settle included (its log is kept in memory: about
/// 0.5 GB at this count).
pub const MAX_TICKS: f64 = 1e6;

pub use crate::limits::{
    APPROACH_BOUNDS, MAX_DAMPING, MAX_DMP_SAMPLES, MAX_PHASE_S, MAX_STIFFNESS, MAX_TOOL_OFFSET_M,
};

/// The most phases a task may have (each is validated, built and checked for stability).
pub const MAX_PHASES: usize = 1000;

/// The longest task name (it names the output folder).
pub const MAX_NAME_LEN: usize = 100;

/// Check the values parsing cannot, before anything is built or allocated: the name (a plain
/// folder name), the control period (within [`CONTROL_PERIOD_RANGE_S`]), every duration
/// (positive, at most [`MAX_PHASE_S`], at most [`MAX_TICKS`] ticks in all), a velocity filter
/// in (0, 1], at least one phase, the start-jump and bridge keys, phase tools among
/// `robot.tools`, every number of every trajectory term (finite, and bounded where it sizes
/// something), the tools' placements, the checks, and the scene's values (tools' contact
/// geometry, table, canvas, simulator settings).
pub fn validate<E: Environment>(spec: &TaskSpec<E>) -> Result<(), TaskError> {
    check_name(spec)?;
    let (lo, hi) = CONTROL_PERIOD_RANGE_S;
    let period = spec.control_period_s;
    if !(period.is_finite() && (lo..=hi).contains(&period)) {
        return Err(invalid(
            spec,
            "control_period_s".into(),
            format!("{} s must be between {lo:e} s and {hi} s", num(period)),
        ));
    }
    if !(spec.velocity_filter_alpha > 0.0 && spec.velocity_filter_alpha <= 1.0) {
        return Err(invalid(
            spec,
            "velocity_filter_alpha".into(),
            "must be in (0, 1]",
        ));
    }
    if spec.phases.is_empty() {
        return Err(invalid(
            spec,
            "phases".into(),
            "a task needs at least one phase",
        ));
    }
    duration(spec, "robot.settle_s", spec.robot.settle_s)?;
    check_approach(spec)?;
    check_joint_limits(spec)?;
    if spec.phases.len() > MAX_PHASES {
        return Err(invalid(
            spec,
            "phases".into(),
            format!(
                "{} phases are more than the {MAX_PHASES} a task may have",
                spec.phases.len()
            ),
        ));
    }
    let mut ticks = spec.robot.settle_s / period;
    let mut names = std::collections::HashMap::with_capacity(spec.phases.len());
    for (i, p) in spec.phases.iter().enumerate() {
        // checks, reports and logs name phases: one name, one phase
        if let Some(j) = names.insert(p.name.as_str(), i) {
            return Err(invalid(
                spec,
                format!("phases[{i}].name"),
                format!("{:?} is also phases[{j}]'s name: each phase needs a name of its own (checks and reports name phases)", p.name),
            ));
        }
        duration(spec, &format!("phases[{i}].duration_s"), p.duration_s)?;
        ticks += p.duration_s / period;
        check_phase(spec, i, p)?;
    }
    if ticks > MAX_TICKS {
        return Err(invalid(
            spec,
            "control_period_s".into(),
            format!(
                "the settle and the phases are {ticks:.3e} control ticks at {period} s, more than {MAX_TICKS:e}: shorten them or lengthen the period"
            ),
        ));
    }
    for (i, t) in spec.robot.tools.iter().enumerate() {
        let key = format!("robot.tools[{i}]");
        finite(spec, &format!("{key}.offset_m"), &t.offset_m)?;
        let reach = t.offset_m.iter().map(|x| x * x).sum::<f64>().sqrt();
        if reach > MAX_TOOL_OFFSET_M {
            return Err(invalid(
                spec,
                format!("{key}.offset_m"),
                format!("the tool's point is {reach:.3} m from its parent frame, more than {MAX_TOOL_OFFSET_M} m"),
            ));
        }
        finite(spec, &format!("{key}.rpy_rad"), &t.rpy_rad)?;
        t.contact
            .validate()
            .map_err(|e| invalid(spec, format!("{key}.contact"), e))?;
    }
    spec.environment
        .validate()
        .map_err(|e: WorldError| spec.world_invalid(&e.key, e.message))?;
    for (i, c) in spec.checks.iter().enumerate() {
        check_bounds(spec, &format!("checks[{i}]"), c)?;
    }
    // the envelope of every numeric key, after the checks that say what a key means
    crate::ranges::check(spec)
}

fn check_approach<E: Environment>(spec: &TaskSpec<E>) -> Result<(), TaskError> {
    let r = &spec.robot;
    let (v, w, h) = APPROACH_BOUNDS;
    let within = |key: &str, x: f64, max: f64, zero_ok: bool| {
        let ok = x.is_finite() && x <= max && (x > 0.0 || (zero_ok && x == 0.0));
        if ok {
            Ok(())
        } else {
            Err(invalid(
                spec,
                format!("robot.{key}"),
                format!(
                    "{} must be {} and at most {max}",
                    num(x),
                    if zero_ok { "zero or more" } else { "positive" }
                ),
            ))
        }
    };
    within("approach_speed_m_s", r.approach_speed_m_s, v, false)?;
    within("approach_speed_rad_s", r.approach_speed_rad_s, w, false)?;
    within("approach_hold_s", r.approach_hold_s, h, true)
}

/// The barrier's bounds: zone (0, 0.5] rad, k [0, 1000] N·m, damping [0, 100] N·m·s/rad.
pub const BARRIER_BOUNDS: (f64, f64, f64) = (0.5, 1000.0, 100.0);

fn check_joint_limits<E: Environment>(spec: &TaskSpec<E>) -> Result<(), TaskError> {
    let j = &spec.robot.joint_limits;
    let (zmax, kmax, bmax) = BARRIER_BOUNDS;
    let bad = |key: &str, v: f64, what: &str| {
        invalid(
            spec,
            format!("robot.joint_limits.{key}"),
            format!("{} must be {what}", num(v)),
        )
    };
    if let Some(z) = j.barrier_zone_rad {
        if !(z > 0.0 && z <= zmax) {
            return Err(bad(
                "barrier_zone_rad",
                z,
                &format!("positive and at most {zmax} rad"),
            ));
        }
    }
    if !(j.barrier_stiffness_nm >= 0.0 && j.barrier_stiffness_nm <= kmax) {
        return Err(bad(
            "barrier_stiffness_nm",
            j.barrier_stiffness_nm,
            &format!("from 0 to {kmax} N·m"),
        ));
    }
    if !(j.barrier_damping_nms_per_rad >= 0.0 && j.barrier_damping_nms_per_rad <= bmax) {
        return Err(bad(
            "barrier_damping_nms_per_rad",
            j.barrier_damping_nms_per_rad,
            &format!("from 0 to {bmax} N·m·s/rad"),
        ));
    }
    Ok(())
}

/// The name names a folder inside the output folder: no separators, no `..`, no NUL.
fn check_name<E: Environment>(spec: &TaskSpec<E>) -> Result<(), TaskError> {
    let name = &spec.name;
    let bad = name.is_empty()
        || name.len() > MAX_NAME_LEN
        || name == "."
        || name == ".."
        || name
            .chars()
            .any(|c| c == '/' || c == '\\' || c == '\0' || c.is_control());
    if bad {
        return Err(invalid(
            spec,
            "name".into(),
            format!(
                "{name:?} must be a plain folder name (1 to {MAX_NAME_LEN} characters, no '/', '\\', '..' or control characters)"
            ),
        ));
    }
    Ok(())
}

/// A duration: finite, positive, at most [`MAX_PHASE_S`].
fn duration<E: Environment>(spec: &TaskSpec<E>, key: &str, v: f64) -> Result<(), TaskError> {
    if v.is_finite() && v > 0.0 && v <= MAX_PHASE_S {
        Ok(())
    } else {
        Err(invalid(
            spec,
            key.into(),
            format!("{} s must be positive and at most {MAX_PHASE_S} s", num(v)),
        ))
    }
}

/// A phase's own keys: the start jump, the bridge, the tool, every term's numbers.
fn check_phase<E: Environment>(
    spec: &TaskSpec<E>,
    i: usize,
    p: &PhaseSpec,
) -> Result<(), TaskError> {
    let key = |k: &str| format!("phases[{i}].{k}");
    if !(p.max_start_jump_m.is_finite() && p.max_start_jump_m >= 0.0) {
        return Err(invalid(
            spec,
            key("max_start_jump_m"),
            format!("{} m must be finite and not negative", p.max_start_jump_m),
        ));
    }
    for (name, v) in [
        ("max_start_angle_rad", p.max_start_angle_rad),
        ("max_start_joint_rad", p.max_start_joint_rad),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(invalid(
                spec,
                key(name),
                format!("{v} rad must be finite and not negative"),
            ));
        }
    }
    if let Some(b) = p.bridge_s {
        if !(b.is_finite() && b > 0.0 && b <= p.duration_s) {
            return Err(invalid(
                spec,
                key("bridge_s"),
                format!("{b} s must be positive and at most the phase's duration_s"),
            ));
        }
    }
    if !(p.bridge_lift_m.is_finite() && p.bridge_lift_m >= 0.0) {
        return Err(invalid(
            spec,
            key("bridge_lift_m"),
            format!("{} m must be finite and not negative", p.bridge_lift_m),
        ));
    }
    if let Some(t) = &p.tool {
        if !spec.robot.tools.iter().any(|x| &x.name == t) {
            return Err(invalid(
                spec,
                key("tool"),
                format!("'{t}' is not one of robot.tools"),
            ));
        }
    }
    for (k, e) in p.position.iter().enumerate() {
        if e.trajectory.is_empty() && !crate::validate_gains::gain_is_zero(&e.stiffness) {
            return Err(invalid(
                spec,
                key(&format!("position[{k}].trajectory")),
                "a position element with stiffness needs a trajectory (only a pure damper, stiffness = 0, may leave it out)",
            ));
        }
        for (j, term) in e.trajectory.iter().enumerate() {
            check_term(spec, &key(&format!("position[{k}].trajectory[{j}]")), term)?;
        }
    }
    if let Some([a, b]) = p.metrics_window_s {
        if !(a.is_finite() && b.is_finite() && 0.0 <= a && a < b && b <= p.duration_s) {
            return Err(invalid(
                spec,
                key("metrics_window_s"),
                format!("[{}, {}] must be a span [from, to] of phase time with 0 ≤ from < to ≤ duration_s ({} s)", num(a), num(b), p.duration_s),
            ));
        }
    }
    crate::validate_gains::check_gains(spec, i, p)
}

/// A trajectory term's numbers: finite; a DMP's sizes bounded before anything is allocated.
/// A term's own numbers: finite, and bounded where they size something.
pub(crate) fn check_term<E: Environment>(
    spec: &TaskSpec<E>,
    key: &str,
    term: &TermSpec,
) -> Result<(), TaskError> {
    match term {
        TermSpec::Constant { position_m } => finite(spec, &format!("{key}.position_m"), position_m),
        TermSpec::Submovement {
            start_s,
            duration_s,
            from_m,
            to_m,
            amplitude_m,
            ..
        } => {
            finite(spec, &format!("{key}.start_s"), &[*start_s])?;
            finite(spec, &format!("{key}.duration_s"), &[*duration_s])?;
            for (name, v) in [
                ("from_m", from_m),
                ("to_m", to_m),
                ("amplitude_m", amplitude_m),
            ] {
                if let Some(v) = v {
                    finite(spec, &format!("{key}.{name}"), v)?;
                }
            }
            Ok(())
        }
        TermSpec::Oscillation {
            radius_m,
            radius2_m,
            omega_rad_s,
            phase_rad,
            start_s,
            stop_s,
            ramp_s,
            ..
        } => {
            let all = [
                *radius_m,
                radius2_m.unwrap_or(0.0),
                *omega_rad_s,
                *phase_rad,
                *start_s,
                stop_s.unwrap_or(0.0),
                *ramp_s,
            ];
            finite(spec, key, &all)
        }
        TermSpec::Dmp(d) => check_dmp(spec, key, d),
        TermSpec::Sampled { speed, start_s, .. } => {
            finite(spec, &format!("{key}.speed"), &[*speed])?;
            finite(spec, &format!("{key}.start_s"), &[*start_s])
        }
    }
}

fn check_dmp<E: Environment>(
    spec: &TaskSpec<E>,
    key: &str,
    d: &DmpTermSpec,
) -> Result<(), TaskError> {
    finite(spec, &format!("{key}.centre_m"), &d.centre_m)?;
    finite(spec, &format!("{key}.start_s"), &[d.start_s])?;
    if d.start_s < 0.0 {
        return Err(invalid(
            spec,
            format!("{key}.start_s"),
            "must not be negative",
        ));
    }
    duration(spec, &format!("{key}.duration_s"), d.duration_s)?;
    if let Some(w) = d.smooth_window_s {
        if !(w.is_finite() && w > 0.0 && w <= d.duration_s) {
            return Err(invalid(
                spec,
                format!("{key}.smooth_window_s"),
                format!(
                    "{} s must be positive and at most the term's duration_s",
                    num(w)
                ),
            ));
        }
    }
    if let Some(p) = d.samples {
        if !(5..=MAX_DMP_SAMPLES).contains(&p) {
            return Err(invalid(
                spec,
                format!("{key}.samples"),
                format!("{p} must be 5 to {MAX_DMP_SAMPLES}"),
            ));
        }
    }
    let n = d.dmp.n_basis;
    if !(1..=MAX_BASIS).contains(&n) || d.samples.is_some_and(|p| n > p) {
        return Err(invalid(
            spec,
            format!("{key}.dmp.n_basis"),
            format!("{n} must be 1 to {MAX_BASIS}, and at most the samples"),
        ));
    }
    Ok(())
}

/// A check names a phase of the task and has finite, ordered bounds.
fn check_bounds<E: Environment>(
    spec: &TaskSpec<E>,
    key: &str,
    c: &CheckSpec,
) -> Result<(), TaskError> {
    let Some(phase) = spec.phases.iter().find(|p| p.name == c.phase) else {
        return Err(invalid(
            spec,
            format!("{key}.phase"),
            format!("'{}' is not the name of a phase", c.phase),
        ));
    };
    crate::metrics::known_phase_metric(phase, &c.metric)
        .map_err(|e| invalid(spec, format!("{key}.metric"), e))?;
    for (name, v) in [("min", c.min), ("max", c.max)] {
        if v.is_some_and(|v| !v.is_finite()) {
            return Err(invalid(spec, format!("{key}.{name}"), "must be finite"));
        }
    }
    match (c.min, c.max) {
        (None, None) => Err(invalid(spec, key.to_owned(), "give min, max or both")),
        (Some(lo), Some(hi)) if lo > hi => Err(invalid(
            spec,
            format!("{key}.min"),
            format!("{lo} is above max = {hi}"),
        )),
        _ => Ok(()),
    }
}

/// The configuration a run starts from before settling: `initial_q_rad`, else
/// `home_q_rad`, else zeros; each given one checked against the model (its length, finite,
/// within the joint limits) under its own key.
pub fn start_guess<E: Environment>(
    spec: &TaskSpec<E>,
    model: &Model,
) -> Result<Vec<f64>, TaskError> {
    let robot = &spec.robot;
    for (key, q) in [
        ("robot.initial_q_rad", &robot.initial_q_rad),
        ("robot.home_q_rad", &robot.home_q_rad),
    ] {
        if let Some(q) = q {
            within_limits(spec, model, key, q)?;
        }
    }
    Ok(robot
        .initial_q_rad
        .clone()
        .or_else(|| robot.home_q_rad.clone())
        .unwrap_or_else(|| vec![0.0; model.dof()]))
}

/// `q` has the model's joint count, finite entries within the joint limits.
pub fn within_limits<E: Environment>(
    spec: &TaskSpec<E>,
    model: &Model,
    key: &str,
    q: &[f64],
) -> Result<(), TaskError> {
    model
        .check_vector("it", q)
        .map_err(|e| invalid(spec, key.into(), e))?;
    let joints = model.joints();
    match (0..q.len()).find(|&i| q[i] < joints[i].lower || q[i] > joints[i].upper) {
        None => Ok(()),
        Some(i) => Err(invalid(
            spec,
            key.into(),
            format!(
                "joint {} at {} rad is outside its limits [{}, {}] rad",
                i + 1,
                q[i],
                joints[i].lower,
                joints[i].upper
            ),
        )),
    }
}
