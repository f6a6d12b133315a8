//! Outputs are kept: never lost, overwritten or NaN; signals stop a run and keep its log.

use super::{eda, out_dir, tasks_dir, tmp};
use std::process::Command;

/// Inputs that once lost or overwrote something, or wrote NaN with exit 0, are refused with a
/// clear message: two runs of one name, a model or rollout over its own demonstration, DMP
/// parameters that overflow or exceed the basis bound, negative values after a flag (read as
/// values, then refused), a real-time priority out of range.
#[test]
fn outputs_are_never_lost_overwritten_or_nan() {
    let task = tasks_dir().join("task1_submovements.toml");
    let task = task.to_str().unwrap();
    let out = out_dir("outputs");
    let (code, _, err) = eda(&["run", task, task, "--out", out.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(
        err.contains("both name their run 'task1-submovements'"),
        "{err}"
    );
    let demo = tmp(
        "own.csv",
        &std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../data/lasa/Angle_1.csv"
        ))
        .unwrap(),
    );
    let demo = demo.to_str().unwrap();
    let before = std::fs::read(demo).unwrap();
    for flag in ["-o", "--rollout"] {
        let model = out.join("m.json");
        let args = match flag {
            "-o" => vec!["learn", demo, "-o", demo],
            _ => vec![
                "learn",
                demo,
                "-o",
                model.to_str().unwrap(),
                "--rollout",
                demo,
            ],
        };
        let (code, _, err) = eda(&args);
        assert_eq!(code, 2, "{flag}");
        assert!(err.contains("one of this command's inputs"), "{err}");
    }
    assert_eq!(
        std::fs::read(demo).unwrap(),
        before,
        "the demonstration is intact"
    );
    let model = out.join("bad.json");
    for (flag, value, expected) in [
        ("--alpha-z", "1e300", "more than 1e6"),
        ("--alpha-z", "-1000", "must be positive"),
        ("--basis", "100000", "must be 2 to 2000"),
        ("--smooth-window-s", "-1", "smooth_window_s"),
        (
            "--smooth-window-s",
            "1e300",
            "longer than the demonstration",
        ),
    ] {
        let (code, _, err) = eda(&["learn", demo, "-o", model.to_str().unwrap(), flag, value]);
        assert_eq!(code, 2, "{flag} {value}: {err}");
        assert!(err.contains(expected), "{flag} {value}: {err}");
        assert!(!model.exists(), "{flag} {value} wrote a model");
    }
    // finite numbers whose learning overflows: bad input, nothing written
    std::fs::create_dir_all(&out).unwrap();
    let huge = out.join("huge.csv");
    let rows: String = (0..100)
        .map(|k| format!("{},{},{k}\n", 0.001 * k as f64, 1e300 * k as f64))
        .collect();
    std::fs::write(&huge, format!("t,x,y\n{rows}")).unwrap();
    let (code, _, err) = eda(&[
        "learn",
        huge.to_str().unwrap(),
        "-o",
        model.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("huge.csv") && err.contains("too large"),
        "{err}"
    );
    assert!(!model.exists());
    let (code, _, err) = eda(&[
        "run",
        task,
        "--robot",
        "fri-sim",
        "--realtime-priority",
        "200",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("1..=99"), "{err}");
}

/// A long run (a 300 s phase) and a signal after `after_s`: (exit code, the log's text, the
/// metrics if written).
fn signalled_run(signal: &str, after_s: f64) -> (Option<i32>, String, Option<serde_json::Value>) {
    let text = std::fs::read_to_string(tasks_dir().join("task2_rhythmic.toml"))
        .unwrap()
        .replace("duration_s = 10.0", "duration_s = 300.0")
        .replace(
            "../data/",
            &format!("{}/../../data/", env!("CARGO_MANIFEST_DIR")),
        );
    let task = tmp(&format!("long-{signal}.toml"), &text);
    let out = out_dir(&format!("signal-{signal}"));
    let child = Command::new(env!("CARGO_BIN_EXE_eda"))
        // SIGINT's run writes its report too (what it says of an incomplete run is tested)
        .args(["run", task.to_str().unwrap(), "--report"])
        .arg(if signal == "-INT" { "full" } else { "none" })
        .args(["--out", out.to_str().unwrap()])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_secs_f64(after_s));
    let sent = Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(sent.success());
    let done = child.wait_with_output().unwrap();
    let dir = out.join("task2-rhythmic");
    let log = std::fs::read_to_string(dir.join("log.csv")).unwrap_or_default();
    let metrics = std::fs::read_to_string(dir.join("metrics.json"))
        .ok()
        .map(|m| serde_json::from_str(&m).unwrap());
    (done.status.code(), log, metrics)
}

/// The whole rows of a CSV log: every line has the header's column count, but for a last line
/// cut short (a process killed in the middle of a write: the kernel may stop a write between
/// two pages), which `cut_ok` allows and which readers drop.
fn whole_rows(log: &str, cut_ok: bool) -> usize {
    let mut lines: Vec<&str> = log.lines().collect();
    let width = lines.first().map_or(0, |h| h.split(',').count());
    assert!(width > 20, "a header");
    if !log.ends_with('\n') {
        assert!(cut_ok, "the last row is cut short");
        lines.pop();
    }
    for l in &lines[1..] {
        assert_eq!(l.split(',').count(), width, "{l}");
    }
    lines.len() - 1
}

/// SIGINT and SIGTERM stop a run cleanly: exit 130 (143 for SIGTERM), the log up to the stop, the metrics of the
/// phase so far and the status `interrupted`. SIGKILL leaves the log streamed so far whole.
#[test]
fn signals_stop_a_run_and_keep_its_log() {
    for signal in ["-INT", "-TERM"] {
        let (code, log, metrics) = signalled_run(signal, 0.6);
        let expected = if signal == "-INT" { 130 } else { 143 };
        assert_eq!(code, Some(expected), "{signal}");
        let rows = whole_rows(&log, false);
        assert!(rows > 100 && rows < 300_000, "{signal}: {rows} rows");
        let m = metrics.expect("metrics written");
        assert_eq!(m["status"], "interrupted", "{signal}");
        assert!(
            m["phases"][0]["metrics"]["tracking_rms_m"]
                .as_f64()
                .unwrap()
                > 0.0
        );
        let stop = m["fault"]["time_s"].as_f64().unwrap();
        assert!(
            (stop - rows as f64 * 0.001).abs() < 0.002,
            "{stop} s, {rows} rows"
        );
        if signal == "-INT" {
            // the report does not present the part that ran as the task's verdict
            let page = std::env::temp_dir()
                .join(format!("eda-cli-out-{}-signal--INT", std::process::id()))
                .join("task2-rhythmic/report.html");
            let page = std::fs::read_to_string(page).unwrap();
            assert!(
                page.contains("The run did not complete (interrupted): 0 of 1 checks pass, and 1 could not be evaluated")
                    && page.contains("not evaluated: its phase did not run to its end")
                    && !page.contains("✓ pass"),
                "the report of an interrupted run"
            );
            // nor do its metrics: the check of the phase cut short is not evaluated
            let check = &m["checks"][0];
            assert!(
                check["evaluated"] == false && check["passed"] == false,
                "{check}"
            );
            assert!(
                check["value"].as_f64().is_some(),
                "the partial value is kept"
            );
        }
    }
    let (code, log, metrics) = signalled_run("-KILL", 0.6);
    assert_eq!(code, None, "killed");
    assert!(metrics.is_none());
    let rows = whole_rows(&log, true);
    assert!(
        rows >= 100,
        "flushed every 100 ms of robot time: {rows} rows"
    );
    // what eda reads of it: the whole rows
    let read = eda::run::Log::from_csv_str(&log, "killed.csv").unwrap();
    assert_eq!(read.rows(), rows);
}
