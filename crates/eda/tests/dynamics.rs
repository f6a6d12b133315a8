use eda::dynamics::{
    coriolis_torques, forward_dynamics, forward_dynamics_after_kinematics, gravity_torques,
    inverse_dynamics, kinetic_energy, mass_matrix, potential_energy,
};
use eda::kinematics::{forward_kinematics, frame_jacobian, frame_pose};
use eda::spatial::so3;
use eda::{Data, Jacobian, Model, Pose};
use nalgebra::{DMatrix, DVector, Vector3};

use crate::common::{planar2, Rng};

fn models() -> Vec<(&'static str, Model)> {
    let mut no_arm = Model::iiwa14();
    no_arm.set_armature(&[0.0; 7]).unwrap();
    let mut tool = Model::iiwa14();
    tool.add_frame(
        "pen",
        "flange",
        Pose::from_translation(Vector3::new(0.0, 0.0, 0.2)),
    )
    .unwrap();
    vec![
        ("iiwa14", tool),
        ("iiwa14 without armature", no_arm),
        ("planar2", planar2()),
        ("tree", crate::urdf::tree_model(None)),
    ]
}

#[test]
fn jacobian_matches_finite_differences_at_100_configurations() {
    for (name, model) in models() {
        let mut data = Data::new(&model);
        let mut rng = Rng(7);
        let frame = model
            .frame_id(if name == "iiwa14" {
                "pen"
            } else {
                &model.frame(model.tip()).name
            })
            .unwrap();
        let n = model.dof();
        let mut jac = Jacobian::zeros(n);
        for _ in 0..100 {
            let q = rng.config(&model);
            forward_kinematics(&model, &mut data, &q);
            frame_jacobian(&model, &data, frame, &mut jac);
            let h = 1e-6;
            let mut fd = Jacobian::zeros(n);
            for j in 0..n {
                let mut qp = q.clone();
                qp[j] += h;
                forward_kinematics(&model, &mut data, &qp);
                let xp = frame_pose(&model, &data, frame);
                let mut qm = q.clone();
                qm[j] -= h;
                forward_kinematics(&model, &mut data, &qm);
                let xm = frame_pose(&model, &data, frame);
                let lin = (xp.translation - xm.translation) / (2.0 * h);
                // world angular velocity: log(R(q+h) R(q−h)ᵀ) / 2h
                let ang = so3::log(&(xp.rotation * xm.rotation.inverse())) / (2.0 * h);
                fd.column_mut(j).fixed_rows_mut::<3>(0).copy_from(&lin);
                fd.column_mut(j).fixed_rows_mut::<3>(3).copy_from(&ang);
            }
            let rel = (&jac - &fd).norm() / jac.norm();
            assert!(rel <= 1e-6, "{name}: relative error {rel:e} at {q:?}");
        }
    }
}

#[test]
fn rnea_equals_mass_matrix_plus_bias_and_aba_inverts_it() {
    for (name, model) in models() {
        let mut data = Data::new(&model);
        let mut rng = Rng(11);
        let n = model.dof();
        for _ in 0..100 {
            let q = rng.config(&model);
            let qd = rng.vec(n, -2.0, 2.0);
            let qdd = rng.vec(n, -5.0, 5.0);
            inverse_dynamics(&model, &mut data, &q, &qd, &qdd);
            let tau = data.tau.clone();
            mass_matrix(&model, &mut data, &q);
            let m = data.mass_matrix.clone();
            coriolis_torques(&model, &mut data, &q, &qd);
            gravity_torques(&model, &mut data, &q);
            let rhs = &m * DVector::from_column_slice(&qdd) + &data.coriolis + &data.gravity;
            let err = (&tau - &rhs).amax();
            assert!(err <= 1e-9, "{name}: RNEA vs M q̈ + c + g: {err:e}");
            forward_dynamics(&model, &mut data, &q, &qd, tau.as_slice());
            let err = (&data.ddq - DVector::from_column_slice(&qdd)).amax();
            assert!(err <= 1e-9, "{name}: ABA(RNEA) vs q̈: {err:e}");
            // with the kinematics already at q (after another algorithm ran them), the same bits
            let ddq = data.ddq.clone();
            data.ddq.fill(0.0);
            forward_kinematics(&model, &mut data, &q);
            forward_dynamics_after_kinematics(&model, &mut data, &qd, tau.as_slice());
            assert_eq!(data.ddq, ddq, "{name}: ABA after kinematics");
            // M symmetric positive definite
            assert!(
                (&m - m.transpose()).amax() <= 1e-12,
                "{name}: M not symmetric"
            );
            let eig = m.clone().symmetric_eigenvalues();
            assert!(eig.min() > 0.0, "{name}: M not positive definite: {eig:?}");
        }
    }
}

#[test]
fn mdot_minus_2c_is_skew() {
    for (name, model) in models() {
        let mut data = Data::new(&model);
        let mut rng = Rng(13);
        let n = model.dof();
        for _ in 0..30 {
            let q = rng.config(&model);
            let qd = rng.vec(n, -1.5, 1.5);
            let h = 1e-6;
            let shifted =
                |s: f64| -> Vec<f64> { q.iter().zip(&qd).map(|(a, b)| a + s * b).collect() };
            let mut md = |qq: &[f64]| -> DMatrix<f64> {
                mass_matrix(&model, &mut data, qq);
                data.mass_matrix.clone()
            };
            let mdot = (md(&shifted(h)) - md(&shifted(-h))) / (2.0 * h);
            coriolis_torques(&model, &mut data, &q, &qd);
            let v = DVector::from_column_slice(&qd);
            // C(q, q̇) q̇ = c(q, q̇), so q̇ᵀ(Ṁ − 2C)q̇ = q̇ᵀṀq̇ − 2 q̇ᵀc.
            let s = v.dot(&(&mdot * &v)) - 2.0 * v.dot(&data.coriolis);
            let scale = v.dot(&(&mdot * &v)).abs().max(1.0);
            assert!(s.abs() / scale < 1e-6, "{name}: q̇ᵀ(Ṁ − 2C)q̇ = {s:e}");
        }
    }
}

#[test]
fn gravity_torques_are_the_gradient_of_potential_energy() {
    for (name, model) in models() {
        let mut data = Data::new(&model);
        let mut rng = Rng(17);
        for _ in 0..30 {
            let q = rng.config(&model);
            gravity_torques(&model, &mut data, &q);
            let g = data.gravity.clone();
            for j in 0..model.dof() {
                let h = 1e-6;
                let mut qp = q.clone();
                qp[j] += h;
                let mut qm = q.clone();
                qm[j] -= h;
                let d = (potential_energy(&model, &mut data, &qp)
                    - potential_energy(&model, &mut data, &qm))
                    / (2.0 * h);
                assert!(
                    (d - g[j]).abs() < 1e-6 * g.amax().max(1.0),
                    "{name}: joint {j}: dV/dq {d} vs g {}",
                    g[j]
                );
            }
        }
    }
}

#[test]
fn kinetic_energy_equals_half_qd_m_qd() {
    let model = Model::iiwa14();
    let mut data = Data::new(&model);
    let mut rng = Rng(19);
    for _ in 0..20 {
        let q = rng.config(&model);
        let qd = rng.vec(7, -2.0, 2.0);
        let ke = kinetic_energy(&model, &mut data, &q, &qd);
        mass_matrix(&model, &mut data, &q);
        let v = DVector::from_column_slice(&qd);
        let ke2 = 0.5 * v.dot(&(&data.mass_matrix * &v));
        assert!((ke - ke2).abs() < 1e-10 * ke2.max(1.0));
    }
}

fn rk4_step(model: &Model, data: &mut Data, q: &mut [f64], qd: &mut [f64], dt: f64) {
    let n = q.len();
    let zero = vec![0.0; n];
    let mut eval = |q: &[f64], v: &[f64]| -> Vec<f64> {
        forward_dynamics(model, data, q, v, &zero);
        data.ddq.as_slice().to_vec()
    };
    let add = |a: &[f64], b: &[f64], s: f64| -> Vec<f64> {
        a.iter().zip(b).map(|(x, y)| x + s * y).collect()
    };
    let k1v = eval(q, qd);
    let k1q = qd.to_vec();
    let q2 = add(q, &k1q, dt / 2.0);
    let v2 = add(qd, &k1v, dt / 2.0);
    let k2v = eval(&q2, &v2);
    let k2q = v2.clone();
    let q3 = add(q, &k2q, dt / 2.0);
    let v3 = add(qd, &k2v, dt / 2.0);
    let k3v = eval(&q3, &v3);
    let k3q = v3.clone();
    let q4 = add(q, &k3q, dt);
    let v4 = add(qd, &k3v, dt);
    let k4v = eval(&q4, &v4);
    let k4q = v4;
    for i in 0..n {
        q[i] += dt / 6.0 * (k1q[i] + 2.0 * k2q[i] + 2.0 * k3q[i] + k4q[i]);
        qd[i] += dt / 6.0 * (k1v[i] + 2.0 * k2v[i] + 2.0 * k3v[i] + k4v[i]);
    }
}

#[test]
fn passive_iiwa_conserves_energy_for_5_s() {
    // No damping, no gravity compensation, gravity on: a pendulum of 7 links.
    let model = Model::iiwa14();
    let mut data = Data::new(&model);
    let mut rng = Rng(23);
    let mut q = rng.config(&model);
    let mut qd = rng.vec(7, -0.5, 0.5);
    let energy = |data: &mut Data, q: &[f64], qd: &[f64]| {
        kinetic_energy(&model, data, q, qd) + potential_energy(&model, data, q)
    };
    let e0 = energy(&mut data, &q, &qd);
    let dt = 2e-4;
    let mut worst: f64 = 0.0;
    for _ in 0..(5.0 / dt) as usize {
        rk4_step(&model, &mut data, &mut q, &mut qd, dt);
        worst = worst.max((energy(&mut data, &q, &qd) - e0).abs());
    }
    let rel = worst / e0.abs();
    assert!(rel < 1e-6, "energy drift {rel:e} (E0 = {e0} J)");
}

#[test]
fn planar_two_link_matches_closed_form() {
    let model = planar2();
    let mut data = Data::new(&model);
    let (l1, m1, m2) = (1.0, 2.0, 1.5);
    let (lc1, lc2) = (0.5, 0.4);
    let (i1, i2) = (0.2, 0.1);
    let g = 9.81;
    let tip = model.frame_id("tip").unwrap();
    let mut rng = Rng(29);
    for _ in 0..50 {
        let q = rng.vec(2, -3.0, 3.0);
        let (c2, s2) = (q[1].cos(), q[1].sin());
        // Spong, Hutchinson, Vidyasagar, "Robot Modeling and Control", two-link planar arm.
        let m11 = m1 * lc1 * lc1 + m2 * (l1 * l1 + lc2 * lc2 + 2.0 * l1 * lc2 * c2) + i1 + i2;
        let m12 = m2 * (lc2 * lc2 + l1 * lc2 * c2) + i2;
        let m22 = m2 * lc2 * lc2 + i2;
        mass_matrix(&model, &mut data, &q);
        let mm = &data.mass_matrix;
        assert!(
            (mm[(0, 0)] - m11).abs() < 1e-12
                && (mm[(0, 1)] - m12).abs() < 1e-12
                && (mm[(1, 1)] - m22).abs() < 1e-12,
            "M {mm} vs {m11} {m12} {m22}"
        );
        // The arm lies in the xz plane, angles measured from +x towards +z (axis −y).
        let g1 = (m1 * lc1 + m2 * l1) * g * q[0].cos() + m2 * lc2 * g * (q[0] + q[1]).cos();
        let g2 = m2 * lc2 * g * (q[0] + q[1]).cos();
        gravity_torques(&model, &mut data, &q);
        assert!((data.gravity[0] - g1).abs() < 1e-12 && (data.gravity[1] - g2).abs() < 1e-12);
        forward_kinematics(&model, &mut data, &q);
        let p = frame_pose(&model, &data, tip).translation;
        let x = l1 * q[0].cos() + 0.8 * (q[0] + q[1]).cos();
        let z = l1 * q[0].sin() + 0.8 * (q[0] + q[1]).sin();
        assert!((p - Vector3::new(x, 0.0, z)).norm() < 1e-12, "tip {p:?}");
        let _ = s2;
    }
}

#[test]
fn iiwa_horizontal_joint2_gravity_torque_is_80_6_nm() {
    let model = Model::iiwa14();
    let mut data = Data::new(&model);
    let q = [0.0, std::f64::consts::FRAC_PI_2, 0.0, 0.0, 0.0, 0.0, 0.0];
    gravity_torques(&model, &mut data, &q);
    assert!(
        (data.gravity[1].abs() - 80.6).abs() < 0.05,
        "g2 = {}",
        data.gravity[1]
    );
    // At q = 0 the arm is upright: the flange is 1.306 m above the base.
    forward_kinematics(&model, &mut data, &[0.0; 7]);
    let p = frame_pose(&model, &data, model.frame_id("flange").unwrap()).translation;
    assert!(
        (p - Vector3::new(0.0, 0.0, 1.306)).norm() < 1e-12,
        "flange {p:?}"
    );
    assert!((model.total_mass() - 30.61).abs() < 1e-9);
    let arm = model.armature();
    assert!(
        (arm[0] - 3.382).abs() < 1e-3
            && (arm[4] - 1.321).abs() < 1e-3
            && (arm[6] - 1.162).abs() < 1e-3
    );
}

#[test]
fn controller_torque_equals_the_papers_formula_at_random_states() {
    use eda::control::{Controller, DampingMode, OrientationReference};
    use eda::primitives::{Basis, Primitive, Submovement, VirtualTrajectory};
    use nalgebra::{Matrix3, Rotation3, UnitQuaternion};
    let mut model = Model::iiwa14();
    let pen = model
        .add_frame(
            "pen",
            "flange",
            Pose::from_translation(Vector3::new(0.0, 0.0, 0.2)),
        )
        .unwrap();
    let mut rng = Rng(31);
    let mut data = Data::new(&model);
    for case in 0..200 {
        let q = rng.config(&model);
        let qd = rng.vec(7, -1.0, 1.0);
        let t = rng.uniform(0.0, 3.0);
        forward_kinematics(&model, &mut data, &q);
        let x = frame_pose(&model, &data, pen);
        // a reference orientation up to a half turn away (near π for a fifth of the cases)
        let axis = nalgebra::Unit::new_normalize(Vector3::new(
            rng.uniform(-1.0, 1.0),
            rng.uniform(-1.0, 1.0),
            rng.uniform(-1.0, 1.0),
        ));
        let angle = if case % 5 == 0 {
            std::f64::consts::PI - rng.uniform(0.0, 1e-6)
        } else {
            rng.uniform(0.0, 3.1)
        };
        let r0 = x.rotation * Rotation3::from_axis_angle(&axis, angle);
        let kp = Matrix3::new(800.0, 50.0, 0.0, 50.0, 600.0, 20.0, 0.0, 20.0, 400.0);
        let bp = kp / 10.0;
        let kr = Matrix3::from_diagonal(&Vector3::new(50.0, 40.0, 30.0));
        let br = Matrix3::identity() * 5.0;
        let bq = DMatrix::from_diagonal(&nalgebra::DVector::from_element(7, 1.0));
        let sub = Submovement::from_to(
            x.translation,
            x.translation + Vector3::new(0.1, -0.05, 0.02),
            0.5,
            2.0,
            Basis::MinimumJerk,
        )
        .unwrap();
        let mut c = Controller::new(model.clone());
        c.add_joint_damping(bq.clone()).unwrap();
        let mut x0 = VirtualTrajectory::new();
        x0.add(sub);
        c.add_position(pen, kp, bp, DampingMode::VelocityError, x0)
            .unwrap();
        c.add_orientation(
            pen,
            kr,
            br,
            DampingMode::Absolute,
            OrientationReference::Constant(r0),
        )
        .unwrap();
        let tau = c.step(t, &q, &qd).to_vec();
        // independently: Jacobian by finite differences, orientation error through quaternions
        let h = 1e-7;
        let mut jp = DMatrix::zeros(3, 7);
        let mut jr = DMatrix::zeros(3, 7);
        for j in 0..7 {
            let (mut qp, mut qm) = (q.clone(), q.clone());
            qp[j] += h;
            qm[j] -= h;
            forward_kinematics(&model, &mut data, &qp);
            let xp = frame_pose(&model, &data, pen);
            forward_kinematics(&model, &mut data, &qm);
            let xm = frame_pose(&model, &data, pen);
            let dp = (xp.translation - xm.translation) / (2.0 * h);
            let dq = UnitQuaternion::from_rotation_matrix(&(xp.rotation * xm.rotation.inverse()));
            let w = dq.scaled_axis() / (2.0 * h);
            for a in 0..3 {
                jp[(a, j)] = dp[a];
                jr[(a, j)] = w[a];
            }
        }
        let v = &jp * nalgebra::DVector::from_column_slice(&qd);
        let w = &jr * nalgebra::DVector::from_column_slice(&qd);
        let s = sub.eval(t);
        let f =
            kp * (s.position - x.translation) + bp * (s.velocity - Vector3::new(v[0], v[1], v[2]));
        let err_q = UnitQuaternion::from_rotation_matrix(&(x.rotation.inverse() * r0));
        let (w4, vec) = (err_q.w, err_q.vector().into_owned());
        // Log via the quaternion: 2 atan2(|v|, w) v/|v|, with w ≥ 0 (the short way)
        let (w4, vec) = if w4 < 0.0 { (-w4, -vec) } else { (w4, vec) };
        let log = if vec.norm() > 0.0 {
            vec.normalize() * 2.0 * vec.norm().atan2(w4)
        } else {
            Vector3::zeros()
        };
        let m = kr * (x.rotation * log) - br * Vector3::new(w[0], w[1], w[2]);
        let expect = -(&bq * nalgebra::DVector::from_column_slice(&qd))
            + jp.transpose() * nalgebra::DVector::from_column_slice(f.as_slice())
            + jr.transpose() * nalgebra::DVector::from_column_slice(m.as_slice());
        for i in 0..7 {
            assert!(
                (tau[i] - expect[i]).abs() < 1e-5 * (1.0 + expect[i].abs()),
                "case {case} (angle {angle}), joint {i}: {} vs {}",
                tau[i],
                expect[i]
            );
        }
        assert!(
            (c.readings()[2].orientation_error_rad - angle).abs() < 1e-9 * (1.0 + angle),
            "orientation error angle"
        );
    }
}
