//! Short passes of seeded mutations through what `eda calibrate` and `eda tune` read: the
//! calibration logs (eda's own and another controller's CSV), calibration files, and tune's
//! key paths, ranges, objectives and constraints. Errors are fine, a panic fails the test. The
//! long runs are libFuzzer's (`fuzz/run.sh`, 100 000 inputs per target).
#![allow(missing_docs)]

#[path = "../../../fuzz/bodies.rs"]
mod bodies;

use eda_testing::mutate;
use eda_testing::Rng;

/// Feed `count` mutations of each seed through `body`; (inputs, accepted by the parser).
fn pass(
    seeds: &[String],
    count: usize,
    mut m: impl FnMut(&str, &mut Rng) -> String,
    body: impl Fn(&str) -> bool,
) -> (usize, usize) {
    let mut rng = Rng(0x5eed_f00d);
    let (mut total, mut accepted) = (0, 0);
    for seed in seeds {
        assert!(body(seed), "the seed itself is accepted:\n{seed}");
        for _ in 0..count {
            let input = m(seed, &mut rng);
            total += 1;
            match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| body(&input))) {
                Ok(a) => accepted += usize::from(a),
                Err(_) => panic!("panic on:\n{input}"),
            }
        }
    }
    (total, accepted)
}

#[test]
fn mutated_calibration_logs_are_refused_or_replayed_never_a_panic() {
    let spec = bodies::task();
    let task = eda_sim::prepare(spec.clone()).unwrap();
    let run = eda_sim::run_task(&task, &eda_task::TaskOptions::default()).unwrap();
    let mut own = Vec::new();
    run.log.write_csv(&mut own).unwrap();
    let own = String::from_utf8(own).unwrap();
    // another controller's CSV: t, q1..q7 at every tenth tick
    let q = run.log.find(eda::log::Quantity::JointPosition(0)).unwrap();
    let mut other = String::from("t,q1,q2,q3,q4,q5,q6,q7\n");
    for r in (0..run.log.rows()).step_by(10) {
        let row = run.log.row(r);
        let qs: Vec<String> = row[q..q + 7].iter().map(|x| x.to_string()).collect();
        other.push_str(&format!("{},{}\n", r as f64 * 0.001, qs.join(",")));
    }
    // what libFuzzer found: an eda log whose joint columns are not the arm's (q8 for q7) is
    // refused, not replayed with six joints
    let renamed = own.replacen("q7_rad", "q8_rad", 1);
    let log = eda::log::Log::from_csv_str(&renamed, "renamed.csv").unwrap();
    let e = eda_calibrate::Measurement::from_log(spec.clone(), &log).unwrap_err();
    assert!(
        e.contains("joints' columns") || e.contains("not in order"),
        "{e}"
    );
    // and the libFuzzer target's seeds (`fuzz/seeds/`), which must stay valid logs of the task
    let seeds = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fuzz/seeds/calibration_log"
    );
    let read = |f: &str| std::fs::read_to_string(format!("{seeds}/{f}")).unwrap();
    let all = [own, other, read("own.csv"), read("other.csv")];
    let (total, accepted) = pass(&all, 200, mutate::lines, |t| {
        bodies::calibration_log(&spec, t)
    });
    eprintln!("{total} mutated calibration logs: {accepted} parsed and replayed");
    assert!(total == 800 && accepted > 0);
}

#[test]
fn mutated_calibration_files_are_refused_or_applied_never_a_panic() {
    let seeds = [
        "[fit]\nended = \"converged\"\niterations = 12\naccept = false\n[environment.sim]\narmature_scale = [0.5, 0.75, 1.0, 1.25, 1.5, 1.75, 2.0]\njoint_viscous_friction = [0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1]\ntorque_lag_s = 0.003\ntorque_delay_s = 0.001\npayload = { mass_kg = 1.5, com_m = [0.0, 0.01, 0.05] }\n".to_owned(),
        "[environment.sim]\njoint_stribeck_friction = [0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3]\nstribeck_velocity_rad_s = 0.02\njoint_coulomb_friction = [1, 1, 1, 1, 1, 1, 1]\njoint_armature = [0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1]\n".to_owned(),
    ];
    let (total, accepted) = pass(&seeds, 2000, mutate::lines, bodies::calibration_file);
    eprintln!("{total} mutated calibration files: {accepted} accepted");
    assert!(total == 4000 && accepted > 0);
}

#[test]
fn mutated_tune_arguments_are_refused_or_applied_never_a_panic() {
    let value = toml::Value::try_from(bodies::task()).unwrap();
    let seeds: Vec<String> = [
        "phases[0].joint_damping=0.5..3",
        "phases[rest].position[0].stiffness=100..2000:log",
        "phases[0].position[0].stiffness[2]=100..1000",
        "phases[0].position[0].trajectory[1].radius_m=0.005..0.02",
        "phases[0].position[0].damping_ratio=0.3..1.5",
        "robot.initial_q_rad[3]=-1.6..-1.4",
    ]
    .map(str::to_owned)
    .into();
    let alphabet: Vec<char> = "[]=.:_-+0123456789eaxlogminrest<>,".chars().collect();
    let (total, accepted) = pass(
        &seeds,
        1000,
        |s, rng| mutate::chars(s, &alphabet, rng),
        |a| bodies::tune_argument(&value, a),
    );
    let objectives = ["min:rest.tracking_rms_m", "rest.tracking_final_m<=0.01"];
    for o in objectives {
        assert!(eda_tune::Objective::parse(o).is_ok() || eda_tune::Constraint::parse(o).is_ok());
    }
    eprintln!("{total} mutated tune arguments: {accepted} parsed as varied keys");
    assert!(total == 6000 && accepted > 0);
}
