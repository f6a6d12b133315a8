//! Kinematic primitives evaluated over a numpy time vector: their positions and velocities,
//! to be summed into a virtual trajectory (the paper's Eq. 5 is a plain sum).

use eda::primitives::{Basis, Oscillation, Plane, Primitive, Submovement};
use nalgebra::Vector3;
use numpy::{AllowTypeChange, PyArrayLike1};
use pyo3::prelude::*;

use crate::{array2, err, reserve, values, Samples};

fn basis(name: &str) -> PyResult<Basis> {
    match name {
        "minimum_jerk" => Ok(Basis::MinimumJerk),
        "minimum_snap" => Ok(Basis::MinimumSnap),
        "raised_cosine" => Ok(Basis::RaisedCosine),
        other => Err(err(format!(
            "basis '{other}' is not one of minimum_jerk, minimum_snap, raised_cosine"
        ))),
    }
}

fn times(t: &PyArrayLike1<'_, f64, AllowTypeChange>) -> PyResult<Vec<f64>> {
    // the outputs are 6 values a time: bounded before t is copied
    let n = t.as_array().len();
    reserve(n.saturating_mul(3), "positions at t")?;
    values(t, "t")
}

fn sample<'py>(py: Python<'py>, p: &dyn Primitive<3>, t: &[f64]) -> PyResult<Samples<'py>> {
    let (mut x, mut v) = (
        reserve(3 * t.len(), "positions at t")?,
        reserve(3 * t.len(), "velocities at t")?,
    );
    for &ti in t {
        let s = p.eval(ti);
        x.extend_from_slice(s.position.as_slice());
        v.extend_from_slice(s.velocity.as_slice());
    }
    Ok((array2(py, t.len(), 3, x), array2(py, t.len(), 3, v)))
}

/// A submovement from `start` to `goal` (m), starting at `t0` (s), lasting `duration` (s):
/// positions and velocities at the times `t`, each (len(t), 3). `basis`: minimum_jerk (the
/// paper's), minimum_snap or raised_cosine. Later submovements of a sequence are displacements:
/// give `start` = 0 and `goal` = the displacement.
#[pyfunction]
#[pyo3(signature = (t, start, goal, t0, duration, basis = "minimum_jerk"))]
pub fn submovement<'py>(
    py: Python<'py>,
    t: PyArrayLike1<'py, f64, AllowTypeChange>,
    start: [f64; 3],
    goal: [f64; 3],
    t0: f64,
    duration: f64,
    basis: &str,
) -> PyResult<Samples<'py>> {
    let s = Submovement::from_to(
        Vector3::from(start),
        Vector3::from(goal),
        t0,
        duration,
        self::basis(basis)?,
    )
    .map_err(err)?;
    sample(py, &s, &times(&t)?)
}

/// A circle (or an ellipse with `radius2`) in `plane` ("xy", "yz", "xz") of `radius` (m) at
/// `omega` (rad/s) with phase `phase` (rad), from `start` to `stop` (s), its amplitude ramped
/// over `ramp` (s; 0 is the paper's jump of r at the start): positions and velocities at `t`.
#[pyfunction]
#[pyo3(signature = (t, radius, omega, plane = "xy", phase = 0.0, start = 0.0, stop = None, ramp = 0.0, radius2 = None))]
pub fn oscillation<'py>(
    py: Python<'py>,
    t: PyArrayLike1<'py, f64, AllowTypeChange>,
    radius: f64,
    omega: f64,
    plane: &str,
    phase: f64,
    start: f64,
    stop: Option<f64>,
    ramp: f64,
    radius2: Option<f64>,
) -> PyResult<Samples<'py>> {
    let (i, j) = match plane {
        "xy" => (0, 1),
        "yz" => (1, 2),
        "xz" => (0, 2),
        other => return Err(err(format!("plane '{other}' is not one of xy, yz, xz"))),
    };
    let o = Oscillation::new(
        Plane::axes(i, j).map_err(err)?,
        radius,
        radius2.unwrap_or(radius),
        omega,
        phase,
        start,
        stop.unwrap_or(f64::INFINITY),
        ramp,
    )
    .map_err(err)?;
    sample(py, &o, &times(&t)?)
}
