//! The stability check of a phase's controller at the control period
//! ([`eda::control::stability`]): the runner refuses a phase whose sampled loop diverges at
//! its start configuration; `eda check` and `eda run` report every phase's worst margin.

use crate::environment::Environment;
use eda::control::stability::{analyse_plant, spectral_radius_of, LoopTiming, Stability};
use eda::control::Controller;

use crate::error::{invalid, TaskError};
use crate::schema::{Actuation, PhaseSpec, TaskSpec};

/// The task-file key of each element of phase `index`'s controller, in the order the builder
/// adds them (joint damping, joint impedances, positions, orientations, the null-space
/// posture, the joint-limit barrier).
pub fn element_keys(index: usize, phase: &PhaseSpec) -> Vec<String> {
    let mut keys = Vec::new();
    let key = |s: String| format!("phases[{index}].{s}");
    if phase.joint_damping.is_some() {
        keys.push(key("joint_damping".into()));
    }
    keys.extend((0..phase.joint_impedance.len()).map(|k| key(format!("joint_impedance[{k}]"))));
    keys.extend((0..phase.position.len()).map(|k| key(format!("position[{k}]"))));
    keys.extend((0..phase.orientation.len()).map(|k| key(format!("orientation[{k}]"))));
    if phase.null_space.is_some() {
        keys.push(key("null_space".into()));
    }
    // the joint-limit barrier, when the robot has one, comes last (no gain away from limits)
    keys.push("robot.joint_limits".into());
    keys
}

/// The loop's sampling for `spec` with `delay_periods` of transport delay (0 in eda's
/// simulator, 1 over FRI).
pub fn timing<E: Environment>(spec: &TaskSpec<E>, delay_periods: usize) -> LoopTiming {
    LoopTiming {
        period_s: spec.control_period_s,
        delay_periods,
        velocity_alpha: spec.velocity_filter_alpha,
    }
}

/// Whether the check applies: the loop model is the torque-actuated one (a position-actuated
/// arm's loop runs through the model step and the drives' servo, which it does not model).
pub fn applies<E: Environment>(spec: &TaskSpec<E>) -> bool {
    spec.actuation == Actuation::Torque
}

/// A phase's worst margin, with its key.
#[derive(Clone, Debug, PartialEq)]
pub struct PhaseStability {
    /// The phase.
    pub phase: usize,
    /// The largest eigenvalue modulus of the loop as set (≤ 1 stable).
    pub spectral_radius: f64,
    /// The element with the smallest margin (its key, its margin), when any has a gain.
    pub worst: Option<(String, f64)>,
}

/// Phase `index`'s loop with controller `c` at q: its radius and worst element.
pub fn phase_stability<E: Environment>(
    spec: &TaskSpec<E>,
    index: usize,
    c: &mut Controller,
    q: &[f64],
    delay_periods: usize,
) -> Result<PhaseStability, TaskError> {
    let keys = element_keys(index, &spec.phases[index]);
    // the loop closes through the world's arm: a calibrated one's rotors, not the model's
    let own: Vec<f64> = c.model().joints().iter().map(|j| j.armature).collect();
    let plant = spec.environment.plant_armature(&own);
    let s = analyse_plant(c, q, &timing(spec, delay_periods), plant.as_deref())
        .map_err(|e| invalid(spec, format!("phases[{index}]"), e))?;
    Ok(summary(index, &keys, &s))
}

fn summary(index: usize, keys: &[String], s: &Stability) -> PhaseStability {
    PhaseStability {
        phase: index,
        spectral_radius: s.spectral_radius,
        worst: limiting(s).map(|w| (keys.get(w.element).cloned().unwrap_or_default(), w.margin)),
    }
}

/// The element whose gains set the limit. In a stable loop, the one with the smallest margin
/// (the nearest to diverging as its gains grow). In a diverging loop, the one whose gains need
/// the smallest cut to make it converge (the largest margin below 1): an element with margin 0
/// (a damper beside a stiffness too high for the period) cannot restore it and is not blamed.
fn limiting(s: &Stability) -> Option<&eda::control::stability::ElementMargin> {
    if s.is_stable() {
        return s.worst();
    }
    s.elements
        .iter()
        .filter(|e| e.margin > 0.0)
        .max_by(|a, b| a.margin.total_cmp(&b.margin))
        .or_else(|| s.worst())
}

/// What a margin means, in words, for the loop at `period_s` with `delay_periods` of delay.
pub fn margin_words(key: &str, margin: f64, period_s: f64, delay_periods: usize) -> String {
    let timing = format!(
        "at {} ms{}",
        period_s * 1e3,
        match delay_periods {
            0 => " without delay (eda's simulator)".to_owned(),
            1 => " with one period of delay (a robot over FRI or FCI)".to_owned(),
            d => format!(" with {d} periods of delay"),
        }
    );
    if margin >= eda::control::stability::MARGIN_CAP {
        format!("stable {timing}: every gain may grow over {margin:.0}× ({key} the nearest)")
    } else if margin >= 1.0 {
        format!("stable {timing}: {key}'s gains may grow {margin:.2}× before the loop diverges")
    } else if margin > 0.0 {
        format!("UNSTABLE {timing}: the loop diverges as set; {key}'s stiffness and damping would have to fall to {margin:.2}× of those set for it to converge")
    } else {
        format!("UNSTABLE {timing}: the loop diverges as set, and no single element's gains restore it ({key} the nearest)")
    }
}

/// Refuse phase `index` when its loop diverges at q: the radius alone when stable (well under
/// a millisecond), the margins to explain a refusal.
pub fn refuse_unstable<E: Environment>(
    spec: &TaskSpec<E>,
    index: usize,
    c: &mut Controller,
    q: &[f64],
    delay_periods: usize,
) -> Result<(), TaskError> {
    if !applies(spec) {
        return Ok(());
    }
    let t = timing(spec, delay_periods);
    let radius =
        spectral_radius_of(c, q, &t).map_err(|e| invalid(spec, format!("phases[{index}]"), e))?;
    if radius <= eda::control::stability::UNIT_CIRCLE {
        return Ok(());
    }
    let s = phase_stability(spec, index, c, q, delay_periods)?;
    let (key, margin) = s.worst.unwrap_or_else(|| (format!("phases[{index}]"), 0.0));
    let scale = if margin > 0.0 {
        format!("this element's stiffness and damping would have to fall to {margin:.2}× of those set for the loop to converge")
    } else {
        "no single element's gains restore it: the damping is too low for the stiffness at this period (the velocity estimate lags by about half a period, which acts as negative damping of K·Δt/2)".into()
    };
    Err(invalid(
        spec,
        key,
        format!(
            "the sampled loop diverges at the control period {} s with {delay_periods} period(s) of delay: the largest eigenvalue modulus of one tick is {radius:.3} (> 1); {scale} (with the arm's inertia at the phase's start{}, the finite-difference velocity (α = {})); lower its gains, shorten control_period_s, or filter less",
            spec.control_period_s,
            if spec.robot.armature { ", armature included" } else { ", armature off" },
            spec.velocity_filter_alpha,
        ),
    ))
}

/// One line for a person: over `phases`, the element that sets the limit and what its margin
/// means, for the loop at `period_s` with `delay_periods` of delay.
pub fn describe(phases: &[PhaseStability], period_s: f64, delay_periods: usize) -> String {
    // a diverging phase first, else the smallest margin
    let worst = phases
        .iter()
        .filter_map(|p| {
            p.worst
                .as_ref()
                .map(|w| (p.spectral_radius > eda::control::stability::UNIT_CIRCLE, w))
        })
        .min_by(|a, b| b.0.cmp(&a.0).then(a.1 .1.total_cmp(&b.1 .1)));
    match worst {
        None => "no gains to check".into(),
        Some((_, (key, m))) => margin_words(key, *m, period_s, delay_periods),
    }
}
