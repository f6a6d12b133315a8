//! Runs over FCI: `eda run --robot franka:…` against `eda sim-robot --fci` in another process,
//! and the flags that only one back end takes.

use std::process::Command;

use super::{eda, free_tcp_port, out_dir, tasks_dir};

/// The simulated Franka controller in one process, eda's FCI client in another: the task
/// runs over one motion and its checks pass; the controller serves its one session and says
/// what it saw.
#[test]
fn franka_run_against_sim_robot_fci_in_another_process() {
    let task = tasks_dir().join("franka/task1_submovements.toml");
    let task = task.to_str().unwrap();
    let out = out_dir("fci");
    let session = |attempt: usize| -> Result<(), String> {
        let port = free_tcp_port();
        let robot = Command::new(env!("CARGO_BIN_EXE_eda"))
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .args(["sim-robot", task, "--fci", "--sessions", "1"])
            .args(["--bind", &format!("127.0.0.1:{port}")])
            .spawn()
            .unwrap();
        // the controller binds before it says so; the client retries nothing, so wait for it
        std::thread::sleep(std::time::Duration::from_millis(500));
        let (code, stdout, err) = eda(&[
            "run",
            task,
            "--robot",
            &format!("franka:127.0.0.1:{port}"),
            "--fci-realtime",
            "ignore",
            "--report",
            "none",
            "--out",
            out.join(format!("attempt-{attempt}")).to_str().unwrap(),
        ]);
        let robot = robot.wait_with_output().unwrap();
        let said = String::from_utf8_lossy(&robot.stdout).into_owned();
        let check = |ok: bool, why: String| if ok { Ok(()) } else { Err(why) };
        check(code == 0, format!("the client: {stdout} {err}"))?;
        check(
            stdout.contains("motion   6000 robot states, 6000 torque commands"),
            stdout.clone(),
        )?;
        check(
            robot.status.code() == Some(0),
            format!("the controller: {said}"),
        )?;
        check(
            said.contains("served 1 connection(s), 1 motion(s)"),
            said.clone(),
        )?;
        let metrics = std::fs::read_to_string(out.join(format!(
            "attempt-{attempt}/fr3-task1-submovements/metrics.json"
        )))
        .unwrap();
        check(
            !metrics.contains("\"passed\": false"),
            format!("a check failed: {metrics}"),
        )
    };
    if let Err(why) = session(0) {
        eprintln!("NOTICE: the cross-process FCI session failed once ({why}); trying again");
        session(1).unwrap();
    }
}

/// Flags of one back end given to another are refused, naming the back end that takes them.
#[test]
fn back_end_flags_are_refused_elsewhere() {
    let franka = tasks_dir().join("franka/task1_submovements.toml");
    let franka = franka.to_str().unwrap();
    let iiwa = tasks_dir().join("task1_submovements.toml");
    let iiwa = iiwa.to_str().unwrap();
    for (args, expected) in [
        (vec!["run", iiwa, "--recover"], "FCI"),
        (
            vec![
                "run",
                iiwa,
                "--robot",
                "fri-sim",
                "--fci-realtime",
                "ignore",
            ],
            "FCI",
        ),
        (
            vec!["run", franka, "--robot", "franka-sim", "--busy-poll"],
            "FRI",
        ),
        (
            vec!["sim-robot", franka, "--fci", "--period-ms", "2"],
            "is for FRI",
        ),
        (
            vec!["sim-robot", franka, "--fci", "--joint-stiffness", "100"],
            "is for FRI",
        ),
        (
            vec!["sim-robot", iiwa, "--sessions", "2"],
            "--sessions is for --fci",
        ),
        (vec!["sim-robot", iiwa, "--joint-damping", "0"], "0.1 to 1"),
        (
            vec!["sim-robot", iiwa, "--joint-stiffness", "100,100"],
            "2 joint stiffness values",
        ),
        (
            vec![
                "sim-robot",
                iiwa,
                "--mode",
                "position",
                "--joint-stiffness",
                "100",
            ],
            "TORQUE overlay",
        ),
        (vec!["run", iiwa, "--robot", "franka:"], "franka:"),
    ] {
        let (code, _, err) = eda(&args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(expected), "{args:?}: {err}");
    }
    // a task FCI cannot run is refused before anything connects: position actuation
    let (code, _, err) = eda(&[
        "run",
        franka,
        "--robot",
        "franka:127.0.0.1:1",
        "--actuation",
        "position",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("torque"), "{err}");
}
