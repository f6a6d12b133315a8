//! What can be checked of a task without building anything: periods, durations, phases and
//! their tools, the scene's values.

use eda::Model;

use crate::load::{invalid, TaskError};
use crate::schema::{CheckSpec, TaskSpec};

/// The longest phase (s) a simulated run accepts (its log is kept in memory).
pub const MAX_PHASE_S: f64 = 600.0;

/// Check the values parsing cannot: a positive control period and phase durations, a
/// velocity filter in (0, 1], at least one phase, phase tools among `robot.tools`, and the
/// scene's values (tools' contact geometry, table, canvas, simulator settings).
pub fn validate(spec: &TaskSpec) -> Result<(), TaskError> {
    let pos = |k: &str, v: f64| {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(invalid(spec, k.into(), format!("{v} must be positive")))
        }
    };
    pos("control_period_s", spec.control_period_s)?;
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
    for (i, t) in spec.robot.tools.iter().enumerate() {
        t.contact
            .validate()
            .map_err(|e| invalid(spec, format!("robot.tools[{i}].contact"), e))?;
    }
    let env = &spec.environment;
    if let Some(t) = &env.table {
        t.validate()
            .map_err(|e| invalid(spec, "environment.table".into(), e))?;
    }
    if let Some(c) = &env.canvas {
        c.validate()
            .map_err(|e| invalid(spec, "environment.canvas".into(), e))?;
    }
    env.sim
        .validate()
        .map_err(|e| invalid(spec, "environment.sim".into(), e))?;
    for (i, p) in spec.phases.iter().enumerate() {
        pos(&format!("phases[{i}].duration_s"), p.duration_s)?;
        if let Some(t) = &p.tool {
            if !spec.robot.tools.iter().any(|x| &x.name == t) {
                return Err(invalid(
                    spec,
                    format!("phases[{i}].tool"),
                    format!("'{t}' is not one of robot.tools"),
                ));
            }
        }
    }
    for (i, c) in spec.checks.iter().enumerate() {
        check_bounds(spec, &format!("checks[{i}]"), c)?;
    }
    Ok(())
}

/// A check names a phase of the task and has finite, ordered bounds.
fn check_bounds(spec: &TaskSpec, key: &str, c: &CheckSpec) -> Result<(), TaskError> {
    if !spec.phases.iter().any(|p| p.name == c.phase) {
        return Err(invalid(
            spec,
            format!("{key}.phase"),
            format!("'{}' is not the name of a phase", c.phase),
        ));
    }
    if c.metric.is_empty() {
        return Err(invalid(spec, format!("{key}.metric"), "must name a metric"));
    }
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
/// `home_q_rad`, else zeros; checked against the model.
pub fn start_guess(spec: &TaskSpec, model: &Model) -> Result<Vec<f64>, TaskError> {
    let q = spec
        .robot
        .initial_q_rad
        .clone()
        .or_else(|| spec.robot.home_q_rad.clone())
        .unwrap_or_else(|| vec![0.0; model.dof()]);
    model
        .check_vector("robot.initial_q_rad", &q)
        .map_err(|e| invalid(spec, "robot.initial_q_rad".into(), e))?;
    Ok(q)
}
