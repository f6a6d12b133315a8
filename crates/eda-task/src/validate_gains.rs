//! A phase's gains within their documented maxima ([`MAX_STIFFNESS`], [`MAX_DAMPING`]), each
//! damping given once (as a gain or a damping ratio), the orientation references' angles finite.

use crate::environment::Environment;
use crate::error::{finite, invalid, num, TaskError};
use crate::limits::{MAX_DAMPING, MAX_STIFFNESS};
use crate::schema::{Gain, PhaseSpec, TaskSpec};

/// Every gain of phase `i` within its documented maximum, every damping given once.
pub(crate) fn check_gains<E: Environment>(
    spec: &TaskSpec<E>,
    i: usize,
    p: &PhaseSpec,
) -> Result<(), TaskError> {
    let key = |s: &str| format!("phases[{i}].{s}");
    let (kt, kr) = MAX_STIFFNESS;
    let (bt, br) = MAX_DAMPING;
    if let Some(b) = &p.joint_damping {
        gain_bound(spec, &key("joint_damping"), b, br, "N·m·s/rad")?;
    }
    for (k, j) in p.joint_impedance.iter().enumerate() {
        let jkey = key(&format!("joint_impedance[{k}]"));
        gain_bound(
            spec,
            &format!("{jkey}.stiffness"),
            &j.stiffness,
            kr,
            "N·m/rad",
        )?;
        damping_bound(spec, &jkey, &j.damping, j.damping_ratio, br, "N·m·s/rad")?;
    }
    if let Some(ns) = &p.null_space {
        let nkey = key("null_space");
        gain_bound(
            spec,
            &format!("{nkey}.stiffness"),
            &ns.stiffness,
            kr,
            "N·m/rad",
        )?;
        gain_bound(
            spec,
            &format!("{nkey}.damping"),
            &ns.damping,
            br,
            "N·m·s/rad",
        )?;
    }
    for (k, e) in p.position.iter().enumerate() {
        let pkey = key(&format!("position[{k}]"));
        gain_bound(spec, &format!("{pkey}.stiffness"), &e.stiffness, kt, "N/m")?;
        damping_bound(spec, &pkey, &e.damping, e.damping_ratio, bt, "N·s/m")?;
    }
    for (k, o) in p.orientation.iter().enumerate() {
        let okey = key(&format!("orientation[{k}]"));
        gain_bound(
            spec,
            &format!("{okey}.stiffness"),
            &o.stiffness,
            kr,
            "N·m/rad",
        )?;
        damping_bound(spec, &okey, &o.damping, o.damping_ratio, br, "N·m·s/rad")?;
        if let Some(r) = &o.rpy_rad {
            finite(spec, &format!("{okey}.rpy_rad"), r)?;
        }
        if let Some(t) = o.turn.as_ref().and_then(|t| t.to_rpy_rad) {
            finite(spec, &format!("{okey}.turn.to_rpy_rad"), &t)?;
        }
    }
    Ok(())
}

/// Whether every entry of a gain is zero.
pub(crate) fn gain_is_zero(g: &Gain) -> bool {
    match g {
        Gain::Scalar(k) => *k == 0.0,
        Gain::Diagonal(d) => d.iter().all(|x| *x == 0.0),
        Gain::Full(rows) => rows.iter().flatten().all(|x| *x == 0.0),
    }
}

/// Every entry of a gain finite and at most `max` in size.
/// An element's damping: a gain within bounds, or a ratio ζ in [0, 10], exactly one of them.
fn damping_bound<E: Environment>(
    spec: &TaskSpec<E>,
    key: &str,
    gain: &Option<Gain>,
    ratio: Option<f64>,
    max: f64,
    unit: &str,
) -> Result<(), TaskError> {
    match (gain, ratio) {
        (Some(g), None) => gain_bound(spec, &format!("{key}.damping"), g, max, unit),
        (None, Some(z)) => {
            let zmax = eda::control::design::MAX_DAMPING_RATIO;
            if z.is_finite() && (0.0..=zmax).contains(&z) {
                Ok(())
            } else {
                Err(invalid(
                    spec,
                    format!("{key}.damping_ratio"),
                    format!("{} is not a number from 0 to {zmax}", num(z)),
                ))
            }
        }
        (None, None) => Err(invalid(
            spec,
            key.into(),
            "missing field `damping` (give a damping gain, or `damping_ratio` ζ)",
        )),
        (Some(_), Some(_)) => Err(invalid(
            spec,
            key.into(),
            "give `damping` or `damping_ratio`, not both",
        )),
    }
}

fn gain_bound<E: Environment>(
    spec: &TaskSpec<E>,
    key: &str,
    g: &Gain,
    max: f64,
    unit: &str,
) -> Result<(), TaskError> {
    let entries: Vec<f64> = match g {
        Gain::Scalar(k) => vec![*k],
        Gain::Diagonal(d) => d.clone(),
        Gain::Full(rows) => rows.iter().flatten().copied().collect(),
    };
    match entries.iter().find(|x| !(x.is_finite() && x.abs() <= max)) {
        None => Ok(()),
        Some(x) => Err(invalid(
            spec,
            key.into(),
            format!(
                "{} {unit} is not a finite number of at most {max:e} {unit}",
                num(*x)
            ),
        )),
    }
}
