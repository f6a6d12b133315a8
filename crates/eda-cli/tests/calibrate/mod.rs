//! `eda calibrate` end to end: fits, the report, logs of other controllers, refusals.

use super::{dom_in_a_browser, eda, out_dir};

/// Run a task file through `eda run` (no report) into `dir`.
fn run(task: &std::path::Path, dir: &std::path::Path) {
    let (code, _, err) = eda(&[
        "run",
        task.to_str().unwrap(),
        "--report",
        "none",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
}

/// The fitted value of `name` in `eda calibrate`'s output.
fn fitted(stdout: &str, name: &str) -> f64 {
    stdout
        .lines()
        .find(|l| l.contains(name))
        .and_then(|l| l.split_whitespace().nth(1))
        .and_then(|v| v.parse::<f64>().ok())
        .unwrap_or_else(|| panic!("no {name} in {stdout}"))
}

/// `eda calibrate` fits the simulated arm to a log of a "real" one (here: the simulator with
/// lighter rotors and a 2 kg payload), and `eda run --calibration` then reproduces that log.
#[test]
fn calibrate_fits_a_log_and_run_applies_the_fit() {
    let out = out_dir("calibrate");
    let nominal = r#"
name = "excite"
control_period_s = 0.003
[robot]
initial_q_rad = [0.0, 0.6, 0.0, -1.4, 0.0, 0.9, 0.0]
[[phases]]
name = "move"
duration_s = 3.0
[[phases.joint_impedance]]
stiffness = 80.0
damping = 6.0
moves = [
  { start_s = 0.2, duration_s = 1.2, amplitude_rad = [0.3, 0.2, -0.3, 0.3, 0.2, -0.2, 0.3] },
  { start_s = 1.6, duration_s = 1.2, amplitude_rad = [-0.3, -0.2, 0.3, -0.3, -0.2, 0.2, -0.3] },
]
"#;
    let truth = nominal.replace(
        "[[phases]]",
        "[environment.sim]\narmature_scale = [0.8, 0.8, 0.8, 0.8, 0.8, 0.8, 0.8]\npayload = { mass_kg = 2.0 }\n[[phases]]",
    );
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("nominal.toml"), nominal).unwrap();
    std::fs::write(out.join("truth.toml"), truth).unwrap();
    let s = |p: &std::path::Path| p.to_str().unwrap().to_owned();
    let real = out.join("real");
    run(&out.join("truth.toml"), &real);
    let cal = out.join("cal.toml");
    let log = real.join("excite/log.csv");
    let (code, stdout, err) = eda(&[
        "calibrate",
        "--task",
        &s(&out.join("nominal.toml")),
        "--log",
        &s(&log),
        "--params",
        "armature,payload",
        "-o",
        &s(&cal),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("payload.mass_kg"), "{stdout}");
    // a log of every 10th tick (--log-every 10) fits the same arm: the fit compares at the
    // logged times
    let sparse = out.join("real-sparse");
    let (code, _, err) = eda(&[
        "run",
        &s(&out.join("truth.toml")),
        "--report",
        "none",
        "--log-every",
        "10",
        "--out",
        &s(&sparse),
    ]);
    assert_eq!(code, 0, "{err}");
    let (code, sparse_out, err) = eda(&[
        "calibrate",
        "--task",
        &s(&out.join("nominal.toml")),
        "--log",
        &s(&sparse.join("excite/log.csv")),
        "--params",
        "armature,payload",
        "-o",
        &s(&out.join("cal-sparse.toml")),
    ]);
    assert_eq!(code, 0, "{err}");
    let (dense, thin) = (
        fitted(&stdout, "payload.mass_kg"),
        fitted(&sparse_out, "payload.mass_kg"),
    );
    assert!(
        (thin - 2.0).abs() < 0.02 && (thin - dense).abs() < 0.02,
        "payload {thin} kg from every 10th tick, {dense} kg from every tick"
    );
    let text = std::fs::read_to_string(&cal).unwrap();
    assert!(
        text.contains("[environment.sim]") && text.contains("payload"),
        "{text}"
    );
    let fitted = out.join("fitted");
    let (code, said, err) = eda(&[
        "run",
        &s(&out.join("nominal.toml")),
        "--calibration",
        &s(&cal),
        "--report",
        "none",
        "--out",
        &s(&fitted),
    ]);
    assert_eq!(code, 0, "{err}");
    // the run names the calibration beside the margin it checked on that arm
    assert!(said.contains("(the simulated arm calibrated by "), "{said}");
    let read = |p: &std::path::Path| {
        eda::log::Log::from_csv_str(&std::fs::read_to_string(p).unwrap(), "log").unwrap()
    };
    let (a, b) = (read(&log), read(&fitted.join("excite/log.csv")));
    let q = |l: &eda::log::Log| l.values(eda::log::Quantity::JointPosition(1));
    let gap = q(&a)
        .iter()
        .zip(q(&b))
        .map(|(x, y)| (x - y).abs())
        .fold(0.0f64, f64::max);
    assert!(
        gap < 1e-6,
        "the calibrated run differs from the log by {gap} rad"
    );
    let record = std::fs::read_to_string(fitted.join("excite/record.json")).unwrap();
    assert!(
        record.contains("cal.toml"),
        "the record names the calibration"
    );
    calibrate_from_another_controllers_log(&out, &a, &log, &cal);
    // two logs of the arm cross-validated: each held out once, neither made worse
    let nominal_task = s(&out.join("nominal.toml"));
    let (code, folds, err) = eda(&[
        "calibrate",
        "--task",
        &nominal_task,
        "--log",
        &s(&log),
        "--task",
        &nominal_task,
        "--log",
        &s(&sparse.join("excite/log.csv")),
        "--params",
        "armature_all,payload",
        "--folds",
        "2",
        "-o",
        &s(&out.join("cal-folds.toml")),
    ]);
    assert_eq!(code, 0, "{err}");
    for fold in ["fold 1: held out", "fold 2: held out"] {
        assert!(folds.contains(fold), "{folds}");
    }
    assert!(
        !folds.contains("WORSE") && folds.contains("supported 2 of 2"),
        "{folds}"
    );
    // what cross-validation and the weights refuse
    for (args, expected) in [
        (vec!["--folds", "2"], "2 folds of 1 logs"),
        (vec!["--params", "auto,armature"], "give it alone"),
        (vec!["--weights", "joint=0"], "--weights: joint = 0"),
        (vec!["--weights", "tool=1"], "not one of position"),
        (
            vec!["--params", "armature,armature_all"],
            "the same joints twice",
        ),
    ] {
        let mut all = vec!["calibrate", "--task", &nominal_task, "--log"];
        let log = s(&log);
        let cal = s(&cal);
        all.extend([log.as_str(), "-o", cal.as_str()]);
        all.extend(args.iter().copied());
        let (code, _, err) = eda(&all);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(expected), "{args:?}: {err}");
    }
    // mismatched arguments and unknown groups are refused
    let (code, _, _) = eda(&[
        "calibrate",
        "--task",
        &s(&out.join("nominal.toml")),
        "-o",
        &s(&cal),
        "--log",
        &s(&log),
        "--log",
        &s(&log),
    ]);
    assert_eq!(code, 2);
    let (code, _, err) = eda(&[
        "calibrate",
        "--task",
        &s(&out.join("nominal.toml")),
        "--log",
        &s(&log),
        "--params",
        "mass",
        "-o",
        &s(&cal),
    ]);
    assert_eq!(code, 2, "{err}");
}

/// A calibration file written with `--force` (its `[fit]` table names what it made worse) or
/// accepted unconverged: `eda check` and `eda run` warn on the console, naming the file, and
/// the run's record keeps it.
#[test]
fn a_forced_or_unconverged_calibration_is_named_by_every_run() {
    let out = out_dir("calibrate-forced");
    std::fs::create_dir_all(&out).unwrap();
    let task = out.join("hold.toml");
    std::fs::write(
        &task,
        "name = \"hold\"\ncontrol_period_s = 0.002\n[robot]\ninitial_q_rad = [0.0, 0.6, 0.0, -1.4, 0.0, 0.9, 0.0]\n[[phases]]\nname = \"hold\"\nduration_s = 0.2\n[[phases.joint_impedance]]\nstiffness = 80.0\ndamping = 6.0\n",
    )
    .unwrap();
    let s = |p: &std::path::Path| p.to_str().unwrap().to_owned();
    let cases = [
        (
            "forced",
            "ended = \"converged\"\niterations = 4\nforced = \"circle/log.csv (held out)\"",
            "written with --force although worse than the model's values on circle/log.csv (held out)",
        ),
        (
            "accepted",
            "ended = \"iteration_limit\"\niterations = 30\naccept = true",
            "its fit did not converge (it ended: iteration limit, after 30 iterations) and the file is accepted anyway",
        ),
    ];
    for (name, fit, says) in cases {
        let cal = out.join(format!("{name}.toml"));
        std::fs::write(
            &cal,
            format!("[fit]\n{fit}\n[environment.sim]\narmature_scale = [0.9, 0.9, 0.9, 0.9, 0.9, 0.9, 0.9]\n"),
        )
        .unwrap();
        let (code, stdout, err) = eda(&["check", &s(&task), "--calibration", &s(&cal)]);
        assert_eq!(code, 0, "{err}");
        let warning = format!("warning: hold: {}: {says}", s(&cal));
        assert!(stdout.contains(&warning), "{stdout}");
        let dir = out.join(format!("run-{name}"));
        let (code, stdout, err) = eda(&[
            "run",
            &s(&task),
            "--calibration",
            &s(&cal),
            "--out",
            &s(&dir),
        ]);
        assert_eq!(code, 0, "{err}");
        assert!(
            stdout.contains(&warning) || err.contains(&warning),
            "{stdout}\n{err}"
        );
        let record = std::fs::read_to_string(dir.join("hold/record.json")).unwrap();
        assert!(
            record.contains("\"calibration_caveat\"") && record.contains(says),
            "{record}"
        );
        let report = std::fs::read_to_string(dir.join("hold/report.html")).unwrap();
        assert!(
            report.contains("The simulated arm is calibrated by") && report.contains(says),
            "the report does not name the calibration's caveat"
        );
    }
    // a converged file written without --force says nothing
    let clean = out.join("clean.toml");
    std::fs::write(
        &clean,
        "[fit]\nended = \"converged\"\niterations = 4\n[environment.sim]\narmature_scale = [0.9, 0.9, 0.9, 0.9, 0.9, 0.9, 0.9]\n",
    )
    .unwrap();
    let (code, stdout, err) = eda(&["check", &s(&task), "--calibration", &s(&clean)]);
    assert_eq!(code, 0, "{err}");
    assert!(!stdout.contains("warning"), "{stdout}");
}

/// `eda calibrate` on another controller's log (`t,q1,…,q7` every 15 ms, from `a`, eda's log
/// `log` of the "real" arm): the payload comes back, a held-out run is reported, and bad
/// external logs are refused with their file and line.
fn calibrate_from_another_controllers_log(
    out: &std::path::Path,
    a: &eda::log::Log,
    log: &std::path::Path,
    cal: &std::path::Path,
) {
    let s = |p: &std::path::Path| p.to_str().unwrap().to_owned();
    // another controller's log (t, q1…q7 every 15 ms) fits too, with a held-out run checked
    let mut external = String::from("t,q1,q2,q3,q4,q5,q6,q7\n");
    let t = a.values(eda::log::Quantity::Time);
    let qs: Vec<Vec<f64>> = (0..7)
        .map(|i| a.values(eda::log::Quantity::JointPosition(i)))
        .collect();
    for k in (0..t.len()).step_by(5) {
        let row: Vec<String> = std::iter::once(t[k])
            .chain(qs.iter().map(|q| q[k]))
            .map(|x| x.to_string())
            .collect();
        external.push_str(&(row.join(",") + "\n"));
    }
    std::fs::write(out.join("external.csv"), external).unwrap();
    let (code, stdout, err) = eda(&[
        "calibrate",
        "--task",
        &s(&out.join("nominal.toml")),
        "--log",
        &s(&out.join("external.csv")),
        "--params",
        "armature,payload",
        "--validate",
        &format!("{}={}", s(&out.join("nominal.toml")), s(log)),
        "-o",
        &s(&out.join("cal2.toml")),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        stdout.contains("(held out)") && stdout.contains("tool position error"),
        "{stdout}"
    );
    let mass = fitted(&stdout, "payload.mass_kg");
    assert!((mass - 2.0).abs() < 0.02, "{stdout}");
    let row = |t: &str| format!("{t},0,0.6,0,-1.4,0,1.1,0\n");
    let bad = format!("t,q1,q2,q3,q4,q5,q6,q7\n{}{}", row("0"), row("0"));
    std::fs::write(out.join("bad.csv"), bad).unwrap();
    let (code, _, err) = eda(&[
        "calibrate",
        "--task",
        &s(&out.join("nominal.toml")),
        "--log",
        &s(&out.join("bad.csv")),
        "-o",
        &s(cal),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("bad.csv:3") && err.contains("time does not increase"),
        "{err}"
    );
}

/// A circle in free space under a Cartesian impedance, 3 ms loop, about where the flange
/// stands at home (no approach: an approach's length depends on where the arm settled, so a
/// log with one would not share the task's clock).
const CIRCLE: &str = r#"
name = "circle"
control_period_s = 0.003
[robot]
home_q_rad = [0.0, 0.6, 0.0, -1.4, 0.0, 1.14, 0.0]
settle_s = 0.5
[environment.sim]
viscous_friction = 0.5
[[phases]]
name = "circle"
duration_s = 5.0
joint_damping = 1.0
null_space = { frame = "flange", stiffness = 20.0, damping = 10.0 }
[[phases.position]]
frame = "flange"
stiffness = 600.0
damping = 60.0
trajectory = [
  { type = "constant", position_m = [0.601, 0.0, 0.414] },
  { type = "oscillation", radius_m = 0.08, omega_rad_s = 1.0, plane = "xy", ramp_s = 0.5 },
]
[[phases.orientation]]
frame = "flange"
stiffness = 50.0
damping = 5.0
matrix = [[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]]
"#;

/// Another controller's log of a Cartesian task (t, q, commanded torques and the virtual
/// position every 15 ms of a 3 ms loop) from an arm with lighter rotors, more friction and a
/// 4.5 ms torque delay: the fit brings the tool prediction from a share of the arm's own
/// tracking error down to nothing, says so per log and in the HTML report (a path and an
/// error figure per log); a log whose virtual position is not the task's is refused.
#[test]
fn calibrate_reports_the_tool_error_against_the_tracking_error() {
    let out = out_dir("calibrate-report");
    std::fs::create_dir_all(&out).unwrap();
    let s = |p: &std::path::Path| p.to_str().unwrap().to_owned();
    std::fs::write(out.join("circle.toml"), CIRCLE).unwrap();
    let truth = CIRCLE.replace(
        "viscous_friction = 0.5",
        "viscous_friction = 1.5\narmature_scale = [0.7, 0.7, 0.7, 0.7, 0.7, 0.7, 0.7]\ntorque_delay_s = 0.0045",
    );
    std::fs::write(out.join("truth.toml"), truth).unwrap();
    let real = out.join("real");
    run(&out.join("truth.toml"), &real);
    let log = eda::log::Log::from_csv_str(
        &std::fs::read_to_string(real.join("circle/log.csv")).unwrap(),
        "log",
    )
    .unwrap();
    use eda::log::{Axis, Quantity, Spatial};
    let col = |q| log.values(q);
    let mut columns = vec![col(Quantity::Time)];
    columns.extend((0..7).map(|i| col(Quantity::JointPosition(i))));
    columns.extend((0..7).map(|i| col(Quantity::JointTorque(i))));
    columns.extend(Axis::ALL.iter().map(|&axis| {
        col(Quantity::Spatial {
            signal: Spatial::VirtualPosition,
            element: 0,
            axis,
        })
    }));
    let write = |name: &str, shift_x0: f64| {
        let mut text = String::from("t,q1,q2,q3,q4,q5,q6,q7");
        text += ",tau1,tau2,tau3,tau4,tau5,tau6,tau7,x0_x,x0_y,x0_z\n";
        for k in (0..columns[0].len()).step_by(5) {
            let row: Vec<String> = columns
                .iter()
                .enumerate()
                .map(|(c, v)| (v[k] + if c == 15 { shift_x0 } else { 0.0 }).to_string())
                .collect();
            text += &(row.join(",") + "\n");
        }
        std::fs::write(out.join(name), text).unwrap();
        out.join(name)
    };
    let external = write("external.csv", 0.0);
    let cal = out.join("cal.toml");
    let (code, stdout, err) = eda(&[
        "calibrate",
        "--task",
        &s(&out.join("circle.toml")),
        "--log",
        &s(&external),
        "--params",
        "armature,viscous,delay",
        "-o",
        &s(&cal),
    ]);
    eprintln!("{stdout}");
    assert_eq!(code, 0, "{err}");
    let line = stdout
        .lines()
        .find(|l| l.contains("tracking error RMS"))
        .expect("the ratio to the tracking error");
    // "…: 30.1 % → 0.0 %": the share before and after
    let shares: Vec<f64> = line
        .split(['%', ':', '→'])
        .filter_map(|w| w.trim().parse::<f64>().ok())
        .collect();
    assert!(shares.len() >= 2, "{line}");
    let (before, after) = (shares[shares.len() - 2], shares[shares.len() - 1]);
    assert!(before > 10.0 && after < 1.0, "{line}");
    assert!(line.contains("commanded torque vs the log"), "{line}");
    let delay = fitted(&stdout, "torque_delay_s");
    assert!((delay / 0.0045 - 1.0).abs() < 0.1, "{stdout}");
    let page = std::fs::read_to_string(out.join("cal.html")).unwrap();
    assert!(
        page.matches("<svg").count() >= 2,
        "a path and an error figure"
    );
    // what was compared, and what the logs supported, as the output says
    assert!(
        page.contains("Compared: tool position per 1 mm") && page.contains("The logs supported "),
        "the fit's terms"
    );
    if let Some(dom) = dom_in_a_browser(&out, &out.join("cal.html")) {
        assert!(
            dom.matches("<svg").count() >= 2,
            "{}",
            &dom[..dom.len().min(300)]
        );
        assert!(
            dom.contains("tracking error") && dom.contains("error, fitted"),
            "the legends"
        );
    }
    // a log whose virtual trajectory is 5 mm off the task's is not a run of it
    let shifted = write("shifted.csv", 0.005);
    let (code, _, err) = eda(&[
        "calibrate",
        "--task",
        &s(&out.join("circle.toml")),
        "--log",
        &s(&shifted),
        "-o",
        &s(&cal),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("shifted.csv") && err.contains("virtual position"),
        "{err}"
    );
}

/// A log that starts after an approach (the task's circle 14 cm above where the arm stands):
/// the approach is not in the task's log (approach.csv has it) and its length depends on where each arm got to in its settle
/// (here the "real" arm's lighter rotors and more friction: its approach is shorter), so the
/// fit counts time from phase 0's first tick; the rotors and the friction come back, and the
/// log's virtual positions match the task's on that clock.
#[test]
fn calibrate_counts_time_from_the_first_phase_after_an_approach() {
    let out = out_dir("calibrate-approach");
    std::fs::create_dir_all(&out).unwrap();
    let s = |p: &std::path::Path| p.to_str().unwrap().to_owned();
    let away = CIRCLE.replace("[0.601, 0.0, 0.414]", "[0.62, 0.0, 0.55]");
    std::fs::write(out.join("circle.toml"), &away).unwrap();
    let truth = away.replace(
        "viscous_friction = 0.5",
        "viscous_friction = 1.5\narmature_scale = [0.7, 0.7, 0.7, 0.7, 0.7, 0.7, 0.7]",
    );
    std::fs::write(out.join("truth.toml"), truth).unwrap();
    let real = out.join("real");
    let (code, stdout, err) = eda(&[
        "run",
        &s(&out.join("truth.toml")),
        "--report",
        "none",
        "--out",
        &s(&real),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("approach"), "{stdout}");
    let (code, stdout, err) = eda(&[
        "calibrate",
        "--task",
        &s(&out.join("circle.toml")),
        "--log",
        &s(&real.join("circle/log.csv")),
        "--params",
        "armature,viscous",
        "-o",
        &s(&out.join("cal.toml")),
    ]);
    eprintln!("{stdout}");
    assert_eq!(code, 0, "{err}");
    let value = |name: &str| fitted(&stdout, name);
    for i in 0..4 {
        let (a, b) = (
            value(&format!("armature_scale[{i}]")),
            value(&format!("joint_viscous_friction[{i}]")),
        );
        assert!((a - 0.7).abs() < 0.01 && (b - 1.5).abs() < 0.02, "{stdout}");
    }
}

/// `eda sensitivity` on a free-space circle: the rotors move the predicted tracking error, a
/// 2 ms lag does not; a group at 0 in the task is skipped unless given a value; bad arguments
/// are refused.
#[test]
fn sensitivity_says_which_parameters_matter_for_a_task() {
    let out = out_dir("sensitivity");
    std::fs::create_dir_all(&out).unwrap();
    let task = out.join("circle.toml");
    std::fs::write(&task, CIRCLE).unwrap();
    let t = task.to_str().unwrap();
    let (code, stdout, err) = eda(&[
        "sensitivity",
        t,
        "--params",
        "armature,coulomb,lag",
        "--set",
        "lag=0.002",
    ]);
    assert_eq!(code, 0, "{err}");
    eprintln!("{stdout}");
    assert!(
        stdout.contains("coulomb: 0 in this task, not studied"),
        "{stdout}"
    );
    // the first two numbers of a group's line: the change at −25 % and +25 % (%)
    let change = |group: &str| -> Vec<f64> {
        stdout
            .lines()
            .find(|l| l.trim_start().starts_with(group))
            .unwrap_or_else(|| panic!("no {group} in {stdout}"))
            .split_whitespace()
            .filter_map(|w| w.parse::<f64>().ok())
            .collect()
    };
    let (rotors, lag) = (change("armature (1)"), change("lag (0.002)"));
    // measured: −15.4 % / +15.0 % for the rotors, ±0.1 % for the lag
    assert!(rotors[0] < -10.0 && rotors[1] > 10.0, "{stdout}");
    assert!(lag[0].abs() < 0.3 && lag[1].abs() < 0.3, "{stdout}");
    for bad in [
        vec!["sensitivity", t, "--set", "mass=1"],
        vec!["sensitivity", t, "--step", "0"],
        vec![
            "sensitivity",
            t,
            "--params",
            "armature",
            "--set",
            "armature=9.5",
        ],
        vec!["sensitivity", t, "--params", "rotors"],
    ] {
        let (code, _, err) = eda(&bad);
        assert_eq!(code, 2, "{bad:?}: {err}");
    }
}
