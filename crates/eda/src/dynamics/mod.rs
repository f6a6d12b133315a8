//! Rigid-body dynamics in Featherstone's body-frame form: inverse dynamics (RNEA), the mass
//! matrix (CRBA), forward dynamics (ABA), gravity and Coriolis torques, and energies.
//!
//! The equation of motion is M(q) q̈ + c(q, q̇) + g(q) = τ, with the armature (reflected rotor
//! inertia) on M's diagonal. All functions write into [`Data`] and allocate nothing.

use nalgebra::Vector3;

use crate::kinematics::forward_kinematics;
use crate::model::{Data, JointKind, Model};
use crate::spatial::{Twist, Wrench};

mod aba;
mod chain;
pub use aba::{forward_dynamics, forward_dynamics_after_kinematics};

/// Motion of body i from its parent's, both in their own frames (`X_iλ · m`).
#[inline(always)]
pub(crate) fn motion_to_child(x: &crate::spatial::Pose, m: &Twist) -> Twist {
    let rt = x.rotation.matrix().transpose();
    Twist::new(
        rt * m.angular,
        rt * (m.linear + m.angular.cross(&x.translation)),
    )
}

/// A wrench on body i expressed in its parent's frame (`X_λi* · f`).
#[inline(always)]
pub(crate) fn force_to_parent(x: &crate::spatial::Pose, f: &Wrench) -> Wrench {
    let r = x.rotation.matrix();
    let force = r * f.force;
    Wrench::new(force, r * f.torque + x.translation.cross(&force))
}

/// z-axis motion of a joint: the subspace S times a rate.
#[inline(always)]
pub(crate) fn joint_motion(kind: JointKind, rate: f64) -> Twist {
    let z = Vector3::new(0.0, 0.0, rate);
    match kind {
        JointKind::Revolute => Twist::new(z, Vector3::zeros()),
        JointKind::Prismatic => Twist::new(Vector3::zeros(), z),
    }
}

/// Sᵀ f: the component of a wrench along the joint's subspace.
#[inline(always)]
pub(crate) fn joint_component(kind: JointKind, f: &Wrench) -> f64 {
    match kind {
        JointKind::Revolute => f.torque.z,
        JointKind::Prismatic => f.force.z,
    }
}

/// RNEA core: τ for (q̇, q̈) with the base accelerating at `base_accel` (−g for gravity).
/// Expects `data.local_pose` to hold q's poses.
fn rnea_pass(
    model: &Model,
    data: &mut Data,
    qd: Option<&[f64]>,
    qdd: Option<&[f64]>,
    base_accel: Vector3<f64>,
    out: Out,
) {
    let n = model.dof();
    let base = Twist::new(Vector3::zeros(), base_accel);
    for i in 0..n {
        let joint = &model.joints()[i];
        let x = &data.local_pose[i];
        let (v_p, a_p) = match joint.parent {
            None => (Twist::default(), base),
            Some(p) => (data.velocity[p], data.acceleration[p]),
        };
        let mut v = motion_to_child(x, &v_p);
        let mut a = motion_to_child(x, &a_p);
        if let Some(qd) = qd {
            let s_qd = joint_motion(joint.kind, qd[i]);
            v.angular += s_qd.angular;
            v.linear += s_qd.linear;
            let c = v.cross_motion(&s_qd);
            a.angular += c.angular;
            a.linear += c.linear;
        }
        if let Some(qdd) = qdd {
            let s = joint_motion(joint.kind, qdd[i]);
            a.angular += s.angular;
            a.linear += s.linear;
        }
        let inertia = &model.bodies()[i].inertia;
        let mut f = inertia.apply(&a);
        if qd.is_some() {
            let h = inertia.apply(&v);
            let b = v.cross_force(&h);
            f.force += b.force;
            f.torque += b.torque;
        }
        data.velocity[i] = v;
        data.acceleration[i] = a;
        data.force[i] = f;
    }
    for i in (0..n).rev() {
        let joint = &model.joints()[i];
        let mut t = joint_component(joint.kind, &data.force[i]);
        if let Some(qdd) = qdd {
            t += joint.armature * qdd[i];
        }
        match out {
            Out::Tau => data.tau[i] = t,
            Out::Gravity => data.gravity[i] = t,
            Out::Coriolis => data.coriolis[i] = t,
        }
        if let Some(p) = joint.parent {
            let fp = force_to_parent(&data.local_pose[i], &data.force[i]);
            data.force[p].force += fp.force;
            data.force[p].torque += fp.torque;
        }
    }
}

#[derive(Clone, Copy)]
enum Out {
    Tau,
    Gravity,
    Coriolis,
}

/// Inverse dynamics by the recursive Newton–Euler algorithm: τ = M(q) q̈ + c(q, q̇) + g(q),
/// into `data.tau`. Also runs [`forward_kinematics`] and fills body velocities,
/// accelerations and joint wrenches.
#[doc(alias = "rnea")]
pub fn inverse_dynamics(model: &Model, data: &mut Data, q: &[f64], qd: &[f64], qdd: &[f64]) {
    forward_kinematics(model, data, q);
    rnea_pass(model, data, Some(qd), Some(qdd), -model.gravity, Out::Tau);
}

/// Gravity torques g(q) = RNEA(q, 0, 0) into `data.gravity` (also runs forward kinematics).
pub fn gravity_torques(model: &Model, data: &mut Data, q: &[f64]) {
    forward_kinematics(model, data, q);
    rnea_pass(model, data, None, None, -model.gravity, Out::Gravity);
}

/// Coriolis and centrifugal torques c(q, q̇) (no gravity) into `data.coriolis`.
pub fn coriolis_torques(model: &Model, data: &mut Data, q: &[f64], qd: &[f64]) {
    forward_kinematics(model, data, q);
    rnea_pass(model, data, Some(qd), None, Vector3::zeros(), Out::Coriolis);
}

/// The joint-space mass matrix M(q) by the composite rigid-body algorithm, into
/// `data.mass_matrix` (full and symmetric, armature on the diagonal). Runs forward kinematics.
///
/// Works in world coordinates about the world origin: composite inertias then add without
/// transforms, and M_ij = S_jᵀ I_i^c S_i with the world joint axes S. A revolute chain of 6 or
/// 7 joints takes the chain path (`chain.rs`).
#[doc(alias = "crba")]
pub fn mass_matrix(model: &Model, data: &mut Data, q: &[f64]) {
    forward_kinematics(model, data, q);
    if model.revolute_chain() {
        match model.dof() {
            6 => return chain::crba::<6>(model, data),
            7 => return chain::crba::<7>(model, data),
            _ => {}
        }
    }
    let n = model.dof();
    for i in 0..n {
        data.composite[i] = model.bodies()[i].inertia.transformed(&data.body_pose[i]);
        data.velocity[i] = world_joint_axis(model, data, i);
    }
    for i in (0..n).rev() {
        if let Some(p) = model.joints()[i].parent {
            let c = data.composite[i];
            data.composite[p] += c;
        }
    }
    for i in 0..n {
        // F = I_c S: the wrench that accelerates the composite body along joint i.
        let f = data.composite[i].apply(&data.velocity[i]);
        data.mass_matrix[(i, i)] = data.velocity[i].power(&f) + model.joints()[i].armature;
        let mut j = i;
        while let Some(p) = model.joints()[j].parent {
            j = p;
            let m = data.velocity[j].power(&f);
            data.mass_matrix[(i, j)] = m;
            data.mass_matrix[(j, i)] = m;
        }
    }
    // Entries between bodies on different branches of a tree stay zero (never written).
}

/// The motion subspace of joint i in world coordinates about the world origin.
#[inline(always)]
fn world_joint_axis(model: &Model, data: &Data, i: usize) -> Twist {
    let x = &data.body_pose[i];
    let z: Vector3<f64> = x.rotation.matrix().column(2).into_owned();
    match model.joints()[i].kind {
        JointKind::Revolute => Twist::new(z, x.translation.cross(&z)),
        JointKind::Prismatic => Twist::new(Vector3::zeros(), z),
    }
}

/// Kinetic energy ½ q̇ᵀ M(q) q̇ (J), armature included, from body twists (runs kinematics).
pub fn kinetic_energy(model: &Model, data: &mut Data, q: &[f64], qd: &[f64]) -> f64 {
    forward_kinematics(model, data, q);
    let mut e = 0.0;
    for i in 0..model.dof() {
        let joint = &model.joints()[i];
        let v_p = joint.parent.map_or(Twist::default(), |p| data.velocity[p]);
        let mut v = motion_to_child(&data.local_pose[i], &v_p);
        let s = joint_motion(joint.kind, qd[i]);
        v.angular += s.angular;
        v.linear += s.linear;
        data.velocity[i] = v;
        e += 0.5 * v.power(&model.bodies()[i].inertia.apply(&v))
            + 0.5 * joint.armature * qd[i] * qd[i];
    }
    e
}

/// Gravitational potential energy −Σ mᵢ g·cᵢ (J), zero at the world origin (runs kinematics).
pub fn potential_energy(model: &Model, data: &mut Data, q: &[f64]) -> f64 {
    forward_kinematics(model, data, q);
    let mut e = 0.0;
    for i in 0..model.dof() {
        let b = &model.bodies()[i].inertia;
        let com_w = data.body_pose[i].transform_position(&b.com());
        e -= b.mass * model.gravity.dot(&com_w);
    }
    e
}
