//! The bad-input corpus: check refuses all that run refuses, and every back end alike.

use super::fri::free_port;
use super::{eda, out_dir, tasks_dir, tmp};
use std::process::Command;

/// A good task: one phase holding the flange (the corpus edits it into bad ones).
pub(crate) const GOOD: &str = r#"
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
const AT_THE_START: [&str; 2] = ["approach-too-long.toml", "start-jump.toml"];

/// Corpus cases refused by the stability check, whose figures depend on the back end's loop
/// delay (none in eda's simulator, a period over FRI).
const DELAYED: [&str; 1] = ["damping-unstable.toml"];

/// "FILE: KEY:" of a refusal's first line (the file and the key it names).
fn file_and_key(line: &str) -> String {
    line.splitn(3, ": ").take(2).collect::<Vec<_>>().join(": ")
}

/// Every bad task file of the corpus (sizes that would exhaust memory, NaN and out-of-range
/// values, values outside their key's physical range, two phases of one name, start
/// configurations outside the limits, a start jump, names that would write outside `--out`) is refused by `eda check` and by `eda run` in simulation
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
/// robot side standing where the file's simulated start is).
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

/// Tasks written as a newcomer writes them (`tests/user-tasks/`, with `EXPECTED`), on the iiwa,
/// a UR5 and a Panda (`models/`): `eda check` refuses each bad one with its cause named and
/// passes the good ones, with the exit code `eda run` gives on the same file (`--robot fri`
/// for check is `--robot fri-sim` for run).
#[test]
fn check_names_the_cause_of_what_a_users_task_meets_and_agrees_with_run() {
    let dir = std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/user-tasks"));
    let expected = std::fs::read_to_string(dir.join("EXPECTED")).unwrap();
    let out = out_dir("user-tasks");
    let mut cases = 0;
    for line in expected
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
    {
        let cols: Vec<&str> = line.split('|').map(str::trim).collect();
        let [file, extra, code, says] = cols[..] else {
            panic!("EXPECTED: {line}")
        };
        let path = dir.join(file);
        let path = path.to_str().unwrap();
        let extra: Vec<&str> = extra.split_whitespace().collect();
        let mut args = vec!["check", path];
        args.extend(&extra);
        let (check, stdout, err) = eda(&args);
        assert_eq!(check.to_string(), code, "{file}: {err}");
        // a task that runs says so on stdout; a refusal on stderr
        let said = if check == 0 { &stdout } else { &err };
        for part in says.split(" && ") {
            assert!(
                said.contains(part),
                "{file}: check says\n{said}\nnot\n{part}"
            );
        }
        let robot: Vec<&str> = extra
            .iter()
            .map(|a| if *a == "fri" { "fri-sim" } else { a })
            .collect();
        let mut args = vec![
            "run",
            path,
            "--report",
            "none",
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend(&robot);
        let (mut run, _, mut run_err) = eda(&args);
        // over fri-sim the session runs over loopback in real time and meets the machine's
        // load (the tests run in parallel on two cores): a session a busy machine broke is
        // tried once more, and says so
        if run != check && run_err.contains("communication with the robot failed") {
            eprintln!("{file}: the fri-sim session was broken by the machine's load ({run_err}); trying once more");
            (run, _, run_err) = eda(&args);
        }
        assert_eq!(run, check, "{file}: run {run_err}");
        cases += 1;
    }
    assert!(cases >= 20);
}
