//! `eda run`, `reproduce`, `check`, `learn`, `metrics`: what a run writes, and the report in a browser.

use super::{eda, out_dir, tasks_dir, tmp};
use std::process::Command;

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
    // figures fit the task: no table, no contact figure; its submovements are shaded and said
    assert!(
        !dir.join("force.svg").exists(),
        "a contact figure without a table"
    );
    let velocity = std::fs::read_to_string(dir.join("velocity.svg")).unwrap();
    assert!(velocity.contains("shaded: submovements"));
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
    // every 7th tick logged (the stream flushes every 100 rows: 7 does not divide them), the
    // metrics of every tick: those of the full log
    let out5 = out_dir("run-log-every");
    let (code, _, err) = eda(&[
        "run",
        task.to_str().unwrap(),
        "--time-scale",
        "0.2",
        "--log-every",
        "7",
        "--out",
        out5.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let fifth = std::fs::read_to_string(out5.join("task2-rhythmic/log.csv")).unwrap();
    let rows: Vec<&str> = log.lines().skip(1).step_by(7).collect();
    assert_eq!(
        fifth.lines().skip(1).collect::<Vec<_>>(),
        rows,
        "rows 0, 7, 14, … of the full log"
    );
    let m5: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out5.join("task2-rhythmic/metrics.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(m5["phases"], m["phases"], "the metrics use every tick");
    let (code, _, err) = eda(&["run", task.to_str().unwrap(), "--log-every", "0"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("must be from 1 to 1000 ticks"), "{err}");
}

/// A whole 18 s run's report and figures stay under 2 MB beside the inlined three.js (figures
/// and paths are decimated), and the paper's claims all hold in the index of `eda reproduce`.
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
    // three.js (0.56 MB) is inlined in every report: the rest stays under 2 MB
    let three = std::fs::metadata(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../eda-report/assets/three/three.min.js"
    ))
    .unwrap()
    .len();
    assert!(
        size - three < 2_000_000,
        "report and figures of 18 s: {size} bytes, {three} of them three.js"
    );
    // drawing and erasing told apart in the path, the erase phase's start marked in time
    let figure = |f: &str| std::fs::read_to_string(dir.join(f)).unwrap();
    let path = figure("path.svg");
    assert!(
        path.contains("p, draw") && path.contains("p0, erase"),
        "the path's phases"
    );
    let labelled = |svg: &str, label: &str| {
        svg.split("<text").skip(1).any(|t| {
            let inner = t.split_once('>').map_or("", |(_, rest)| rest);
            inner.split("</text>").next().unwrap_or("").trim() == label
        })
    };
    for f in ["position.svg", "velocity.svg", "joints.svg", "force.svg"] {
        assert!(
            labelled(&figure(f), "erase"),
            "{f} marks where erasing begins"
        );
        assert!(
            !labelled(&figure(f), "draw"),
            "{f}: the first phase needs no mark"
        );
    }
    let one_phase = std::fs::read_to_string(out.join("task2-rhythmic/path.svg")).unwrap();
    assert!(one_phase.contains("actual p") && !one_phase.contains("p, move"));
    // the logs of every 20th tick (--log-every's default for reproduce): 18 s in 900 rows,
    // 20 ms apart, and the whole output under 10 MB
    let log = std::fs::read_to_string(dir.join("log.csv")).unwrap();
    let t: Vec<f64> = log
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert_eq!(t.len(), 900, "rows of task 3's log");
    assert!(
        t.windows(2).all(|w| ((w[1] - w[0]) - 0.02).abs() < 1e-9),
        "20 ms apart"
    );
    let total: u64 = walk(&out).iter().map(|p| p.metadata().unwrap().len()).sum();
    assert!(total < 10_000_000, "eda reproduce wrote {total} bytes");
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
        // its key figure is a link to its report
        assert!(
            index.contains(&format!(
                "<a href=\"{task}/report.html\"><img class=\"thumb\" src=\"{task}/"
            )),
            "{task}"
        );
    }
    assert!(
        index.contains("task3-draw-erase/drawing.svg")
            && index.contains("task1-submovements/path.svg")
    );
}

/// `eda reproduce --tasks tasks/franka`: the paper's three tasks on an FR3, each with its own
/// claims, all of which hold; a folder with none of the paper's files is refused by name.
#[test]
fn reproduce_runs_the_fr3_s_paper_tasks_from_their_folder() {
    let out = out_dir("reproduce-fr3");
    let tasks = tasks_dir().join("franka");
    let (code, stdout, err) = eda(&[
        "reproduce",
        "--tasks",
        tasks.to_str().unwrap(),
        "--report",
        "none",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    // task 1's two, task 2's two, task 3's four
    assert!(stdout.contains("checks: 8 of 8 pass"), "{stdout}");
    let index = std::fs::read_to_string(out.join("index.html")).unwrap();
    for task in [
        "fr3-task1-submovements",
        "fr3-task2-rhythmic",
        "fr3-task3-draw-erase",
    ] {
        assert!(index.contains(task), "{task}");
    }
    let empty = out_dir("reproduce-empty");
    std::fs::create_dir_all(&empty).unwrap();
    let (code, _, err) = eda(&[
        "reproduce",
        "--tasks",
        empty.to_str().unwrap(),
        "--out",
        out_dir("reproduce-none").to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("none of the paper's task files (task1_submovements.toml"),
        "{err}"
    );
}

/// `--gzip-logs`: the run's log is replaced by `log.csv.gz` (smaller, the same rows), which
/// `eda plot` reads; a plain run into the same folder leaves no stale compressed log.
#[test]
fn gzip_logs_write_log_csv_gz_that_plot_reads() {
    let task = tasks_dir().join("task1_submovements.toml");
    let out = out_dir("gzip-logs");
    let run = |gzip: bool| {
        let mut args = vec!["run", task.to_str().unwrap(), "--report", "none"];
        args.extend(["--out", out.to_str().unwrap()]);
        if gzip {
            args.push("--gzip-logs");
        }
        let (code, _, err) = eda(&args);
        assert_eq!(code, 0, "{err}");
    };
    let dir = out.join("task1-submovements");
    run(false);
    let plain = std::fs::read_to_string(dir.join("log.csv")).unwrap();
    run(true);
    assert!(!dir.join("log.csv").exists());
    let gz = dir.join("log.csv.gz");
    let size = std::fs::metadata(&gz).unwrap().len() as usize;
    // measured: 3 901 471 → 1 605 494 bytes (41 %; full-precision numbers compress little)
    assert!(size * 100 < plain.len() * 45, "{size} of {}", plain.len());
    let replot = |log: &std::path::Path, into: &str| {
        let (code, stdout, err) = eda(&[
            "plot",
            log.to_str().unwrap(),
            "--out",
            out.join(into).to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{err}");
        stdout
    };
    let stdout = replot(&gz, "replot");
    assert!(stdout.contains("path.svg") && out.join("replot/path.svg").exists());
    // the same rows: the redrawn figure equals the one drawn from the plain log
    let plain_log = out.join("plain.csv");
    std::fs::write(&plain_log, &plain).unwrap();
    replot(&plain_log, "replot-plain");
    assert_eq!(
        std::fs::read_to_string(out.join("replot/path.svg")).unwrap(),
        std::fs::read_to_string(out.join("replot-plain/path.svg")).unwrap()
    );
    run(false);
    assert!(
        dir.join("log.csv").exists() && !gz.exists(),
        "a stale log.csv.gz"
    );
}

#[test]
fn check_accepts_every_task_file() {
    let mut files: Vec<_> = std::fs::read_dir(tasks_dir())
        .unwrap()
        .chain(std::fs::read_dir(tasks_dir().join("franka")).unwrap())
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

#[test]
fn a_run_that_faults_exits_1_with_its_log_complete_up_to_the_fault() {
    // joint 1 is swung faster than it may move (a goal inside its limits, which check's
    // static pass accepts): the guard stops the run on the velocity limit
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
moves = [{ start_s = 0.5, duration_s = 1.0, amplitude_rad = [2.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0] }]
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
        err.contains("joint 1") && err.contains("velocity limit"),
        "{err}"
    );
    // eda check meets the same fault, with the term that drove it
    let (code, _, check_err) = eda(&["check", path.to_str().unwrap()]);
    assert_eq!(code, 1, "{check_err}");
    assert!(
        check_err.contains("velocity limit")
            && check_err.contains("while phases[0].joint_impedance[0].moves[0] moved"),
        "{check_err}"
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
        last_t > 0.5 && (last_t - fault_t).abs() < 2e-3,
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
    // WebGL in a headless browser comes from SwiftShader (software)
    let common = [
        "--headless",
        "--no-sandbox",
        "--enable-unsafe-swiftshader",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--window-size=1200,1600",
        "--virtual-time-budget=3000",
    ];
    let url = format!("file://{}", report.display());
    let dom_of = |url: &str, extra: &[&str]| -> String {
        let out = Command::new(chromium)
            .args(common)
            .args(extra)
            .arg(format!("--user-data-dir={}", profile.display()))
            .arg("--dump-dom")
            .arg(url)
            .output()
            .unwrap();
        String::from_utf8_lossy(&out.stdout).into_owned()
    };
    let data = |dom: &str, key: &str| -> Option<f64> {
        dom.split(&format!("data-{key}=\""))
            .nth(1)?
            .split('"')
            .next()?
            .parse()
            .ok()
    };
    // the 3-D replay renders: drawn, no errors, thousands of pixels painted
    let dom = dom_of(&url, &[]);
    assert!(
        dom.contains("data-status=\"drawn3d\""),
        "the 3-D replay did not draw: {}",
        &dom[..dom.len().min(400)]
    );
    assert!(
        dom.contains("data-errors=\"0\""),
        "console errors on the page"
    );
    let painted = data(&dom, "nonblank").unwrap_or(0.0);
    assert!(
        painted > 20_000.0,
        "the 3-D replay is nearly blank: {painted} pixels"
    );
    // the built-in iiwa's links drawn from its URDF's eleven visuals
    assert_eq!(data(&dom, "looks"), Some(11.0), "the links' visuals");
    // it seeks: #t=4 opens it at 4 s (frames 20 ms apart), scrolled down to it
    let dom = dom_of(&format!("{url}#t=4"), &[]);
    assert!(dom.contains("data-status=\"drawn3d\"") && dom.contains("data-errors=\"0\""));
    assert_eq!(data(&dom, "frame"), Some(200.0), "the frame at 4 s");
    let scrolled = data(&dom, "scrolled").unwrap_or(0.0);
    assert!(
        scrolled > 1000.0,
        "the page stayed at its top: scrolled {scrolled} px"
    );
    // it turns: the same frame seen from two azimuths is two different pictures, each painted
    let seen = |view: &str| {
        let dom = dom_of(&format!("{url}#t=4&view={view}"), &[]);
        (
            data(&dom, "signature"),
            data(&dom, "nonblank").unwrap_or(0.0),
        )
    };
    let (a, b) = (seen("35,25"), seen("125,25"));
    assert!(
        a.0.is_some() && a.0 != b.0,
        "turning the view changed nothing: {a:?} {b:?}"
    );
    assert!(a.1 > 20_000.0 && b.1 > 20_000.0, "{a:?} {b:?}");
    // without WebGL (no GPU, no software rasteriser), the 2-D replay takes its place
    let dom = dom_of(&url, &["--disable-gpu", "--disable-software-rasterizer"]);
    assert!(
        dom.contains("data-status=\"drawn\"") && dom.contains("data-errors=\"0\""),
        "no 2-D fallback: {}",
        &dom[..dom.len().min(400)]
    );
    assert!(
        data(&dom, "nonblank").unwrap_or(0.0) > 2000.0,
        "the 2-D replay is blank"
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

/// Every `eda new` template, on the iiwa, the UR5 and the Panda, is a task that `eda check
/// --robot fri` passes (stable with a period of delay, and its simulated run completes); the
/// written file is never overwritten.
#[test]
fn every_starter_template_runs_clean_on_three_arms() {
    let models = concat!(env!("CARGO_MANIFEST_DIR"), "/../../models");
    let ur5 = format!("{models}/ur5.urdf");
    let panda = format!("{models}/panda.urdf");
    let arms: [(&str, Vec<&str>); 3] = [
        ("iiwa", vec![]),
        (
            "ur5",
            vec!["--robot", &ur5, "--home", "0,-1.57,1.57,-1.57,-1.57,0"],
        ),
        (
            "panda",
            vec![
                "--robot",
                &panda,
                "--home",
                "0,-0.785,0,-2.356,0,1.571,0.785",
            ],
        ),
    ];
    let dir = out_dir("new");
    std::fs::create_dir_all(&dir).unwrap();
    for template in ["hold", "point-to-point", "circle", "joint-move", "draw"] {
        for (arm, extra) in &arms {
            let file = dir.join(format!("{arm}-{template}.toml"));
            let mut args = vec!["new", template, "-o", file.to_str().unwrap()];
            args.extend(extra);
            let (code, _, err) = eda(&args);
            assert_eq!(code, 0, "{arm} {template}: {err}");
            let (code, out, err) = eda(&["check", "--robot", "fri", file.to_str().unwrap()]);
            assert_eq!(code, 0, "{arm} {template}: {out}{err}");
            assert!(out.contains("simulated: the run completes"), "{out}");
            // written once: a second `eda new` to the same file is refused
            let (code, _, err) = eda(&args);
            assert_eq!(code, 2, "{err}");
            assert!(err.contains("not overwritten"), "{err}");
        }
    }
}

/// Every file under `dir`.
fn walk(dir: &std::path::Path) -> Vec<std::path::PathBuf> {
    let mut files = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            files.extend(walk(&path));
        } else {
            files.push(path);
        }
    }
    files
}

/// A joint-space task: its log holds the joint reference q0, its phase reports the joint
/// tracking metrics (and the summary line shows them), and its joints figure draws the
/// reference beside the measurement.
#[test]
fn a_joint_space_task_logs_its_reference_and_reports_its_joint_tracking() {
    let out = out_dir("joint-space");
    std::fs::create_dir_all(&out).unwrap();
    let task = out.join("joint.toml");
    let (code, _, err) = eda(&["new", "joint-move", "-o", task.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let (code, stdout, err) = eda(&[
        "run",
        task.to_str().unwrap(),
        "--report",
        "figures",
        "--out",
        out.join("run").to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        stdout.contains("joint_tracking_rms_rad"),
        "the summary line: {stdout}"
    );
    let dir = out.join("run/joint-move");
    let log = eda::run::Log::from_csv_str(
        &std::fs::read_to_string(dir.join("log.csv")).unwrap(),
        "log",
    )
    .unwrap();
    let q0 = |joint| log.values(eda::log::Quantity::JointReference { element: 0, joint });
    let q = |joint| log.values(eda::log::Quantity::JointPosition(joint));
    assert_eq!(q0(6).len(), log.rows(), "q0_1_rad … q0_7_rad");
    // joint 2 moves by +0.3 rad and back: the reference's peak is 0.3 above its start, and it
    // ends where it began; the arm follows within a few hundredths of a radian
    let (r, first) = (q0(1), q0(1)[0]);
    let peak = r.iter().fold(f64::MIN, |a, &b| a.max(b));
    assert!((peak - first - 0.3).abs() < 1e-9 && (r[r.len() - 1] - first).abs() < 1e-9);
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("metrics.json")).unwrap()).unwrap();
    let metric = |k: &str| m["phases"][0]["metrics"][k].as_f64().unwrap();
    let rms = metric("joint_tracking_rms_rad");
    let (max, last) = (
        metric("joint_tracking_max_rad"),
        metric("joint_tracking_final_rad"),
    );
    assert!(
        0.0 < rms && rms <= max && last <= max && max < 0.2,
        "{rms} {max} {last}"
    );
    let worst = (0..7)
        .flat_map(|j| {
            q0(j)
                .into_iter()
                .zip(q(j))
                .map(|(a, b)| (a - b).powi(2))
                .collect::<Vec<_>>()
        })
        .collect::<Vec<_>>();
    let rows = log.rows();
    let largest = (0..rows)
        .map(|k| (0..7).map(|j| worst[j * rows + k]).sum::<f64>().sqrt())
        .fold(0.0f64, f64::max);
    assert!(
        (largest - max).abs() < 1e-12,
        "the max from the log: {largest} vs {max}"
    );
    let joints = std::fs::read_to_string(dir.join("joints.svg")).unwrap();
    assert!(
        joints.contains("Joint positions and their reference")
            && joints.contains("q0, the reference (thin)")
    );
}
