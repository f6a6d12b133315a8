//! Where a frame of the arm can be and how fast it can move, bounded from the model alone; and
//! every phase's virtual positions held to those bounds when the task is prepared, so that a
//! target out of reach, a term faster than the arm (often a unit slip) or a trajectory with no
//! start is refused with its key before anything runs.
//!
//! The bounds are upper bounds (the triangle inequality along the chain): a virtual position
//! past them can never be reached, so nothing reachable is refused. A position inside them may
//! still be out of reach; the run (and `eda check`'s simulation) meets that.

use eda::primitives::Primitive;
use eda::{FrameId, Model};
use nalgebra::Vector3;

use crate::build::build_trajectory;
use crate::dmp_term::TaskCache;
use crate::environment::Environment;
use crate::error::{invalid, TaskError};
use crate::schema::{TaskSpec, TermSpec};

/// A frame's bounds: it stays within `radius_m` of `centre_m` (world) and moves at most
/// `speed_m_s` (every joint at its velocity limit); infinite where a joint is unbounded.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameBounds {
    /// The origin of the chain's first joint (world, m): fixed whatever q.
    pub centre_m: Vector3<f64>,
    /// The farthest the frame can be from `centre_m` (m).
    pub radius_m: f64,
    /// The fastest the frame can move (m/s).
    pub speed_m_s: f64,
}

/// The bounds of `frame` on `model`'s arm.
pub fn frame_bounds(model: &Model, frame: FrameId) -> FrameBounds {
    let f = model.frame(frame);
    let joints = model.joints();
    // from the frame up the chain: each joint's lever to the frame is bounded by the sum of
    // the offsets between it and the frame
    let mut lever = f.placement.translation.norm();
    let mut radius = 0.0;
    let mut speed = 0.0;
    let mut body = f.body;
    let mut centre = match body {
        None => model_frame_world(model, frame),
        Some(_) => Vector3::zeros(),
    };
    while let Some(b) = body {
        let j = &joints[b];
        match j.kind {
            eda::model::JointKind::Prismatic => {
                let travel = j.lower.abs().max(j.upper.abs());
                lever += travel;
                speed += j.velocity_limit;
            }
            _ => speed += j.velocity_limit * lever,
        }
        match j.parent {
            Some(_) => lever += j.placement.translation.norm(),
            None => {
                // the root joint's origin is fixed in the world
                radius = lever;
                centre = j.placement.translation;
            }
        }
        body = j.parent;
    }
    FrameBounds {
        centre_m: centre,
        radius_m: radius,
        speed_m_s: speed,
    }
}

/// A frame on no body stands where it is placed in the world.
fn model_frame_world(model: &Model, frame: FrameId) -> Vector3<f64> {
    model.frame(frame).placement.translation
}

/// How many times a phase's trajectories are sampled (at most).
const SAMPLES: usize = 4000;

/// The sample times of a phase of `duration_s` at control period `period_s`: both ends, at
/// most [`SAMPLES`].
fn sample_times(duration_s: f64, period_s: f64) -> impl Iterator<Item = f64> {
    let n = ((duration_s / period_s).ceil() as usize).clamp(2, SAMPLES);
    (0..=n).map(move |k| duration_s * k as f64 / n as f64)
}

/// Hold phase `i`'s position elements to their frames' bounds: each trajectory with terms has
/// one that places it (a displacement alone would start at the world origin), no term moves
/// faster than the frame can, and the virtual position stays within the frame's reach.
pub(crate) fn check_phase<E: Environment>(
    spec: &TaskSpec<E>,
    model: &Model,
    i: usize,
    cache: &mut TaskCache,
) -> Result<(), TaskError> {
    let phase = &spec.phases[i];
    let period = spec.control_period_s;
    for (k, p) in phase.position.iter().enumerate() {
        if p.trajectory.is_empty() {
            continue;
        }
        let key = format!("phases[{i}].position[{k}]");
        if !p.trajectory.iter().any(TermSpec::places) {
            return Err(invalid(
                spec,
                format!("{key}.trajectory"),
                "every term is a displacement (amplitude_m, an oscillation), so the virtual position would start at the world origin, the robot's base: give it a start, a `constant` term's position_m or from_m on the first submovement (eda model prints the tool's position at a configuration)",
            ));
        }
        let Ok(frame) = model.frame_id(&p.frame) else {
            continue; // building the controller names an unknown frame
        };
        let bounds = frame_bounds(model, frame);
        let mut scratch = Vec::new();
        for (j, term) in p.trajectory.iter().enumerate() {
            let one = build_trajectory(
                spec,
                &key,
                std::slice::from_ref(term),
                period,
                &mut scratch,
                cache,
            )?;
            let peak = sample_times(phase.duration_s, period)
                .map(|t| one.eval(t).velocity.norm())
                .fold(0.0, f64::max);
            // far faster than the arm and far larger than its reach, or faster still: a
            // length in the wrong unit, most often (a virtual position merely faster than the
            // arm is an impedance's business: the arm lags, and the simulation judges it)
            let extent = extent_m(term);
            let slip = peak > 10.0 * bounds.speed_m_s
                || (peak > bounds.speed_m_s && extent > 2.0 * bounds.radius_m);
            if slip {
                let size = if extent > 0.0 {
                    format!(" over {extent:.3} m")
                } else {
                    String::new()
                };
                return Err(invalid(
                    spec,
                    format!("{key}.trajectory[{j}]"),
                    format!(
                        "moves its virtual position{size} at up to {peak:.3} m/s, faster than frame '{}' can move with every joint at its velocity limit ({:.3} m/s; it reaches {:.3} m from the arm's first joint) — that looks like a unit slip (lengths are in metres, angles in radians, times in seconds)",
                        p.frame, bounds.speed_m_s, bounds.radius_m
                    ),
                ));
            }
            step_inside(spec, phase, &format!("{key}.trajectory[{j}]"), term, &one)?;
        }
        let whole = build_trajectory(spec, &key, &p.trajectory, period, &mut scratch, cache)?;
        // the farthest the virtual position goes from the arm's first joint
        let (t, x, d) = sample_times(phase.duration_s, period)
            .map(|t| {
                let x = whole.eval(t).position;
                (t, x, (x - bounds.centre_m).norm())
            })
            .fold(
                (0.0, Vector3::zeros(), -1.0),
                |a, b| if b.2 > a.2 { b } else { a },
            );
        if d > bounds.radius_m {
            let c = bounds.centre_m;
            return Err(invalid(
                spec,
                format!("{key}.trajectory"),
                format!(
                    "its virtual position goes out of the arm's reach: at t = {t:.3} s it is at [{:.3}, {:.3}, {:.3}] m, {d:.3} m from the arm's first joint at [{:.3}, {:.3}, {:.3}] m, and frame '{}' reaches at most {:.3} m from it{}",
                    x.x, x.y, x.z, c.x, c.y, c.z, p.frame, bounds.radius_m,
                    moving_at(&p.trajectory, t)
                ),
            ));
        }
    }
    Ok(())
}

/// An oscillation that starts or stops inside the phase without a ramp steps the virtual
/// position there: refused when the step is larger than the phase's `max_start_jump_m`,
/// unless the term says `allow_step = true`.
fn step_inside<E: Environment>(
    spec: &TaskSpec<E>,
    phase: &crate::schema::PhaseSpec,
    key: &str,
    term: &TermSpec,
    one: &eda::primitives::VirtualTrajectory<3>,
) -> Result<(), TaskError> {
    let TermSpec::Oscillation {
        start_s,
        stop_s,
        ramp_s,
        allow_step,
        ..
    } = term
    else {
        return Ok(());
    };
    if *allow_step || *ramp_s > 0.0 {
        return Ok(());
    }
    let inside = |t: f64| t > 0.0 && t < phase.duration_s;
    for (t, what) in [
        (*start_s, "starts"),
        (stop_s.unwrap_or(f64::INFINITY), "stops"),
    ] {
        if !inside(t) {
            continue;
        }
        let h = 1e-9;
        let step = (one.eval(t + h).position - one.eval(t - h).position).norm();
        if step > phase.max_start_jump_m {
            return Err(invalid(
                spec,
                key.to_owned(),
                format!(
                    "it {what} at {t} s without a ramp, so the virtual position steps by {step:.4} m there (more than the phase's max_start_jump_m = {} m): give it ramp_s (a smooth onset), or allow_step = true when the step is meant",
                    phase.max_start_jump_m
                ),
            ));
        }
    }
    Ok(())
}

/// How far a displacement term moves (m): a submovement's displacement, an oscillation's
/// larger radius; 0 for the others.
fn extent_m(term: &TermSpec) -> f64 {
    match term {
        TermSpec::Submovement {
            from_m: Some(a),
            to_m: Some(b),
            ..
        } => (Vector3::from(*b) - Vector3::from(*a)).norm(),
        TermSpec::Submovement {
            amplitude_m: Some(a),
            ..
        } => Vector3::from(*a).norm(),
        TermSpec::Oscillation {
            radius_m,
            radius2_m,
            ..
        } => radius_m.abs().max(radius2_m.map_or(0.0, f64::abs)),
        _ => 0.0,
    }
}

/// "; the latest term started by then is …": the latest term that had started by phase time
/// `t`.
fn moving_at(terms: &[TermSpec], t: f64) -> String {
    let started = |term: &TermSpec| term.moving_s().is_none_or(|(a, _)| a <= t);
    match terms.iter().rposition(started) {
        Some(j) => format!(
            "; the latest term started by then is trajectory[{j}] ({})",
            terms[j].kind()
        ),
        None => String::new(),
    }
}
