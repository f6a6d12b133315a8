//! Runs over FRI: against the simulated robot in one process and in another (`eda sim-robot`).

use super::{eda, out_dir, tasks_dir, tmp};
use std::process::Command;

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
        err.contains("expected sim, fri, fri:ADDR:PORT, fri-sim, franka:HOST[:PORT] or franka-sim"),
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
pub(crate) fn free_port() -> u16 {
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
    // the session over loopback between two processes meets the machine's load: a session
    // that a busy machine broke (missed replies) is tried once more, and says so
    let session = |attempt: usize| -> Result<(), String> {
        let out = out.join(format!("attempt-{attempt}"));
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
        let check = |ok: bool, why: String| if ok { Ok(()) } else { Err(why) };
        check(code == 0, format!("the client: {err}"))?;
        check(stdout.contains("session"), stdout.clone())?;
        let session = std::fs::read_to_string(out.join("robot/session.csv")).unwrap();
        assert!(session.starts_with("t_s,session_state,quality,missed,q1_rad"));
        check(
            session.lines().count() > 300,
            format!("{} session rows", session.lines().count()),
        )?;
        // the client ran 1.5 s at 5 ms: 300 rows
        let log = std::fs::read_to_string(out.join("client/task1-submovements/log.csv")).unwrap();
        check(
            log.lines().count() == 1 + 300,
            format!("{} log lines", log.lines().count()),
        )?;
        // the robot side ended when the client stopped answering, the normal end of a session
        check(
            robot.status.code() == Some(0),
            format!("the robot side: {:?}", robot.status),
        )?;
        let said = String::from_utf8_lossy(&robot.stdout);
        check(said.contains("final joint positions"), said.into_owned())
    };
    if let Err(why) = session(0) {
        eprintln!("NOTICE: the cross-process session failed once ({why}); trying again");
        session(1).unwrap();
    }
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

/// Over FRI the client says where it waits for the robot, and Ctrl-C (SIGINT) while it waits
/// ends it at once with exit 130 (it used to wait out the connect timeout and exit 1).
#[test]
fn a_client_waiting_for_the_robot_says_where_and_stops_on_sigint() {
    use std::io::{BufRead, BufReader};
    let port = free_port();
    // a table: the simulated world's, which a real robot leaves out and says so
    let task = tmp(
        "with_table.toml",
        &format!(
            "{}\n[environment.table]\nheight_m = -0.2\n",
            std::fs::read_to_string(tasks_dir().join("task1_submovements.toml")).unwrap()
        ),
    );
    let out = out_dir("fri-wait");
    let mut child = Command::new(env!("CARGO_BIN_EXE_eda"))
        .args(["run", task.to_str().unwrap(), "--report", "none"])
        .args(["--robot", &format!("fri:127.0.0.1:{port}")])
        .args(["--out", out.to_str().unwrap()])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut lines = BufReader::new(child.stdout.take().unwrap()).lines();
    let unused = lines
        .find_map(|l| l.ok().filter(|l| l.contains("simulated world")))
        .expect("the client names what it leaves out");
    assert!(
        unused.ends_with(
            "environment.table, environment.sim describe the simulated world: not used on a real robot"
        ),
        "{unused}"
    );
    let waiting = lines
        .find_map(|l| l.ok().filter(|l| l.contains("waiting for the robot")))
        .expect("the client says it waits");
    assert!(waiting.contains(&format!("127.0.0.1:{port}")), "{waiting}");
    std::thread::sleep(std::time::Duration::from_millis(300));
    let sent = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(sent.success());
    let t = std::time::Instant::now();
    let done = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&done.stderr);
    assert_eq!(done.status.code(), Some(130), "{err}");
    assert!(err.contains("stopped while waiting for the robot"), "{err}");
    assert!(
        t.elapsed() < std::time::Duration::from_secs(2),
        "{:?}",
        t.elapsed()
    );
}
