//! Forward kinematics, frame poses and world-aligned frame Jacobians.

use nalgebra::{Matrix3, Rotation3, Vector3};

use crate::model::{Data, FrameId, Jacobian, JointKind, Model};
use crate::spatial::trig::{sin_cos_lanes, LANES};
use crate::spatial::{Pose, Twist};

/// The pose of body i in its parent (`X_λi`) for joint position `q` (rad or m), with `sc` its
/// (sin q, cos q) for a revolute joint.
#[inline(always)]
pub(crate) fn joint_pose(model: &Model, i: usize, q: f64, (s, c): (f64, f64)) -> Pose {
    let j = &model.joints()[i];
    match j.kind {
        JointKind::Revolute => {
            // R0 · Rz(q), written out by columns.
            let m = j.placement.rotation.matrix();
            let (c0, c1) = (m.column(0), m.column(1));
            let x = c0 * c + c1 * s;
            let y = c1 * c - c0 * s;
            let r = Matrix3::from_columns(&[x, y, m.column(2).into_owned()]);
            Pose::new(Rotation3::from_matrix_unchecked(r), j.placement.translation)
        }
        JointKind::Prismatic => Pose::new(
            j.placement.rotation,
            j.placement.translation + j.placement.rotation.matrix().column(2) * q,
        ),
    }
}

/// Compute the pose of every body: fills `data.local_pose` and `data.body_pose` (world).
///
/// `q` has n entries (rad for revolute, m for prismatic joints). The joints' sines and cosines
/// are evaluated [`LANES`] at a time ([`crate::spatial::trig`]).
pub fn forward_kinematics(model: &Model, data: &mut Data, q: &[f64]) {
    debug_assert_eq!(q.len(), model.dof());
    let (mut s, mut c) = ([0.0; LANES], [0.0; LANES]);
    for (chunk, angles) in q.chunks(LANES).enumerate() {
        sin_cos_lanes(angles, &mut s, &mut c);
        for k in 0..angles.len() {
            let i = chunk * LANES + k;
            let local = joint_pose(model, i, q[i], (s[k], c[k]));
            data.local_pose[i] = local;
            data.body_pose[i] = match model.joints()[i].parent {
                None => local,
                Some(p) => data.body_pose[p] * local,
            };
        }
    }
}

/// World pose `X_WF` of a frame; needs [`forward_kinematics`] first.
pub fn frame_pose(model: &Model, data: &Data, frame: FrameId) -> Pose {
    let f = model.frame(frame);
    match f.body {
        None => f.placement,
        Some(b) => data.body_pose[b] * f.placement,
    }
}

/// The 6×n world-aligned Jacobian of a frame into `jacobian`: rows 0–2 the linear velocity of
/// the frame origin (J_p), rows 3–5 the angular velocity (J_r), in world axes. Needs
/// [`forward_kinematics`] first. Columns of joints that do not move the frame are zero.
pub fn frame_jacobian(model: &Model, data: &Data, frame: FrameId, jacobian: &mut Jacobian) {
    jacobian.fill(0.0);
    let f = model.frame(frame);
    let Some(mut k) = f.body else {
        return;
    };
    let p = data.body_pose[k].transform_position(&f.placement.translation);
    loop {
        let x = &data.body_pose[k];
        let axis: Vector3<f64> = x.rotation.matrix().column(2).into_owned();
        let mut col = jacobian.column_mut(k);
        match model.joints()[k].kind {
            JointKind::Revolute => {
                let lin = axis.cross(&(p - x.translation));
                col.fixed_rows_mut::<3>(0).copy_from(&lin);
                col.fixed_rows_mut::<3>(3).copy_from(&axis);
            }
            JointKind::Prismatic => col.fixed_rows_mut::<3>(0).copy_from(&axis),
        }
        match model.joints()[k].parent {
            Some(parent) => k = parent,
            None => break,
        }
    }
}

/// The world-aligned velocity of a frame (angular, and linear of its origin), J(q) q̇.
/// Needs [`forward_kinematics`] and the frame's Jacobian in `jacobian`.
pub fn frame_velocity(jacobian: &Jacobian, qd: &[f64]) -> Twist {
    let mut lin = Vector3::zeros();
    let mut ang = Vector3::zeros();
    for (j, &v) in qd.iter().enumerate() {
        let c = jacobian.column(j);
        lin += c.fixed_rows::<3>(0) * v;
        ang += c.fixed_rows::<3>(3) * v;
    }
    Twist::new(ang, lin)
}
