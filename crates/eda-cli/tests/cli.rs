//! Runs the real `eda` binary.
#![allow(missing_docs)]

use std::process::Command;

mod calibrate;

fn eda(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_eda"))
        .args(args)
        .output()
        .expect("run eda");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn tmp(name: &str, text: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("eda-cli-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn model_summary_of_the_builtin_iiwa() {
    let (code, out, _) = eda(&["model"]);
    assert_eq!(code, 0);
    assert!(
        out.contains("7 degrees of freedom") && out.contains("total mass 30.6100 kg"),
        "{out}"
    );
    assert!(out.contains("flange"));
}

#[test]
fn model_json_with_states_and_a_tool() {
    let states = tmp(
        "states.json",
        r#"[{"q": [0, 1.5707963267948966, 0, 0, 0, 0, 0]}, {"q": [0.1,0.2,0.3,0.4,0.5,0.6,0.7], "qd": [1,1,1,1,1,1,1], "tau": [1,2,3,4,5,6,7]}]"#,
    );
    let (code, out, err) = eda(&[
        "model",
        "--tool",
        "pen=0,0,0.2",
        "--states",
        states.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["dof"], 7);
    let s0 = &v["states"][0];
    let g2 = s0["gravity"][1].as_f64().unwrap();
    assert!((g2.abs() - 80.6).abs() < 0.05);
    // the pen is 0.2 m beyond the flange: at q2 = 90° it points along +x
    let pen = &s0["frames"][1];
    assert_eq!(pen["frame"], "pen");
    let x = pen["pose"]["position_m"][0].as_f64().unwrap();
    assert!((x - (1.306 - 0.36 + 0.2)).abs() < 1e-9, "{x}");
    assert_eq!(s0["mass_matrix"].as_array().unwrap().len(), 7);
    assert_eq!(pen["jacobian"].as_array().unwrap().len(), 6);
    assert_eq!(v["states"][1]["aba"].as_array().unwrap().len(), 7);
}

#[test]
fn model_bad_input_exits_2_with_a_clear_message() {
    let (code, _, err) = eda(&["model", "/nonexistent/robot.urdf"]);
    assert_eq!(code, 2);
    assert!(err.contains("/nonexistent/robot.urdf"), "{err}");
    let bad = tmp("bad.urdf", "<robot>\n<link name=\"a\"/>\n<joint name=\"j\" type=\"fixed\"><parent link=\"b\"/><child link=\"a\"/></joint>\n</robot>");
    let (code, _, err) = eda(&["model", bad.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(
        err.contains("bad.urdf:3") && err.contains("parent link 'b'"),
        "{err}"
    );
    let states = tmp("short.json", r#"[{"q": [0, 1]}]"#);
    let (code, _, err) = eda(&["model", "--states", states.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(
        err.contains("state 0: q has 2 entries, expected 7"),
        "{err}"
    );
    let (code, _, err) = eda(&["model", "--tool", "pen=0,0"]);
    assert_eq!(code, 2);
    assert!(err.contains("expected 3"), "{err}");
}

#[test]
fn model_loads_a_urdf_and_selects_a_chain() {
    let urdf = concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/planar2.urdf");
    let (code, out, err) = eda(&["model", urdf, "--tip", "link2"]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("2 degrees of freedom") && out.contains("tip: link2"),
        "{out}"
    );
}

fn tasks_dir() -> std::path::PathBuf {
    std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../tasks"))
}

fn out_dir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("eda-cli-out-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn run_writes_log_metrics_figures_and_report() {
    let out = out_dir("run");
    let task = tasks_dir().join("task2_rhythmic.toml");
    let (code, stdout, err) = eda(&[
        "run",
        task.to_str().unwrap(),
        "--time-scale",
        "0.2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        stdout.contains("task2-rhythmic") && stdout.contains("tracking_rms_m"),
        "{stdout}"
    );
    let dir = out.join("task2-rhythmic");
    let log = std::fs::read_to_string(dir.join("log.csv")).unwrap();
    let header = log.lines().next().unwrap();
    assert!(
        header.starts_with("t_s,phase,q1_rad")
            && header.contains("p0_y_m")
            && header.contains("tau7_nm"),
        "{header}"
    );
    assert_eq!(log.lines().count(), 1 + 2000, "one row per control step");
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("metrics.json")).unwrap()).unwrap();
    assert!(
        m["phases"][0]["metrics"]["tracking_rms_m"]
            .as_f64()
            .unwrap()
            > 0.0
    );
    assert!(m["fault"].is_null());
    for f in [
        "path.svg",
        "position.svg",
        "velocity.svg",
        "joints.svg",
        "report.html",
    ] {
        let text = std::fs::read_to_string(dir.join(f)).unwrap();
        assert!(text.len() > 1000, "{f}");
    }
    // redraw from the log
    let (code, stdout, err) = eda(&[
        "plot",
        dir.join("log.csv").to_str().unwrap(),
        "--out",
        out.join("replot").to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("path.svg") && out.join("replot/velocity.svg").exists());
    // the run record beside the log, and what --report leaves out
    let record: eda_task::RunRecord =
        serde_json::from_str(&std::fs::read_to_string(dir.join("record.json")).unwrap()).unwrap();
    assert_eq!(record.outcome.task, "task2-rhythmic");
    assert_eq!(record.outcome.checks.len(), 1);
    for (level, svg, html) in [("none", false, false), ("figures", true, false)] {
        let out = out_dir(&format!("run-report-{level}"));
        let (code, _, err) = eda(&[
            "run",
            task.to_str().unwrap(),
            "--time-scale",
            "0.1",
            "--report",
            level,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{err}");
        let dir = out.join("task2-rhythmic");
        assert!(dir.join("log.csv").exists() && dir.join("record.json").exists());
        assert_eq!(dir.join("path.svg").exists(), svg, "{level}");
        assert_eq!(dir.join("report.html").exists(), html, "{level}");
    }
}

/// A whole 18 s run's report and figures stay under 2 MB (figures are decimated; the log
/// keeps every row), and the paper's claims all hold in the index of `eda reproduce`.
#[test]
fn reports_stay_small_and_reproduce_indexes_the_claims() {
    let out = out_dir("reproduce");
    let (code, stdout, err) = eda(&["reproduce", "--out", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let dir = out.join("task3-draw-erase");
    let size: u64 = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "svg" || e == "html"))
        .map(|p| p.metadata().unwrap().len())
        .sum();
    assert!(size < 2_000_000, "report and figures of 18 s: {size} bytes");
    let log = dir.join("log.csv").metadata().unwrap().len();
    assert!(log > 10_000_000, "the log keeps every row: {log} bytes");
    // the task files built into eda were written beside the outputs
    assert!(out.join("inputs/tasks/task3_draw_erase.toml").exists());
    assert!(out.join("inputs/data/lasa/GShape_1.csv").exists());
    let index = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(stdout.contains("checks: 11 of 11 pass"), "{stdout}");
    assert!(index.contains("11 of 11 checks pass") && !index.contains("✗ fail"));
    for task in [
        "task1-submovements",
        "task2-rhythmic",
        "task3-draw-erase",
        "task3-draw-erase-stiff",
    ] {
        assert!(
            index.contains(&format!("href=\"{task}/report.html\"")),
            "{task}"
        );
    }
    assert!(
        index.contains("task3-draw-erase/drawing.svg")
            && index.contains("task1-submovements/path.svg")
    );
}

#[test]
fn check_accepts_every_task_file() {
    let mut files: Vec<_> = std::fs::read_dir(tasks_dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    let args: Vec<&str> = std::iter::once("check")
        .chain(files.iter().map(|f| f.to_str().unwrap()))
        .collect();
    let (code, stdout, err) = eda(&args);
    assert_eq!(code, 0, "{err}");
    assert_eq!(stdout.matches(": ok").count(), files.len(), "{stdout}");
    // from a robot standing elsewhere: the approach planned, then simulated
    let task1 = tasks_dir().join("task1_submovements.toml");
    let q = "0.3,1.1,0,-1.5,0.3,-1.0,0";
    let (code, stdout, err) = eda(&["check", task1.to_str().unwrap(), "--start-q", q]);
    assert_eq!(code, 0, "{err}");
    assert!(
        stdout.contains("a minimum-jerk move there")
            && stdout.contains("in simulation it brings the arm within phase 0's bounds"),
        "{stdout}"
    );
}

const GOOD: &str = r#"
name = "t"
[robot]
initial_q_rad = [0.0, 0.5, 0.0, -1.5, 0.0, 1.0, 0.0]
[[phases]]
name = "hold"
duration_s = 1.0
joint_damping = 1.0
[[phases.position]]
frame = "flange"
stiffness = 800.0
damping = 80.0
trajectory = [{ type = "constant", position_m = [0.5, 0.0, 0.6] }]
"#;

#[test]
fn malformed_task_files_get_clear_errors_and_exit_2() {
    let cases: &[(&str, &str, &[&str])] = &[
        ("stifness = 800.0", "stiffness = 800.0", &["unknown field `stifness`", "did you mean `stiffness`", "bad.toml:11"]),
        ("duration_ms = 1000.0", "duration_s = 1.0", &["unknown field `duration_ms`", "did you mean `duration_s`"]),
        ("", "name = \"hold\"\nduration_s = 1.0", &["missing field `duration_s`"]),
        ("stiffness = \"stiff\"", "stiffness = 800.0", &["stiffness", "bad.toml:11"]),
        ("stiffness = [[800.0, 900.0, 0.0], [900.0, 800.0, 0.0], [0.0, 0.0, 800.0]]", "stiffness = 800.0", &["phases[0].position[0]", "not positive semi-definite"]),
        ("duration_s = -1.0", "duration_s = 1.0", &["phases[0].duration_s", "must be positive"]),
        ("trajectory = [{ type = \"dmp\", demo = \"missing.csv\", size_m = 0.3, centre_m = [0.6, 0.0, 0.1], duration_s = 7.0 }]", "trajectory = [{ type = \"constant\", position_m = [0.5, 0.0, 0.6] }]", &["phases[0].position[0].trajectory[0]", "missing.csv"]),
        ("frame = \"flang\"", "frame = \"flange\"", &["unknown frame 'flang'", "did you mean 'flange'"]),
        ("type = \"spiral\", position_m = [0.5, 0.0, 0.6]", "type = \"constant\", position_m = [0.5, 0.0, 0.6]", &["unknown variant `spiral`"]),
        ("[[phases.position]\n", "[[phases.position]]\n", &["bad.toml:"]),
        ("name = \"t\"\nactuation = \"velocity\"", "name = \"t\"", &["bad.toml:3", "unknown variant `velocity`", "`position`"]),
        ("[environment.canvas]\nresolution_m = 0.0\n[[phases]]", "[[phases]]", &["environment.canvas", "resolution_m = 0 must be positive"]),
        ("[environment.sim]\nposition_servo = { stiffness_nm_per_rad = -1.0, damping_nms_per_rad = 10.0 }\n[[phases]]", "[[phases]]", &["bad.toml: environment.sim", "position_servo", "must be finite and positive"]),
    ];
    for (bad, good, needles) in cases {
        let text = if bad.is_empty() {
            GOOD.replacen(good, "name = \"hold\"", 1)
        } else {
            GOOD.replacen(good, bad, 1)
        };
        assert_ne!(text, GOOD, "case {bad:?} did not change the file");
        let path = tmp("bad.toml", &text);
        let (code, _, err) = eda(&["check", path.to_str().unwrap()]);
        assert_eq!(code, 2, "{bad:?}: {err}");
        for n in *needles {
            assert!(err.contains(n), "{bad:?}: {err:?} lacks {n:?}");
        }
        let (code, _, _) = eda(&[
            "run",
            path.to_str().unwrap(),
            "--out",
            out_dir("bad").to_str().unwrap(),
        ]);
        assert_eq!(code, 2);
    }
    let (code, _, err) = eda(&["check", "/no/such/task.toml"]);
    assert_eq!(code, 2);
    assert!(err.contains("/no/such/task.toml"));
}

#[test]
fn a_run_that_faults_exits_1_with_its_log_complete_up_to_the_fault() {
    // joint 1 is driven past its 170° limit: the guard stops the run
    let text = r#"
name = "faulting"
[robot]
initial_q_rad = [0.0, 0.5, 0.0, -1.5, 0.0, 1.0, 0.0]
[[phases]]
name = "swing"
duration_s = 8.0
[[phases.joint_impedance]]
stiffness = [400.0, 400.0, 200.0, 200.0, 50.0, 30.0, 20.0]
damping = [60.0, 60.0, 30.0, 30.0, 8.0, 5.0, 3.0]
moves = [{ start_s = 0.5, duration_s = 6.0, amplitude_rad = [4.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0] }]
"#;
    let path = tmp("faulting.toml", text);
    let out = out_dir("fault");
    let (code, _, err) = eda(&[
        "run",
        path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("joint 1") && err.contains("outside its limits"),
        "{err}"
    );
    let log = std::fs::read_to_string(out.join("faulting/log.csv")).unwrap();
    let rows: Vec<&str> = log.lines().collect();
    let width = rows[0].split(',').count();
    assert!(
        rows[1..].iter().all(|r| r.split(',').count() == width),
        "every row complete"
    );
    let last_t: f64 = rows
        .last()
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("faulting/metrics.json")).unwrap())
            .unwrap();
    let fault_t = m["fault"]["time_s"].as_f64().unwrap();
    assert!(
        last_t > 1.0 && (last_t - fault_t).abs() < 2e-3,
        "log ends at {last_t} s, fault at {fault_t} s"
    );
    assert!(rows.len() < 8001, "stopped early");
}

#[test]
fn learn_writes_a_model_and_reports_the_reproduction_error() {
    let demo = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/lasa/Angle_1.csv");
    let dir = out_dir("learn");
    std::fs::create_dir_all(&dir).unwrap();
    let model = dir.join("angle.json");
    let rollout = dir.join("rollout.csv");
    let (code, stdout, err) = eda(&[
        "learn",
        demo,
        "-o",
        model.to_str().unwrap(),
        "--smooth-window-s",
        "0.165",
        "--rollout",
        rollout.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        stdout.contains("reproduction error") && stdout.contains("% of the extent"),
        "{stdout}"
    );
    let dmp =
        eda::dmp::Dmp::from_json(&std::fs::read_to_string(&model).unwrap(), "angle.json").unwrap();
    assert_eq!(dmp.config.n_basis, 100);
    assert_eq!(
        std::fs::read_to_string(&rollout).unwrap().lines().count(),
        1001
    );
    // a demonstration whose 6-decimal time stamps once lost its last sample to a floor: every
    // sample is learned, and the rollout has a row at every time stamp of the file
    let demo = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/lasa/CShape_5.csv");
    let (code, stdout, err) = eda(&[
        "learn",
        demo,
        "-o",
        model.to_str().unwrap(),
        "--rollout",
        rollout.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("from 1000 samples"), "{stdout}");
    let stamps = |text: &str| -> Vec<String> {
        text.lines()
            .skip(1)
            .map(|l| l.split(',').next().unwrap().to_owned())
            .collect()
    };
    let written = std::fs::read_to_string(&rollout).unwrap();
    let given = std::fs::read_to_string(demo).unwrap();
    let parse = |v: Vec<String>| -> Vec<f64> { v.iter().map(|t| t.parse().unwrap()).collect() };
    assert_eq!(parse(stamps(&written)), parse(stamps(&given)));
    let bad = tmp("demo.csv", "t,x\n0,1\n1,2\n");
    let (code, _, err) = eda(&[
        "learn",
        bad.to_str().unwrap(),
        "-o",
        model.to_str().unwrap(),
    ]);
    assert_eq!(code, 2);
    assert!(
        err.contains("demo.csv:1") && err.contains("at least 5"),
        "{err}"
    );
}

#[test]
fn the_html_report_loads_and_draws_in_a_real_browser() {
    let chromium = ["/usr/bin/chromium", "/usr/bin/chromium-browser"]
        .into_iter()
        .find(|p| std::path::Path::new(p).exists());
    let Some(chromium) = chromium else {
        eprintln!("NOTICE: chromium is not installed; the browser check of the HTML report is skipped (apt-get install chromium)");
        return;
    };
    let out = out_dir("browser");
    let task = tasks_dir().join("task3b_draw_erase_stiff.toml");
    let (code, _, err) = eda(&[
        "run",
        task.to_str().unwrap(),
        "--time-scale",
        "0.3",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let report = out.join("task3-draw-erase-stiff/report.html");
    let profile = out.join("chromium-profile");
    let shot = out.join("shot.png");
    let common = [
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--window-size=1200,1600",
        "--virtual-time-budget=3000",
    ];
    let url = format!("file://{}", report.display());
    let dom = Command::new(chromium)
        .args(common)
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg("--dump-dom")
        .arg(&url)
        .output()
        .unwrap();
    let dom = String::from_utf8_lossy(&dom.stdout);
    assert!(
        dom.contains("data-status=\"drawn\""),
        "the replay did not draw: {}",
        &dom[..dom.len().min(400)]
    );
    assert!(
        dom.contains("data-errors=\"0\""),
        "console errors on the page"
    );
    let nonblank: usize = dom
        .split("data-nonblank=\"")
        .nth(1)
        .and_then(|s| s.split('"').next())
        .and_then(|s| s.parse().ok())
        .unwrap_or(0);
    assert!(
        nonblank > 2000,
        "the replay canvas is nearly blank: {nonblank} pixels"
    );
    let status = Command::new(chromium)
        .args(common)
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg(format!("--screenshot={}", shot.display()))
        .arg(&url)
        .output()
        .unwrap();
    assert!(status.status.success());
    let png = std::fs::read(&shot).unwrap();
    assert!(
        png.starts_with(b"\x89PNG") && png.len() > 30_000,
        "screenshot of {} bytes",
        png.len()
    );
    // the replay opened at 4 s (report.html#t=4), in the erasing phase: drawn, no errors
    let dom = Command::new(chromium)
        .args(common)
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg("--dump-dom")
        .arg(format!("{url}#t=4"))
        .output()
        .unwrap();
    let dom = String::from_utf8_lossy(&dom.stdout);
    assert!(dom.contains("data-status=\"drawn\"") && dom.contains("data-errors=\"0\""));
    // the index of the paper's tasks, as a picture: its size and that it is not blank (four
    // thumbnails and the tables: a blank page of this size compresses to a few kB)
    let repro = out.join("reproduce");
    let (code, _, err) = eda(&["reproduce", "--out", repro.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let index_shot = out.join("index.png");
    let status = Command::new(chromium)
        .args(common)
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg(format!("--screenshot={}", index_shot.display()))
        .arg(format!("file://{}", repro.join("index.html").display()))
        .output()
        .unwrap();
    assert!(status.status.success());
    let png = std::fs::read(&index_shot).unwrap();
    let dims = |b: &[u8]| {
        let be = |i: usize| u32::from_be_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]]);
        (be(16), be(20))
    };
    assert!(png.starts_with(b"\x89PNG"));
    assert_eq!(dims(&png), (1200, 1600), "the window size");
    assert!(
        png.len() > 100_000,
        "index screenshot of {} bytes",
        png.len()
    );
}

#[test]
fn run_over_fri_against_the_simulated_fri_robot() {
    // at the paper's 3 ms period: the other tests share the two cores with this real-time run
    let out = out_dir("frisim");
    let text = std::fs::read_to_string(tasks_dir().join("task1_submovements.toml"))
        .unwrap()
        .replace("control_period_s = 0.001", "control_period_s = 0.003");
    assert!(text.contains("control_period_s = 0.003"));
    let task = tmp("task1_3ms.toml", &text);
    let (code, stdout, err) = eda(&[
        "run",
        task.to_str().unwrap(),
        "--robot",
        "fri-sim",
        "--time-scale",
        "0.3",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("over fri-sim"), "{stdout}");
    assert!(
        stdout.contains("session  ")
            && stdout.contains("monitoring messages")
            && stdout.contains("replies missed while the client ran"),
        "{stdout}"
    );
    let log = std::fs::read_to_string(out.join("task1-submovements/log.csv")).unwrap();
    assert_eq!(
        log.lines().count(),
        1 + 600,
        "1.8 s at 3 ms, every period commanded"
    );
    let (code, _, err) = eda(&["run", task.to_str().unwrap(), "--robot", "kuka"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("expected sim, fri, fri:ADDR:PORT or fri-sim"),
        "{err}"
    );
    // position-actuated over FRI's POSITION client mode (paper Sec. V)
    let (code, stdout, err) = eda(&[
        "run",
        task.to_str().unwrap(),
        "--robot",
        "fri-sim",
        "--actuation",
        "position",
        "--time-scale",
        "0.2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("over fri-sim"), "{stdout}");
    let (code, _, err) = eda(&["run", task.to_str().unwrap(), "--actuation", "velocity"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("expected torque, position or position_admittance"),
        "{err}"
    );
}

/// A free UDP port on loopback (bound and released: the OS will not reuse it at once).
fn free_port() -> u16 {
    std::net::UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// `eda sim-robot` on its own port at 5 ms, and eda's client (`eda run --robot fri:…`) in
/// another process: the session runs, the robot side writes its log and names why it ended;
/// bad options are refused, and a robot that no client answers exits 1.
#[test]
fn sim_robot_serves_a_client_in_another_process_and_refuses_bad_options() {
    let task = tasks_dir().join("task1_submovements.toml");
    let task = task.to_str().unwrap();
    let out = out_dir("sim-robot");
    let (robot_port, client_port) = (free_port(), free_port());
    let robot = Command::new(env!("CARGO_BIN_EXE_eda"))
        .stdout(std::process::Stdio::piped())
        .args(["sim-robot", task, "--period-ms", "5", "--active-s", "2"])
        .args(["--bind", &format!("127.0.0.1:{robot_port}")])
        .args(["--client", &format!("127.0.0.1:{client_port}")])
        .args(["--out", out.join("robot").to_str().unwrap()])
        .spawn()
        .unwrap();
    // a 5 ms task: the client's period follows the robot's
    let five_ms = tmp(
        "five_ms.toml",
        &std::fs::read_to_string(task)
            .unwrap()
            .replace("control_period_s = 0.001", "control_period_s = 0.005"),
    );
    let (code, stdout, err) = eda(&[
        "run",
        five_ms.to_str().unwrap(),
        "--robot",
        &format!("fri:127.0.0.1:{client_port}"),
        "--time-scale",
        "0.25",
        "--out",
        out.join("client").to_str().unwrap(),
    ]);
    let robot = robot.wait_with_output().unwrap();
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("session"), "{stdout}");
    let session = std::fs::read_to_string(out.join("robot/session.csv")).unwrap();
    assert!(session.starts_with("t_s,session_state,quality,missed,q1_rad"));
    assert!(
        session.lines().count() > 300,
        "{} rows",
        session.lines().count()
    );
    // the client ran 1.5 s at 5 ms: 300 rows
    let log = std::fs::read_to_string(out.join("client/task1-submovements/log.csv")).unwrap();
    assert_eq!(log.lines().count(), 1 + 300);
    // the robot side ended when the client stopped answering, the normal end of a session
    assert_eq!(robot.status.code(), Some(0));
    let said = String::from_utf8_lossy(&robot.stdout);
    assert!(said.contains("final joint positions"), "{said}");
    for (args, expected) in [
        (vec!["--mode", "wrench"], "not simulated"),
        (vec!["--period-ms", "0"], "--period-ms"),
        (vec!["--start-q", "0,0,0,9,0,0,0"], "outside its limits"),
    ] {
        let (code, _, err) = eda(&[&["sim-robot", task][..], &args[..]].concat());
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(expected), "{args:?}: {err}");
    }
    // nobody answers: exit 1, the reason named
    let (code, stdout, err) = eda(&[
        "sim-robot",
        task,
        "--bind",
        "127.0.0.1:0",
        "--client",
        &format!("127.0.0.1:{}", free_port()),
        "--out",
        out.join("alone").to_str().unwrap(),
    ]);
    assert_eq!(code, 1, "{stdout} {err}");
    assert!(err.contains("no client answered"), "{err}");
}

/// The bad task files of the corpus (`tests/corpus/tasks`), sorted.
fn corpus_files() -> Vec<std::path::PathBuf> {
    let corpus = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/corpus/tasks");
    let mut files: Vec<_> = std::fs::read_dir(&corpus)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 30, "{} cases", files.len());
    files
}

/// Corpus cases refused at the start of the run, where the arm stands: the simulated start
/// (`initial_q_rad`, or the settle in the simulated world) or a robot's measured pose.
const AT_THE_START: [&str; 3] = [
    "approach-too-long.toml",
    "friction-huge.toml",
    "start-jump.toml",
];

/// Corpus cases refused by the stability check, whose figures depend on the back end's loop
/// delay (none in eda's simulator, a period over FRI).
const DELAYED: [&str; 1] = ["damping-unstable.toml"];

/// "FILE: KEY:" of a refusal's first line (the file and the key it names).
fn file_and_key(line: &str) -> String {
    line.splitn(3, ": ").take(2).collect::<Vec<_>>().join(": ")
}

/// Every bad task file of the corpus (sizes that would exhaust memory, NaN and out-of-range
/// values, start configurations outside the limits, a start jump, a settle that faults, names
/// that would write outside `--out`) is refused by `eda check` and by `eda run` in simulation
/// alike: exit 2, the same message naming the file and the key, nothing written.
#[test]
fn check_refuses_all_that_run_refuses_before_its_first_tick() {
    let out = out_dir("corpus");
    for f in &corpus_files() {
        let name = f.file_name().unwrap().to_string_lossy().into_owned();
        let (check, _, check_err) = eda(&["check", f.to_str().unwrap()]);
        let (run, _, run_err) = eda(&["run", f.to_str().unwrap(), "--out", out.to_str().unwrap()]);
        assert_eq!(
            (check, run),
            (2, 2),
            "{name}: check {check_err} / run {run_err}"
        );
        let first = |s: &str| s.lines().next().unwrap_or("").to_owned();
        assert_eq!(first(&check_err), first(&run_err), "{name}");
        assert!(check_err.contains(&name), "{name}: {check_err}");
        assert!(!check_err.contains("panicked"), "{name}: {check_err}");
    }
    let written = std::fs::read_dir(&out).map_or(0, |d| d.count());
    assert_eq!(written, 0, "a refused run writes nothing");
    // a missing gain is named as missing, not as a malformed one
    let missing = corpus_files()
        .into_iter()
        .find(|f| f.ends_with("missing-damping.toml"))
        .unwrap();
    let (_, _, err) = eda(&["check", missing.to_str().unwrap()]);
    assert!(err.contains("missing field `damping`"), "{err}");
}

/// The corpus through the robot back ends: `eda run --robot fri-sim` (the simulated FRI robot
/// in this process) and `eda run --robot fri:ADDR` against `eda sim-robot` in another process
/// refuse every case that does not depend on where the arm stands with `eda check`'s message
/// (the stability case with the same file and key, its figures for a period of delay), exit
/// 2, before a socket is bound: the robot side sees no client and records no command. The
/// cases refused at the start are refused from the measured pose with check's message (the
/// robot side standing where the file's simulated start is); a settle that faults in the
/// simulated world is the simulator's, and a robot has none.
#[test]
fn every_back_end_refuses_the_corpus_alike_before_the_first_command() {
    let out = out_dir("corpus-robots");
    let first = |s: &str| s.lines().next().unwrap_or("").to_owned();
    // a simulated KUKA controller in another process, serving task 1 to one client port
    let sim_robot = |serves: &std::path::Path, dir: &str| {
        let client_port = free_port();
        let robot = Command::new(env!("CARGO_BIN_EXE_eda"))
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .args(["sim-robot", serves.to_str().unwrap(), "--active-s", "1"])
            .args(["--bind", "127.0.0.1:0"])
            .args(["--client", &format!("127.0.0.1:{client_port}")])
            .args(["--out", out.join(dir).to_str().unwrap()])
            .spawn()
            .unwrap();
        (robot, format!("fri:127.0.0.1:{client_port}"))
    };
    let (robot, fri) = sim_robot(&tasks_dir().join("task1_submovements.toml"), "robot");
    for f in &corpus_files() {
        let name = f.file_name().unwrap().to_string_lossy().into_owned();
        let file = f.to_str().unwrap();
        let (_, _, check_err) = eda(&["check", file]);
        let check = first(&check_err);
        if name == "friction-huge.toml" {
            // the simulated world's own fault: `check` names it; a real arm has no settle
            assert!(check.contains("robot.settle_s"), "{name}: {check}");
            continue;
        }
        // where the arm stands matters: a robot side of its own, standing at the file's start
        let own = AT_THE_START
            .contains(&name.as_str())
            .then(|| sim_robot(f, &format!("robot-{name}")));
        let at = own.as_ref().map_or(&fri, |(_, a)| a);
        let dir = out.join("client").join(&name);
        let over = |robot: &str| {
            eda(&[
                "run",
                file,
                "--robot",
                robot,
                "--out",
                dir.to_str().unwrap(),
            ])
        };
        for (back_end, (code, _, err)) in [("fri", over(at)), ("fri-sim", over("fri-sim"))] {
            assert_eq!(code, 2, "{name} over {back_end}: {err}");
            let line = first(&err);
            if DELAYED.contains(&name.as_str()) {
                assert_eq!(
                    file_and_key(&line),
                    file_and_key(&check),
                    "{name} over {back_end}"
                );
                assert!(line.contains("1 period(s) of delay"), "{name}: {line}");
            } else {
                assert_eq!(line, check, "{name} over {back_end}");
            }
            assert!(!err.contains("panicked"), "{name} over {back_end}: {err}");
        }
        if let Some((robot, _)) = own {
            robot.wait_with_output().unwrap();
        }
    }
    // refused before a socket was bound: the robot side never heard from a client
    let robot = robot.wait_with_output().unwrap();
    let robot_out = String::from_utf8_lossy(&robot.stdout);
    let robot_err = String::from_utf8_lossy(&robot.stderr);
    assert_eq!(robot.status.code(), Some(1), "{robot_out} {robot_err}");
    assert!(robot_err.contains("no client answered"), "{robot_err}");
    assert!(robot_out.contains("(0 active cycles"), "{robot_out}");
}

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
        assert!(err.contains("the demonstration itself"), "{err}");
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
        .args(["run", task.to_str().unwrap(), "--report", "none"])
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

/// SIGINT and SIGTERM stop a run cleanly: exit 130, the log up to the stop, the metrics of the
/// phase so far and the status `interrupted`. SIGKILL leaves the log streamed so far whole.
#[test]
fn signals_stop_a_run_and_keep_its_log() {
    for signal in ["-INT", "-TERM"] {
        let (code, log, metrics) = signalled_run(signal, 0.6);
        assert_eq!(code, Some(130), "{signal}");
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

/// `eda tune` re-tunes the paper's drawing for "ink within 5 mm of the demonstration, contact
/// force within 3–15 N" (the paper's K_p = 400 N/m draws 11.9 mm off): the best task file it
/// writes meets both when run; the page shows the trade-off; bad arguments are refused.
#[test]
fn tune_finds_a_drawing_that_meets_its_ink_and_force_bounds() {
    let out = out_dir("tune");
    let task = tasks_dir().join("task3_draw_erase.toml");
    let tune = out.join("sweep");
    let (code, stdout, err) = eda(&[
        "tune",
        task.to_str().unwrap(),
        "--vary",
        "phases[draw].position[0].stiffness=600..3000:log",
        "--vary",
        "phases[draw].position[0].trajectory[0].centre_m[2]=0.132..0.149",
        "--objective",
        "phases[draw].position[0].stiffness",
        "--constraint",
        "draw.ink_to_demo_mean_mm<=5",
        "--constraint",
        "draw.contact_force_mean_n=3..15",
        "--method",
        "random",
        "--budget",
        "24",
        "--seed",
        "3",
        "--out",
        tune.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("feasible"), "{stdout}");
    let best = tune.join("best.toml");
    let (code, _, err) = eda(&[
        "run",
        best.to_str().unwrap(),
        "--report",
        "none",
        "--out",
        out.join("best").to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let metrics: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("best/task3-draw-erase/metrics.json")).unwrap(),
    )
    .unwrap();
    let draw = &metrics["phases"][0]["metrics"];
    let (ink, force) = (
        draw["ink_to_demo_mean_mm"].as_f64().unwrap(),
        draw["contact_force_mean_n"].as_f64().unwrap(),
    );
    eprintln!(
        "re-tuned drawing: ink {ink:.2} mm from the demonstration, contact force {force:.2} N"
    );
    assert!(
        ink <= 5.0 && (3.0..=15.0).contains(&force),
        "{ink} mm, {force} N"
    );
    let page = std::fs::read_to_string(tune.join("tune.html")).unwrap();
    assert!(page.matches("<svg").count() >= 4, "figures on the page");
    tune_page_in_a_browser(&out, &tune.join("tune.html"));
    // the one-line question: the lowest drawing stiffness whose ink stays within 8 mm
    let lowest = out.join("lowest");
    let (code, stdout, err) = eda(&[
        "tune",
        task.to_str().unwrap(),
        "--lowest",
        "phases[draw].position[0].stiffness=300..2000:log",
        "--constraint",
        "draw.ink_to_demo_mean_mm<=8",
        "--budget",
        "10",
        "--out",
        lowest.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        stdout.contains("best phases[draw].position[0].stiffness"),
        "{stdout}"
    );
    assert!(lowest.join("best.toml").exists());
    // CMA-ES: two generations of six on the drawing stiffness and the plane's height
    let evolved = out.join("cmaes");
    let cmaes = |extra: &[&str]| {
        let mut args = vec![
            "tune",
            task.to_str().unwrap(),
            "--vary",
            "phases[draw].position[0].stiffness=600..3000:log",
            "--vary",
            "phases[draw].position[0].trajectory[0].centre_m[2]=0.132..0.149",
            "--objective",
            "draw.ink_to_demo_mean_mm",
            "--constraint",
            "draw.contact_force_mean_n=3..15",
            "--method",
            "cmaes",
            "--out",
            evolved.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        eda(&args)
    };
    let (code, stdout, err) = cmaes(&["--budget", "12"]);
    assert_eq!(code, 0, "{err}");
    assert!(
        stdout.contains("12 candidates (cmaes seed 1, budget 12: 2 generations"),
        "{stdout}"
    );
    assert!(evolved.join("best.toml").exists());
    for bad in [
        vec!["--budget", "12", "--shard", "0/2"],
        vec!["--budget", "11"],
        vec!["--budget", "12", "--objective", "draw.tracking_rms_m"],
    ] {
        let (code, _, err) = cmaes(&bad);
        assert_eq!(code, 2, "{bad:?}: {err}");
    }
    for bad in [
        vec![
            "tune",
            task.to_str().unwrap(),
            "--vary",
            "phases[nope].duration_s=1..2",
            "--objective",
            "draw.tracking_rms_m",
        ],
        vec![
            "tune",
            task.to_str().unwrap(),
            "--vary",
            "phases[0].duration_s=3..1",
            "--objective",
            "draw.tracking_rms_m",
        ],
        vec![
            "tune",
            task.to_str().unwrap(),
            "--vary",
            "phases[0].duration_s=5..6",
        ],
        vec![
            "tune",
            task.to_str().unwrap(),
            "--lowest",
            "phases[0].duration_s=5..6",
        ],
        // flags that would be ignored are refused: a seed for a grid, a method or a seed for
        // the bisection, a budget for a merge
        vec![
            "tune",
            task.to_str().unwrap(),
            "--vary",
            "phases[0].duration_s=5..6",
            "--objective",
            "draw.tracking_rms_m",
            "--seed",
            "3",
        ],
        vec![
            "tune",
            task.to_str().unwrap(),
            "--lowest",
            "phases[0].duration_s=5..6",
            "--constraint",
            "draw.tracking_rms_m<=1",
            "--method",
            "random",
        ],
        vec!["tune", "--merge", "/nonexistent", "--budget", "5"],
    ] {
        let (code, _, err) = eda(&bad);
        assert_eq!(code, 2, "{bad:?}: {err}");
    }
}

/// A page's DOM in headless Chromium (`out` holds its profile), or `None` with a notice when
/// Chromium is not installed.
fn dom_in_a_browser(out: &std::path::Path, page: &std::path::Path) -> Option<String> {
    let Some(chromium) = ["/usr/bin/chromium", "/usr/bin/chromium-browser"]
        .into_iter()
        .find(|p| std::path::Path::new(p).exists())
    else {
        eprintln!(
            "NOTICE: chromium is not installed; the browser check of {} is skipped",
            page.display()
        );
        return None;
    };
    let dom = Command::new(chromium)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--dump-dom",
        ])
        .arg(format!(
            "--user-data-dir={}",
            out.join("chromium-profile").display()
        ))
        .arg(format!("file://{}", page.display()))
        .output()
        .unwrap();
    Some(String::from_utf8_lossy(&dom.stdout).into_owned())
}

/// tune.html in headless Chromium: it parses, and its figures are there with their dots.
fn tune_page_in_a_browser(out: &std::path::Path, page: &std::path::Path) {
    let Some(dom) = dom_in_a_browser(out, page) else {
        return;
    };
    assert!(
        dom.matches("<svg").count() >= 4,
        "{}",
        &dom[..dom.len().min(300)]
    );
    assert!(dom.matches("<circle").count() >= 24, "the candidates' dots");
}

#[test]
fn eda_metrics_lists_what_each_phase_reports_and_check_warns_of_an_unmeasured_claim() {
    let (code, table, err) = eda(&["metrics", "--markdown"]);
    assert_eq!(code, 0, "{err}");
    let docs = std::fs::read_to_string(tasks_dir().join("../docs/task-files.md")).unwrap();
    assert!(
        docs.contains(&table),
        "docs/task-files.md holds eda metrics --markdown"
    );
    let task3 = tasks_dir().join("task3_draw_erase.toml");
    let (code, out, err) = eda(&["metrics", task3.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let phase = |name: &str| {
        out.lines()
            .find_map(|l| l.strip_prefix(&format!("{name}: ")))
            .unwrap_or_else(|| panic!("{out}"))
            .split(", ")
            .map(str::to_owned)
            .collect::<Vec<_>>()
    };
    let (draw, erase) = (phase("draw"), phase("erase"));
    assert!(
        draw.contains(&"ink_to_demo_mean_mm".into())
            && !draw.contains(&"ink_erased_fraction".into())
    );
    assert!(
        erase.contains(&"ink_erased_fraction".into())
            && erase.contains(&"contact_force_mean_n".into())
    );
    // task 1 has no table: a claim on its contact force is never measured, and check says so
    let dir = out_dir("unmeasured");
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(tasks_dir().join("task1_submovements.toml")).unwrap();
    let first_phase = text
        .split("[[phases]]")
        .nth(1)
        .and_then(|p| p.lines().find_map(|l| l.trim().strip_prefix("name = ")))
        .unwrap()
        .trim_matches('"')
        .to_owned();
    let claim = format!(
        "{text}\n[[checks]]\nclaim = \"presses\"\nphase = \"{first_phase}\"\nmetric = \"contact_force_mean_n\"\nmin = 1.0\n"
    );
    let file = dir.join("claim.toml");
    std::fs::write(&file, claim).unwrap();
    let (code, out, err) = eda(&["check", file.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("warning: checks[")
            && out.contains("reports no contact_force_mean_n (it needs a table"),
        "{out}"
    );
}
