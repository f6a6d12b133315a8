//! Figures of a phase computed from its log rows: tracking of the first position element,
//! the largest orientation error, the largest commanded torque.

use std::collections::BTreeMap;

use eda::log::{Axis, Quantity, Spatial};
use eda::run::Log;
use nalgebra::Vector3;

/// The metrics a phase's log gives ([`phase_metrics`]), each also as `window_…` over the
/// phase's `metrics_window_s`.
pub const LOG_METRICS: &[&str] = &[
    "tracking_rms_m",
    "tracking_max_m",
    "tracking_final_m",
    "p_final_x_m",
    "p_final_y_m",
    "p_final_z_m",
    "p0_final_x_m",
    "p0_final_y_m",
    "p0_final_z_m",
    "orientation_error_max_rad",
    "torque_max_nm",
    "torque_rate_max_nm_s",
    "work_j",
];

/// The other metrics a phase's run can report, over the whole phase: the joint-limit
/// excursions (policy `warn`) and the simulator's contact and ink figures.
pub const RUN_METRICS: &[&str] = &[
    "joint_limit_excursions",
    "contact_fraction",
    "contact_force_mean_n",
    "contact_force_max_n",
    "contact_force_min_n",
    "ink_cells",
    "ink_to_demo_mean_mm",
    "demo_covered_within_2mm",
    "ink_erased_fraction",
];

/// Whether `name` is a metric a phase can report (`metrics.json`: one of [`LOG_METRICS`],
/// one of them prefixed `window_`, or one of [`RUN_METRICS`]); when not, the message naming
/// it, with the nearest name. A task's checks and `eda tune`'s objectives and constraints
/// name one of these.
pub fn known_metric(name: &str) -> Result<(), String> {
    let windowed = name
        .strip_prefix("window_")
        .is_some_and(|m| LOG_METRICS.contains(&m));
    if windowed || LOG_METRICS.contains(&name) || RUN_METRICS.contains(&name) {
        return Ok(());
    }
    let all = LOG_METRICS.iter().chain(RUN_METRICS).copied();
    let hint = eda::error::did_you_mean(name, all);
    Err(format!(
        "'{name}' is not a metric a phase reports{hint} (docs/task-files.md lists them)"
    ))
}

/// [`known_metric`] for `phase`: a `window_…` metric needs the phase's `metrics_window_s`.
pub fn known_phase_metric(phase: &crate::schema::PhaseSpec, name: &str) -> Result<(), String> {
    known_metric(name)?;
    if name.starts_with("window_") && phase.metrics_window_s.is_none() {
        return Err(format!(
            "'{name}' is a windowed metric and phase '{}' has no metrics_window_s",
            phase.name
        ));
    }
    Ok(())
}

/// The column of the first position element's `signal` along x (y and z follow it).
fn spatial(log: &Log, signal: Spatial) -> Option<usize> {
    log.find(Quantity::Spatial {
        signal,
        element: 0,
        axis: Axis::X,
    })
}

/// Tracking and torque figures over rows [a, b) (units in the names): `tracking_rms_m`,
/// `tracking_max_m`, `tracking_final_m` (|p − p0| of the first position element),
/// `p_final_{x,y,z}_m`, `p0_final_{x,y,z}_m`, `orientation_error_max_rad` (first orientation
/// element), `torque_max_nm` (over all joints).
pub fn phase_metrics(log: &Log, a: usize, b: usize) -> BTreeMap<String, f64> {
    let mut m = BTreeMap::new();
    if b <= a {
        return m;
    }
    let track = spatial(log, Spatial::Position).zip(spatial(log, Spatial::VirtualPosition));
    let err = |r: &[f64], (px, p0x): (usize, usize)| {
        Vector3::new(
            r[px] - r[p0x],
            r[px + 1] - r[p0x + 1],
            r[px + 2] - r[p0x + 2],
        )
        .norm()
    };
    let turn = log.find(Quantity::OrientationError { element: 0 });
    let t0 = log.find(Quantity::JointTorque(0));
    let v0 = log.find(Quantity::JointVelocity(0));
    let n = log.layout.joints();
    // one pass over the rows (a phase's log is larger than a core's cache), each sum in row
    // order from −0 (as `Iterator::sum`)
    let (mut sq, mut e_max, mut o_max, mut t_max, mut rate, mut work) =
        (-0.0, 0.0_f64, 0.0_f64, 0.0_f64, 0.0_f64, -0.0);
    let mut prev: Option<&[f64]> = None;
    for k in a..b {
        let r = log.row(k);
        if let Some(cols) = track {
            let e = err(r, cols);
            sq += e.powi(2);
            e_max = e_max.max(e);
        }
        if let Some(c) = turn {
            o_max = o_max.max(r[c]);
        }
        if let Some(t0) = t0 {
            for x in &r[t0..t0 + n] {
                t_max = t_max.max(x.abs());
            }
            if let Some(p) = prev {
                // the largest change of any joint's torque per second between two ticks
                let dt = r[0] - p[0];
                for i in 0..n {
                    let d = (r[t0 + i] - p[t0 + i]).abs() / dt;
                    if d.is_finite() {
                        rate = rate.max(d);
                    }
                }
                // the controller's work on the arm, Σ τ·q̇ Δt (J; negative: the impedance
                // absorbed)
                if let Some(v0) = v0 {
                    work += (0..n).map(|i| r[t0 + i] * r[v0 + i]).sum::<f64>() * dt;
                }
            }
        }
        prev = Some(r);
    }
    if let Some(cols) = track {
        let (px, p0x) = cols;
        m.insert("tracking_rms_m".into(), (sq / (b - a) as f64).sqrt());
        m.insert("tracking_max_m".into(), e_max);
        m.insert("tracking_final_m".into(), err(log.row(b - 1), cols));
        let last = log.row(b - 1);
        for ax in Axis::ALL {
            let (i, name) = (ax.index(), ax.name());
            m.insert(format!("p_final_{name}_m"), last[px + i]);
            m.insert(format!("p0_final_{name}_m"), last[p0x + i]);
        }
    }
    if turn.is_some() {
        m.insert("orientation_error_max_rad".into(), o_max);
    }
    if t0.is_some() {
        m.insert("torque_max_nm".into(), t_max);
        m.insert("torque_rate_max_nm_s".into(), rate);
        if v0.is_some() {
            m.insert("work_j".into(), work);
        }
    }
    m
}
