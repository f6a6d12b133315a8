//! The stability check of a phase's controller at the control period
//! ([`eda::control::stability`]): the runner refuses a phase whose sampled loop diverges at
//! its start configuration; `eda check` and `eda run` report every phase's worst margin.

use eda::control::stability::{analyse, spectral_radius_of, LoopTiming, Stability};
use eda::control::Controller;

use crate::load::{invalid, TaskError};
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
pub fn timing(spec: &TaskSpec, delay_periods: usize) -> LoopTiming {
    LoopTiming {
        period_s: spec.control_period_s,
        delay_periods,
        velocity_alpha: spec.velocity_filter_alpha,
    }
}

/// Whether the check applies: the loop model is the torque-actuated one (a position-actuated
/// arm's loop runs through the model step and the drives' servo, which it does not model).
pub fn applies(spec: &TaskSpec) -> bool {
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
pub fn phase_stability(
    spec: &TaskSpec,
    index: usize,
    c: &mut Controller,
    q: &[f64],
    delay_periods: usize,
) -> Result<PhaseStability, TaskError> {
    let keys = element_keys(index, &spec.phases[index]);
    let s = analyse(c, q, &timing(spec, delay_periods))
        .map_err(|e| invalid(spec, format!("phases[{index}]"), e))?;
    Ok(summary(index, &keys, &s))
}

fn summary(index: usize, keys: &[String], s: &Stability) -> PhaseStability {
    PhaseStability {
        phase: index,
        spectral_radius: s.spectral_radius,
        worst: s
            .worst()
            .map(|w| (keys.get(w.element).cloned().unwrap_or_default(), w.margin)),
    }
}

/// Refuse phase `index` when its loop diverges at q: the radius alone when stable (well under
/// a millisecond), the margins to explain a refusal.
pub fn refuse_unstable(
    spec: &TaskSpec,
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
        format!("this element is stable only up to {margin:.2}× its gains as set")
    } else {
        "this element is unstable at any scale of its gains: its damping is too low for its stiffness at this period (the velocity estimate lags by about half a period, which acts as negative damping of K·Δt/2)".into()
    };
    Err(invalid(
        spec,
        key,
        format!(
            "the sampled loop diverges at the control period {} s: the largest eigenvalue modulus of one tick is {radius:.3} (> 1); {scale} (with the arm's inertia at the phase's start{}, the finite-difference velocity (α = {}) and {delay_periods} period(s) of delay); lower its gains, shorten control_period_s, or filter less",
            spec.control_period_s,
            if spec.robot.armature { ", armature included" } else { ", armature off" },
            spec.velocity_filter_alpha,
        ),
    ))
}

/// Every phase's loop built at q (the start configuration): its radius and worst margin, with
/// `delay_periods` of delay. Empty when the check does not apply ([`applies`]).
pub fn report(
    task: &crate::PreparedTask,
    q: &[f64],
    delay_periods: usize,
) -> Result<Vec<PhaseStability>, TaskError> {
    let (spec, model) = (task.spec(), task.model());
    if !applies(spec) {
        return Ok(Vec::new());
    }
    let mut cache = task.cache().clone();
    (0..spec.phases.len())
        .map(|i| {
            let mut c = crate::build::phase_controller(spec, model, i, q, &mut cache)?;
            phase_stability(spec, i, &mut c, q, delay_periods)
        })
        .collect()
}

/// One line for a person: the smallest margin over `phases`, with its key, or why none.
pub fn describe(phases: &[PhaseStability]) -> String {
    let worst = phases
        .iter()
        .filter_map(|p| p.worst.as_ref())
        .min_by(|a, b| a.1.total_cmp(&b.1));
    match worst {
        None => "no gains to check".into(),
        Some((key, m)) if *m >= eda::control::stability::MARGIN_CAP => {
            format!("every gain stable to over {m:.0}× ({key} the nearest)")
        }
        Some((key, m)) if *m < 1.0 => {
            format!("UNSTABLE: {key} is stable only up to {m:.2}× its gains")
        }
        Some((key, m)) => format!("worst margin {m:.1}× ({key})"),
    }
}
