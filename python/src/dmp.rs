//! `eda.Dmp` and `eda.RhythmicDmp`: learned from a demonstration by linear least squares (the
//! paper's imitation learning), rolled out, saved as the same JSON model files as `eda learn`.

use eda::dmp::{
    Demonstration, Differences, DmpConfig, Preprocess, Regression, RhythmicConfig, RolloutOptions,
};
use numpy::{AllowTypeChange, PyArray1, PyArray2, PyArrayLike1, PyArrayLike2};
use pyo3::prelude::*;

use crate::{array1, array2, err, matrix};

fn demonstration(
    t: &PyArrayLike1<'_, f64, AllowTypeChange>,
    x: &PyArrayLike2<'_, f64, AllowTypeChange>,
    names: Option<Vec<String>>,
) -> PyResult<Demonstration> {
    let times = crate::values(t, "t")?;
    let d = x.as_array().dim().1;
    let (rows, flat) = matrix(x, Some(times.len()), d, "x")?;
    let names = names.unwrap_or_else(|| {
        (0..d)
            .map(|k| {
                ["x", "y", "z"]
                    .get(k)
                    .map_or(format!("x{k}"), |s| s.to_string())
            })
            .collect()
    });
    if names.len() != d {
        return Err(err(format!("{} names for {d} coordinates", names.len())));
    }
    let positions = (0..rows)
        .map(|r| flat[r * d..(r + 1) * d].to_vec())
        .collect();
    Demonstration::from_samples(names, times, positions).map_err(err)
}

type RolloutArrays<'py> = (
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<f64>>,
);

fn arrays(py: Python<'_>, r: eda::dmp::Rollout) -> RolloutArrays<'_> {
    let (n, d) = (r.len(), r.dim);
    (
        array1(py, r.times),
        array2(py, n, d, r.positions),
        array2(py, n, d, r.velocities),
        array2(py, n, d, r.accelerations),
    )
}

/// A discrete DMP (the paper's formulation).
#[pyclass(module = "eda")]
pub struct Dmp {
    dmp: eda::dmp::Dmp,
}

#[pymethods]
impl Dmp {
    /// Learn from times `t` (s, increasing) and positions `x` (len(t) × D), with the options
    /// of `eda learn`: `n_basis` (N), `alpha_z`, `beta_z`, `alpha_s`, `ridge`, `regression`
    /// ("least_squares" or "locally_weighted"), `smooth_window_s` (Gaussian smoothing of the
    /// derivatives), `central` (central differences). Releases the GIL.
    #[staticmethod]
    #[pyo3(signature = (t, x, n_basis = 100, alpha_z = 1000.0, beta_z = 250.0, alpha_s = 1.0, ridge = 0.0, regression = "least_squares", smooth_window_s = None, central = false, names = None))]
    fn learn(
        py: Python<'_>,
        t: PyArrayLike1<'_, f64, AllowTypeChange>,
        x: PyArrayLike2<'_, f64, AllowTypeChange>,
        n_basis: usize,
        alpha_z: f64,
        beta_z: f64,
        alpha_s: f64,
        ridge: f64,
        regression: &str,
        smooth_window_s: Option<f64>,
        central: bool,
        names: Option<Vec<String>>,
    ) -> PyResult<Self> {
        let demo = demonstration(&t, &x, names)?;
        let regression = match regression {
            "least_squares" => Regression::LeastSquares,
            "locally_weighted" => Regression::LocallyWeighted,
            other => {
                return Err(err(format!(
                    "regression '{other}' is not least_squares or locally_weighted"
                )))
            }
        };
        let config = DmpConfig {
            n_basis,
            alpha_z,
            beta_z,
            alpha_s,
            ridge,
            regression,
            ..Default::default()
        };
        let pre = Preprocess {
            smooth_window_s,
            differences: if central {
                Differences::Central
            } else {
                Differences::Forward
            },
            ..Default::default()
        };
        let dmp = py
            .allow_threads(|| {
                let d = demo.preprocess(&pre)?;
                eda::dmp::Dmp::learn(&d, &config)
            })
            .map_err(err)?;
        Ok(Self { dmp })
    }

    /// Roll out every `dt` s (default: the demonstration's mean step) for `duration` s
    /// (default τ), optionally from a new `start`, to a new `goal`, with a new `tau`:
    /// (t, x, ẋ, ẍ).
    #[pyo3(signature = (dt = None, duration = None, start = None, goal = None, tau = None))]
    fn rollout<'py>(
        &self,
        py: Python<'py>,
        dt: Option<f64>,
        duration: Option<f64>,
        start: Option<Vec<f64>>,
        goal: Option<Vec<f64>>,
        tau: Option<f64>,
    ) -> PyResult<RolloutArrays<'py>> {
        let dt = dt.unwrap_or(self.dmp.tau_s / 1000.0);
        let options = RolloutOptions {
            duration_s: duration,
            start,
            goal,
            tau_s: tau,
            ..RolloutOptions::at_step(dt)
        };
        let dmp = &self.dmp;
        let r = py.allow_threads(|| dmp.rollout(&options)).map_err(err)?;
        Ok(arrays(py, r))
    }

    /// The model as JSON (the format of `eda learn -o`).
    fn to_json(&self) -> String {
        self.dmp.to_json()
    }

    /// Write the model to `path` (JSON, as `eda learn -o`): a new file renamed over what is
    /// there, so that a link at `path` is replaced, never written through.
    fn save(&self, path: std::path::PathBuf) -> PyResult<()> {
        eda::output::replace(&path, self.dmp.to_json().as_bytes())
            .map_err(|e| err(format!("cannot write {}: {e}", path.display())))
    }

    /// Read a model written by `save` or `eda learn -o`.
    #[staticmethod]
    fn load(path: std::path::PathBuf) -> PyResult<Self> {
        let text = eda::io::read_text(&path, eda::io::MAX_INPUT_BYTES).map_err(err)?;
        let dmp = eda::dmp::Dmp::from_json(&text, &path.display().to_string()).map_err(err)?;
        Ok(Self { dmp })
    }

    /// τ (s).
    #[getter]
    fn tau(&self) -> f64 {
        self.dmp.tau_s
    }

    /// Number of coordinates D.
    #[getter]
    fn dim(&self) -> usize {
        self.dmp.dim()
    }

    /// Coordinate names.
    #[getter]
    fn names(&self) -> Vec<String> {
        self.dmp.names.clone()
    }

    /// What learning warned about (an ill-conditioned fit, a goal near the start, …).
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.dmp.warnings.clone()
    }

    fn __repr__(&self) -> String {
        format!(
            "Dmp({} coordinates, tau = {} s)",
            self.dmp.dim(),
            self.dmp.tau_s
        )
    }
}

/// A rhythmic DMP learned from one period of a demonstration.
#[pyclass(module = "eda")]
pub struct RhythmicDmp {
    dmp: eda::dmp::RhythmicDmp,
}

#[pymethods]
impl RhythmicDmp {
    /// Learn from one period: times `t` (s) and positions `x` (len(t) × D), `n_basis` von
    /// Mises bases.
    #[staticmethod]
    #[pyo3(signature = (t, x, n_basis = 50, alpha_z = 1000.0, beta_z = 250.0, ridge = 1e-9))]
    fn learn(
        py: Python<'_>,
        t: PyArrayLike1<'_, f64, AllowTypeChange>,
        x: PyArrayLike2<'_, f64, AllowTypeChange>,
        n_basis: usize,
        alpha_z: f64,
        beta_z: f64,
        ridge: f64,
    ) -> PyResult<Self> {
        let demo = demonstration(&t, &x, None)?;
        let config = RhythmicConfig {
            n_basis,
            alpha_z,
            beta_z,
            ridge,
            ..Default::default()
        };
        let dmp = py
            .allow_threads(|| {
                let d = demo.preprocess(&Preprocess::default())?;
                eda::dmp::RhythmicDmp::learn(&d, &config)
            })
            .map_err(err)?;
        Ok(Self { dmp })
    }

    /// Roll out every `dt` s for `duration` s: (t, x, ẋ, ẍ).
    fn rollout<'py>(
        &self,
        py: Python<'py>,
        dt: f64,
        duration: f64,
    ) -> PyResult<RolloutArrays<'py>> {
        let dmp = &self.dmp;
        let r = py
            .allow_threads(|| dmp.rollout(dt, duration))
            .map_err(err)?;
        Ok(arrays(py, r))
    }

    /// The period (s).
    #[getter]
    fn period(&self) -> f64 {
        self.dmp.period_s
    }
}
