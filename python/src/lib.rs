//! `import eda`: eda's library on numpy arrays (the package's Rust half, `eda._eda`).
//!
//! Inputs are numpy arrays or anything numpy converts (lists); outputs are new numpy arrays.
//! Every error of the library is raised as `eda.EdaError` (a `ValueError`) with the library's
//! own message (task files: file, line and key). Long calls (a task run, a batch, a learn)
//! release the GIL.

// Python functions take their options as keyword arguments, as the workspace's lints allow
#![allow(clippy::too_many_arguments)]

use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{
    AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArray3, PyArrayLike1, PyArrayLike2,
};
use pyo3::prelude::*;

mod control;
mod dmp;
mod model;
mod primitives;
mod sim;
mod task;

pyo3::create_exception!(
    _eda,
    EdaError,
    pyo3::exceptions::PyValueError,
    "An error of eda's library: bad input, a refused task, a failed build."
);

/// An [`EdaError`] with `e`'s message.
pub(crate) fn err(e: impl std::fmt::Display) -> PyErr {
    EdaError::new_err(e.to_string())
}

/// The most values (f64) one call copies in from an argument or returns in one array: 2^28,
/// 2 GiB. Checked before anything is copied or allocated: a broadcast view of 10⁸ rows is
/// refused, not copied.
pub(crate) const MAX_VALUES: usize = 1 << 28;

/// An empty vector with room for `len` values: more than [`MAX_VALUES`] is an [`EdaError`]
/// naming `what`, an allocation the machine refuses a `MemoryError` (never an abort).
pub(crate) fn reserve(len: usize, what: &str) -> PyResult<Vec<f64>> {
    if len > MAX_VALUES {
        return Err(err(format!(
            "{what}: {len} values are more than the {MAX_VALUES} one call may take or return"
        )));
    }
    let mut v = Vec::new();
    v.try_reserve_exact(len).map_err(|_| {
        pyo3::exceptions::PyMemoryError::new_err(format!("{what}: cannot allocate {len} values"))
    })?;
    Ok(v)
}

/// A 1-D argument's values, bounded ([`reserve`]) and finite.
pub(crate) fn values(a: &PyArrayLike1<'_, f64, AllowTypeChange>, what: &str) -> PyResult<Vec<f64>> {
    let view = a.as_array();
    let mut v = reserve(view.len(), what)?;
    v.extend(view.iter().copied());
    if v.iter().any(|x| !x.is_finite()) {
        return Err(err(format!("{what} has NaN or infinite entries")));
    }
    Ok(v)
}

/// A vector argument with exactly `n` finite entries.
pub(crate) fn vector(
    a: &PyArrayLike1<'_, f64, AllowTypeChange>,
    n: usize,
    what: &str,
) -> PyResult<Vec<f64>> {
    let v = a.as_array();
    if v.len() != n {
        return Err(err(format!("{what} has {} entries, expected {n}", v.len())));
    }
    let v: Vec<f64> = v.iter().copied().collect();
    if v.iter().any(|x| !x.is_finite()) {
        return Err(err(format!("{what} has NaN or infinite entries")));
    }
    Ok(v)
}

/// A matrix argument of `cols` columns (any number of rows when `rows` is `None`), finite, as
/// rows.
pub(crate) fn matrix(
    a: &PyArrayLike2<'_, f64, AllowTypeChange>,
    rows: Option<usize>,
    cols: usize,
    what: &str,
) -> PyResult<(usize, Vec<f64>)> {
    let m = a.as_array();
    let (r, c) = m.dim();
    if c != cols || rows.is_some_and(|n| n != r) {
        let want = rows.map_or(format!("(N, {cols})"), |n| format!("({n}, {cols})"));
        return Err(err(format!("{what} has shape ({r}, {c}), expected {want}")));
    }
    let mut v = reserve(r.saturating_mul(c), what)?;
    v.extend(m.iter().copied());
    if v.iter().any(|x| !x.is_finite()) {
        return Err(err(format!("{what} has NaN or infinite entries")));
    }
    Ok((r, v))
}

/// Positions and velocities over time, each (len(t), 3).
pub(crate) type Samples<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>);

/// A tool frame: (name, parent, xyz in m, rpy in rad).
pub(crate) type ToolFrame = (String, String, [f64; 3], [f64; 3]);

pub(crate) fn array1(py: Python<'_>, v: Vec<f64>) -> Bound<'_, PyArray1<f64>> {
    Array1::from_vec(v).into_pyarray(py)
}

pub(crate) fn array2(
    py: Python<'_>,
    rows: usize,
    cols: usize,
    v: Vec<f64>,
) -> Bound<'_, PyArray2<f64>> {
    Array2::from_shape_vec((rows, cols), v)
        .expect("rows × cols values")
        .into_pyarray(py)
}

pub(crate) fn array3(
    py: Python<'_>,
    shape: (usize, usize, usize),
    v: Vec<f64>,
) -> Bound<'_, PyArray3<f64>> {
    Array3::from_shape_vec(shape, v)
        .expect("a × b × c values")
        .into_pyarray(py)
}

#[pymodule]
fn _eda(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("EdaError", m.py().get_type::<EdaError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<model::Model>()?;
    m.add_class::<dmp::Dmp>()?;
    m.add_class::<dmp::RhythmicDmp>()?;
    m.add_class::<control::Controller>()?;
    m.add_class::<task::Task>()?;
    m.add_class::<task::Run>()?;
    m.add_class::<sim::Sim>()?;
    m.add_class::<sim::SimState>()?;
    m.add_function(wrap_pyfunction!(primitives::submovement, m)?)?;
    m.add_function(wrap_pyfunction!(primitives::oscillation, m)?)?;
    Ok(())
}
