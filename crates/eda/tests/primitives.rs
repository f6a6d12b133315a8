use eda::primitives::{
    Basis, Constant, FourierCurve, OrientationSubmovement, Oscillation, Plane, Primitive, Reversed,
    SampledTrajectory, Submovement, VirtualTrajectory,
};
use eda::spatial::so3;
use nalgebra::{Rotation3, Vector2, Vector3};
use std::f64::consts::PI;

const BASES: [Basis; 3] = [Basis::MinimumJerk, Basis::MinimumSnap, Basis::RaisedCosine];

/// Velocity and acceleration equal central differences of position and velocity.
fn check_derivatives<const D: usize>(
    p: &dyn Primitive<D>,
    times: impl Iterator<Item = f64>,
    tol: f64,
) {
    let h = 1e-6;
    for t in times {
        let s = p.eval(t);
        let (a, b) = (p.eval(t - h), p.eval(t + h));
        let v_fd = (b.position - a.position) / (2.0 * h);
        let a_fd = (b.velocity - a.velocity) / (2.0 * h);
        let scale_v = s.velocity.norm().max(1.0);
        let scale_a = s.acceleration.norm().max(1.0);
        assert!(
            (v_fd - s.velocity).norm() < tol * scale_v,
            "{p:?} at {t}: velocity {:?} vs fd {:?}",
            s.velocity,
            v_fd
        );
        assert!(
            (a_fd - s.acceleration).norm() < tol * scale_a,
            "{p:?} at {t}: acceleration {:?} vs fd {:?}",
            s.acceleration,
            a_fd
        );
    }
}

fn grid(a: f64, b: f64, n: usize) -> impl Iterator<Item = f64> {
    (0..n).map(move |k| a + (b - a) * (k as f64 + 0.37) / n as f64)
}

#[test]
fn bases_start_and_end_at_rest_and_are_unimodal() {
    for basis in BASES {
        assert_eq!(basis.eval(0.0), (0.0, 0.0, 0.0));
        assert_eq!(basis.eval(1.0), (1.0, 0.0, 0.0));
        // C² at both ends: the derivatives tend to zero from inside
        let (f0, v0, a0) = basis.eval(1e-6);
        let (f1, v1, a1) = basis.eval(1.0 - 1e-6);
        assert!(f0 < 1e-5 && v0 < 1e-5 && a0.abs() < 1e-4, "{basis:?} start");
        assert!(
            1.0 - f1 < 1e-5 && v1 < 1e-5 && a1.abs() < 1e-4,
            "{basis:?} end"
        );
        // unimodal velocity: rises then falls, peak at the middle for these symmetric bases
        let v: Vec<f64> = (1..100).map(|k| basis.eval(k as f64 / 100.0).1).collect();
        let peak = v
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(b.1))
            .unwrap()
            .0;
        assert!(
            v[..peak].windows(2).all(|w| w[1] >= w[0])
                && v[peak..].windows(2).all(|w| w[1] <= w[0])
        );
        assert_eq!(peak, 49);
    }
    // the paper's minimum-jerk polynomial exactly
    let t: f64 = 0.3;
    assert!(
        (Basis::MinimumJerk.eval(t).0 - (10.0 * t.powi(3) - 15.0 * t.powi(4) + 6.0 * t.powi(5)))
            .abs()
            < 1e-15
    );
}

#[test]
fn every_primitive_has_consistent_analytic_derivatives() {
    let plane = Plane::<3>::axes(1, 2).unwrap();
    let prims: Vec<Box<dyn Primitive<3>>> = vec![
        Box::new(
            Submovement::from_to(
                Vector3::new(0.1, 0.2, 0.3),
                Vector3::new(0.5, -0.1, 0.4),
                0.5,
                2.0,
                Basis::MinimumJerk,
            )
            .unwrap(),
        ),
        Box::new(
            Submovement::displacement(Vector3::new(0.1, 0.2, 0.3), 0.2, 1.0, Basis::MinimumSnap)
                .unwrap(),
        ),
        Box::new(
            Submovement::displacement(Vector3::new(0.1, 0.2, 0.3), 0.2, 1.0, Basis::RaisedCosine)
                .unwrap(),
        ),
        Box::new(Oscillation::circle(plane, 0.03, 3.0 * PI).unwrap()),
        Box::new(Oscillation::new(plane, 0.03, 0.01, 2.0 * PI, 0.4, 0.5, 3.0, 0.5).unwrap()),
        Box::new(
            FourierCurve::new(
                Vector3::zeros(),
                vec![Vector3::new(0.1, 0.0, 0.02), Vector3::new(0.0, 0.03, 0.0)],
                vec![Vector3::new(0.0, 0.1, 0.0), Vector3::new(0.01, 0.0, 0.0)],
                2.0,
                0.0,
            )
            .unwrap(),
        ),
    ];
    for p in &prims {
        check_derivatives(p.as_ref(), grid(0.0, 3.5, 97), 1e-5);
    }
}

#[test]
fn superposition_equals_the_closed_form_sum_and_goal_change_reaches_p3() {
    // Task 1 of the paper: p1 → p2 starting at 0.5 s (T = 2 s), goal change to p3 at 1.5 s.
    let p1 = Vector3::new(0.6735, 0.1396, 0.2048);
    let p2 = Vector3::new(0.6735, 0.3396, 0.4048);
    let p3 = Vector3::new(0.6735, 0.4396, 0.3048);
    let sub1 = Submovement::from_to(p1, p2, 0.5, 2.0, Basis::MinimumJerk).unwrap();
    let sub2 = Submovement::displacement(p3 - p2, 1.5, 2.0, Basis::MinimumJerk).unwrap();
    let mut x0 = VirtualTrajectory::new();
    x0.add(sub1).add(sub2);
    let f = |t: f64| {
        let tau = t.clamp(0.0, 1.0);
        10.0 * tau.powi(3) - 15.0 * tau.powi(4) + 6.0 * tau.powi(5)
    };
    for t in grid(0.0, 5.0, 200) {
        let closed = p1 + (p2 - p1) * f((t - 0.5) / 2.0) + (p3 - p2) * f((t - 1.5) / 2.0);
        assert!((x0.eval(t).position - closed).norm() < 1e-14);
    }
    // exactly p3 at rest after both end (the erratum: sub2 is the displacement p3 − p2)
    let end = x0.eval(3.5);
    assert_eq!(end.position, p3);
    assert_eq!(end.velocity, Vector3::zeros());
    // adding a term did not modify the first one
    assert_eq!(x0.terms()[0].eval(3.5).position, p2);
    assert_eq!(x0.span(), (0.5, 3.5));
}

#[test]
fn time_reversal_retraces_backwards() {
    let sub = Submovement::from_to(
        Vector2::new(0.0, 0.0),
        Vector2::new(0.3, -0.1),
        0.0,
        2.0,
        Basis::MinimumJerk,
    )
    .unwrap();
    let rev = Reversed::new(sub, 5.0).unwrap();
    for t in grid(0.0, 2.0, 50) {
        let a = sub.eval(2.0 - t);
        let b = rev.eval(5.0 + t);
        assert!((a.position - b.position).norm() < 1e-15);
        assert!((a.velocity + b.velocity).norm() < 1e-14);
        assert!((a.acceleration - b.acceleration).norm() < 1e-12);
    }
    assert_eq!(rev.eval(4.0).position, sub.goal());
    assert_eq!(rev.eval(8.0).position, Vector2::zeros());
    check_derivatives::<2>(&rev, grid(4.5, 7.5, 60), 1e-5);
    assert!(
        Reversed::new(
            Oscillation::circle(Plane::<2>::axes(0, 1).unwrap(), 0.1, 1.0).unwrap(),
            0.0
        )
        .is_none(),
        "an unbounded primitive cannot be reversed"
    );
}

#[test]
fn oscillation_radius_period_and_smooth_onset() {
    let plane = Plane::<3>::axes(1, 2).unwrap();
    let osc = Oscillation::circle(plane, 0.03, 3.0 * PI).unwrap();
    let period = osc.period_s();
    assert!((period - 2.0 / 3.0).abs() < 1e-15);
    for t in grid(0.0, 2.0, 50) {
        let s = osc.eval(t);
        assert!((s.position.norm() - 0.03).abs() < 1e-15, "radius");
        assert_eq!(s.position.x, 0.0, "stays in the YZ plane");
        assert!(
            (osc.eval(t + period).position - s.position).norm() < 1e-14,
            "period"
        );
        assert!(
            (s.velocity.norm() - 0.03 * 3.0 * PI).abs() < 1e-12,
            "speed r ω"
        );
    }
    // the paper's form jumps by r at t = 0: r[0, cos 0, sin 0]
    assert!((osc.eval(0.0).position - Vector3::new(0.0, 0.03, 0.0)).norm() < 1e-15);
    assert_eq!(osc.eval(-1e-9).position, Vector3::zeros());
    // the smooth form starts and stops at rest
    let smooth = Oscillation::new(plane, 0.03, 0.03, 3.0 * PI, 0.0, 1.0, 4.0, 0.5).unwrap();
    for t in [1.0, 4.0 - 1e-12] {
        let s = smooth.eval(t);
        assert!(
            s.position.norm() < 1e-9 && s.velocity.norm() < 1e-6,
            "at {t}: {s:?}"
        );
    }
    assert!((smooth.eval(2.5).position.norm() - 0.03).abs() < 1e-15);
    assert!(
        Plane::<3>::new(Vector3::x(), Vector3::new(1.0, 1.0, 0.0)).is_err(),
        "non-orthonormal axes"
    );
    assert!(
        Oscillation::new(plane, 0.03, 0.03, 1.0, 0.0, 2.0, 1.0, 0.0).is_err(),
        "stop before start"
    );
}

#[test]
fn orientation_submovement_ends_at_the_goal_at_rest() {
    let ri = so3::from_rpy(PI, 0.0, 0.0);
    let rg = so3::from_rpy(PI - 0.4, 0.3, 0.9);
    let m = OrientationSubmovement::new(ri, rg, 1.0, 2.0, Basis::MinimumJerk).unwrap();
    let end = m.eval(3.0);
    assert!((end.rotation.matrix() - rg.matrix()).amax() < 1e-12);
    assert_eq!(end.angular_velocity, Vector3::zeros());
    assert!((m.eval(0.5).rotation.matrix() - ri.matrix()).amax() < 1e-15);
    // ω and ω̇ match finite differences of R(t)
    let h = 1e-6;
    for t in grid(1.0, 3.0, 40) {
        let s = m.eval(t);
        let (a, b) = (m.eval(t - h), m.eval(t + h));
        let w_fd = so3::log(&(b.rotation * a.rotation.inverse())) / (2.0 * h);
        assert!((w_fd - s.angular_velocity).norm() < 1e-6 * s.angular_velocity.norm().max(1.0));
        let dw_fd = (b.angular_velocity - a.angular_velocity) / (2.0 * h);
        assert!(
            (dw_fd - s.angular_acceleration).norm() < 1e-5 * s.angular_acceleration.norm().max(1.0)
        );
    }
    // a half turn is well defined too
    let flip = OrientationSubmovement::new(
        Rotation3::identity(),
        so3::from_rpy(PI, 0.0, 0.0),
        0.0,
        1.0,
        Basis::MinimumJerk,
    )
    .unwrap();
    assert!(
        (flip.eval(1.0).rotation.matrix() - so3::from_rpy(PI, 0.0, 0.0).matrix()).amax() < 1e-12
    );
}

#[test]
fn sampled_trajectories_interpolate_smoothly_with_playback_speed() {
    let times: Vec<f64> = (0..40)
        .map(|k| k as f64 * 0.05 + 0.01 * (k as f64 * 0.7).sin())
        .collect();
    let pos: Vec<Vector2<f64>> = times
        .iter()
        .map(|&t| Vector2::new((2.0 * t).sin(), t * t))
        .collect();
    let traj = SampledTrajectory::from_positions(times.clone(), pos.clone()).unwrap();
    for (t, p) in times.iter().zip(&pos) {
        assert!(
            (traj.eval(*t).position - p).norm() < 1e-12,
            "interpolates the samples"
        );
    }
    // C²: acceleration is continuous at the knots
    for &t in &times[1..times.len() - 1] {
        let (a, b) = (traj.eval(t - 1e-9), traj.eval(t + 1e-9));
        assert!((a.acceleration - b.acceleration).norm() < 1e-5);
        assert!((a.velocity - b.velocity).norm() < 1e-7);
    }
    check_derivatives::<2>(&traj, grid(0.1, 1.8, 80), 1e-4);
    // close to the underlying curve in the interior
    let s = traj.eval(1.0);
    assert!((s.position - Vector2::new(2.0f64.sin(), 1.0)).norm() < 1e-4);
    // playback at twice the speed from t = 3 s
    let fast = traj.clone().played(3.0, 2.0).unwrap();
    let (a, b) = (traj.eval(1.0), fast.eval(3.0 + (1.0 - times[0]) / 2.0));
    assert!(
        (a.position - b.position).norm() < 1e-12 && (a.velocity * 2.0 - b.velocity).norm() < 1e-9
    );
    // quintic Hermite from full states reproduces a quintic polynomial exactly
    let q = |t: f64| {
        (
            t.powi(5) - 2.0 * t.powi(3),
            5.0 * t.powi(4) - 6.0 * t * t,
            20.0 * t.powi(3) - 12.0 * t,
        )
    };
    let ts = vec![0.0, 0.4, 1.0, 1.3];
    let st: Vec<_> = ts.iter().map(|&t| q(t)).collect();
    let h = SampledTrajectory::<1>::from_states(
        ts,
        st.iter().map(|s| [s.0].into()).collect(),
        st.iter().map(|s| [s.1].into()).collect(),
        st.iter().map(|s| [s.2].into()).collect(),
    )
    .unwrap();
    for t in grid(0.0, 1.3, 30) {
        let (p, v, a) = q(t);
        let s = h.eval(t);
        assert!(
            (s.position[0] - p).abs() < 1e-12
                && (s.velocity[0] - v).abs() < 1e-11
                && (s.acceleration[0] - a).abs() < 1e-9
        );
    }
    // bad samples
    assert!(
        SampledTrajectory::from_positions(vec![0.0, 1.0, 1.0], vec![Vector2::zeros(); 3]).is_err()
    );
    assert!(SampledTrajectory::from_positions(
        vec![0.0, 1.0],
        vec![Vector2::new(f64::NAN, 0.0); 2]
    )
    .is_err());
}

#[test]
fn constructors_reject_bad_numbers() {
    assert!(Submovement::displacement(
        Vector3::new(f64::NAN, 0.0, 0.0),
        0.0,
        1.0,
        Basis::MinimumJerk
    )
    .is_err());
    assert!(Submovement::displacement(Vector3::zeros(), 0.0, 0.0, Basis::MinimumJerk).is_err());
    assert!(Submovement::displacement(Vector3::zeros(), 0.0, -1.0, Basis::MinimumJerk).is_err());
    assert!(Oscillation::circle(Plane::<3>::axes(0, 1).unwrap(), -0.1, 1.0).is_err());
    assert!(Plane::<3>::axes(1, 1).is_err());
    let v = VirtualTrajectory::starting_at(Vector3::new(1.0, 2.0, 3.0));
    assert_eq!(v.eval(10.0).position, Vector3::new(1.0, 2.0, 3.0));
    assert_eq!(
        Constant(Vector3::new(1.0, 2.0, 3.0)).eval(0.0).velocity,
        Vector3::zeros()
    );
}
