//! Build a task's model, simulator and controllers, settle the start, run the phases, and
//! measure what happened.

use std::collections::{BTreeMap, HashMap};

use eda::control::{
    Controller, Guarded, Limits, OrientationReference, PositionActuated, PositionActuation,
};
use eda::dmp::{Demonstration, Dmp, Preprocess, RolloutOptions};
use eda::kinematics::{forward_kinematics, frame_pose};
use eda::model::UrdfOptions;
use eda::primitives::{
    InPlane, OrientationSubmovement, Oscillation, Plane, Primitive, Reversed, SampledTrajectory,
    Submovement, VirtualTrajectory,
};
use eda::robot::{Fault, Robot};
use eda::run::{run, Log, RunOptions, VelocitySource};
use eda::spatial::so3;
use eda::{Data, FrameId, Model, Pose};
use nalgebra::{Matrix3, Rotation3, Vector2, Vector3};

use crate::task::{Actuation, PhaseSpec, TaskError, TaskSpec, TermSpec};
use crate::{SimConfig, SimRobot, Tool};

/// How to run a task.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TaskOptions {
    /// Multiply every phase duration by this (< 1 for short test runs; phases of a shortened
    /// run that start away from their virtual trajectory are bridged over 0.5 s).
    pub time_scale: f64,
}

impl Default for TaskOptions {
    fn default() -> Self {
        Self { time_scale: 1.0 }
    }
}

/// The outcome of one phase.
#[derive(Clone, Debug, PartialEq)]
pub struct PhaseResult {
    /// The phase's name.
    pub name: String,
    /// Robot time at its start and end (s).
    pub span_s: (f64, f64),
    /// Rows of the log belonging to it.
    pub rows: (usize, usize),
    /// Named figures (units in the names).
    pub metrics: BTreeMap<String, f64>,
}

/// Everything a task run produced.
#[derive(Debug)]
pub struct TaskRun {
    /// The task's name.
    pub name: String,
    /// One row per control tick of every phase.
    pub log: Log,
    /// The joint configuration the run started from (settled or given), rad.
    pub start_q: Vec<f64>,
    /// Per phase.
    pub phases: Vec<PhaseResult>,
    /// The fault that ended the run early, with its robot time.
    pub fault: Option<(Fault, f64)>,
    /// Demonstrated paths (world x, y in m) of the DMP terms, for figures and metrics.
    pub demonstrations: Vec<Vec<[f64; 2]>>,
    /// The DMP's reproduction of each demonstration (world x, y in m).
    pub reproductions: Vec<Vec<[f64; 2]>>,
    /// Ink on the canvas at the end of each phase (world x, y in m).
    pub ink_after_phase: Vec<Vec<[f64; 2]>>,
    /// World poses of every body at the log rows (sampled every `replay_stride` rows) for replay.
    pub replay: Vec<Vec<[f64; 3]>>,
    /// Rows between replay samples.
    pub replay_stride: usize,
}

fn invalid(spec: &TaskSpec, key: String, e: impl std::fmt::Display) -> TaskError {
    TaskError::Invalid {
        path: if spec.origin.is_empty() {
            spec.base_dir.display().to_string()
        } else {
            spec.origin.clone()
        },
        key,
        message: e.to_string(),
    }
}

/// The task's model with its tool frames.
pub fn build_model(spec: &TaskSpec) -> Result<Model, TaskError> {
    let mut model = if spec.robot.model == "iiwa14" {
        Model::from_urdf_str(
            eda::model::IIWA14_URDF,
            "iiwa14",
            &UrdfOptions {
                tip: spec.robot.tip.clone(),
                armature: spec.robot.armature,
                ..Default::default()
            },
        )
    } else {
        Model::from_urdf_file(
            spec.resolve(&spec.robot.model),
            &UrdfOptions {
                tip: spec.robot.tip.clone(),
                armature: spec.robot.armature,
                ..Default::default()
            },
        )
    }
    .map_err(|e| invalid(spec, "robot.model".into(), e))?;
    for (i, t) in spec.robot.tools.iter().enumerate() {
        model
            .add_frame(
                &t.name,
                &t.parent,
                Pose::from_xyz_rpy(t.offset_m, t.rpy_rad),
            )
            .map_err(|e| invalid(spec, format!("robot.tools[{i}]"), e))?;
    }
    Ok(model)
}

/// A demonstrated path and its DMP rollout (world x, y in m).
/// A DMP term's demonstration and its reproduction (world x, y in m).
pub type DrawnPath = (Vec<[f64; 2]>, Vec<[f64; 2]>);

/// A built DMP term: the trajectory, the demonstrated path and its rollout (world xy).
#[derive(Clone, Debug)]
struct DmpTerm {
    trajectory: InPlane<SampledTrajectory<2>>,
    demo: Vec<[f64; 2]>,
    rollout: Vec<[f64; 2]>,
}

/// What building a task's controllers costs most, done once: the DMP terms (demonstration
/// loaded, shaped, smoothed, learned and rolled out), shared by the phases and the settle that
/// use the same term. Prepare it before a real robot starts commanding, so that building a
/// phase's controller between two ticks takes microseconds, not milliseconds.
#[derive(Debug, Default)]
pub struct TaskCache {
    dmps: HashMap<String, DmpTerm>,
}

impl TaskCache {
    /// DMP terms held.
    pub fn len(&self) -> usize {
        self.dmps.len()
    }

    /// Whether no term is held.
    pub fn is_empty(&self) -> bool {
        self.dmps.is_empty()
    }

    /// Build every DMP term of every phase of `spec`.
    pub fn prepare(spec: &TaskSpec) -> Result<Self, TaskError> {
        let mut cache = Self::default();
        for (i, phase) in spec.phases.iter().enumerate() {
            for (k, p) in phase.position.iter().enumerate() {
                for (j, term) in p.trajectory.iter().enumerate() {
                    if matches!(term, TermSpec::Dmp { .. }) {
                        let key = format!("phases[{i}].position[{k}].trajectory[{j}]");
                        cache.dmp(spec, &key, term, spec.control_period_s)?;
                    }
                }
            }
        }
        Ok(cache)
    }

    /// The DMP term `term` (its key names it in errors), built on first use.
    fn dmp(
        &mut self,
        spec: &TaskSpec,
        key: &str,
        term: &TermSpec,
        period: f64,
    ) -> Result<DmpTerm, TaskError> {
        // everything the built term depends on: the term without its start time and direction
        let mut canonical = term.clone();
        if let TermSpec::Dmp {
            start_s, reversed, ..
        } = &mut canonical
        {
            *start_s = 0.0;
            *reversed = false;
        }
        let id = format!("{canonical:?}|{period:?}");
        if let Some(d) = self.dmps.get(&id) {
            return Ok(d.clone());
        }
        let d = build_dmp(spec, key, term, period)?;
        self.dmps.insert(id, d.clone());
        Ok(d)
    }
}

fn build_dmp(
    spec: &TaskSpec,
    key: &str,
    term: &TermSpec,
    period: f64,
) -> Result<DmpTerm, TaskError> {
    let TermSpec::Dmp {
        demo,
        size_m,
        centre_m,
        samples,
        duration_s,
        smooth_window_s,
        dmp,
        ..
    } = term
    else {
        unreachable!()
    };
    let err = |e: eda::Error| invalid(spec, key.to_owned(), e);
    let raw = Demonstration::from_csv(spec.resolve(demo)).map_err(err)?;
    if raw.dim() != 2 {
        return Err(invalid(
            spec,
            key.into(),
            format!(
                "the demonstration has {} coordinates; a drawing needs 2 (t, x, y)",
                raw.dim()
            ),
        ));
    }
    // resample to the requested count, stretch to τ, scale and centre on the table
    let resampled = match samples {
        Some(p) if *p >= 5 => raw
            .preprocess(&Preprocess {
                resample_dt_s: Some(raw.duration_s() / (*p - 1) as f64),
                ..Default::default()
            })
            .map_err(err)?,
        Some(p) => {
            return Err(invalid(
                spec,
                format!("{key}.samples"),
                format!("{p} is fewer than 5"),
            ))
        }
        None => raw.clone(),
    };
    eda::primitives::check_positive(&format!("{key}.duration_s"), *duration_s).map_err(err)?;
    if *duration_s > MAX_PHASE_S
        || samples.is_some_and(|p| p > 1_000_000)
        || duration_s / period > 1e7
    {
        return Err(invalid(spec, key.into(), format!("duration_s must be at most {MAX_PHASE_S} s (and 1e7 control periods), samples at most 1e6")));
    }
    eda::primitives::check_positive(&format!("{key}.size_m"), *size_m).map_err(err)?;
    let stretch = duration_s / resampled.duration_s();
    let t0 = resampled.times[0];
    let times: Vec<f64> = resampled.times.iter().map(|t| (t - t0) * stretch).collect();
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in &resampled.positions {
        for d in 0..2 {
            lo[d] = lo[d].min(p[d]);
            hi[d] = hi[d].max(p[d]);
        }
    }
    let factor = size_m / (hi[0] - lo[0]).max(hi[1] - lo[1]);
    let pos: Vec<Vec<f64>> = resampled
        .positions
        .iter()
        .map(|p| {
            (0..2)
                .map(|d| (p[d] - 0.5 * (lo[d] + hi[d])) * factor + centre_m[d])
                .collect()
        })
        .collect();
    let demo_world: Vec<[f64; 2]> = pos.iter().map(|p| [p[0], p[1]]).collect();
    let shaped = Demonstration::from_samples(resampled.names.clone(), times, pos).map_err(err)?;
    let pre = shaped
        .preprocess(&Preprocess {
            smooth_window_s: *smooth_window_s,
            ..Default::default()
        })
        .map_err(err)?;
    let learned = Dmp::learn(&pre, dmp).map_err(err)?;
    let r = learned
        .rollout(&RolloutOptions::at_step(period))
        .map_err(err)?;
    let rollout: Vec<[f64; 2]> = r.positions.chunks_exact(2).map(|c| [c[0], c[1]]).collect();
    let trajectory = InPlane {
        inner: r.to_trajectory::<2>().map_err(err)?,
        origin: Vector3::new(0.0, 0.0, centre_m[2]),
        u: Vector3::x(),
        v: Vector3::y(),
    };
    Ok(DmpTerm {
        trajectory,
        demo: demo_world,
        rollout,
    })
}

fn plane(spec: &TaskSpec, key: &str, name: &str) -> Result<Plane<3>, TaskError> {
    let (i, j) = match name {
        "xy" => (0, 1),
        "yz" => (1, 2),
        "xz" => (0, 2),
        other => {
            return Err(invalid(
                spec,
                format!("{key}.plane"),
                format!("'{other}' is not one of \"xy\", \"yz\", \"xz\""),
            ))
        }
    };
    Plane::axes(i, j).map_err(|e| invalid(spec, key.into(), e))
}

/// The virtual trajectory of a position element, plus the DMP terms' paths.
fn build_trajectory(
    spec: &TaskSpec,
    key: &str,
    terms: &[TermSpec],
    period: f64,
    paths: &mut Vec<DrawnPath>,
    cache: &mut TaskCache,
) -> Result<VirtualTrajectory<3>, TaskError> {
    let mut x0 = VirtualTrajectory::new();
    for (k, term) in terms.iter().enumerate() {
        let key = format!("{key}.trajectory[{k}]");
        let err = |e: eda::Error| invalid(spec, key.clone(), e);
        match term {
            TermSpec::Constant { position_m } => {
                x0.add(eda::primitives::Constant(Vector3::from(*position_m)));
            }
            TermSpec::Submovement {
                start_s,
                duration_s,
                from_m,
                to_m,
                amplitude_m,
                basis,
            } => {
                let sub = match (from_m, to_m, amplitude_m) {
                    (Some(a), Some(b), None) => Submovement::from_to(
                        Vector3::from(*a),
                        Vector3::from(*b),
                        *start_s,
                        *duration_s,
                        *basis,
                    ),
                    (None, None, Some(a)) => {
                        Submovement::displacement(Vector3::from(*a), *start_s, *duration_s, *basis)
                    }
                    _ => {
                        return Err(invalid(
                            spec,
                            key,
                            "give either from_m and to_m, or amplitude_m",
                        ))
                    }
                }
                .map_err(err)?;
                x0.add(sub);
            }
            TermSpec::Oscillation {
                radius_m,
                radius2_m,
                omega_rad_s,
                plane: p,
                phase_rad,
                start_s,
                stop_s,
                ramp_s,
            } => {
                let pl = plane(spec, &key, p)?;
                let osc = Oscillation::new(
                    pl,
                    *radius_m,
                    radius2_m.unwrap_or(*radius_m),
                    *omega_rad_s,
                    *phase_rad,
                    *start_s,
                    stop_s.unwrap_or(f64::INFINITY),
                    *ramp_s,
                )
                .map_err(err)?;
                x0.add(osc);
            }
            TermSpec::Dmp {
                reversed, start_s, ..
            } => {
                let d = cache.dmp(spec, &key, term, period)?;
                paths.push((d.demo, d.rollout));
                if *reversed {
                    let r = Reversed::new(d.trajectory, *start_s)
                        .ok_or_else(|| invalid(spec, key.clone(), "cannot reverse"))?;
                    x0.add(r);
                } else {
                    x0.add(eda::primitives::Shifted {
                        inner: d.trajectory,
                        delay_s: *start_s,
                        offset: Vector3::zeros(),
                    });
                }
            }
            TermSpec::Sampled {
                file,
                speed,
                start_s,
            } => {
                let demo = Demonstration::from_csv(spec.resolve(file)).map_err(err)?;
                if demo.dim() != 3 {
                    return Err(invalid(
                        spec,
                        key,
                        format!(
                            "{} has {} position columns; expected 3 (x, y, z in m)",
                            file,
                            demo.dim()
                        ),
                    ));
                }
                let pos = demo
                    .positions
                    .iter()
                    .map(|p| Vector3::new(p[0], p[1], p[2]))
                    .collect();
                let t = SampledTrajectory::from_positions(demo.times.clone(), pos)
                    .map_err(err)?
                    .played(*start_s, *speed)
                    .map_err(err)?;
                x0.add(t);
            }
        }
    }
    Ok(x0)
}

/// Build the controller of a phase for the robot at `q` (orientation "hold" and joint targets
/// start from the measured pose).
fn build_controller(
    spec: &TaskSpec,
    model: &Model,
    index: usize,
    phase: &PhaseSpec,
    q: &[f64],
    paths: &mut Vec<DrawnPath>,
    cache: &mut TaskCache,
) -> Result<Controller, TaskError> {
    let n = model.dof();
    let key = |s: &str| format!("phases[{index}].{s}");
    let period = spec.control_period_s;
    let mut c = Controller::new(model.clone());
    let mut data = Data::new(model);
    forward_kinematics(model, &mut data, q);
    if let Some(b) = &phase.joint_damping {
        let m = b
            .matrix(n, &key("joint_damping"))
            .map_err(|e| invalid(spec, key("joint_damping"), e))?;
        c.add_joint_damping(m)
            .map_err(|e| invalid(spec, key("joint_damping"), e))?;
    }
    for (k, j) in phase.joint_impedance.iter().enumerate() {
        let kk = key(&format!("joint_impedance[{k}]"));
        let err = |e: eda::Error| invalid(spec, kk.clone(), e);
        let mut refs: Vec<VirtualTrajectory<1>> = q
            .iter()
            .map(|&qi| VirtualTrajectory::starting_at(nalgebra::Vector1::new(qi)))
            .collect();
        for (m, mv) in j.moves.iter().enumerate() {
            if mv.amplitude_rad.len() != n {
                return Err(invalid(
                    spec,
                    format!("{kk}.moves[{m}].amplitude_rad"),
                    format!("has {} entries, expected {n}", mv.amplitude_rad.len()),
                ));
            }
            for (i, r) in refs.iter_mut().enumerate() {
                r.add(
                    Submovement::displacement(
                        nalgebra::Vector1::new(mv.amplitude_rad[i]),
                        mv.start_s,
                        mv.duration_s,
                        mv.basis,
                    )
                    .map_err(err)?,
                );
            }
        }
        c.add_joint_impedance(
            j.stiffness.matrix(n, &kk).map_err(err)?,
            j.damping.matrix(n, &kk).map_err(err)?,
            refs,
        )
        .map_err(err)?;
    }
    let m3 = |g: &crate::task::Gain, k: &str| -> Result<Matrix3<f64>, TaskError> {
        let m = g.matrix(3, k).map_err(|e| invalid(spec, k.to_owned(), e))?;
        Ok(Matrix3::from_fn(|i, j| m[(i, j)]))
    };
    for (k, p) in phase.position.iter().enumerate() {
        let kk = key(&format!("position[{k}]"));
        let frame = model
            .frame_id(&p.frame)
            .map_err(|e| invalid(spec, format!("{kk}.frame"), e))?;
        let x0 = build_trajectory(spec, &kk, &p.trajectory, period, paths, cache)?;
        c.add_position(
            frame,
            m3(&p.stiffness, &format!("{kk}.stiffness"))?,
            m3(&p.damping, &format!("{kk}.damping"))?,
            p.damping_mode,
            x0,
        )
        .map_err(|e| invalid(spec, kk.clone(), e))?;
    }
    for (k, o) in phase.orientation.iter().enumerate() {
        let kk = key(&format!("orientation[{k}]"));
        let frame = model
            .frame_id(&o.frame)
            .map_err(|e| invalid(spec, format!("{kk}.frame"), e))?;
        let r0 = match (o.rpy_rad, o.matrix) {
            (Some(rpy), None) => so3::from_rpy(rpy[0], rpy[1], rpy[2]),
            (None, Some(m)) => {
                let mm = Matrix3::from_fn(|i, j| m[i][j]);
                if (mm.transpose() * mm - Matrix3::identity()).amax() > 1e-6
                    || mm.determinant() < 0.0
                {
                    return Err(invalid(
                        spec,
                        format!("{kk}.matrix"),
                        "is not a rotation (orthonormal, determinant +1)",
                    ));
                }
                so3::orthonormalize(&mm)
            }
            (None, None) => frame_pose(model, &data, frame).rotation,
            (Some(_), Some(_)) => {
                return Err(invalid(spec, kk, "give rpy_rad or matrix, not both"))
            }
        };
        let reference = match &o.turn {
            None => OrientationReference::Constant(r0),
            Some(t) => OrientationReference::Submovement(
                OrientationSubmovement::new(
                    r0,
                    so3::from_rpy(t.to_rpy_rad[0], t.to_rpy_rad[1], t.to_rpy_rad[2]),
                    t.start_s,
                    t.duration_s,
                    t.basis,
                )
                .map_err(|e| invalid(spec, format!("{kk}.turn"), e))?,
            ),
        };
        c.add_orientation(
            frame,
            m3(&o.stiffness, &format!("{kk}.stiffness"))?,
            m3(&o.damping, &format!("{kk}.damping"))?,
            o.damping_mode,
            reference,
        )
        .map_err(|e| invalid(spec, kk.clone(), e))?;
    }
    Ok(c)
}

/// The pieces of a task for driving another robot (the FRI loopback): the model with tools, the
/// start configuration (settled in simulation unless the file gives one), and a simulator at it.
pub fn prepare(spec: &TaskSpec) -> Result<(Model, Vec<f64>), TaskError> {
    validate(spec)?;
    let model = build_model(spec)?;
    let q = start_configuration(spec, &model, &mut TaskCache::default())?;
    Ok((model, q))
}

/// A simulator of the task's environment at `q`, with the first phase's tool.
pub fn simulator(spec: &TaskSpec, model: &Model, q: &[f64]) -> Result<SimRobot, TaskError> {
    let mut sim = make_sim(spec, model, q)?;
    SimStage::new(spec, model).mount(&mut sim, &spec.phases[0]);
    Ok(sim)
}

/// The controller of phase `index` for the robot at `q`.
pub fn phase_controller(
    spec: &TaskSpec,
    model: &Model,
    index: usize,
    q: &[f64],
) -> Result<Controller, TaskError> {
    phase_controller_cached(spec, model, index, q, &mut TaskCache::default())
}

/// The controller of phase `index` for the robot at `q`, its DMP terms from `cache`.
pub fn phase_controller_cached(
    spec: &TaskSpec,
    model: &Model,
    index: usize,
    q: &[f64],
    cache: &mut TaskCache,
) -> Result<Controller, TaskError> {
    let phase = spec
        .phases
        .get(index)
        .ok_or_else(|| invalid(spec, "phases".into(), format!("no phase {index}")))?;
    build_controller(spec, model, index, phase, q, &mut Vec::new(), cache)
}

/// Tracking and contact metrics of log rows [a, b).
pub fn log_metrics(log: &Log, a: usize, b: usize, table: bool) -> BTreeMap<String, f64> {
    phase_metrics(log, a, b, table)
}

/// Check the whole task without running it: model, tools, every phase's controller and
/// trajectories (DMPs are learned).
pub fn check_task(spec: &TaskSpec) -> Result<Model, TaskError> {
    validate(spec)?;
    let model = build_model(spec)?;
    let q = start_guess(spec, &model)?;
    // the simulated world (friction, servo, table, canvas) is checked by building it
    make_sim(spec, &model, &q)?;
    let mut paths = Vec::new();
    let mut cache = TaskCache::default();
    for (i, p) in spec.phases.iter().enumerate() {
        build_controller(spec, &model, i, p, &q, &mut paths, &mut cache)?;
    }
    Ok(model)
}

/// The longest phase (s) a simulated run accepts (its log is kept in memory).
pub const MAX_PHASE_S: f64 = 600.0;

fn validate(spec: &TaskSpec) -> Result<(), TaskError> {
    let pos = |k: &str, v: f64| {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(invalid(spec, k.into(), format!("{v} must be positive")))
        }
    };
    pos("control_period_s", spec.control_period_s)?;
    if !(spec.velocity_filter_alpha > 0.0 && spec.velocity_filter_alpha <= 1.0) {
        return Err(invalid(
            spec,
            "velocity_filter_alpha".into(),
            "must be in (0, 1]",
        ));
    }
    if spec.phases.is_empty() {
        return Err(invalid(
            spec,
            "phases".into(),
            "a task needs at least one phase",
        ));
    }
    for (i, t) in spec.robot.tools.iter().enumerate() {
        t.contact
            .validate()
            .map_err(|e| invalid(spec, format!("robot.tools[{i}].contact"), e))?;
    }
    if let Some(t) = &spec.environment.table {
        t.validate()
            .map_err(|e| invalid(spec, "environment.table".into(), e))?;
    }
    for (i, p) in spec.phases.iter().enumerate() {
        pos(&format!("phases[{i}].duration_s"), p.duration_s)?;
        if let Some(t) = &p.tool {
            if !spec.robot.tools.iter().any(|x| &x.name == t) {
                return Err(invalid(
                    spec,
                    format!("phases[{i}].tool"),
                    format!("'{t}' is not one of robot.tools"),
                ));
            }
        }
    }
    Ok(())
}

fn start_guess(spec: &TaskSpec, model: &Model) -> Result<Vec<f64>, TaskError> {
    let q = spec
        .robot
        .initial_q_rad
        .clone()
        .or_else(|| spec.robot.home_q_rad.clone())
        .unwrap_or_else(|| vec![0.0; model.dof()]);
    model
        .check_vector("robot.initial_q_rad", &q)
        .map_err(|e| invalid(spec, "robot.initial_q_rad".into(), e))?;
    Ok(q)
}

fn sim_config(spec: &TaskSpec) -> SimConfig {
    let mut c = spec.environment.sim.clone();
    c.period_s = spec.control_period_s;
    if spec.environment.table.is_some() {
        c.table = spec.environment.table;
    }
    c
}

fn make_sim(spec: &TaskSpec, model: &Model, q: &[f64]) -> Result<SimRobot, TaskError> {
    let mut sim = SimRobot::new(model.clone(), q, sim_config(spec))
        .map_err(|e| invalid(spec, "environment.sim".into(), e))?;
    if let Some(c) = spec.environment.canvas {
        sim.set_canvas(c)
            .map_err(|e| invalid(spec, "environment.canvas".into(), e))?;
    }
    Ok(sim)
}

/// Settle: hold the first virtual pose of phase 0 with its own gains from the home posture.
fn settle(spec: &TaskSpec, model: &Model, cache: &mut TaskCache) -> Result<Vec<f64>, TaskError> {
    let home = start_guess(spec, model)?;
    let first = &spec.phases[0];
    // the same elements, every trajectory frozen at its value at t = 0
    // (the phase's own controller is built, and fully checked, when the phase starts)
    let mut frozen = first.clone();
    for (k, p) in frozen.position.iter_mut().enumerate() {
        let x0 = build_trajectory(
            spec,
            &format!("phases[0].position[{k}]"),
            &p.trajectory,
            spec.control_period_s,
            &mut Vec::new(),
            cache,
        )?;
        let start = x0.eval(0.0).position;
        p.trajectory = vec![TermSpec::Constant {
            position_m: [start.x, start.y, start.z],
        }];
    }
    for o in &mut frozen.orientation {
        o.turn = None;
    }
    frozen.joint_impedance.clear();
    let mut c = build_controller(spec, model, 0, &frozen, &home, &mut Vec::new(), cache)?;
    let mut sim = make_sim(spec, model, &home)?;
    SimStage::new(spec, model).mount(&mut sim, first);
    let mut log = Log::for_run(&c, &sim);
    let opts = RunOptions {
        duration_s: spec.robot.settle_s,
        phase: 0,
        velocity: VelocitySource::FiniteDifference {
            alpha: spec.velocity_filter_alpha,
        },
    };
    let out = run(&mut sim, &mut c, &opts, &mut log)
        .map_err(|e| invalid(spec, "robot.settle_s".into(), e))?;
    if let Some(f) = out.fault {
        return Err(invalid(
            spec,
            "robot.home_q_rad".into(),
            format!("settling from the home posture faulted: {f}"),
        ));
    }
    Ok(sim.q().to_vec())
}

/// The parts of a task run that depend on the robot it runs on: the simulator mounts each
/// phase's tool and measures its canvas; a real robot has nothing to add.
pub trait Stage<R> {
    /// The joint positions (rad) the robot is at now, when known without reading a tick (the
    /// runner otherwise uses the last logged measurement).
    fn q_now(&self, _robot: &R) -> Option<Vec<f64>> {
        None
    }
    /// Before phase `index` starts.
    fn begin_phase(&mut self, _robot: &mut R, _index: usize, _phase: &PhaseSpec) {}
    /// After phase `index`: add the stage's own figures to its metrics.
    fn end_phase(
        &mut self,
        _robot: &R,
        _phase: &PhaseSpec,
        _paths: &[DrawnPath],
        _metrics: &mut BTreeMap<String, f64>,
    ) {
    }
}

/// Robots backed by the simulator: directly, or through position actuation.
pub trait Simulated {
    /// The simulator.
    fn sim(&self) -> &SimRobot;
    /// The simulator, mutably.
    fn sim_mut(&mut self) -> &mut SimRobot;
}

impl Simulated for SimRobot {
    fn sim(&self) -> &SimRobot {
        self
    }
    fn sim_mut(&mut self) -> &mut SimRobot {
        self
    }
}

impl Simulated for PositionActuated<SimRobot> {
    fn sim(&self) -> &SimRobot {
        self.inner()
    }
    fn sim_mut(&mut self) -> &mut SimRobot {
        self.inner_mut()
    }
}

/// The simulator's stage: tools per phase, ink after each phase and the drawing metrics.
#[derive(Clone, Debug)]
pub struct SimStage {
    spec_tools: Vec<(String, FrameId, Tool)>,
    tip: FrameId,
    ink_before: usize,
    /// Ink on the canvas at the end of each phase (world x, y in m).
    pub ink_after_phase: Vec<Vec<[f64; 2]>>,
}

impl SimStage {
    /// For a task's tools on `model`.
    pub fn new(spec: &TaskSpec, model: &Model) -> Self {
        Self {
            spec_tools: spec
                .robot
                .tools
                .iter()
                .map(|t| {
                    let frame = model.frame_id(&t.name).expect("tool frames exist");
                    (t.name.clone(), frame, t.contact.clone())
                })
                .collect(),
            tip: model.tip(),
            ink_before: 0,
            ink_after_phase: Vec::new(),
        }
    }

    /// Mount the tool of `phase` on `sim`.
    pub fn mount(&self, sim: &mut SimRobot, phase: &PhaseSpec) {
        match phase
            .tool
            .as_ref()
            .and_then(|t| self.spec_tools.iter().find(|x| &x.0 == t))
        {
            Some((_, frame, tool)) => sim.set_tool(*frame, tool.clone()),
            None => sim.set_tool(self.tip, Tool::None),
        }
    }
}

impl<R: Simulated> Stage<R> for SimStage {
    fn q_now(&self, robot: &R) -> Option<Vec<f64>> {
        Some(robot.sim().q().to_vec())
    }
    fn begin_phase(&mut self, robot: &mut R, _index: usize, phase: &PhaseSpec) {
        self.mount(robot.sim_mut(), phase);
        self.ink_before = robot.sim().canvas().map_or(0, |c| c.ink_cells());
    }
    fn end_phase(
        &mut self,
        robot: &R,
        phase: &PhaseSpec,
        paths: &[DrawnPath],
        metrics: &mut BTreeMap<String, f64>,
    ) {
        if let Some(canvas) = robot.sim().canvas() {
            let ink = canvas.ink_points();
            let tool = phase
                .tool
                .as_ref()
                .and_then(|t| self.spec_tools.iter().find(|x| &x.0 == t))
                .map(|t| &t.2);
            canvas_metrics(
                tool,
                paths,
                self.ink_before,
                &ink,
                canvas.ink_cells(),
                metrics,
            );
            self.ink_after_phase.push(ink);
        }
    }
}

/// The drawing figures of a phase: ink against every shape drawn so far (with a pen), or the
/// fraction of the ink erased (with an eraser).
pub fn canvas_metrics(
    tool: Option<&Tool>,
    paths: &[DrawnPath],
    ink_before: usize,
    ink: &[[f64; 2]],
    ink_cells: usize,
    metrics: &mut BTreeMap<String, f64>,
) {
    metrics.insert("ink_cells".into(), ink_cells as f64);
    match tool {
        Some(Tool::Pen) if !paths.is_empty() => {
            // all ink against every shape drawn so far (a word has several)
            let demos: Vec<&[[f64; 2]]> = paths.iter().map(|(d, _)| d.as_slice()).collect();
            let (mean, coverage) = ink_vs_paths(ink, &demos, 0.002);
            metrics.insert("ink_to_demo_mean_mm".into(), mean * 1000.0);
            metrics.insert("demo_covered_within_2mm".into(), coverage);
        }
        Some(Tool::Eraser { .. }) if ink_before > 0 => {
            metrics.insert(
                "ink_erased_fraction".into(),
                1.0 - ink_cells as f64 / ink_before as f64,
            );
        }
        _ => {}
    }
}

/// What running a task's phases on a robot produced.
#[derive(Debug)]
pub struct PhasesRun {
    /// One row per control tick of every phase.
    pub log: Log,
    /// Per phase.
    pub phases: Vec<PhaseResult>,
    /// The fault that ended the run early, with its robot time.
    pub fault: Option<(Fault, f64)>,
    /// The DMP terms' demonstrations and reproductions (world x, y in m).
    pub paths: Vec<DrawnPath>,
}

/// Run every phase of a task on `robot` from `start_q`: each phase's controller is built from
/// where the robot is, its start checked for continuity or bridged, and run for the phase's
/// duration; a fault stops the run with the log kept. The same code drives the simulator and a
/// robot over FRI; `stage` adds what only the simulator has.
pub fn run_phases<R: Robot, S: Stage<R>>(
    spec: &TaskSpec,
    model: &Model,
    robot: &mut Guarded<R>,
    start_q: &[f64],
    options: &TaskOptions,
    stage: &mut S,
    cache: &mut TaskCache,
) -> Result<PhasesRun, TaskError> {
    let mut log = Log::default();
    let mut phases = Vec::new();
    let mut fault = None;
    let mut paths = Vec::new();
    let n = model.dof();
    for (i, phase) in spec.phases.iter().enumerate() {
        let q_now = match stage.q_now(robot.inner()) {
            Some(q) => q,
            None if log.rows() > 0 => {
                let q0 = log.index("q1_rad").expect("q columns");
                log.row(log.rows() - 1)[q0..q0 + n].to_vec()
            }
            None => start_q.to_vec(),
        };
        let mut c = build_controller(spec, model, i, phase, &q_now, &mut paths, cache)?;
        // a shortened run cuts phases short, so later phases may start away from where they
        // expect: bridge them instead of refusing
        let bridge = phase.bridge_s.or((options.time_scale < 1.0).then_some(0.5));
        match bridge {
            Some(b) => {
                let (dp, _, _) = c.mismatch(0.0, &q_now);
                if dp > phase.max_start_jump_m {
                    c.bridge_from(0.0, &q_now, b, Vector3::new(0.0, 0.0, phase.bridge_lift_m))
                        .map_err(|e| invalid(spec, format!("phases[{i}].bridge_s"), e))?;
                }
            }
            None => c
                .check_continuity(0.0, &q_now, phase.max_start_jump_m, 0.35, 0.35)
                .map_err(|e| invalid(spec, format!("phases[{i}].max_start_jump_m"), e))?,
        }
        stage.begin_phase(robot.inner_mut(), i, phase);
        if log.columns.is_empty() {
            log = Log::for_run(&c, robot);
        } else if Log::for_run(&c, robot).columns != log.columns {
            return Err(invalid(spec, format!("phases[{i}]"), "every phase needs the same kinds of elements in the same order (the log has one layout)"));
        }
        let row0 = log.rows();
        let opts = RunOptions {
            duration_s: phase.duration_s * options.time_scale,
            phase: i,
            velocity: VelocitySource::FiniteDifference {
                alpha: spec.velocity_filter_alpha,
            },
        };
        let out = run(robot, &mut c, &opts, &mut log)
            .map_err(|e| invalid(spec, format!("phases[{i}]"), e))?;
        // the stage's own figures now (its state is the phase's end); the log's after the run,
        // so that nothing heavy runs between two phases' ticks on a real robot
        let mut metrics = BTreeMap::new();
        stage.end_phase(robot.inner(), phase, &paths, &mut metrics);
        let t = |k: usize| log.row(k)[0];
        let span_s = if log.rows() > row0 {
            (t(row0), t(log.rows() - 1) + robot.period_s())
        } else {
            (out.end_time_s, out.end_time_s)
        };
        phases.push(PhaseResult {
            name: phase.name.clone(),
            span_s,
            rows: (row0, log.rows()),
            metrics,
        });
        if let Some(f) = out.fault {
            fault = Some((f, out.end_time_s));
            break;
        }
    }
    for p in &mut phases {
        let table = spec.environment.table.is_some();
        p.metrics
            .extend(phase_metrics(&log, p.rows.0, p.rows.1, table));
    }
    Ok(PhasesRun {
        log,
        phases,
        fault,
        paths,
    })
}

/// The start of a run in simulation: the configuration given, or settled from home.
fn start_configuration(
    spec: &TaskSpec,
    model: &Model,
    cache: &mut TaskCache,
) -> Result<Vec<f64>, TaskError> {
    match &spec.robot.initial_q_rad {
        Some(q) => start_guess(spec, model).map(|_| q.clone()),
        None => settle(spec, model, cache),
    }
}

/// The robot's own limits guard every run: a fault stops it with the log kept.
pub fn guarded<R: Robot>(
    spec: &TaskSpec,
    model: &Model,
    robot: R,
) -> Result<Guarded<R>, TaskError> {
    Guarded::new(robot, Limits::from_model(model)).map_err(|e| invalid(spec, "robot".into(), e))
}

/// Run a task in simulation, torque- or position-actuated as the task says.
pub fn run_task(spec: &TaskSpec, options: &TaskOptions) -> Result<TaskRun, TaskError> {
    validate(spec)?;
    let model = build_model(spec)?;
    let mut cache = TaskCache::default();
    let start_q = start_configuration(spec, &model, &mut cache)?;
    let sim = make_sim(spec, &model, &start_q)?;
    let mut stage = SimStage::new(spec, &model);
    let run = match spec.actuation {
        Actuation::Torque => {
            let mut robot = guarded(spec, &model, sim)?;
            run_phases(
                spec, &model, &mut robot, &start_q, options, &mut stage, &mut cache,
            )?
        }
        Actuation::Position | Actuation::PositionAdmittance => {
            let robot = position_actuated(spec, &model, sim)?;
            let mut robot = guarded(spec, &model, robot)?;
            run_phases(
                spec, &model, &mut robot, &start_q, options, &mut stage, &mut cache,
            )?
        }
    };
    Ok(task_run(spec, &model, start_q, run, stage.ink_after_phase))
}

/// `robot` driven through positions as the task's `actuation` says (one semi-implicit model
/// step per period; the external torque added for `position_admittance`).
pub fn position_actuated<R: eda::robot::PositionRobot>(
    spec: &TaskSpec,
    model: &Model,
    robot: R,
) -> Result<PositionActuated<R>, TaskError> {
    let map = PositionActuation::new(model, spec.control_period_s, 1)
        .map_err(|e| invalid(spec, "control_period_s".into(), e))?;
    let robot = PositionActuated::new(robot, map);
    Ok(match spec.actuation {
        Actuation::PositionAdmittance => robot.with_external_torque(),
        _ => robot,
    })
}

/// Assemble a task run's results, with the replay frames.
pub fn task_run(
    spec: &TaskSpec,
    model: &Model,
    start_q: Vec<f64>,
    run: PhasesRun,
    ink_after_phase: Vec<Vec<[f64; 2]>>,
) -> TaskRun {
    let stride = (0.02 / spec.control_period_s).round().max(1.0) as usize;
    let replay = replay_frames(model, &run.log, stride);
    let (demonstrations, reproductions) = run.paths.into_iter().unzip();
    TaskRun {
        name: spec.name.clone(),
        log: run.log,
        start_q,
        phases: run.phases,
        fault: run.fault,
        demonstrations,
        reproductions,
        ink_after_phase,
        replay,
        replay_stride: stride,
    }
}

/// Body origins (and the tip) at every `stride`-th row, for a stick-figure replay.
pub fn replay_frames(model: &Model, log: &Log, stride: usize) -> Vec<Vec<[f64; 3]>> {
    let n = model.dof();
    let Some(q0) = log.index("q1_rad") else {
        return Vec::new();
    };
    let mut data = Data::new(model);
    (0..log.rows())
        .step_by(stride)
        .map(|k| {
            let q = &log.row(k)[q0..q0 + n];
            forward_kinematics(model, &mut data, q);
            let mut pts = vec![[0.0, 0.0, 0.0]];
            pts.extend(
                data.body_pose
                    .iter()
                    .map(|x| [x.translation.x, x.translation.y, x.translation.z]),
            );
            let tip = frame_pose(model, &data, model.tip()).translation;
            pts.push([tip.x, tip.y, tip.z]);
            for f in model
                .frames()
                .iter()
                .skip_while(|f| f.name != model.frame(model.tip()).name)
                .skip(1)
            {
                let x = f
                    .body
                    .map_or(f.placement, |b| data.body_pose[b] * f.placement)
                    .translation;
                pts.push([x.x, x.y, x.z]);
            }
            pts
        })
        .collect()
}

/// Tracking and contact figures over rows [a, b).
fn phase_metrics(log: &Log, a: usize, b: usize, table: bool) -> BTreeMap<String, f64> {
    let mut m = BTreeMap::new();
    if b <= a {
        return m;
    }
    let col = |name: &str| log.index(name);
    if let (Some(px), Some(p0x)) = (col("p_x_m"), col("p0_x_m")) {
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
        for (i, ax) in ["x", "y", "z"].iter().enumerate() {
            m.insert(format!("p_final_{ax}_m"), last[px + i]);
            m.insert(format!("p0_final_{ax}_m"), last[p0x + i]);
        }
    }
    if let Some(r) = col("rot_err_rad") {
        m.insert(
            "orientation_error_max_rad".into(),
            (a..b).map(|k| log.row(k)[r]).fold(0.0, f64::max),
        );
    }
    if let (true, Some(c), Some(fz)) = (table, col("contact"), col("fz_n")) {
        let n_contact = (a..b).filter(|&k| log.row(k)[c] > 0.0).count();
        m.insert("contact_fraction".into(), n_contact as f64 / (b - a) as f64);
        if n_contact > 0 {
            let forces: Vec<f64> = (a..b)
                .filter(|&k| log.row(k)[c] > 0.0)
                .map(|k| log.row(k)[fz])
                .collect();
            m.insert(
                "contact_force_mean_n".into(),
                forces.iter().sum::<f64>() / forces.len() as f64,
            );
            m.insert(
                "contact_force_max_n".into(),
                forces.iter().cloned().fold(0.0, f64::max),
            );
            m.insert(
                "contact_force_min_n".into(),
                forces.iter().cloned().fold(f64::INFINITY, f64::min),
            );
        }
    }
    if let Some(t0) = col("tau1_nm") {
        let n = log
            .columns
            .iter()
            .filter(|c| c.starts_with("tau") && c.ends_with("_nm"))
            .count();
        m.insert(
            "torque_max_nm".into(),
            (a..b)
                .flat_map(|k| log.row(k)[t0..t0 + n].to_vec())
                .fold(0.0, |acc: f64, x| acc.max(x.abs())),
        );
    }
    m
}

/// Mean distance (m) from ink points to the nearest of several polylines, and the fraction of
/// all their vertices that have ink within `radius_m`.
pub fn ink_vs_paths(ink: &[[f64; 2]], paths: &[&[[f64; 2]]], radius_m: f64) -> (f64, f64) {
    let paths: Vec<&[[f64; 2]]> = paths.iter().copied().filter(|p| p.len() >= 2).collect();
    if ink.is_empty() || paths.is_empty() {
        return (f64::NAN, 0.0);
    }
    let mut index: Vec<PathIndex> = paths.iter().map(|p| PathIndex::new(p)).collect();
    let mean = ink
        .iter()
        .map(|p| {
            index
                .iter_mut()
                .fold(f64::INFINITY, |best, i| i.distance(p, best))
        })
        .sum::<f64>()
        / ink.len() as f64;
    // coverage: a vertex is covered when some ink point lies within the radius (grid lookup)
    let mut grid: HashMap<(i64, i64), Vec<[f64; 2]>> = HashMap::new();
    for p in ink {
        grid.entry((
            (p[0] / radius_m).floor() as i64,
            (p[1] / radius_m).floor() as i64,
        ))
        .or_default()
        .push(*p);
    }
    let near = |q: &[f64; 2]| {
        let (ci, cj) = (
            (q[0] / radius_m).floor() as i64,
            (q[1] / radius_m).floor() as i64,
        );
        (ci - 1..=ci + 1).any(|i| {
            (cj - 1..=cj + 1).any(|j| {
                grid.get(&(i, j)).is_some_and(|pts| {
                    pts.iter()
                        .any(|p| (p[0] - q[0]).hypot(p[1] - q[1]) <= radius_m)
                })
            })
        })
    };
    let total: usize = paths.iter().map(|p| p.len()).sum();
    let covered = paths
        .iter()
        .flat_map(|p| p.iter())
        .filter(|q| near(q))
        .count();
    (mean, covered as f64 / total as f64)
}

/// Mean distance (m) from ink points to a polyline, and the fraction of the polyline's
/// vertices that have ink within `radius_m`.
pub fn ink_vs_path(ink: &[[f64; 2]], path: &[[f64; 2]], radius_m: f64) -> (f64, f64) {
    ink_vs_paths(ink, &[path], radius_m)
}

/// Nearest-segment queries on a polyline: every segment is listed in the grid cells its
/// bounding box touches, so a segment within d of a point has a cell within d of it.
struct PathIndex<'a> {
    path: &'a [[f64; 2]],
    origin: [f64; 2],
    cell: f64,
    nx: usize,
    ny: usize,
    cells: Vec<Vec<u32>>,
    /// The segment nearest to the previous query: queries come in neighbouring order (canvas
    /// rows), so its distance is a tight first bound.
    last: usize,
}

impl<'a> PathIndex<'a> {
    /// The cell size: 2 mm, coarser for paths longer than 2 m across (at most ~10⁶ cells).
    fn new(path: &'a [[f64; 2]]) -> Self {
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for q in path {
            for a in 0..2 {
                lo[a] = lo[a].min(q[a]);
                hi[a] = hi[a].max(q[a]);
            }
        }
        let extent = (hi[0] - lo[0]).max(hi[1] - lo[1]);
        let cell = (extent / 1000.0).max(0.002);
        let nx = ((hi[0] - lo[0]) / cell) as usize + 1;
        let ny = ((hi[1] - lo[1]) / cell) as usize + 1;
        let mut index = Self {
            path,
            origin: lo,
            cell,
            nx,
            ny,
            cells: vec![Vec::new(); nx * ny],
            last: 0,
        };
        for s in 0..path.len() - 1 {
            let (a, b) = (path[s], path[s + 1]);
            let (i0, j0) = index.cell_of(a[0].min(b[0]), a[1].min(b[1]));
            let (i1, j1) = index.cell_of(a[0].max(b[0]), a[1].max(b[1]));
            for j in j0..=j1 {
                for i in i0..=i1 {
                    index.cells[j * nx + i].push(s as u32);
                }
            }
        }
        index
    }

    /// The cell holding (x, y), clamped to the grid.
    fn cell_of(&self, x: f64, y: f64) -> (usize, usize) {
        let f =
            |v: f64, o: f64, n: usize| (((v - o) / self.cell).floor().max(0.0) as usize).min(n - 1);
        (f(x, self.origin[0], self.nx), f(y, self.origin[1], self.ny))
    }

    fn segment(&self, s: usize, p: &[f64; 2]) -> f64 {
        let (a, b) = (Vector2::from(self.path[s]), Vector2::from(self.path[s + 1]));
        let p = Vector2::from(*p);
        let ab = b - a;
        let t = ((p - a).dot(&ab) / ab.norm_squared().max(1e-30)).clamp(0.0, 1.0);
        (a + ab * t - p).norm()
    }

    /// min(`bound`, the distance from p to the polyline). Rings of cells around p's cell are
    /// searched outwards; a cell of ring r is at least (r − 1) cells away (more when p lies
    /// outside the grid), so the search stops once that exceeds the best distance. Cells farther
    /// than the best distance so far are skipped.
    fn distance(&mut self, p: &[f64; 2], bound: f64) -> f64 {
        let mut best = bound.min(self.segment(self.last, p));
        let (ci, cj) = self.cell_of(p[0], p[1]);
        let (ci, cj) = (ci as isize, cj as isize);
        let (nx, ny) = (self.nx as isize, self.ny as isize);
        for r in 0isize.. {
            if (r - 1) as f64 * self.cell >= best
                || (ci - r < 0 && cj - r < 0 && ci + r >= nx && cj + r >= ny)
            {
                break;
            }
            for j in (cj - r).max(0)..=(cj + r).min(ny - 1) {
                let y0 = self.origin[1] + j as f64 * self.cell;
                let dy = (y0 - p[1]).max(p[1] - (y0 + self.cell)).max(0.0);
                // on the ring: every cell of its top and bottom rows, the two ends otherwise
                let edge = (j - cj).abs() == r;
                let step = if edge { 1 } else { (2 * r).max(1) };
                let mut i = ci - r;
                while i <= ci + r {
                    if (0..nx).contains(&i) {
                        let x0 = self.origin[0] + i as f64 * self.cell;
                        let dx = (x0 - p[0]).max(p[0] - (x0 + self.cell)).max(0.0);
                        if dx * dx + dy * dy < best * best {
                            for &s in &self.cells[(j * nx + i) as usize] {
                                let d = self.segment(s as usize, p);
                                if d < best {
                                    best = d;
                                    self.last = s as usize;
                                }
                            }
                        }
                    }
                    i += step;
                }
            }
        }
        best
    }
}

/// The rotation R0 = diag(−1, 1, −1): a tool pointing straight down.
pub fn pointing_down() -> Rotation3<f64> {
    Rotation3::from_matrix_unchecked(Matrix3::new(-1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, -1.0))
}
