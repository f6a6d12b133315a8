//! The paper's three tasks end to end, asserting the physics.

use eda::dynamics::mass_matrix;
use eda::kinematics::{forward_kinematics, frame_jacobian};
use eda::{Data, Jacobian};
use nalgebra::{Complex, DMatrix, Matrix6, Vector3, Vector6};

use crate::common::run;

fn col(r: &eda_task::TaskRun, name: &str) -> Vec<f64> {
    let c = r.log.values(eda::log::Quantity::parse(name).unwrap());
    assert!(!c.is_empty(), "column {name}");
    c
}

#[test]
fn task1_goal_change_converges_to_p3_with_two_overlapping_bumps() {
    let r = run("task1_submovements.toml", 1.0);
    assert!(r.fault.is_none(), "{:?}", r.fault);
    let m = &r.phases[0].metrics;
    let p3 = [0.6735, 0.4396, 0.3048];
    // the virtual trajectory ends exactly at p3: p2 + (p3 − p2)
    for (k, ax) in ["x", "y", "z"].iter().enumerate() {
        assert!((m[&format!("p0_final_{ax}_m")] - p3[k]).abs() < 1e-12);
    }
    let p_final = Vector3::new(m["p_final_x_m"], m["p_final_y_m"], m["p_final_z_m"]);
    let err = (p_final - Vector3::from(p3)).norm();
    assert!(err < 0.002, "settles within 2 mm of p3: {err} m");
    // tool velocity in z: sub1 lifts (+0.2 m), sub2 lowers (−0.1 m), overlapping in 1.5–2.5 s:
    // a positive bump peaking near sub1's peak (1.5 s), a negative one near sub2's (2.5 s)
    let t = col(&r, "t_s");
    let vz = col(&r, "v_z_m_s");
    let vy = col(&r, "v_y_m_s");
    let (kmax, _) = vz
        .iter()
        .enumerate()
        .fold((0, f64::MIN), |a, (k, &v)| if v > a.1 { (k, v) } else { a });
    let (kmin, _) = vz
        .iter()
        .enumerate()
        .fold((0, f64::MAX), |a, (k, &v)| if v < a.1 { (k, v) } else { a });
    assert!(
        (t[kmax] - 1.5).abs() < 0.35 && (t[kmin] - 2.6).abs() < 0.4,
        "z peaks at {} s and {} s",
        t[kmax],
        t[kmin]
    );
    // y: both bumps are positive and overlap, so the speed never drops to zero in between
    let inside: Vec<f64> = t
        .iter()
        .zip(&vy)
        .filter(|(t, _)| **t > 0.8 && **t < 3.2)
        .map(|(_, v)| *v)
        .collect();
    assert!(
        inside.iter().all(|v| *v > 0.005),
        "y speed stays positive between the bumps"
    );
    let peak_y = vy.iter().cloned().fold(f64::MIN, f64::max);
    assert!(
        peak_y > 0.1 && peak_y < 0.3,
        "y speed peak {peak_y} m/s (sum of 0.1875 and 0.094 peaks, overlapping)"
    );
}

/// The predicted steady-state circle of the linearised arm: radius and phase lag, from
/// Λ ẍ + B ẋ + K x = K x0 + B_p ẋ0 in 6-D task space at configuration q (the orientation spring
/// and the joint damping included through the dynamically consistent Λ = (J M⁻¹ Jᵀ)⁻¹).
fn linear_circle(q: &[f64], omega: f64, r: f64) -> (f64, f64) {
    let model = eda_task::build::build_model(
        &eda_sim::TaskSpec::from_file(crate::common::task_path("task2_rhythmic.toml")).unwrap(),
    )
    .unwrap();
    let mut data = Data::new(&model);
    forward_kinematics(&model, &mut data, q);
    let mut j = Jacobian::zeros(7);
    frame_jacobian(&model, &data, model.frame_id("flange").unwrap(), &mut j);
    mass_matrix(&model, &mut data, q);
    let minv = data.mass_matrix.clone().try_inverse().unwrap();
    let jd = DMatrix::from_fn(6, 7, |a, b| j[(a, b)]);
    let lambda = (&jd * &minv * jd.transpose()).try_inverse().unwrap();
    let bq = DMatrix::identity(7, 7) * (1.0 + 0.5); // B_q and the viscous joint friction
    let b_joint = &lambda * &jd * &minv * bq * &minv * jd.transpose() * &lambda;
    let to6 = |m: &DMatrix<f64>| Matrix6::from_fn(|a, b| m[(a, b)]);
    let (lam, bj) = (to6(&lambda), to6(&b_joint));
    let k = Matrix6::from_diagonal(&Vector6::new(800.0, 800.0, 800.0, 50.0, 50.0, 50.0));
    let b = Matrix6::from_diagonal(&Vector6::new(80.0, 80.0, 80.0, 5.0, 5.0, 5.0)) + bj;
    let i = Complex::new(0.0, 1.0);
    let a = lam.map(|x| Complex::new(x, 0.0)) * Complex::new(-omega * omega, 0.0)
        + b.map(|x| Complex::new(x, 0.0)) * (i * omega)
        + k.map(|x| Complex::new(x, 0.0));
    // p0 = r [0, cos ωt, sin ωt] → phasors Y0 = r, Z0 = −i r
    let mut f = nalgebra::Vector6::<Complex<f64>>::zeros();
    f[1] = Complex::new(r, 0.0) * (Complex::new(800.0, 0.0) + i * (80.0 * omega));
    f[2] = -i * r * (Complex::new(800.0, 0.0) + i * (80.0 * omega));
    let x = a.lu().solve(&f).unwrap();
    let radius = 0.5 * (x[1].norm() + x[2].norm());
    let lag = -(x[1] / Complex::new(r, 0.0)).arg();
    (radius, lag)
}

/// Least-squares fit of y(t) = a cos ωt + b sin ωt + c: amplitude and phase lag behind cos ωt.
fn fit(t: &[f64], y: &[f64], omega: f64) -> (f64, f64) {
    let a = DMatrix::from_fn(t.len(), 3, |k, j| match j {
        0 => (omega * t[k]).cos(),
        1 => (omega * t[k]).sin(),
        _ => 1.0,
    });
    let sol = a
        .clone()
        .svd(true, true)
        .solve(&nalgebra::DVector::from_column_slice(y), 1e-12)
        .unwrap();
    (sol[0].hypot(sol[1]), sol[1].atan2(sol[0]))
}

#[test]
fn task2_circle_matches_the_linearised_impedance_model() {
    let r = run("task2_rhythmic.toml", 1.0);
    assert!(r.fault.is_none(), "{:?}", r.fault);
    let omega = 3.0 * std::f64::consts::PI;
    // the last pause (after the third submovement ends at 7.5 s), transient left out; the
    // oscillation's phase is measured against the virtual trajectory's own cos ωt
    let t = col(&r, "t_s");
    let y = col(&r, "p_y_m");
    let z = col(&r, "p_z_m");
    let sel: Vec<usize> = (0..t.len())
        .filter(|&k| t[k] > 8.3 && t[k] < 10.0)
        .collect();
    let ts: Vec<f64> = sel.iter().map(|&k| t[k] - t[0]).collect();
    let (ay, phy) = fit(&ts, &sel.iter().map(|&k| y[k]).collect::<Vec<_>>(), omega);
    let (az, phz) = fit(&ts, &sel.iter().map(|&k| z[k]).collect::<Vec<_>>(), omega);
    let radius = 0.5 * (ay + az);
    let lag = phy; // y lags cos ωt by phy
    let q_mid: Vec<f64> = (1..=7)
        .map(|i| col(&r, &format!("q{i}_rad"))[sel[sel.len() / 2]])
        .collect();
    let (r_lin, lag_lin) = linear_circle(&q_mid, omega, 0.03);
    eprintln!(
        "task 2 circle: radius {:.4} m (model {:.4}), lag {:.3} rad (model {:.3}); z lag {:.3}",
        radius,
        r_lin,
        lag,
        lag_lin,
        phz - std::f64::consts::FRAC_PI_2
    );
    assert!(
        (radius - r_lin).abs() < 0.2 * r_lin,
        "radius {radius} vs linear model {r_lin}"
    );
    assert!(
        (lag - lag_lin).abs() < 0.2 * lag_lin.abs(),
        "phase lag {lag} vs linear model {lag_lin}"
    );
}

fn check_draw_erase(name: &str) -> (f64, f64) {
    let r = run(name, 1.0);
    assert!(r.fault.is_none(), "{:?}", r.fault);
    let draw = &r.phases[0].metrics;
    let erase = &r.phases[1].metrics;
    // the pen stays on the paper, pressing about K_p,z·ε = 400 N/m × 0.02 m = 8 N
    assert!(
        draw["contact_fraction"] >= 0.95,
        "contact {}",
        draw["contact_fraction"]
    );
    let (a, b) = r.phases[0].rows;
    let fz = col(&r, "fz_n");
    let in_band = (a..b).filter(|&k| fz[k] > 1.0 && fz[k] < 15.0).count() as f64 / (b - a) as f64;
    assert!(
        in_band >= 0.95,
        "normal force in 1–15 N for {in_band:.3} of the drawing"
    );
    assert!(
        (draw["contact_force_mean_n"] - 8.0).abs() < 2.0,
        "mean force {}",
        draw["contact_force_mean_n"]
    );
    (draw["ink_to_demo_mean_mm"], erase["ink_erased_fraction"])
}

#[test]
fn task3_paper_gains_draw_in_contact_and_what_they_reach() {
    // With the paper's K_p = 400 N/m the simulated iiwa (Drake's armature) lags the G by
    // centimetres: the ink is about 12 mm from the demonstration on average, and the eraser,
    // retracing the demonstration rather than the ink, takes about 92 % of it. Asserted as what
    // these gains reach; the stiffened variant below meets the 5 mm and 95 % goals.
    let (ink_mm, erased) = check_draw_erase("task3_draw_erase.toml");
    assert!(ink_mm > 5.0 && ink_mm < 25.0, "ink {ink_mm} mm");
    assert!(erased > 0.85, "erased {erased}");
}

#[test]
fn task3_stiffened_drawing_meets_5_mm_and_erases_95_percent() {
    let (ink_mm, erased) = check_draw_erase("task3b_draw_erase_stiff.toml");
    assert!(ink_mm < 5.0, "ink {ink_mm} mm from the demonstration");
    assert!(erased >= 0.95, "erased {erased}");
}

/// Task 3 with every shape of the LASA set the repository ships (the first demonstration of
/// each; the task file's is the G): each draws within the task's checks (pen on the table,
/// about 8 N, ink within 15 mm of the shape) and is erased (at least 90 %). Measured: ink
/// 3.2–11.9 mm from the demonstrations, 7.2–8.6 N, 91.7–100 % erased (the G the least).
#[test]
fn task3_draws_and_erases_every_lasa_shape_within_its_checks() {
    let lasa = crate::common::task_path("../data/lasa");
    let mut shapes: Vec<String> = std::fs::read_dir(&lasa)
        .unwrap()
        .filter_map(|e| {
            let name = e.unwrap().file_name().to_string_lossy().into_owned();
            name.strip_suffix("_1.csv").map(str::to_owned)
        })
        .collect();
    shapes.sort();
    assert!(shapes.len() >= 10, "{shapes:?}");
    let text = std::fs::read_to_string(crate::common::task_path("task3_draw_erase.toml")).unwrap();
    std::thread::scope(|s| {
        let runs: Vec<_> = shapes
            .iter()
            .map(|shape| {
                let text = text.replace("GShape_1.csv", &format!("{shape}_1.csv"));
                s.spawn(move || {
                    let mut spec = eda_sim::TaskSpec::from_toml(&text, "task3.toml").unwrap();
                    spec.base_dir = crate::common::task_path("");
                    let run = eda_sim::prepare(spec.clone())
                        .and_then(|t| eda_sim::run_task(&t, &eda_task::TaskOptions::default()))
                        .unwrap();
                    (spec, run)
                })
            })
            .collect();
        for (shape, r) in shapes.iter().zip(runs) {
            let (spec, run) = r.join().unwrap();
            assert!(run.fault.is_none(), "{shape}: {:?}", run.fault);
            let record = run.record(&spec, 1.0);
            for c in &record.outcome.checks {
                assert!(c.passed, "{shape}: {} ({:?})", c.claim, c.value);
            }
            let m = &run.phases[1].metrics;
            eprintln!(
                "{shape}: ink {:.1} mm, {:.1} N, {:.1} % erased",
                run.phases[0].metrics["ink_to_demo_mean_mm"],
                run.phases[0].metrics["contact_force_mean_n"],
                100.0 * m["ink_erased_fraction"]
            );
        }
    });
}
