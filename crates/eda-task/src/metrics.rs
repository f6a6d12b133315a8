//! Figures of a phase computed from its log rows: tracking of the first position element,
//! the largest orientation error, the largest commanded torque.

use std::collections::BTreeMap;

use eda::log::{Axis, Quantity, Spatial};
use eda::run::Log;
use nalgebra::Vector3;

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
    if let (Some(px), Some(p0x)) = (
        spatial(log, Spatial::Position),
        spatial(log, Spatial::VirtualPosition),
    ) {
        let err = |k: usize| {
            let r = log.row(k);
            Vector3::new(
                r[px] - r[p0x],
                r[px + 1] - r[p0x + 1],
                r[px + 2] - r[p0x + 2],
            )
            .norm()
        };
        let rms = ((a..b).map(|k| err(k).powi(2)).sum::<f64>() / (b - a) as f64).sqrt();
        m.insert("tracking_rms_m".into(), rms);
        m.insert("tracking_max_m".into(), (a..b).map(err).fold(0.0, f64::max));
        m.insert("tracking_final_m".into(), err(b - 1));
        let last = log.row(b - 1);
        for ax in Axis::ALL {
            let (i, name) = (ax.index(), ax.name());
            m.insert(format!("p_final_{name}_m"), last[px + i]);
            m.insert(format!("p0_final_{name}_m"), last[p0x + i]);
        }
    }
    if let Some(r) = log.find(Quantity::OrientationError { element: 0 }) {
        m.insert(
            "orientation_error_max_rad".into(),
            (a..b).map(|k| log.row(k)[r]).fold(0.0, f64::max),
        );
    }
    if let Some(t0) = log.find(Quantity::JointTorque(0)) {
        let n = log.layout.joints();
        m.insert(
            "torque_max_nm".into(),
            (a..b)
                .flat_map(|k| log.row(k)[t0..t0 + n].iter().copied())
                .fold(0.0, |acc: f64, x| acc.max(x.abs())),
        );
        // the largest change of any joint's torque per second between two ticks
        let rate = (a + 1..b)
            .flat_map(|k| {
                let dt = log.row(k)[0] - log.row(k - 1)[0];
                (0..n).map(move |i| (log.row(k)[t0 + i] - log.row(k - 1)[t0 + i]).abs() / dt)
            })
            .filter(|r| r.is_finite())
            .fold(0.0, f64::max);
        m.insert("torque_rate_max_nm_s".into(), rate);
        // the controller's work on the arm, Σ τ·q̇ Δt (J; negative: the impedance absorbed)
        if let Some(v0) = log.find(Quantity::JointVelocity(0)) {
            let work: f64 = (a + 1..b)
                .map(|k| {
                    let (r, dt) = (log.row(k), log.row(k)[0] - log.row(k - 1)[0]);
                    (0..n).map(|i| r[t0 + i] * r[v0 + i]).sum::<f64>() * dt
                })
                .sum();
            m.insert("work_j".into(), work);
        }
    }
    m
}
