//! `eda.Task` and `eda.Run`: a task file loaded, checked and run in eda's simulator through the
//! same task layer as `eda run`; the log as numpy columns, the metrics as dicts.

use std::collections::BTreeMap;

use eda_task::{PreparedTask, TaskOptions, TaskSpec};
use numpy::PyArray1;
use pyo3::prelude::*;

use crate::{array1, err};

/// A task file (TOML), read, parsed and prepared for eda's simulator (validated, built, its
/// DMPs learned) by the same constructor as every back end; errors name the file, the line
/// and the key.
#[pyclass(module = "eda")]
pub struct Task {
    task: PreparedTask,
}

impl Task {
    /// Prepared and checked as `eda check --static` checks (the settle and the first phase's
    /// start simulated): a task that loads is one that `run` starts.
    fn prepared(py: Python<'_>, spec: TaskSpec) -> PyResult<Self> {
        py.allow_threads(|| {
            let mut task = eda_sim::prepare(spec)?;
            eda_sim::check_task(&mut task)?;
            Ok(task)
        })
        .map(|task| Self { task })
        .map_err(|e: eda_task::TaskError| err(e))
    }
}

impl Task {
    /// The prepared task, to build a simulator of its world from.
    pub(crate) fn prepared_mut(&mut self) -> &mut PreparedTask {
        &mut self.task
    }
}

#[pymethods]
impl Task {
    /// The task's model, with its tool frames (what its controllers are built on).
    #[getter]
    fn model(&self) -> crate::model::Model {
        crate::model::Model::new(self.task.model().clone())
    }

    /// Read a task file; raises when it is invalid or when its run would be refused before
    /// its first tick (as `eda check --static`).
    #[staticmethod]
    fn load(py: Python<'_>, path: std::path::PathBuf) -> PyResult<Self> {
        Self::prepared(py, TaskSpec::from_file(&path).map_err(err)?)
    }

    /// Parse a task from its text; relative paths resolve against `base_dir`.
    #[staticmethod]
    #[pyo3(signature = (text, origin = "task.toml", base_dir = None))]
    fn from_toml(
        py: Python<'_>,
        text: &str,
        origin: &str,
        base_dir: Option<std::path::PathBuf>,
    ) -> PyResult<Self> {
        let mut spec = TaskSpec::from_toml(text, origin).map_err(err)?;
        spec.base_dir = base_dir.unwrap_or_else(|| ".".into());
        // the calibration file, as Task.load applies it (relative to base_dir)
        if let Some(c) = spec.robot.calibration.clone() {
            spec.apply_calibration(&c).map_err(err)?;
        }
        Self::prepared(py, spec)
    }

    /// The task's name.
    #[getter]
    fn name(&self) -> String {
        self.task.spec().name.clone()
    }

    /// The phases' names.
    #[getter]
    fn phases(&self) -> Vec<String> {
        self.task
            .spec()
            .phases
            .iter()
            .map(|p| p.name.clone())
            .collect()
    }

    /// Check everything `eda check` checks (it settles in simulation, and keeps the settled
    /// start for the runs after); raises on a refusal.
    fn check(&mut self, py: Python<'_>) -> PyResult<()> {
        let task = &mut self.task;
        py.allow_threads(|| eda_sim::check_task(task))
            .map_err(err)?;
        Ok(())
    }

    /// Run in eda's simulator with every phase's duration × `time_scale`. Releases the GIL.
    #[pyo3(signature = (time_scale = 1.0))]
    fn run(&self, py: Python<'_>, time_scale: f64) -> PyResult<Run> {
        if !(time_scale > 0.0 && time_scale <= 1.0) {
            return Err(err(format!("time_scale {time_scale} must be in (0, 1]")));
        }
        let task = &self.task;
        let run = py
            .allow_threads(|| eda_sim::run_task(task, &TaskOptions::scaled(time_scale)))
            .map_err(err)?;
        Ok(Run { run })
    }
}

/// The outcome of a run.
#[pyclass(module = "eda")]
pub struct Run {
    run: eda_task::TaskRun,
}

#[pymethods]
impl Run {
    /// The log's columns by name (`t_s`, `q1_rad`, `p_x_m`, `fz_n`, …), one entry per tick.
    #[getter]
    fn log<'py>(&self, py: Python<'py>) -> BTreeMap<String, Bound<'py, PyArray1<f64>>> {
        let log = &self.run.log;
        let w = log.layout.names().len();
        log.layout
            .names()
            .iter()
            .enumerate()
            .map(|(c, name)| {
                let col: Vec<f64> = (0..log.rows()).map(|r| log.data[r * w + c]).collect();
                (name.clone(), array1(py, col))
            })
            .collect()
    }

    /// Each phase's metrics (`tracking_rms_m`, `contact_force_mean_n`, …), by phase name.
    #[getter]
    fn metrics(&self) -> BTreeMap<String, BTreeMap<String, f64>> {
        self.run
            .phases
            .iter()
            .map(|p| (p.name.clone(), p.metrics.clone()))
            .collect()
    }

    /// Why the run stopped early, or None.
    #[getter]
    fn fault(&self) -> Option<String> {
        self.run.fault_line()
    }

    /// The joint configuration the run started from (rad).
    #[getter]
    fn start_q<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, self.run.start_q.clone())
    }
}
