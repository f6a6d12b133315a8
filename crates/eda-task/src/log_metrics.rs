//! The figures of a phase computed from its log rows ([`Source::Log`] in [`crate::metrics`]):
//! tracking of the first position element, the largest orientation error, the largest
//! commanded torque and its rate, the controller's work.

use std::collections::BTreeMap;

use eda::log::{Axis, Quantity, Spatial};
use eda::run::Log;
use nalgebra::Vector3;

#[cfg(doc)]
use crate::metrics::Source;
use crate::metrics::{
    JOINT_TRACKING_FINAL, JOINT_TRACKING_MAX, JOINT_TRACKING_RMS, ORIENTATION_ERROR_MAX, P0_FINAL,
    P_FINAL, TORQUE_MAX, TORQUE_RATE_MAX, TRACKING_FINAL, TRACKING_MAX, TRACKING_RMS, WORK,
};

/// The column of the first position element's `signal` along x (y and z follow it).
fn spatial(log: &Log, signal: Spatial) -> Option<usize> {
    log.find(Quantity::Spatial {
        signal,
        element: 0,
        axis: Axis::X,
    })
}

/// The [`Source::Log`] metrics over rows [a, b), those the log's columns allow (their
/// meanings in [`crate::metrics::METRICS`]).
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
    // the first joint impedance's reference and the measured q
    let joint_ref = log.find(Quantity::JointReference {
        element: 0,
        joint: 0,
    });
    let q_col = log.find(Quantity::JointPosition(0));
    let jtrack = joint_ref.zip(q_col);
    let jerr = |r: &[f64], (r0, q0): (usize, usize)| {
        (0..log.layout.joints())
            .map(|i| (r[r0 + i] - r[q0 + i]).powi(2))
            .sum::<f64>()
            .sqrt()
    };
    let t0 = log.find(Quantity::JointTorque(0));
    let v0 = log.find(Quantity::JointVelocity(0));
    let n = log.layout.joints();
    // one pass over the rows (a phase's log is larger than a core's cache), each sum in row
    // order from −0 (as `Iterator::sum`)
    let (mut sq, mut e_max, mut o_max, mut t_max, mut rate, mut work) =
        (-0.0, 0.0_f64, 0.0_f64, 0.0_f64, 0.0_f64, -0.0);
    let (mut jsq, mut j_max) = (-0.0, 0.0_f64);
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
        if let Some(cols) = jtrack {
            let e = jerr(r, cols);
            jsq += e.powi(2);
            j_max = j_max.max(e);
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
        m.insert(TRACKING_RMS.key(), (sq / (b - a) as f64).sqrt());
        m.insert(TRACKING_MAX.key(), e_max);
        m.insert(TRACKING_FINAL.key(), err(log.row(b - 1), cols));
        let last = log.row(b - 1);
        for ax in Axis::ALL {
            let i = ax.index();
            m.insert(P_FINAL[i].key(), last[px + i]);
            m.insert(P0_FINAL[i].key(), last[p0x + i]);
        }
    }
    if let Some(cols) = jtrack {
        m.insert(JOINT_TRACKING_RMS.key(), (jsq / (b - a) as f64).sqrt());
        m.insert(JOINT_TRACKING_MAX.key(), j_max);
        m.insert(JOINT_TRACKING_FINAL.key(), jerr(log.row(b - 1), cols));
    }
    if turn.is_some() {
        m.insert(ORIENTATION_ERROR_MAX.key(), o_max);
    }
    if t0.is_some() {
        m.insert(TORQUE_MAX.key(), t_max);
        m.insert(TORQUE_RATE_MAX.key(), rate);
        if v0.is_some() {
            m.insert(WORK.key(), work);
        }
    }
    m
}
