//! Tuning against answers known in closed form, determinism and shards, and the paper's
//! drawing task re-tuned for its ink and contact force.

use eda_sim::TaskSpec;
use eda_tune::space::Scale;
use eda_tune::{search, Constraint, Method, Objective, Problem, Shard, Tuned, Vary};

/// A 2 kg cart on a horizontal prismatic joint, a position element on it tracking
/// x0 = A sin(ωt) with damping b on the velocity error: its steady-state tracking error is
/// A m ω² / √((k − m ω²)² + (b ω)²), so the lowest k that keeps it under X is
/// m ω² + √((A m ω² / X)² − (b ω)²).
fn slider_task(dir: &std::path::Path) -> TaskSpec {
    std::fs::create_dir_all(dir).unwrap();
    std::fs::write(
        dir.join("slider.urdf"),
        r#"<robot name="slider">
  <link name="base"/>
  <link name="cart"><inertial><origin xyz="0 0 0"/><mass value="2.0"/>
    <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="x" type="prismatic"><parent link="base"/><child link="cart"/>
    <axis xyz="1 0 0"/><limit lower="-1" upper="1" effort="10000" velocity="10"/></joint>
</robot>"#,
    )
    .unwrap();
    let (a, w) = (0.05, 2.0 * std::f64::consts::PI);
    let mut csv = String::from("t,x,y,z\n");
    for k in 0..=4000 {
        let t = k as f64 * 0.0025;
        csv.push_str(&format!("{t},{},0,0\n", a * (w * t).sin()));
    }
    std::fs::write(dir.join("sine.csv"), csv).unwrap();
    let text = r#"
name = "slider"
[robot]
model = "slider.urdf"
tip = "cart"
armature = false
initial_q_rad = [0.0]
[environment.sim]
viscous_friction = 0.0
coulomb_friction = 0.0
[[phases]]
name = "track"
duration_s = 10.0
metrics_window_s = [5.0, 10.0]
[[phases.position]]
frame = "cart"
stiffness = [300.0, 0.0, 0.0]
damping = [20.0, 0.0, 0.0]
trajectory = [{ type = "sampled", file = "sine.csv" }]
"#;
    let mut spec = TaskSpec::from_toml(text, "slider.toml").unwrap();
    spec.base_dir = dir.to_path_buf();
    spec
}

fn tmp(name: &str) -> std::path::PathBuf {
    std::env::temp_dir().join(format!("eda-tune-{name}-{}", std::process::id()))
}

#[test]
fn the_lowest_stiffness_meeting_a_tracking_bound_is_found_within_5_percent() {
    let dir = tmp("slider");
    let spec = slider_task(&dir);
    let (a, m, w, b, x) = (0.05, 2.0, 2.0 * std::f64::consts::PI, 20.0, 0.01);
    let mw2 = m * w * w;
    let exact = mw2 + ((a * mw2 / x).powi(2) - (b * w).powi(2)).sqrt();
    let problem = Problem::new(
        spec,
        vec![Vary::parse("phases[track].position[0].stiffness[0]=100..3000:log").unwrap()],
        vec![],
        vec![Constraint::parse("track.window_tracking_max_m<=0.01").unwrap()],
    )
    .unwrap();
    let (evals, best) = search::lowest(&problem, 24, &|| {});
    let found = evals[best.expect("a feasible stiffness")].values[0];
    eprintln!(
        "lowest stiffness: found {found:.1} N/m, closed form {exact:.1} N/m ({} runs)",
        evals.len()
    );
    assert!((found / exact - 1.0).abs() < 0.05, "{found} vs {exact}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn sweeps_repeat_with_their_seed_and_shards_merged_equal_the_whole() {
    let dir = tmp("shards");
    let spec = slider_task(&dir);
    let mut spec = spec;
    spec.phases[0].duration_s = 1.0;
    spec.phases[0].metrics_window_s = None;
    let problem = Problem::new(
        spec,
        vec![
            Vary::parse("phases[0].position[0].stiffness[0]=100..2000:log").unwrap(),
            Vary::parse("phases[0].position[0].damping[0]=5..60").unwrap(),
        ],
        vec![
            Objective::parse("track.tracking_rms_m").unwrap(),
            Objective::parse("track.torque_max_nm").unwrap(),
        ],
        vec![],
    )
    .unwrap();
    assert_eq!(problem.vary[0].scale, Scale::Log);
    let points = search::candidates(Method::Random, 2, 12, 42);
    let whole = search::sweep(&problem, &points, Shard::ALL, &|| {});
    let again = search::sweep(&problem, &points, Shard::ALL, &|| {});
    assert_eq!(whole, again, "deterministic with a seed");
    let mut parts = Vec::new();
    for i in 0..3 {
        parts.extend(search::sweep(
            &problem,
            &points,
            Shard { index: i, count: 3 },
            &|| {},
        ));
    }
    let merged = Tuned::from_evaluations(parts, &problem.objectives);
    let direct = Tuned::from_evaluations(whole, &problem.objectives);
    assert_eq!(merged, direct);
    assert!(!direct.front.is_empty() && direct.front.len() < 12);
    // through files, as `eda tune --merge` does
    let setup = eda_tune::setup(&problem, "random seed 42, budget 12".into(), Shard::ALL);
    let mut shards = Vec::new();
    for i in 0..3 {
        let shard = Shard { index: i, count: 3 };
        let evals = search::sweep(&problem, &points, shard, &|| {});
        let s = eda_tune::setup(&problem, "random seed 42, budget 12".into(), shard);
        let out = dir.join(format!("shard{i}"));
        eda_tune::write(
            &out,
            &s,
            &Tuned::from_evaluations(evals, &problem.objectives),
            None,
        )
        .unwrap();
        shards.push(eda_tune::read_shard(&out).unwrap());
    }
    let (merged_setup, from_files) = eda_tune::merge(shards).unwrap();
    assert_eq!(merged_setup, setup);
    assert_eq!(from_files, direct);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn refused_and_faulting_candidates_are_recorded_not_fatal() {
    let dir = tmp("faults");
    let mut spec = slider_task(&dir);
    spec.phases[0].duration_s = 0.5;
    spec.phases[0].metrics_window_s = None;
    spec.control_period_s = 0.01;
    // damping far beyond the sampled loop's limit at 10 ms on a 2 kg cart: unstable
    let problem = Problem::new(
        spec,
        vec![Vary::parse("phases[0].position[0].damping[0]=20..8000:log").unwrap()],
        vec![Objective::parse("track.tracking_rms_m").unwrap()],
        vec![],
    )
    .unwrap();
    let evals = search::sweep(
        &problem,
        &search::candidates(Method::Grid, 1, 4, 0),
        Shard::ALL,
        &|| {},
    );
    assert_eq!(evals.len(), 4);
    assert_eq!(evals[0].status, eda_tune::Status::Ok);
    assert!(
        matches!(evals[3].status, eda_tune::Status::Unstable(_)),
        "{:?}",
        evals[3].status
    );
    assert!(!evals[3].feasible);
    std::fs::remove_dir_all(&dir).ok();
}

/// Two keys, the optimum on the range's edge: the lowest stiffness meeting the tracking bound
/// over stiffness and damping is at the highest damping, k* = m ω² + √((A m ω²/X)² − (b_max ω)²).
/// CMA-ES finds it from every seed tried with 300 evaluations (measured: 421.9–422.7 N/m for
/// seeds 1–7 against 425.8, the simulation's 1 % below the formula as in the 1-D case; with
/// 150 evaluations two seeds of seven stopped 3 % and 10 % high), and a seed repeats every
/// evaluation.
#[test]
fn cmaes_finds_the_lowest_stiffness_over_two_keys_and_repeats_with_its_seed() {
    let dir = tmp("cmaes");
    let mut spec = slider_task(&dir);
    spec.phases[0].duration_s = 5.0;
    spec.phases[0].metrics_window_s = Some([3.0, 5.0]);
    let (a, m, w, b, x) = (0.05, 2.0, 2.0 * std::f64::consts::PI, 30.0, 0.01);
    let mw2 = m * w * w;
    let exact = mw2 + ((a * mw2 / x).powi(2) - (b * w).powi(2)).sqrt();
    let key = "phases[track].position[0].stiffness[0]";
    let problem = Problem::new(
        spec,
        vec![
            Vary::parse(&format!("{key}=100..3000:log")).unwrap(),
            Vary::parse("phases[track].position[0].damping[0]=5..30").unwrap(),
        ],
        vec![Objective::parse(key).unwrap()],
        vec![Constraint::parse("track.window_tracking_max_m<=0.01").unwrap()],
    )
    .unwrap();
    for seed in 1..=3 {
        let run = eda_tune::evolve::cmaes(&problem, 300, seed, &|| {}).unwrap();
        let tuned = Tuned::from_evaluations(run.evaluations.clone(), &problem.objectives);
        let best = &tuned.evaluations[tuned.best.expect("a feasible candidate")];
        eprintln!(
            "CMA-ES seed {seed}: k = {:.1} N/m at b = {:.2} (closed form {exact:.1} at {b}), {} evaluations, {} generations, {}",
            best.values[0],
            best.values[1],
            run.evaluations.len(),
            run.generations,
            run.stopped
        );
        assert!(
            (best.values[0] / exact - 1.0).abs() < 0.02,
            "{} vs {exact}",
            best.values[0]
        );
        assert!(best.values[1] > 0.98 * b, "{}", best.values[1]);
        assert!(run.evaluations.len() <= 300 + 6);
        if seed == 1 {
            let again = eda_tune::evolve::cmaes(&problem, 300, seed, &|| {}).unwrap();
            assert_eq!(
                again.evaluations, run.evaluations,
                "deterministic with a seed"
            );
        }
    }
    // one objective only; a budget below two generations is refused
    let mut two = problem.clone();
    two.objectives
        .push(Objective::parse("track.torque_max_nm").unwrap());
    assert!(eda_tune::evolve::cmaes(&two, 150, 3, &|| {}).is_err());
    assert!(eda_tune::evolve::cmaes(&problem, 11, 3, &|| {}).is_err());
    std::fs::remove_dir_all(&dir).ok();
}

/// A metric no candidate could report is refused before the sweep, with the nearest name: a
/// misspelt metric or phase, a windowed metric of a phase without a window.
#[test]
fn metrics_no_candidate_reports_are_refused_before_the_sweep() {
    let dir = tmp("unknown-metrics");
    let spec = slider_task(&dir);
    let vary = || vec![Vary::parse("phases[0].position[0].stiffness[0]=10..100").unwrap()];
    let problem = |objective: &str, constraint: Option<&str>| {
        Problem::new(
            spec.clone(),
            vary(),
            vec![Objective::parse(objective).unwrap()],
            constraint
                .map(|c| vec![Constraint::parse(c).unwrap()])
                .unwrap_or_default(),
        )
        .map(|_| ())
    };
    let e = problem("track.tracking_rms", None).unwrap_err();
    assert!(e.contains("did you mean 'tracking_rms_m'"), "{e}");
    let e = problem("trak.tracking_rms_m", None).unwrap_err();
    assert!(e.contains("did you mean 'track'"), "{e}");
    let e = problem("track.tracking_rms_m", Some("track.contact_force_mean<=10")).unwrap_err();
    assert!(e.contains("contact_force_mean_n"), "{e}");
    // the ones a run reports, a windowed one where the phase has a window, a varied key
    problem(
        "track.tracking_rms_m",
        Some("track.window_tracking_max_m<=1"),
    )
    .unwrap();
    problem(
        "phases[0].position[0].stiffness[0]",
        Some("stability_margin>=2"),
    )
    .unwrap();
    let mut bare = spec.clone();
    bare.phases[0].metrics_window_s = None;
    let e = Problem::new(
        bare,
        vary(),
        vec![Objective::parse("track.window_tracking_max_m").unwrap()],
        vec![],
    )
    .map(|_| ())
    .unwrap_err();
    assert!(e.contains("no metrics_window_s"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}
