use eda::dmp::{
    smooth_gaussian, Demonstration, Differences, Dmp, DmpConfig, GaussianBasis, Preprocess,
    Regression, RhythmicConfig, RhythmicDmp, RolloutOptions,
};
use std::path::PathBuf;

fn lasa_dir() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/lasa"))
}

fn lasa_files() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(lasa_dir())
        .expect("data/lasa")
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "csv"))
        .collect();
    v.sort();
    v
}

/// Learn and roll out at the demonstration's own time stamps; RMS error relative to extent.
fn reproduction_error(demo: &Demonstration, config: &DmpConfig) -> f64 {
    let dmp = Dmp::learn(demo, config).unwrap();
    let dt = demo.duration_s() / (demo.len() - 1) as f64;
    let r = dmp
        .rollout(&RolloutOptions {
            duration_s: Some(demo.duration_s()),
            ..RolloutOptions::at_step(dt)
        })
        .unwrap();
    assert_eq!(r.len(), demo.len());
    r.rms_error(demo) / demo.extent()
}

#[test]
fn dmp_reproduces_every_lasa_demonstration() {
    let files = lasa_files();
    assert_eq!(files.len(), 70, "the LASA set in data/lasa");
    let config = DmpConfig::default();
    let mut worst_raw: (f64, String) = (0.0, String::new());
    let mut worst_smooth: (f64, String) = (0.0, String::new());
    let mut per_shape: std::collections::BTreeMap<String, (f64, f64)> = Default::default();
    for f in &files {
        let demo = Demonstration::from_csv(f).unwrap();
        let raw = demo.preprocess(&Preprocess::default()).unwrap();
        let smooth = demo
            .preprocess(&Preprocess {
                smooth_window_s: Some(0.165),
                ..Default::default()
            })
            .unwrap();
        let e_raw = reproduction_error(&raw, &config);
        let e_smooth = reproduction_error(&smooth, &config);
        let name = f.file_stem().unwrap().to_string_lossy().into_owned();
        let shape = name.split('_').next().unwrap().to_owned();
        let entry = per_shape.entry(shape).or_default();
        entry.0 = entry.0.max(e_raw);
        entry.1 = entry.1.max(e_smooth);
        if e_raw > worst_raw.0 {
            worst_raw = (e_raw, name.clone());
        }
        if e_smooth > worst_smooth.0 {
            worst_smooth = (e_smooth, name);
        }
    }
    println!("worst RMS error / extent per shape (N = 100, α_z = 1000, β_z = 250):");
    println!("{:<14} {:>12} {:>16}", "shape", "raw", "smoothed 165 ms");
    for (shape, (a, b)) in &per_shape {
        println!("{shape:<14} {:>11.4}% {:>15.4}%", a * 100.0, b * 100.0);
    }
    assert!(
        worst_raw.0 < 5e-4,
        "raw: {:.4}% on {}",
        worst_raw.0 * 100.0,
        worst_raw.1
    );
    assert!(
        worst_smooth.0 < 5e-3,
        "smoothed: {:.4}% on {}",
        worst_smooth.0 * 100.0,
        worst_smooth.1
    );
}

fn angle_demo() -> Demonstration {
    Demonstration::from_csv(lasa_dir().join("Angle_1.csv"))
        .unwrap()
        .preprocess(&Preprocess::default())
        .unwrap()
}

#[test]
fn dmp_reaches_its_goal_and_generalises() {
    let demo = angle_demo();
    let dmp = Dmp::learn(&demo, &DmpConfig::default()).unwrap();
    let tau = dmp.tau_s;
    // converges to the goal and rests there, well past τ (the Gaussian sum would underflow there)
    // (with α_s = 1 the forcing fades as s = e^(−t/τ), so the goal is reached asymptotically)
    let r = dmp
        .rollout(&RolloutOptions {
            duration_s: Some(15.0 * tau),
            ..RolloutOptions::at_step(0.001)
        })
        .unwrap();
    let last = r.position(r.len() - 1);
    let err: f64 = last
        .iter()
        .zip(&dmp.goal)
        .map(|(a, b)| (a - b).powi(2))
        .sum::<f64>()
        .sqrt();
    assert!(err < 1e-6 * demo.extent(), "final error {err}");
    assert!(r
        .positions
        .iter()
        .chain(&r.velocities)
        .all(|x| x.is_finite()));
    // a new start and goal: ends at the new goal
    let goal = vec![10.0, -5.0];
    let start = vec![-30.0, 20.0];
    let r = dmp
        .rollout(&RolloutOptions {
            duration_s: Some(15.0 * tau),
            start: Some(start.clone()),
            goal: Some(goal.clone()),
            ..RolloutOptions::at_step(0.001)
        })
        .unwrap();
    assert_eq!(r.position(0), &start[..]);
    let last = r.position(r.len() - 1);
    assert!(
        (last[0] - goal[0]).abs() < 1e-3 && (last[1] - goal[1]).abs() < 1e-3,
        "{last:?}"
    );
    // temporal scaling: twice τ traces the same path at half the speed
    let r1 = dmp.rollout(&RolloutOptions::at_step(0.001)).unwrap();
    let r2 = dmp
        .rollout(&RolloutOptions {
            tau_s: Some(2.0 * tau),
            ..RolloutOptions::at_step(0.002)
        })
        .unwrap();
    for k in (0..r1.len()).step_by(97) {
        let d: f64 = r1
            .position(k)
            .iter()
            .zip(r2.position(k))
            .map(|(a, b)| (a - b).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(d < 1e-3 * demo.extent(), "sample {k}: {d}");
    }
}

#[test]
fn online_goal_change_has_no_jump_in_position_or_velocity() {
    let demo = angle_demo();
    let dmp = Dmp::learn(&demo, &DmpConfig::default()).unwrap();
    let tc = 0.4 * dmp.tau_s;
    let new_goal = vec![15.0, 12.0];
    // Largest change of x, ẋ and ẍ over one step across the switch. A jump would stay as the
    // step shrinks; a continuous signal's change shrinks with the step.
    let across = |dt: f64| {
        let r = dmp
            .rollout(&RolloutOptions {
                duration_s: Some(15.0 * dmp.tau_s),
                goal_change: Some((tc, new_goal.clone())),
                ..RolloutOptions::at_step(dt)
            })
            .unwrap();
        let k = (tc / dt).floor() as usize;
        let d = r.dim;
        let delta = |v: &[f64]| {
            (k - 1..k + 2)
                .map(|i| {
                    v[(i + 1) * d..(i + 2) * d]
                        .iter()
                        .zip(&v[i * d..(i + 1) * d])
                        .map(|(a, b)| (a - b).abs())
                        .fold(0.0, f64::max)
                })
                .fold(0.0, f64::max)
        };
        let last = r.position(r.len() - 1).to_vec();
        (
            delta(&r.positions),
            delta(&r.velocities),
            delta(&r.accelerations),
            last,
        )
    };
    let (x1, v1, a1, last) = across(1e-3);
    let (x2, v2, a2, _) = across(2.5e-4);
    assert!(
        x1 / x2 > 3.0,
        "position change across the switch does not shrink with the step: {x1} vs {x2}"
    );
    assert!(
        v1 / v2 > 3.0,
        "velocity change across the switch does not shrink with the step: {v1} vs {v2}"
    );
    assert!(
        a1 / a2 > 2.0,
        "acceleration change across the switch does not shrink with the step: {a1} vs {a2}"
    );
    assert!(
        (last[0] - new_goal[0]).abs() < 1e-3 && (last[1] - new_goal[1]).abs() < 1e-3,
        "reaches the new goal: {last:?}"
    );
}

#[test]
fn singular_scaling_falls_back_without_nan_or_huge_weights() {
    // A closed loop in y (starts and ends at y = 0) and a line in x.
    let n = 500;
    let times: Vec<f64> = (0..n).map(|k| k as f64 * 0.004).collect();
    let pos: Vec<Vec<f64>> = times
        .iter()
        .map(|&t| {
            let u = t / times[n - 1];
            let f = 10.0 * u.powi(3) - 15.0 * u.powi(4) + 6.0 * u.powi(5);
            vec![0.3 * f, 0.1 * (std::f64::consts::PI * f).sin()]
        })
        .collect();
    let demo = Demonstration::from_samples(vec!["x".into(), "y".into()], times, pos)
        .unwrap()
        .preprocess(&Preprocess::default())
        .unwrap();
    let dmp = Dmp::learn(&demo, &DmpConfig::default()).unwrap();
    assert_eq!(dmp.unscaled, vec![false, true]);
    assert_eq!(dmp.warnings.len(), 1);
    assert!(
        dmp.warnings[0].contains("'y'") && dmp.warnings[0].contains("singular"),
        "{}",
        dmp.warnings[0]
    );
    let wmax = dmp
        .weights
        .iter()
        .flatten()
        .fold(0.0f64, |a, b| a.max(b.abs()));
    assert!(wmax.is_finite() && wmax < 1e6, "weights {wmax}");
    let e = reproduction_error(&demo, &DmpConfig::default());
    assert!(e < 5e-4, "the unscaled coordinate is still reproduced: {e}");
}

#[test]
fn basis_activations_never_underflow() {
    let basis = GaussianBasis::new(100, 1.0);
    let mut a = vec![0.0; 100];
    for t_over_tau in [0.0f64, 0.5, 1.0, 1.3, 2.0, 5.0, 20.0, 700.0] {
        let s = (-t_over_tau).exp();
        let (lo, hi) = basis.activations(s, &mut a);
        let sum: f64 = a[lo..hi].iter().sum();
        assert!(
            sum.is_finite() && (sum - s).abs() <= 1e-12 * s.max(1e-300),
            "t/τ = {t_over_tau}: Σa = {sum}, s = {s}"
        );
        // the plain sum of Gaussians has underflowed here for large t/τ
    }
    // centres and widths are the paper's
    let c = basis.centres();
    assert!((c[0] - 1.0).abs() < 1e-15 && (c[99] - (-1.0f64).exp()).abs() < 1e-15);
    assert!((basis.widths()[0] - 1.0 / (c[1] - c[0]).powi(2)).abs() < 1e-6);
    assert_eq!(basis.widths()[99], basis.widths()[98]);
}

#[test]
fn locally_weighted_regression_also_reproduces() {
    let demo = angle_demo();
    let lls = reproduction_error(&demo, &DmpConfig::default());
    let lwr = reproduction_error(
        &demo,
        &DmpConfig {
            regression: Regression::LocallyWeighted,
            ..Default::default()
        },
    );
    println!(
        "Angle_1: LLS {:.4}%, LWR {:.4}% of extent",
        lls * 100.0,
        lwr * 100.0
    );
    assert!(lwr < 0.02, "LWR {lwr}");
    assert!(lls <= lwr, "least squares fits at least as well as LWR");
}

#[test]
fn dmp_round_trips_through_json_and_rejects_bad_files() {
    let demo = angle_demo();
    let dmp = Dmp::learn(&demo, &DmpConfig::default()).unwrap();
    let back = Dmp::from_json(&dmp.to_json(), "m.json").unwrap();
    assert_eq!(back, dmp);
    let mut broken = dmp.clone();
    broken.weights[0].pop();
    let e = Dmp::from_json(&broken.to_json(), "m.json")
        .unwrap_err()
        .to_string();
    assert!(e.contains("m.json") && e.contains("n_basis"), "{e}");
    let e = Dmp::from_json("{\"config\": 1}", "m.json")
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("m.json:1"), "{e}");
}

#[test]
fn bad_demonstration_csvs_name_the_file_line_and_column() {
    let check = |text: &str, needles: &[&str]| {
        let e = Demonstration::from_csv_str(text, "demo.csv")
            .unwrap_err()
            .to_string();
        for n in needles {
            assert!(e.contains(n), "{e:?} lacks {n:?}");
        }
    };
    let rows = |n: usize| {
        (0..n)
            .map(|k| format!("{},{},{}\n", k as f64 * 0.1, k, 2 * k))
            .collect::<String>()
    };
    check(
        &format!("t,x,y\n{}0.2,1,1\n", rows(6)),
        &["demo.csv:8", "column 't'", "does not increase"],
    );
    check(
        &format!("t,x,y\n{}0.9,nan,1\n", rows(6)),
        &["demo.csv:8", "column 'x'", "not finite"],
    );
    check(
        &format!("t,x,y\n{}0.9,abc,1\n", rows(6)),
        &["demo.csv:8", "column 'x'", "not a number"],
    );
    check(
        &format!("t,x,y\n{}0.9,1\n", rows(6)),
        &["demo.csv:8", "2 values", "3 columns"],
    );
    check(
        "t,x,y\n0,0,0\n0.1,1,1\n",
        &["demo.csv:1", "2 samples", "at least 5"],
    );
    check("0,0,0\n0.1,1,1\n", &["demo.csv:1", "header"]);
    check("", &["empty"]);
    // columns are found by their names: no time column, or a name twice, is refused
    check(
        &format!("a,x,y\n{}", rows(6)),
        &["demo.csv:1", "no time column"],
    );
    check(
        &format!("t,x,x\n{}", rows(6)),
        &["demo.csv:1", "named 'x' as an earlier one"],
    );
    check(
        &format!("t,x,time\n{}", rows(6)),
        &["more than one time column"],
    );
    // a header `x,y,t` is read by its names: the same demonstration as `t,x,y`
    let by_name = |header: &str, order: [usize; 3]| {
        let text: String = (0..6)
            .map(|k| {
                let v = [k as f64 * 0.1, k as f64, 2.0 * k as f64];
                format!("{},{},{}\n", v[order[0]], v[order[1]], v[order[2]])
            })
            .collect();
        Demonstration::from_csv_str(&format!("{header}\n{text}"), "demo.csv").unwrap()
    };
    let (a, b) = (by_name("t,x,y", [0, 1, 2]), by_name("x,y,t", [1, 2, 0]));
    assert_eq!((&a.times, &a.positions), (&b.times, &b.positions));
    let c = by_name("t,y,x", [0, 2, 1]);
    assert_eq!((&a.positions, &a.names), (&c.positions, &c.names));
    let e = Demonstration::from_csv("/no/such/demo.csv")
        .unwrap_err()
        .to_string();
    assert!(e.contains("/no/such/demo.csv"));
}

#[test]
fn gaussian_smoothing_matches_matlab_smoothdata() {
    // constant data stays constant, also at the truncated, renormalised edges
    let c: Vec<Vec<f64>> = (0..30).map(|_| vec![2.5]).collect();
    assert!(smooth_gaussian(&c, 7)
        .iter()
        .all(|v| (v[0] - 2.5).abs() < 1e-15));
    // an impulse gives the kernel: exp(−½ (k/σ)²), σ = w/5, w/2 before and w/2 − 1 after for even w
    let mut imp: Vec<Vec<f64>> = (0..40).map(|_| vec![0.0]).collect();
    imp[20][0] = 1.0;
    for w in [7usize, 8] {
        let out = smooth_gaussian(&imp, w);
        let sigma = w as f64 / 5.0;
        let before = w / 2;
        let after = w - 1 - before;
        let kernel: Vec<f64> = (0..w)
            .map(|i| (-0.5 * ((i as f64 - before as f64) / sigma).powi(2)).exp())
            .collect();
        let total: f64 = kernel.iter().sum();
        // y[k] = Σ_j K(j − k) x[j] / ΣK: the impulse at 20 shows up at k = 20 − (j − k)
        for k in 0..40usize {
            let off = 20isize - k as isize; // j − k
            let expect = if off >= -(before as isize) && off <= after as isize {
                kernel[(off + before as isize) as usize] / total
            } else {
                0.0
            };
            assert!((out[k][0] - expect).abs() < 1e-15, "w = {w}, k = {k}");
        }
    }
    // a linear ramp is preserved in the interior for an odd window
    let ramp: Vec<Vec<f64>> = (0..30).map(|k| vec![k as f64]).collect();
    let s = smooth_gaussian(&ramp, 9);
    assert!((5..25).all(|k| (s[k][0] - k as f64).abs() < 1e-12));
}

#[test]
fn preprocessing_resamples_nonuniform_time() {
    let times: Vec<f64> = (0..50)
        .map(|k| (k as f64 * 0.02) + if k % 2 == 1 { 0.004 } else { 0.0 })
        .collect();
    let pos: Vec<Vec<f64>> = times.iter().map(|&t| vec![t * 2.0]).collect();
    let demo = Demonstration::from_samples(vec!["x".into()], times, pos).unwrap();
    let p = demo
        .preprocess(&Preprocess {
            differences: Differences::Central,
            ..Default::default()
        })
        .unwrap();
    let dt = p.times[1] - p.times[0];
    assert!(p
        .times
        .windows(2)
        .all(|w| ((w[1] - w[0]) - dt).abs() < 1e-12));
    assert!(
        p.velocities.iter().all(|v| (v[0] - 2.0).abs() < 1e-9),
        "velocity of a line"
    );
}

/// Time stamps written with 6 decimals (LASA's CSVs) are not uniform to 1e-6 and get
/// resampled: every sample count and step must keep the first and the last sample (the DMP's
/// start and goal), never drop the last one to a floor.
#[test]
fn resampling_keeps_the_first_and_the_last_sample() {
    for (n, duration) in [(1000, 4.69), (1000, 1.0), (999, 3.3), (2331, 7.0), (7, 0.5)] {
        let times: Vec<f64> = (0..n)
            .map(|k| {
                let t = duration * k as f64 / (n - 1) as f64;
                (t * 1e6).round() / 1e6
            })
            .collect();
        let pos: Vec<Vec<f64>> = times.iter().map(|&t| vec![t.sin(), t * t]).collect();
        let demo = Demonstration::from_samples(vec!["x".into(), "y".into()], times, pos).unwrap();
        let p = demo.preprocess(&Preprocess::default()).unwrap();
        assert_eq!(p.len(), n, "{n} samples over {duration} s");
        assert_eq!(p.times[n - 1], demo.times[n - 1]);
        assert_eq!(p.positions[n - 1], demo.positions[n - 1], "the goal");
        assert_eq!(p.positions[0], demo.positions[0], "the start");
        // resampled to P samples (task files' `samples`), whatever P
        for samples in [5, 100, 2331, 4000] {
            let dt = demo.duration_s() / (samples - 1) as f64;
            let r = demo
                .preprocess(&Preprocess {
                    resample_dt_s: Some(dt),
                    ..Default::default()
                })
                .unwrap();
            assert_eq!(r.len(), samples, "{n} → {samples}");
            assert_eq!(r.positions[samples - 1], demo.positions[n - 1]);
        }
    }
    // a step that does not divide the span: the nearest smaller one that does
    let times: Vec<f64> = (0..11).map(|k| k as f64 * 0.1).collect();
    let pos: Vec<Vec<f64>> = times.iter().map(|&t| vec![t]).collect();
    let demo = Demonstration::from_samples(vec!["x".into()], times, pos).unwrap();
    let r = demo
        .preprocess(&Preprocess {
            resample_dt_s: Some(0.3),
            ..Default::default()
        })
        .unwrap();
    assert_eq!(r.len(), 5, "4 steps of 0.25 s");
    assert_eq!(r.positions[4], vec![1.0]);
    assert!((r.times[1] - 0.25).abs() < 1e-15);
}

#[test]
fn rhythmic_dmp_learns_one_period_and_repeats_it() {
    let period = 1.2;
    let p = 400;
    let dt = period / p as f64;
    let f = |t: f64| {
        let w = 2.0 * std::f64::consts::PI / period;
        vec![
            0.05 * (w * t).cos() + 0.01 * (3.0 * w * t).sin() + 0.3,
            0.04 * (w * t).sin(),
        ]
    };
    let times: Vec<f64> = (0..p).map(|k| k as f64 * dt).collect();
    let pos: Vec<Vec<f64>> = times.iter().map(|&t| f(t)).collect();
    let demo = Demonstration::from_samples(vec!["x".into(), "y".into()], times, pos).unwrap();
    let dmp = RhythmicDmp::learn(&demo, &RhythmicConfig::default()).unwrap();
    assert!((dmp.period_s - period).abs() < 1e-12);
    let r = dmp.rollout(0.001, 3.0 * period).unwrap();
    let mut worst: f64 = 0.0;
    for (t, x) in r
        .times
        .iter()
        .zip(r.positions.chunks_exact(2))
        .filter(|(t, _)| **t > 2.0 * period)
    {
        let e = f(*t);
        worst = worst.max(((x[0] - e[0]).powi(2) + (x[1] - e[1]).powi(2)).sqrt());
    }
    assert!(worst < 0.01 * 0.05, "third period error {worst} m");
}
