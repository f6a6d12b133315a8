//! Every command that can take more than a second stops on SIGINT or SIGTERM, keeps what it
//! finished and exits 130 or 143 (the reliability issue's class 3). How soon it stops is
//! reported, and held with slack for a loaded machine: the figure the README quotes is the
//! one measured here on an idle one.

use super::{eda, out_dir};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// A hold task of `seconds` (one phase).
fn hold(seconds: f64) -> String {
    format!(
        r#"
name = "hold"
[robot]
initial_q_rad = [0.0, 0.5, 0.0, -1.5, 0.0, 1.0, 0.0]
[[phases]]
name = "rest"
duration_s = {seconds}
joint_damping = 1.0
[[phases.position]]
frame = "flange"
stiffness = 800.0
damping = 80.0
trajectory = [{{ type = "constant", position_m = [0.5, 0.0, 0.6] }}, {{ type = "oscillation", plane = "xy", radius_m = 0.02, omega_rad_s = 3.0, ramp_s = 0.5 }}]
"#
    )
}

/// Run `eda ARGS`, send `signal` after `after_s`: (exit code, seconds from the signal to the
/// exit, stderr).
fn signalled(args: &[&str], signal: &str, after_s: f64) -> (Option<i32>, f64, String) {
    signalled_after(args, signal, None, after_s)
}

/// Run `eda ARGS`, send `signal` `after_s` after it printed a line starting with `marker`
/// (after its start without one): (exit code, seconds from the signal to the exit, stderr).
fn signalled_after(
    args: &[&str],
    signal: &str,
    marker: Option<&str>,
    after_s: f64,
) -> (Option<i32>, f64, String) {
    use std::io::BufRead;
    let mut child = Command::new(env!("CARGO_BIN_EXE_eda"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut lines = std::io::BufReader::new(child.stdout.take().unwrap()).lines();
    if let Some(marker) = marker {
        assert!(
            lines.any(|l| l.is_ok_and(|l| l.starts_with(marker))),
            "no line starting with {marker:?}"
        );
    }
    // the rest of its output is read (not dropped: a closed pipe would end it by SIGPIPE)
    let drain = std::thread::spawn(move || lines.count());
    std::thread::sleep(Duration::from_secs_f64(after_s));
    let sent = Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap();
    let at = Instant::now();
    assert!(sent.success());
    let done = child.wait_with_output().unwrap();
    let took = at.elapsed().as_secs_f64();
    drain.join().unwrap();
    (
        done.status.code(),
        took,
        String::from_utf8_lossy(&done.stderr).into_owned(),
    )
}

/// Within this of the signal a command has exited: half a second, with slack for a loaded
/// two-core machine (what the README quotes is measured on an idle one: see the notice).
const SLACK_S: f64 = 5.0;

fn code_of(signal: &str) -> i32 {
    if signal == "-INT" {
        130
    } else {
        143
    }
}

#[test]
fn tune_keeps_its_evaluations_and_front_when_stopped() {
    let dir = out_dir("signal-tune");
    std::fs::create_dir_all(&dir).unwrap();
    let task = dir.join("hold.toml");
    std::fs::write(&task, hold(2.0)).unwrap();
    for signal in ["-INT", "-TERM"] {
        let out = dir.join(format!("tune{signal}"));
        let args = [
            "tune",
            task.to_str().unwrap(),
            "--vary",
            "phases[0].joint_damping=0.5..3",
            "--objective",
            "min:rest.tracking_rms_m",
            "--budget",
            "4000",
            "--out",
            out.to_str().unwrap(),
        ];
        // 4 000 candidates take some 30 s here: the signal comes in the middle of the sweep
        let (code, took, err) = signalled(&args, signal, 2.5);
        eprintln!("NOTICE: tune stopped {took:.3} s after {signal}");
        assert_eq!(code, Some(code_of(signal)), "{signal}: {err}");
        assert!(took < SLACK_S, "{signal}: {took} s");
        assert!(
            err.contains("evaluations, written with their front"),
            "{err}"
        );
        let rows = std::fs::read_to_string(out.join("evaluations.csv")).unwrap();
        let n = rows.lines().count() - 1;
        assert!((1..4000).contains(&n), "{signal}: {n} evaluations");
        assert!(
            !rows.contains("interrupted"),
            "no stopped candidate is kept"
        );
        assert!(out.join("front.csv").is_file() && out.join("tune.html").is_file());
    }
}

#[test]
fn calibrate_keeps_its_best_values_marked_as_not_converged() {
    let dir = out_dir("signal-calibrate");
    std::fs::create_dir_all(&dir).unwrap();
    let task = dir.join("hold.toml");
    std::fs::write(&task, hold(120.0)).unwrap();
    // the log of an arm unlike the task's (rotors ×1.5, more friction): a fit that must work
    // for seconds (a 120 s log: 2.8 s here)
    let other = dir.join("other.toml");
    let unlike = "[environment.sim]\narmature_scale = [1.5, 1.5, 1.5, 1.5, 1.5, 1.5, 1.5]\nviscous_friction = 2.0\n[[phases]]";
    std::fs::write(&other, hold(120.0).replacen("[[phases]]", unlike, 1)).unwrap();
    let runs = dir.join("runs");
    let (code, _, err) = eda(&[
        "run",
        other.to_str().unwrap(),
        "--out",
        runs.to_str().unwrap(),
        "--report",
        "none",
    ]);
    assert_eq!(code, 0, "{err}");
    let log = runs.join("hold/log.csv");
    let cal = dir.join("cal.toml");
    let args = [
        "calibrate",
        "--task",
        task.to_str().unwrap(),
        "--log",
        log.to_str().unwrap(),
        "--params",
        "armature,viscous",
        "--iterations",
        "200",
        "-o",
        cal.to_str().unwrap(),
    ];
    // the signal 0.3 s into the fit (calibrate says when it starts fitting)
    let (code, took, err) = signalled_after(&args, "-TERM", Some("fitting"), 0.3);
    eprintln!("NOTICE: calibrate stopped {took:.3} s after SIGTERM");
    assert_eq!(code, Some(143), "{err}");
    assert!(took < SLACK_S, "{took} s");
    let text = std::fs::read_to_string(&cal).unwrap();
    assert!(text.contains("ended = \"interrupted\""), "{text}");
    // the file is refused where it would be used, and accepted when the user says so
    let check = || {
        let (task, cal) = (task.to_str().unwrap(), cal.to_str().unwrap());
        eda(&["check", "--static", task, "--calibration", cal])
    };
    let (code, _, err) = check();
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("cal.toml: fit.ended") && err.contains("did not converge"),
        "{err}"
    );
    std::fs::write(&cal, text.replace("accept = false", "accept = true")).unwrap();
    let (code, _, err) = check();
    assert_eq!(code, 0, "{err}");
}

#[test]
fn sim_robot_check_and_sensitivity_stop_at_once() {
    let dir = out_dir("signal-others");
    std::fs::create_dir_all(&dir).unwrap();
    let task = dir.join("long.toml");
    std::fs::write(&task, hold(500.0)).unwrap();
    let task = task.to_str().unwrap();
    // the simulated FRI robot waiting for a client: its session log is written
    let out = dir.join("robot");
    let args = [
        "sim-robot",
        task,
        "--bind",
        "127.0.0.1:0",
        "--client",
        "127.0.0.1:9",
        "--out",
        out.to_str().unwrap(),
    ];
    let (code, took, err) = signalled(&args, "-INT", 1.0);
    eprintln!("NOTICE: sim-robot stopped {took:.3} s after SIGINT");
    assert_eq!(code, Some(130), "{err}");
    assert!(took < SLACK_S, "{took} s");
    assert!(out.join("session.csv").is_file(), "{err}");
    // check simulating a 500 s task, sensitivity running its study: nothing to keep
    for (args, signal) in [
        (vec!["check", task], "-INT"),
        (vec!["check", task], "-TERM"),
        (
            vec![
                "sensitivity",
                task,
                "--params",
                "viscous",
                "--set",
                "viscous=0.5",
            ],
            "-INT",
        ),
    ] {
        // 0.3 s in: the check of a 500 s task takes about 1 s here, and a command with
        // nothing to keep ends at once at any stage
        let (code, took, err) = signalled(&args, signal, 0.3);
        eprintln!("NOTICE: {} stopped {took:.3} s after {signal}", args[0]);
        assert_eq!(code, Some(code_of(signal)), "{args:?} {signal}: {err}");
        assert!(took < SLACK_S, "{args:?}: {took} s");
    }
}
