use eda::spatial::{so3, Pose, Twist, Wrench};
use nalgebra::{Rotation3, Unit, Vector3};
use proptest::prelude::*;
use std::f64::consts::PI;

fn axis_strategy() -> impl Strategy<Value = Vector3<f64>> {
    (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64)
        .prop_filter("non-zero", |(x, y, z)| x * x + y * y + z * z > 1e-4)
        .prop_map(|(x, y, z)| Vector3::new(x, y, z).normalize())
}

/// Angles over the whole ball, with extra weight at both ends.
fn angle_strategy() -> impl Strategy<Value = f64> {
    prop_oneof![
        0.0..PI,
        (0.0..1e-6f64),
        (0.0..1e-6f64).prop_map(|e| PI - e),
        Just(PI),
        Just(0.0),
    ]
}

fn pose_strategy() -> impl Strategy<Value = Pose> {
    (
        axis_strategy(),
        angle_strategy(),
        -2.0..2.0f64,
        -2.0..2.0f64,
        -2.0..2.0f64,
    )
        .prop_map(|(a, t, x, y, z)| Pose::new(so3::exp(&(a * t)), Vector3::new(x, y, z)))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn log_of_exp_is_identity_on_the_ball(axis in axis_strategy(), theta in angle_strategy()) {
        let phi = axis * theta;
        let back = so3::log(&so3::exp(&phi));
        if theta < PI - 1e-9 {
            prop_assert!((back - phi).norm() < 1e-10, "phi {phi:?} back {back:?}");
        } else {
            // At θ = π, ±π·a are both valid logarithms.
            prop_assert!((back - phi).norm() < 1e-7 || (back + phi).norm() < 1e-7, "phi {phi:?} back {back:?}");
        }
        prop_assert!(back.iter().all(|x| x.is_finite()));
    }

    #[test]
    fn exp_of_log_is_identity(axis in axis_strategy(), theta in angle_strategy()) {
        // Build R independently of so3::exp.
        let r = Rotation3::from_axis_angle(&Unit::new_normalize(axis), theta);
        let back = so3::exp(&so3::log(&r));
        prop_assert!((back.matrix() - r.matrix()).amax() < 1e-12);
    }

    #[test]
    fn log_angle_matches_and_axis_is_right(axis in axis_strategy(), theta in 1e-3..(PI - 1e-3)) {
        let r = Rotation3::from_axis_angle(&Unit::new_normalize(axis), theta);
        let phi = so3::log(&r);
        prop_assert!((phi.norm() - theta).abs() < 1e-12);
        prop_assert!((so3::angle(&r) - theta).abs() < 1e-12);
        prop_assert!((phi.normalize() - axis).norm() < 1e-9);
    }

    #[test]
    fn pose_compose_inverse_identities(a in pose_strategy(), b in pose_strategy(), c in pose_strategy()) {
        let id = Pose::identity();
        prop_assert!((a * a.inverse()).max_abs_diff(&id) < 1e-12);
        prop_assert!((a.inverse() * a).max_abs_diff(&id) < 1e-12);
        prop_assert!(((a * b) * c).max_abs_diff(&(a * (b * c))) < 1e-12);
        prop_assert!((a * b).inverse().max_abs_diff(&(b.inverse() * a.inverse())) < 1e-12);
        let p = Vector3::new(0.3, -0.2, 0.5);
        let q1 = (a * b).transform_position(&p);
        let q2 = a.transform_position(&b.transform_position(&p));
        prop_assert!((q1 - q2).norm() < 1e-12);
    }

    #[test]
    fn twist_and_wrench_transforms_preserve_power(a in pose_strategy(), w in -1.0..1.0f64, f in -5.0..5.0f64) {
        let v = Twist::new(Vector3::new(w, 0.3, -0.1), Vector3::new(0.2, -w, 0.4));
        let wr = Wrench::new(Vector3::new(f, 1.0, 0.5), Vector3::new(-0.3, 0.2, f));
        let p1 = v.power(&wr);
        let p2 = a.act_twist(&v).power(&a.act_wrench(&wr));
        prop_assert!((p1 - p2).abs() < 1e-10);
    }
}

#[test]
fn log_near_pi_from_rounded_matrices() {
    // A rotation by π about a skewed axis, perturbed at rounding level: no NaN, right axis.
    let axis = Vector3::new(1.0, 2.0, -0.5).normalize();
    let r = Rotation3::from_axis_angle(&Unit::new_normalize(axis), PI);
    let mut m = *r.matrix();
    m[(0, 1)] += 3e-16;
    m[(2, 2)] -= 2e-16;
    let phi = so3::log(&Rotation3::from_matrix_unchecked(m));
    assert!(phi.iter().all(|x| x.is_finite()));
    assert!((phi.norm() - PI).abs() < 1e-7);
    assert!((phi.normalize().cross(&axis)).norm() < 1e-7);
    // Trace pushed below −1 by rounding must not produce NaN.
    let m2 = nalgebra::Matrix3::new(-1.0 - 1e-15, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 1.0);
    let phi2 = so3::log(&Rotation3::from_matrix_unchecked(m2));
    // diag(−1, −1, 1) is a half turn about z.
    assert!(
        (phi2.z.abs() - PI).abs() < 1e-7 && phi2.x.abs() < 1e-7 && phi2.y.abs() < 1e-7,
        "{phi2:?}"
    );
}

#[test]
fn small_angle_series_is_accurate() {
    for &t in &[1e-12, 1e-9, 1e-6, 5e-5, 1e-4, 2e-4] {
        let phi = Vector3::new(0.6, -0.8, 0.0) * t;
        let r = Rotation3::from_axis_angle(&Unit::new_normalize(phi), t);
        assert!((so3::exp(&phi).matrix() - r.matrix()).amax() < 1e-15);
        assert!((so3::log(&r) - phi).norm() < 1e-15 + 1e-12 * t);
    }
}

#[test]
fn rpy_matches_urdf_convention() {
    // URDF rpy is fixed-axis XYZ: R = Rz(y) Ry(p) Rx(r).
    let r = so3::from_rpy(0.1, 0.2, 0.3);
    let e = Rotation3::from_euler_angles(0.1, 0.2, 0.3);
    assert!((r.matrix() - e.matrix()).amax() < 1e-15);
}
