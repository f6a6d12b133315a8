//! Goals as a task file gives them: orientations as roll-pitch-yaw, a rotation matrix or a
//! quaternion (a matrix or quaternion rounded in a file is accepted within a stated tolerance
//! and made exact); joint references from the measured start with displacements or absolute
//! goals.

use eda::control::OrientationReference;
use eda::primitives::{OrientationSubmovement, Primitive, Submovement, VirtualTrajectory};
use eda::spatial::so3;
use nalgebra::{Matrix3, Quaternion, Rotation3, UnitQuaternion, Vector1};

use crate::environment::Environment;
use crate::error::{invalid, TaskError};
use crate::schema::{JointImpedanceSpec, OrientationSpec, TaskSpec};

/// How far a matrix may be from a rotation (largest entry of RᵀR − I), or a quaternion's norm
/// from 1, and still be accepted (then orthonormalised or normalised): four decimals in a file.
pub const ROTATION_TOLERANCE: f64 = 1e-3;

/// A rotation given one of three ways under `key` (`names`: the keys of rpy, matrix and
/// quaternion), or `None` when none is given.
pub fn rotation<E: Environment>(
    spec: &TaskSpec<E>,
    key: &str,
    names: [&str; 3],
    rpy: Option<[f64; 3]>,
    matrix: Option<[[f64; 3]; 3]>,
    quaternion: Option<[f64; 4]>,
) -> Result<Option<Rotation3<f64>>, TaskError> {
    let given = rpy.is_some() as usize + matrix.is_some() as usize + quaternion.is_some() as usize;
    if given > 1 {
        return Err(invalid(
            spec,
            key.to_owned(),
            format!("give one of {}, {} or {}", names[0], names[1], names[2]),
        ));
    }
    let at = |k: &str| format!("{key}.{k}");
    if let Some(r) = rpy {
        if r.iter().any(|x| !x.is_finite()) {
            return Err(invalid(spec, at(names[0]), "has a NaN or infinite angle"));
        }
        return Ok(Some(so3::from_rpy(r[0], r[1], r[2])));
    }
    if let Some(m) = matrix {
        let mm = Matrix3::from_fn(|i, j| m[i][j]);
        let off = (mm.transpose() * mm - Matrix3::identity()).amax();
        if !(off <= ROTATION_TOLERANCE && mm.determinant() > 0.0) {
            return Err(invalid(
                spec,
                at(names[1]),
                format!("is not a rotation within {ROTATION_TOLERANCE} (largest entry of RᵀR − I: {off:.2e}; determinant {:.4}); give rows of an orthonormal matrix with determinant +1", mm.determinant()),
            ));
        }
        return Ok(Some(so3::orthonormalize(&mm)));
    }
    if let Some([w, x, y, z]) = quaternion {
        let q = Quaternion::new(w, x, y, z);
        let norm = q.norm();
        if !(norm.is_finite() && (norm - 1.0).abs() <= ROTATION_TOLERANCE) {
            return Err(invalid(
                spec,
                at(names[2]),
                format!("[w, x, y, z] has norm {norm:.6}, not within {ROTATION_TOLERANCE} of 1"),
            ));
        }
        return Ok(Some(
            UnitQuaternion::from_quaternion(q).to_rotation_matrix(),
        ));
    }
    Ok(None)
}

/// R0(t) of an orientation element: its goal (or `here`, the measured orientation) and its
/// turn.
pub fn orientation_reference<E: Environment>(
    spec: &TaskSpec<E>,
    key: &str,
    o: &OrientationSpec,
    here: Rotation3<f64>,
) -> Result<OrientationReference, TaskError> {
    let r0 = rotation(
        spec,
        key,
        ["rpy_rad", "matrix", "quaternion"],
        o.rpy_rad,
        o.matrix,
        o.quaternion,
    )?
    .unwrap_or(here);
    let Some(t) = &o.turn else {
        return Ok(OrientationReference::Constant(r0));
    };
    let tkey = format!("{key}.turn");
    let names = ["to_rpy_rad", "to_matrix", "to_quaternion"];
    let goal = rotation(
        spec,
        &tkey,
        names,
        t.to_rpy_rad,
        t.to_matrix,
        t.to_quaternion,
    )?
    .ok_or_else(|| {
        invalid(
            spec,
            tkey.clone(),
            "give the goal: to_rpy_rad, to_matrix or to_quaternion",
        )
    })?;
    Ok(OrientationReference::Submovement(
        OrientationSubmovement::new(r0, goal, t.start_s, t.duration_s, t.basis)
            .map_err(|e| invalid(spec, tkey, e))?,
    ))
}

/// q0(t) of a joint impedance: the measured start plus its moves, each a displacement
/// (`amplitude_rad`) or an absolute goal (`to_rad`: the displacement that brings the reference,
/// with the moves before it, there when this move ends).
pub fn joint_references<E: Environment>(
    spec: &TaskSpec<E>,
    key: &str,
    j: &JointImpedanceSpec,
    q: &[f64],
) -> Result<Vec<VirtualTrajectory<1>>, TaskError> {
    let n = q.len();
    let mut refs: Vec<VirtualTrajectory<1>> = q
        .iter()
        .map(|&qi| VirtualTrajectory::starting_at(Vector1::new(qi)))
        .collect();
    for (m, mv) in j.moves.iter().enumerate() {
        let mkey = format!("{key}.moves[{m}]");
        let (values, name) = match (&mv.amplitude_rad, &mv.to_rad) {
            (Some(a), None) => (a, "amplitude_rad"),
            (None, Some(t)) => (t, "to_rad"),
            _ => {
                return Err(invalid(
                    spec,
                    mkey,
                    "give amplitude_rad (a displacement) or to_rad (a goal), one of them",
                ))
            }
        };
        if values.len() != n {
            return Err(invalid(
                spec,
                format!("{mkey}.{name}"),
                format!("has {} entries, expected {n}", values.len()),
            ));
        }
        let end = mv.start_s + mv.duration_s;
        for (i, r) in refs.iter_mut().enumerate() {
            let amplitude = match mv.to_rad {
                Some(_) => values[i] - r.eval(end).position[0],
                None => values[i],
            };
            r.add(
                Submovement::displacement(
                    Vector1::new(amplitude),
                    mv.start_s,
                    mv.duration_s,
                    mv.basis,
                )
                .map_err(|e| invalid(spec, mkey.clone(), e))?,
            );
        }
    }
    Ok(refs)
}
