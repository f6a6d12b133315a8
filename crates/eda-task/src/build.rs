//! From a task's values to eda objects: the model with its tool frames, the virtual
//! trajectories of position elements (Eq. 5: a sum of primitives), and each phase's
//! [`Controller`] (the sum of its impedances) for the robot where it stands.

use eda::control::design::{damping_for_ratio, task_inertia, Motion};
use eda::control::Controller;
use eda::dmp::Demonstration;
use eda::kinematics::{forward_kinematics, frame_pose};
use eda::model::UrdfOptions;
use eda::primitives::{
    Oscillation, Plane, Reversed, SampledTrajectory, Submovement, VirtualTrajectory,
};
use eda::{Data, Model, Pose};
use nalgebra::{DMatrix, Matrix3, Vector3};

use crate::dmp_term::{DrawnPath, TaskCache};
use crate::environment::Environment;
use crate::error::{invalid, TaskError};
use crate::goals::{joint_references, orientation_reference};
use crate::schema::{Gain, NullSpaceSpec, PhaseSpec, SampledTimes, TaskSpec, TermSpec};

/// The task's model with its tool frames.
pub fn build_model<E: Environment>(spec: &TaskSpec<E>) -> Result<Model, TaskError> {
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
    .map_err(|e| {
        invalid(
            spec,
            "robot.model".into(),
            spec.file_error(&spec.robot.model, e),
        )
    })?;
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

/// The virtual trajectory of a position element, plus the DMP terms' paths.
pub(crate) fn build_trajectory<E: Environment>(
    spec: &TaskSpec<E>,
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
                ..
            } => {
                let (i, j) = p.axes();
                let pl = Plane::axes(i, j).map_err(|e| invalid(spec, key.clone(), e))?;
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
            TermSpec::Dmp(dmp) => {
                let d = cache.dmp(spec, &key, dmp, period)?;
                paths.push((d.demo, d.rollout));
                let start_s = &dmp.start_s;
                if dmp.reversed {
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
                times,
            } => {
                x0.add(sampled(spec, &key, file, *speed, *start_s, *times)?);
            }
        }
    }
    Ok(x0)
}

/// A `sampled` term: the CSV's (t, x, y, z) as a C² spline, played from `start_s` at `speed`,
/// from its first row or on its own clock.
fn sampled<E: Environment>(
    spec: &TaskSpec<E>,
    key: &str,
    file: &str,
    speed: f64,
    start_s: f64,
    times: SampledTimes,
) -> Result<SampledTrajectory<3>, TaskError> {
    let err = |e: eda::Error| invalid(spec, key.to_owned(), e);
    let demo = Demonstration::from_csv(spec.resolve(file))
        .map_err(|e| invalid(spec, format!("{key}.file"), spec.file_error(file, e)))?;
    if demo.dim() != 3 {
        return Err(invalid(
            spec,
            key.to_owned(),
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
    // played maps phase time start to the first row; the file's clock shifts it
    let start = match times {
        SampledTimes::FromFirstRow => start_s,
        SampledTimes::AsInFile => start_s + demo.times[0] / speed,
    };
    SampledTrajectory::from_positions(demo.times.clone(), pos)
        .map_err(err)?
        .played(start, speed)
        .map_err(err)
}

/// The controller of phase `index` of `spec` for the robot at `q` (an orientation "hold" and
/// joint targets start from the measured pose), its DMP terms from `cache` (learned there on
/// first use).
pub fn phase_controller<E: Environment>(
    spec: &TaskSpec<E>,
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

/// [`phase_controller`] for a phase given by value (the settle's frozen copy of phase 0), the
/// DMP terms' paths appended to `paths`.
pub(crate) fn build_controller<E: Environment>(
    spec: &TaskSpec<E>,
    model: &Model,
    index: usize,
    phase: &PhaseSpec,
    q: &[f64],
    paths: &mut Vec<DrawnPath>,
    cache: &mut TaskCache,
) -> Result<Controller, TaskError> {
    let n = model.dof();
    let key = |s: &str| format!("phases[{index}].{s}");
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
        for (m, mv) in j.moves.iter().enumerate() {
            if let Some(to) = &mv.to_rad {
                crate::validate::within_limits(
                    spec,
                    model,
                    &format!("{kk}.moves[{m}].to_rad"),
                    to,
                )?;
            }
        }
        let k = j.stiffness.matrix(n, &kk).map_err(err)?;
        let b = damping(spec, &kk, &j.damping, j.damping_ratio, &k, || {
            let mut d = Data::new(model);
            eda::dynamics::mass_matrix(model, &mut d, q);
            Ok(d.mass_matrix)
        })?;
        let refs = joint_references(spec, &kk, j, q)?;
        moves_within_limits(spec, model, &kk, j, &refs)?;
        c.add_joint_impedance(k, b, refs).map_err(err)?;
    }
    for (k, p) in phase.position.iter().enumerate() {
        let kk = key(&format!("position[{k}]"));
        let frame = model
            .frame_id(&p.frame)
            .map_err(|e| invalid(spec, format!("{kk}.frame"), e))?;
        let x0 = if p.trajectory.is_empty() {
            // a pure damper: p0 holds where the frame is
            VirtualTrajectory::starting_at(frame_pose(model, &data, frame).translation)
        } else {
            let period = spec.control_period_s;
            build_trajectory(spec, &kk, &p.trajectory, period, paths, cache)?
        };
        let k = matrix3(spec, &p.stiffness, &format!("{kk}.stiffness"))?;
        let b = damping3(spec, &kk, &p.damping, p.damping_ratio, &k, || {
            task_inertia(model, q, frame, Motion::Linear)
        })?;
        c.add_position(frame, k, b, p.damping_mode, x0)
            .map_err(|e| invalid(spec, kk.clone(), e))?;
    }
    for (k, o) in phase.orientation.iter().enumerate() {
        let kk = key(&format!("orientation[{k}]"));
        let frame = model
            .frame_id(&o.frame)
            .map_err(|e| invalid(spec, format!("{kk}.frame"), e))?;
        let here = frame_pose(model, &data, frame).rotation;
        let k = matrix3(spec, &o.stiffness, &format!("{kk}.stiffness"))?;
        let b = damping3(spec, &kk, &o.damping, o.damping_ratio, &k, || {
            task_inertia(model, q, frame, Motion::Angular)
        })?;
        c.add_orientation(
            frame,
            k,
            b,
            o.damping_mode,
            orientation_reference(spec, &kk, o, here)?,
        )
        .map_err(|e| invalid(spec, kk.clone(), e))?;
    }
    if let Some(ns) = &phase.null_space {
        add_null_space(spec, model, &key("null_space"), ns, q, &mut c)?;
    }
    let limits = &spec.robot.joint_limits;
    if let Some(zone) = limits.barrier_zone_rad {
        let joints = model.joints();
        let barrier = eda::control::JointLimitBarrier::new(
            joints.iter().map(|j| j.lower).collect(),
            joints.iter().map(|j| j.upper).collect(),
            zone,
            limits.barrier_stiffness_nm,
            limits.barrier_damping_nms_per_rad,
        )
        .map_err(|e| invalid(spec, "robot.joint_limits.barrier_zone_rad".into(), e))?;
        c.add_joint_limit_barrier(barrier);
    }
    Ok(c)
}

/// A phase's null-space posture element (`kk` its key) on `c`, the posture checked within the
/// joint limits (q when the file gives none).
fn add_null_space<E: Environment>(
    spec: &TaskSpec<E>,
    model: &Model,
    kk: &str,
    ns: &NullSpaceSpec,
    q: &[f64],
    c: &mut Controller,
) -> Result<(), TaskError> {
    let n = model.dof();
    let frame = model
        .frame_id(&ns.frame)
        .map_err(|e| invalid(spec, format!("{kk}.frame"), e))?;
    let posture = match &ns.posture_q_rad {
        Some(p) => {
            crate::validate::within_limits(spec, model, &format!("{kk}.posture_q_rad"), p)?;
            nalgebra::DVector::from_column_slice(p)
        }
        None => nalgebra::DVector::from_column_slice(q),
    };
    let err = |e: eda::Error| invalid(spec, kk.to_owned(), e);
    c.add_null_space_posture(
        frame,
        ns.stiffness
            .matrix(n, &format!("{kk}.stiffness"))
            .map_err(err)?,
        ns.damping
            .matrix(n, &format!("{kk}.damping"))
            .map_err(err)?,
        posture,
    )
    .map_err(err)?;
    Ok(())
}

/// An element's damping: its gain, or the one for `damping_ratio` ζ from its stiffness and
/// the inertia at the phase's start configuration (computed once, when the phase starts).
fn damping<E: Environment>(
    spec: &TaskSpec<E>,
    key: &str,
    gain: &Option<Gain>,
    ratio: Option<f64>,
    k: &DMatrix<f64>,
    inertia: impl FnOnce() -> eda::Result<DMatrix<f64>>,
) -> Result<DMatrix<f64>, TaskError> {
    let n = k.nrows();
    match (gain, ratio) {
        (Some(g), _) => g
            .matrix(n, &format!("{key}.damping"))
            .map_err(|e| invalid(spec, format!("{key}.damping"), e)),
        (None, Some(z)) => {
            let err = |e| invalid(spec, format!("{key}.damping_ratio"), e);
            damping_for_ratio(k, &inertia().map_err(err)?, z).map_err(err)
        }
        (None, None) => Err(invalid(spec, key.into(), "missing field `damping`")),
    }
}

/// [`damping`] for a task-space element (3×3).
fn damping3<E: Environment>(
    spec: &TaskSpec<E>,
    key: &str,
    gain: &Option<Gain>,
    ratio: Option<f64>,
    k: &Matrix3<f64>,
    inertia: impl FnOnce() -> eda::Result<Matrix3<f64>>,
) -> Result<Matrix3<f64>, TaskError> {
    let kd = DMatrix::from_fn(3, 3, |i, j| k[(i, j)]);
    let b = damping(spec, key, gain, ratio, &kd, || {
        inertia().map(|m| DMatrix::from_fn(3, 3, |i, j| m[(i, j)]))
    })?;
    Ok(Matrix3::from_fn(|i, j| b[(i, j)]))
}

fn matrix3<E: Environment>(
    spec: &TaskSpec<E>,
    g: &Gain,
    key: &str,
) -> Result<Matrix3<f64>, TaskError> {
    let m = g
        .matrix(3, key)
        .map_err(|e| invalid(spec, key.to_owned(), e))?;
    Ok(Matrix3::from_fn(|i, j| m[(i, j)]))
}

/// Each displacement move (`amplitude_rad`) of a joint impedance ends inside the joint limits,
/// from where the phase starts (a `to_rad` goal is checked as it is given), unless a barrier
/// or policy `warn` handles a joint at its limit.
pub(crate) fn moves_within_limits<E: Environment>(
    spec: &TaskSpec<E>,
    model: &Model,
    key: &str,
    j: &crate::schema::JointImpedanceSpec,
    refs: &[VirtualTrajectory<1>],
) -> Result<(), TaskError> {
    // a barrier keeps the joint inside, and policy "warn" accepts excursions: a reference past
    // a limit is then the task's own business
    let limits = &spec.robot.joint_limits;
    if limits.barrier_zone_rad.is_some() || limits.policy == eda::control::LimitPolicy::Warn {
        return Ok(());
    }
    for (m, mv) in j.moves.iter().enumerate() {
        if mv.amplitude_rad.is_none() {
            continue;
        }
        let end = mv.start_s + mv.duration_s;
        let joints = model.joints();
        for (i, r) in refs.iter().enumerate() {
            use eda::primitives::Primitive;
            let (from, to) = (r.eval(0.0).position[0], r.eval(end).position[0]);
            let (lo, hi) = (joints[i].lower, joints[i].upper);
            if !(lo..=hi).contains(&to) {
                return Err(invalid(
                    spec,
                    format!("{key}.moves[{m}].amplitude_rad"),
                    format!(
                        "the move ends with joint {} at {to:.4} rad (from {from:.4} rad where the phase starts), outside its limits [{lo:.4}, {hi:.4}] rad (a joint-limit barrier or policy \"warn\" would allow it)",
                        i + 1
                    ),
                ));
            }
        }
    }
    Ok(())
}
