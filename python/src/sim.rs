//! `eda.Sim`: eda's simulated arm, stepped one control period at a time from Python, as eda's
//! run loop steps it: read what the robot measures, compute a torque, command it.

use eda::control::{Guarded, Limits, VelocityEstimator};
use eda::robot::{Robot, RobotState};
use eda::{Data, FrameId};
use eda_sim::{SimConfig, SimRobot};
use numpy::{AllowTypeChange, PyArray1, PyArrayLike1};
use pyo3::prelude::*;

use crate::model::Model;
use crate::task::Task;
use crate::{array1, err, vector};

/// What the simulator is made of: a task's world, or a bare arm.
#[derive(FromPyObject)]
pub enum Source<'py> {
    /// A task: its model with tool frames, table, canvas, simulated drives and friction (the
    /// calibration file applied), the first phase's tool mounted, at the task's start.
    Task(PyRefMut<'py, Task>),
    /// A model alone: no table, ideal drives, no friction.
    Model(PyRef<'py, Model>),
}

/// What `Sim.read` returns: (t, q, q̇).
type Measured<'py> = (f64, Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>);

/// The arm's state after a step.
#[pyclass(module = "eda", frozen)]
pub struct SimState {
    /// Time since the last reset (s).
    #[pyo3(get)]
    t: f64,
    q: Vec<f64>,
    qd: Vec<f64>,
    tool: [f64; 3],
    force: [f64; 3],
}

#[pymethods]
impl SimState {
    /// Joint positions (rad), exact (no sensor noise).
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, self.q.clone())
    }

    /// Joint velocities (rad/s), exact.
    #[getter]
    fn qd<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, self.qd.clone())
    }

    /// The tool frame's position (m, world): the first phase's first position element's
    /// frame for a task, the model's tip otherwise.
    #[getter]
    fn tool_position<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, self.tool.to_vec())
    }

    /// The table's force on the tool (N, world); zeros without a table or contact.
    #[getter]
    fn contact_force<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, self.force.to_vec())
    }

    fn __repr__(&self) -> String {
        format!(
            "SimState(t={:.4}, tool_position=[{:.4}, {:.4}, {:.4}], contact_force_z={:.3})",
            self.t, self.tool[0], self.tool[1], self.tool[2], self.force[2]
        )
    }
}

/// eda's simulated arm, stepped by the caller: `read()` gives what eda's run loop gives its
/// controller (the time since reset, the measured q with the task's sensor noise, q̇ by finite
/// differences with the task's velocity filter), `step(tau)` commands a torque (N·m, without
/// gravity: the simulated robot compensates it, as KUKA's and Franka's do) for one control
/// period and returns the new state. A loop of `read`, `Controller.step` and `step` is the
/// run loop of `eda run`, with its guard: torques saturated at the effort limits, a joint past
/// its position or velocity limit or a torque that is not finite raises `EdaError` naming the
/// fault; `reset` starts again.
#[pyclass(module = "eda", unsendable)]
pub struct Sim {
    /// The arm inside the run loop's guard.
    robot: Guarded<SimRobot>,
    start: (Vec<f64>, Vec<f64>),
    estimator: VelocityEstimator,
    alpha: f64,
    state: RobotState,
    t0: f64,
    tool: FrameId,
    data: Data,
    /// A task's tools and phases, to mount a phase's tool; None for a bare arm.
    scene: Option<Scene>,
}

/// What `Sim.mount` needs of a task: its world (tools and their contact geometry), and per
/// phase its name, its spec and the frame whose position the state reports.
struct Scene {
    world: eda_sim::SimWorld,
    phases: Vec<(eda_task::schema::PhaseSpec, FrameId)>,
}

impl Sim {
    fn build(
        sim: SimRobot,
        limits: Limits,
        alpha: f64,
        tool: FrameId,
        scene: Option<Scene>,
    ) -> PyResult<Self> {
        let n = sim.dof();
        let estimator = VelocityEstimator::new(n, sim.period_s(), alpha).map_err(err)?;
        let data = Data::new(sim.model());
        Ok(Self {
            start: (sim.q().to_vec(), sim.qd().to_vec()),
            t0: sim.time_s(),
            estimator,
            alpha,
            state: RobotState::new(n),
            tool,
            data,
            scene,
            robot: Guarded::new(sim, limits).map_err(err)?,
        })
    }

    fn sim(&self) -> &SimRobot {
        self.robot.inner()
    }

    fn snapshot(&mut self) -> SimState {
        let sim = self.robot.inner();
        let model = sim.model();
        eda::kinematics::forward_kinematics(model, &mut self.data, sim.q());
        let p = eda::kinematics::frame_pose(model, &self.data, self.tool).translation;
        let f = sim.contact_force();
        SimState {
            t: sim.time_s() - self.t0,
            q: sim.q().to_vec(),
            qd: sim.qd().to_vec(),
            tool: [p.x, p.y, p.z],
            force: [f.x, f.y, f.z],
        }
    }
}

#[pymethods]
impl Sim {
    /// The simulated world of `source`: a `Task` (at its start: `initial_q_rad`, or where the
    /// arm settles) or a `Model` (at `q`, default zeros, with `period_s` and the velocity
    /// filter `velocity_filter_alpha`, 1: none). `q` overrides a task's start.
    #[new]
    #[pyo3(signature = (source, q = None, period_s = 0.001, velocity_filter_alpha = 1.0))]
    fn new(
        py: Python<'_>,
        source: Source<'_>,
        q: Option<PyArrayLike1<'_, f64, AllowTypeChange>>,
        period_s: f64,
        velocity_filter_alpha: f64,
    ) -> PyResult<Self> {
        match source {
            Source::Task(mut task) => {
                let prepared = task.prepared_mut();
                let start = match q {
                    Some(q) => {
                        let q = vector(&q, prepared.model().dof(), "q")?;
                        eda_task::validate::within_limits(
                            prepared.spec(),
                            prepared.model(),
                            "q",
                            &q,
                        )
                        .map_err(err)?;
                        q
                    }
                    None => py
                        .allow_threads(|| eda_sim::task::start_configuration(prepared))
                        .map_err(err)?,
                };
                let sim = eda_sim::task::simulator(prepared, &start).map_err(err)?;
                let spec = prepared.spec();
                let limits = Limits {
                    position_policy: spec.robot.joint_limits.policy,
                    ..Limits::from_model(prepared.model())
                };
                let model = prepared.model();
                let phases: Vec<_> = spec
                    .phases
                    .iter()
                    .map(|p| {
                        let frame = p
                            .position
                            .first()
                            .and_then(|e| model.frame_id(&e.frame).ok());
                        (p.clone(), frame.unwrap_or_else(|| model.tip()))
                    })
                    .collect();
                let scene = Scene {
                    world: eda_sim::SimWorld::new(spec, model),
                    phases,
                };
                let tool = scene.phases[0].1;
                Self::build(sim, limits, spec.velocity_filter_alpha, tool, Some(scene))
            }
            Source::Model(model) => {
                let model = model.model.clone();
                let q = match q {
                    Some(q) => vector(&q, model.dof(), "q")?,
                    None => vec![0.0; model.dof()],
                };
                let (tip, limits) = (model.tip(), Limits::from_model(&model));
                let config = SimConfig::with_period(period_s);
                let sim = SimRobot::new(model, &q, config).map_err(err)?;
                Self::build(sim, limits, velocity_filter_alpha, tip, None)
            }
        }
    }

    /// Start again at `q` and `qd` (default: where the simulator started; rad, rad/s): the
    /// time since reset, the velocity estimate and the drives' history start anew, the canvas
    /// is blank and the first phase's tool mounted.
    #[pyo3(signature = (q = None, qd = None))]
    fn reset(
        &mut self,
        q: Option<PyArrayLike1<'_, f64, AllowTypeChange>>,
        qd: Option<PyArrayLike1<'_, f64, AllowTypeChange>>,
    ) -> PyResult<()> {
        let n = self.sim().dof();
        let q = match q {
            Some(q) => vector(&q, n, "q")?,
            None => self.start.0.clone(),
        };
        let qd = match qd {
            Some(qd) => vector(&qd, n, "qd")?,
            None => self.start.1.clone(),
        };
        let outside = q
            .iter()
            .zip(self.sim().model().joints())
            .position(|(x, j)| *x < j.lower || *x > j.upper);
        if let Some(i) = outside {
            return Err(err(format!(
                "q: joint {} at {} rad is outside its limits",
                i + 1,
                q[i]
            )));
        }
        // the guard anew (no fault, no last torque) around the arm at its new state
        self.robot.restart();
        let sim = self.robot.inner_mut();
        sim.set_state(&q, &qd);
        sim.reset_drives();
        self.t0 = sim.time_s();
        // the canvas blank and the first phase's tool mounted, as at the start
        if let Some(config) = sim.canvas().map(|c| *c.config()) {
            sim.set_canvas(config).map_err(err)?;
        }
        if let Some(scene) = &self.scene {
            let (spec, frame) = &scene.phases[0];
            scene.world.mount(sim, spec);
            self.tool = *frame;
        }
        self.estimator = VelocityEstimator::new(n, sim.period_s(), self.alpha).map_err(err)?;
        Ok(())
    }

    /// What eda's run loop gives its controller at this tick: (t since reset in s, measured q
    /// in rad, q̇ estimated in rad/s). Call it once per tick, before `step`: each call advances
    /// the velocity estimate.
    fn read<'py>(&mut self, py: Python<'py>) -> PyResult<Measured<'py>> {
        self.robot
            .read(&mut self.state)
            .map_err(|f| err(format!("the simulated arm stopped: {f}")))?;
        let qd = self.estimator.update(&self.state.q).to_vec();
        Ok((
            self.state.time_s - self.t0,
            array1(py, self.state.q.clone()),
            array1(py, qd),
        ))
    }

    /// Command `tau` (N·m, without gravity) for one control period; the new state. Raises
    /// `EdaError` naming the fault when the arm faults.
    fn step(&mut self, tau: PyArrayLike1<'_, f64, AllowTypeChange>) -> PyResult<SimState> {
        let tau = vector(&tau, self.sim().dof(), "tau")?;
        self.robot
            .command(&tau)
            .map_err(|f| err(format!("the simulated arm stopped: {f}")))?;
        Ok(self.snapshot())
    }

    /// Mount the tool of the task's phase `phase` (its name or index), as eda's run loop does
    /// when the phase begins: its contact geometry touches the table (a pen inks, an eraser
    /// erases), and the state reports the phase's first position element's frame. A phase
    /// without a tool leaves the flange bare.
    fn mount(&mut self, phase: &Bound<'_, PyAny>) -> PyResult<()> {
        let Some(scene) = &self.scene else {
            return Err(err(
                "mount: a Sim of a bare model has no tools (build it from a Task)",
            ));
        };
        let names = || {
            scene
                .phases
                .iter()
                .map(|(p, _)| format!("'{}'", p.name))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let index = if let Ok(i) = phase.extract::<usize>() {
            (i < scene.phases.len()).then_some(i).ok_or_else(|| {
                err(format!(
                    "mount: phase {i} is not one of the task's {} phases",
                    scene.phases.len()
                ))
            })?
        } else if let Ok(name) = phase.extract::<String>() {
            scene
                .phases
                .iter()
                .position(|(p, _)| p.name == name)
                .ok_or_else(|| {
                    err(format!(
                        "mount: the task has no phase '{name}' (its phases: {})",
                        names()
                    ))
                })?
        } else {
            return Err(pyo3::exceptions::PyTypeError::new_err(
                "mount: give a phase's name (str) or index (int)",
            ));
        };
        let (spec, frame) = &scene.phases[index];
        scene.world.mount(self.robot.inner_mut(), spec);
        self.tool = *frame;
        Ok(())
    }

    /// The ink on the task's canvas (m, world x and y), (N, 2): one point per inked cell;
    /// None without a canvas.
    #[getter]
    fn ink<'py>(&self, py: Python<'py>) -> Option<Bound<'py, numpy::PyArray2<f64>>> {
        let points = self.sim().canvas()?.ink_points();
        let flat: Vec<f64> = points.iter().flatten().copied().collect();
        Some(crate::array2(py, points.len(), 2, flat))
    }

    /// The state now.
    #[getter]
    fn state(&mut self) -> SimState {
        self.snapshot()
    }

    /// The control period (s).
    #[getter]
    fn period_s(&self) -> f64 {
        self.sim().period_s()
    }

    /// The arm's joints.
    #[getter]
    fn dof(&self) -> usize {
        self.sim().dof()
    }

    fn __repr__(&self) -> String {
        format!(
            "Sim('{}', {} joints, {} s period)",
            self.sim().model().name,
            self.sim().dof(),
            self.sim().period_s()
        )
    }
}
