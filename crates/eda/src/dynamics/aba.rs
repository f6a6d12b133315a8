use nalgebra::{Matrix3, Vector3};

use super::{joint_component, joint_motion, motion_to_child};
use crate::kinematics::forward_kinematics;
use crate::model::{ArticulatedInertia, Data, JointKind, Model};
use crate::spatial::{skew, Pose, Twist, Wrench};

/// Forward dynamics by the articulated-body algorithm: q̈ = M(q)⁻¹ (τ − c(q, q̇) − g(q)) into
/// `data.ddq`, in O(n), armature included. Runs forward kinematics. On a revolute chain of 6
/// or 7 joints ([`Model::revolute_chain`]) it takes the chain path (`chain.rs`).
#[doc(alias = "aba")]
pub fn forward_dynamics(model: &Model, data: &mut Data, q: &[f64], qd: &[f64], tau: &[f64]) {
    forward_kinematics(model, data, q);
    forward_dynamics_after_kinematics(model, data, qd, tau);
}

/// [`forward_dynamics`] without its forward kinematics: `data` must hold
/// [`forward_kinematics`] at the q the accelerations are for (a simulator that has just used
/// them for contact saves a second pass).
pub fn forward_dynamics_after_kinematics(model: &Model, data: &mut Data, qd: &[f64], tau: &[f64]) {
    if model.revolute_chain() {
        match model.dof() {
            6 => return super::chain::aba::<6>(model, data, qd, tau),
            7 => return super::chain::aba::<7>(model, data, qd, tau),
            _ => {}
        }
    }
    let n = model.dof();
    // Pass 1: velocities, velocity-product accelerations, rigid-body inertias and bias wrenches.
    for i in 0..n {
        let joint = &model.joints()[i];
        let v_p = joint.parent.map_or(Twist::default(), |p| data.velocity[p]);
        let mut v = motion_to_child(&data.local_pose[i], &v_p);
        let s_qd = joint_motion(joint.kind, qd[i]);
        v.angular += s_qd.angular;
        v.linear += s_qd.linear;
        data.bias_accel[i] = v.cross_motion(&s_qd);
        let inertia = &model.bodies()[i].inertia;
        data.bias_force[i] = v.cross_force(&inertia.apply(&v));
        data.velocity[i] = v;
        let a = &mut data.articulated[i];
        a.a = inertia.rotational;
        a.b = skew(&inertia.first_moment);
        a.c = Matrix3::identity() * inertia.mass;
    }
    // Pass 2: articulated inertias from the leaves to the root.
    for i in (0..n).rev() {
        let joint = &model.joints()[i];
        let ia = data.articulated[i];
        let (u_ang, u_lin, d) = match joint.kind {
            JointKind::Revolute => (
                ia.a.column(2).into_owned(),
                ia.b.row(2).transpose(),
                ia.a[(2, 2)],
            ),
            JointKind::Prismatic => (
                ia.b.column(2).into_owned(),
                ia.c.column(2).into_owned(),
                ia.c[(2, 2)],
            ),
        };
        let d_inv = 1.0 / (d + joint.armature);
        let u = tau[i] - joint_component(joint.kind, &data.bias_force[i]);
        data.u_ang[i] = u_ang;
        data.u_lin[i] = u_lin;
        data.d_inv[i] = d_inv;
        data.u_joint[i] = u;
        if let Some(p) = joint.parent {
            // Ia = IA − U Uᵀ / D; pa = pA + Ia c + U u / D
            let mut a = ia;
            a.a -= u_ang * u_ang.transpose() * d_inv;
            a.b -= u_ang * u_lin.transpose() * d_inv;
            a.c -= u_lin * u_lin.transpose() * d_inv;
            let c = &data.bias_accel[i];
            let pf = &data.bias_force[i];
            let k = u * d_inv;
            let pa = Wrench::new(
                pf.force + a.b.transpose() * c.angular + a.c * c.linear + u_lin * k,
                pf.torque + a.a * c.angular + a.b * c.linear + u_ang * k,
            );
            let x = &data.local_pose[i];
            add_transformed(&mut data.articulated[p], &a, x);
            let fp = super::force_to_parent(x, &pa);
            data.bias_force[p].force += fp.force;
            data.bias_force[p].torque += fp.torque;
        }
    }
    // Pass 3: accelerations from the root to the leaves.
    let base = Twist::new(Vector3::zeros(), -model.gravity);
    for i in 0..n {
        let joint = &model.joints()[i];
        let a_p = joint.parent.map_or(base, |p| data.acceleration[p]);
        let mut a = motion_to_child(&data.local_pose[i], &a_p);
        a.angular += data.bias_accel[i].angular;
        a.linear += data.bias_accel[i].linear;
        let ua = data.u_ang[i].dot(&a.angular) + data.u_lin[i].dot(&a.linear);
        let qdd = (data.u_joint[i] - ua) * data.d_inv[i];
        let s = joint_motion(joint.kind, qdd);
        a.angular += s.angular;
        a.linear += s.linear;
        data.acceleration[i] = a;
        data.ddq[i] = qdd;
    }
}

/// `parent += Xᵀ child X` for an articulated inertia of body i given in its frame, with
/// `x = X_λi` (pose of i in its parent). With A' = R A Rᵀ (etc.) and P = [p]×:
/// A_λ += A' − B'P − (B'P)ᵀ − P C' P, B_λ += B' + P C', C_λ += C'.
#[inline(always)]
fn add_transformed(parent: &mut ArticulatedInertia, child: &ArticulatedInertia, x: &Pose) {
    let r = x.rotation.matrix();
    let rt = r.transpose();
    let a = r * child.a * rt;
    let b = r * child.b * rt;
    let c = r * child.c * rt;
    let p = skew(&x.translation);
    let pc = p * c;
    let bp = b * p;
    parent.a += a - bp - bp.transpose() - pc * p;
    parent.b += b + pc;
    parent.c += c;
}
