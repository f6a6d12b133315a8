//! `eda.Task` and `eda.Run`: a task file loaded, checked and run in eda's simulator through the
//! same task layer as `eda run`; the log as numpy columns, the metrics as dicts.

use std::collections::BTreeMap;

use eda_sim::{PreparedTask, TaskSpec};
use eda_task::TaskOptions;
use numpy::{PyArray1, PyArray2};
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
        let start = std::time::Instant::now();
        let run = py
            .allow_threads(|| eda_sim::run_task(task, &TaskOptions::scaled(time_scale)))
            .map_err(err)?;
        let wall_s = start.elapsed().as_secs_f64();
        let record = run.record(task.spec(), wall_s);
        Ok(Run {
            run,
            record,
            spec: task.spec().clone(),
            wall_s,
        })
    }
}

/// The outcome of a run.
#[pyclass(module = "eda")]
pub struct Run {
    run: eda_task::TaskRun,
    record: eda_task::RunRecord,
    /// The task it ran (its name, its inputs, what its record and figures read).
    spec: TaskSpec,
    /// Its wall-clock time (s).
    wall_s: f64,
}

impl Run {
    /// The log's columns of `names` (all present) as an (N, len) array, or None.
    fn columns<'py>(&self, py: Python<'py>, names: &[String]) -> Option<Bound<'py, PyArray2<f64>>> {
        let log = &self.run.log;
        let all = log.layout.names();
        let at: Vec<usize> = names
            .iter()
            .map(|n| all.iter().position(|c| c == n))
            .collect::<Option<_>>()?;
        let w = all.len();
        let mut v = Vec::with_capacity(log.rows() * at.len());
        for r in 0..log.rows() {
            v.extend(at.iter().map(|&c| log.data[r * w + c]));
        }
        Some(crate::array2(py, log.rows(), at.len(), v))
    }

    /// Per joint `prefix{i}{suffix}`, i from 1.
    fn joints<'py>(
        &self,
        py: Python<'py>,
        prefix: &str,
        suffix: &str,
    ) -> Option<Bound<'py, PyArray2<f64>>> {
        let n = self.run.start_q.len();
        let names: Vec<String> = (1..=n).map(|i| format!("{prefix}{i}{suffix}")).collect();
        self.columns(py, &names)
    }

    /// `prefix_x…`, `_y…`, `_z…` with `suffix`.
    fn xyz<'py>(
        &self,
        py: Python<'py>,
        prefix: &str,
        suffix: &str,
    ) -> Option<Bound<'py, PyArray2<f64>>> {
        let names: Vec<String> = ["x", "y", "z"]
            .iter()
            .map(|a| format!("{prefix}_{a}{suffix}"))
            .collect();
        self.columns(py, &names)
    }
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

    /// How the run ended: "completed", "interrupted", "fault" or "refused" (as `metrics.json`).
    #[getter]
    fn status(&self) -> PyResult<String> {
        let v = serde_json::to_value(self.record.outcome.status).map_err(err)?;
        Ok(v.as_str().unwrap_or_default().to_owned())
    }

    /// The task's checks with their verdicts: dicts of claim, phase, metric, min, max, value,
    /// evaluated (its phase ran to its end) and passed.
    #[getter]
    fn checks<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json(py, &self.record.outcome.checks)
    }

    /// The run record (`record.json` of `eda run`) as a dict.
    #[getter]
    fn record<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json(py, &self.record)
    }

    /// The time of every tick (s), (N,).
    #[getter]
    fn t<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, self.run.log.values(eda::log::Quantity::Time))
    }

    /// Measured joint positions (rad), (N, n).
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray2<f64>>> {
        self.joints(py, "q", "_rad")
    }

    /// The joint velocities the controller saw (rad/s), (N, n).
    #[getter]
    fn qd<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray2<f64>>> {
        self.joints(py, "qd", "_rad_s")
    }

    /// The commanded torques (N·m, without gravity), (N, n).
    #[getter]
    fn tau<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray2<f64>>> {
        self.joints(py, "tau", "_nm")
    }

    /// The first joint impedance's reference q0 (rad), (N, n), or None without one.
    #[getter]
    fn q0<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray2<f64>>> {
        self.joints(py, "q0_", "_rad")
    }

    /// The first position element's frame position (m), (N, 3), or None without one.
    #[getter]
    fn p<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray2<f64>>> {
        self.xyz(py, "p", "_m")
    }

    /// Write the run's files into `dir`/<task name>, as `eda run TASK --out dir --report
    /// REPORT --log-every N` does: `log.csv` (every `log_every`-th tick), `record.json`,
    /// `metrics.json`, and by `report` ("none", "figures" or "full") the figures (SVG) and
    /// `report.html`; with `gzip_logs`, `log.csv.gz` instead of `log.csv` (as `--gzip-logs`).
    /// Returns the run's folder.
    /// Refused: a folder there that eda did not make and that is not empty, a link, or one that
    /// holds the task's own files; a folder of an earlier run is replaced.
    #[pyo3(signature = (dir, report = "full", log_every = 1, gzip_logs = false))]
    fn save(
        &self,
        py: Python<'_>,
        dir: std::path::PathBuf,
        report: &str,
        log_every: usize,
        gzip_logs: bool,
    ) -> PyResult<std::path::PathBuf> {
        if !(1..=1000).contains(&log_every) {
            return Err(err(format!(
                "log_every {log_every} must be from 1 to 1000 ticks"
            )));
        }
        use eda_report::files::Level;
        let level = match report {
            "none" => Level::None,
            "figures" => Level::Figures,
            "full" => Level::Full,
            other => {
                return Err(err(format!(
                    "report '{other}' is not none, figures or full"
                )))
            }
        };
        let spec = &self.spec;
        py.allow_threads(|| {
            let at = eda_task::RunDir::create(&dir, &spec.name, &spec.inputs()).map_err(err)?;
            eda_report::files::save(
                spec,
                &self.run,
                &at,
                self.wall_s,
                level,
                log_every,
                gzip_logs,
            )
            .map(|saved| saved.dir)
            .map_err(err)
        })
    }

    /// The summary, the checks, the metrics and the key figures, for Jupyter.
    fn _repr_html_(&self) -> String {
        let figures = eda_report::figures::task_figures(&self.record, &self.run.log);
        eda_report::html::notebook(&self.record, &self.run.log, &figures)
    }

    /// Its virtual position p0 (m), (N, 3), or None.
    #[getter]
    fn p0<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray2<f64>>> {
        self.xyz(py, "p0", "_m")
    }
}

/// `value` as Python objects (through JSON: dicts, lists, numbers, strings).
fn json<'py, T: serde::Serialize>(py: Python<'py>, value: &T) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(value).map_err(err)?;
    py.import("json")?.call_method1("loads", (text,))
}
