//! The references of single elements from task-file fragments, for a library's or Python's
//! controller built by hand (`add_position(…, trajectory=…)`, `add_orientation(…, turn=…)`,
//! `add_joint_impedance(…, moves=…)`): each fragment is set inside a one-phase task, so that
//! every check of a task file applies (finite numbers, each key's range, a DMP's sizes), and
//! its errors name the argument (`trajectory[1].duration_s`, `turn.to_rpy_rad`).

use std::path::Path;

use eda::control::{DampingMode, OrientationReference};
use eda::primitives::VirtualTrajectory;
use eda::Model;
use nalgebra::Rotation3;

use crate::dmp_term::TaskCache;
use crate::environment::NoEnvironment;
use crate::error::TaskError;
use crate::schema::{
    Gain, JointImpedanceSpec, JointMoveSpec, OrientationSpec, TaskSpec, TermSpec, TurnSpec,
};

/// A task of one phase with no elements, its values' errors named after `origin`.
fn one_phase(
    origin: &str,
    base_dir: &Path,
    period_s: f64,
) -> Result<TaskSpec<NoEnvironment>, TaskError> {
    let template =
        "name = \"fragment\"\n[robot]\ninitial_q_rad = []\n[[phases]]\nname = \"fragment\"\nduration_s = 1.0\n";
    let mut spec = TaskSpec::from_toml(template, origin)?;
    spec.base_dir = base_dir.to_path_buf();
    spec.control_period_s = period_s;
    Ok(spec)
}

/// An error of the one-phase task with its element's key (`phases[0].position[0].`) removed:
/// what is left names the argument.
fn renamed(element: &str) -> impl Fn(TaskError) -> TaskError + '_ {
    move |e| match e {
        TaskError::Invalid { path, key, message } => TaskError::Invalid {
            path,
            key: key.replace(&format!("phases[0].{element}."), ""),
            message,
        },
        other => other,
    }
}

/// A virtual trajectory from terms as a task file gives them: checked as a task file's terms
/// are (every number finite and within its key's range, a trajectory that places p0, a DMP's
/// sizes), relative paths against `base_dir`, DMP terms learned and rolled out at
/// `period_s`. Errors name `origin` and the term (`trajectory[1].duration_s`).
pub fn trajectory_from_terms(
    terms: Vec<TermSpec>,
    origin: &str,
    base_dir: &Path,
    period_s: f64,
) -> Result<VirtualTrajectory<3>, TaskError> {
    let mut spec = one_phase(origin, base_dir, period_s)?;
    spec.phases[0].position.push(crate::schema::PositionSpec {
        frame: "tip".into(),
        stiffness: Gain::Scalar(0.0),
        damping: Some(Gain::Scalar(0.0)),
        damping_ratio: None,
        damping_mode: DampingMode::VelocityError,
        trajectory: terms,
    });
    let renamed = renamed("position[0]");
    let terms = &spec.phases[0].position[0].trajectory;
    for (k, term) in terms.iter().enumerate() {
        let key = format!("phases[0].position[0].trajectory[{k}]");
        crate::validate::check_term(&spec, &key, term).map_err(&renamed)?;
    }
    crate::ranges::check(&spec).map_err(&renamed)?;
    if !terms.iter().any(TermSpec::places) {
        return Err(TaskError::Invalid {
            path: origin.to_owned(),
            key: "trajectory".into(),
            message: "no term places the virtual position (a constant, a submovement with from_m, a dmp or a sampled file): of displacements alone it would start at the world origin".into(),
        });
    }
    let mut cache = TaskCache::default();
    crate::build::build_trajectory(
        &spec,
        "trajectory",
        terms,
        period_s,
        &mut Vec::new(),
        &mut cache,
    )
    .map_err(renamed)
}

/// An orientation reference from R0 and a task file's `turn` (to a goal given as rpy, a
/// matrix or a quaternion, over `start_s`…`start_s + duration_s`): checked as a task file's
/// turn is. Errors name `origin` and the key (`turn.duration_s`).
pub fn orientation_from_turn(
    r0: Rotation3<f64>,
    turn: TurnSpec,
    origin: &str,
) -> Result<OrientationReference, TaskError> {
    let mut spec = one_phase(origin, Path::new("."), 0.001)?;
    spec.phases[0].orientation.push(OrientationSpec {
        frame: "tip".into(),
        stiffness: Gain::Scalar(0.0),
        damping: Some(Gain::Scalar(0.0)),
        damping_ratio: None,
        damping_mode: DampingMode::Absolute,
        rpy_rad: None,
        matrix: None,
        quaternion: None,
        turn: Some(turn),
    });
    let renamed = renamed("orientation[0]");
    crate::ranges::check(&spec).map_err(&renamed)?;
    let o = &spec.phases[0].orientation[0];
    crate::goals::orientation_reference(&spec, "phases[0].orientation[0]", o, r0).map_err(renamed)
}

/// One virtual trajectory per joint of `model`, starting at `q0` (rad, within the limits), with a task file's
/// joint submovements (`moves`: displacements `amplitude_rad` or goals `to_rad`) superimposed:
/// checked as a task file's are (ranges, sizes, goals and ends within the joint limits).
/// Errors name `origin` and the key (`moves[0].to_rad`).
pub fn joint_references_from_moves(
    model: &Model,
    q0: &[f64],
    moves: Vec<JointMoveSpec>,
    origin: &str,
) -> Result<Vec<VirtualTrajectory<1>>, TaskError> {
    let mut spec = one_phase(origin, Path::new("."), 0.001)?;
    spec.phases[0].joint_impedance.push(JointImpedanceSpec {
        stiffness: Gain::Scalar(0.0),
        damping: Some(Gain::Scalar(0.0)),
        damping_ratio: None,
        moves,
    });
    let renamed = renamed("joint_impedance[0]");
    crate::validate::within_limits(&spec, model, "q0", q0)?;
    crate::ranges::check(&spec).map_err(&renamed)?;
    let key = "phases[0].joint_impedance[0]";
    let j = &spec.phases[0].joint_impedance[0];
    for (m, mv) in j.moves.iter().enumerate() {
        if let Some(to) = &mv.to_rad {
            let k = format!("{key}.moves[{m}].to_rad");
            crate::validate::within_limits(&spec, model, &k, to).map_err(&renamed)?;
        }
    }
    let refs = crate::goals::joint_references(&spec, key, j, q0).map_err(&renamed)?;
    crate::build::moves_within_limits(&spec, model, key, j, &refs).map_err(&renamed)?;
    Ok(refs)
}
