//! franka-rs's own examples, built unchanged from the crate's source as cargo fetched it, run
//! against the simulated Franka controller as an independent client: they know nothing of
//! eda, only FCI (KUKA's SDK examples play that part for the simulated FRI robot).
#![allow(missing_docs)]

use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;
use std::time::Duration;

use eda_franka_sim::task::served_urdf;
use eda_franka_sim::{serve_linked, Injection, SimFciConfig, SimFciReport};
use eda_sim::task::{simulator, start_configuration};
use eda_sim::TaskSpec;

/// The examples' binaries: franka-rs's source (where cargo keeps it) copied under target/,
/// made a workspace of its own and built offline with what cargo already fetched.
fn examples() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let source = franka_rs_source(&root);
        let work = std::env::var_os("CARGO_TARGET_DIR")
            .map(PathBuf::from)
            .unwrap_or_else(|| root.join("target"))
            .join("franka-rs-examples");
        let copy = work.join("src");
        let _ = std::fs::remove_dir_all(&copy);
        copy_dir(&source, &copy);
        // its own workspace (not eda's), resolved offline from eda's lock file: the versions
        // eda builds with, and nothing that is not already fetched. Its optional
        // `model-library` feature (libloading, to open Franka's shared model library) is
        // taken out of the manifest: eda never fetched it, and the examples do not use it.
        let toml = copy.join("Cargo.toml");
        let mut manifest_text = std::fs::read_to_string(&toml)
            .unwrap()
            .replace("model-library = [\"dep:libloading\"]\n", "")
            .replace(
                "[dependencies.libloading]\nversion = \"0.8\"\noptional = true\n",
                "",
            );
        assert!(
            !manifest_text.contains("libloading"),
            "franka-rs's manifest changed"
        );
        manifest_text.push_str("\n[workspace]\n");
        std::fs::write(&toml, manifest_text).unwrap();
        std::fs::copy(root.join("Cargo.lock"), copy.join("Cargo.lock")).unwrap();
        let build = Command::new(&cargo)
            .args([
                "build",
                "--offline",
                "--release",
                "--examples",
                "--manifest-path",
            ])
            .arg(&toml)
            .arg("--target-dir")
            .arg(work.join("target"))
            .output()
            .expect("cargo build");
        assert!(
            build.status.success(),
            "building franka-rs's examples: {}",
            String::from_utf8_lossy(&build.stderr)
        );
        work.join("target/release/examples")
    })
}

/// franka-rs's source as cargo unpacked it: the version of eda's Cargo.lock, under
/// `$CARGO_HOME/registry/src/<index>/`.
fn franka_rs_source(root: &Path) -> PathBuf {
    let lock = std::fs::read_to_string(root.join("Cargo.lock")).unwrap();
    let at = lock
        .find("name = \"franka-rs\"\nversion = \"")
        .expect("franka-rs in Cargo.lock");
    let from = at + "name = \"franka-rs\"\nversion = \"".len();
    let version = &lock[from..from + lock[from..].find('"').unwrap()];
    let home = std::env::var_os("CARGO_HOME")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(std::env::var_os("HOME").unwrap()).join(".cargo"));
    let registry = home.join("registry/src");
    std::fs::read_dir(&registry)
        .unwrap_or_else(|e| panic!("{}: {e}", registry.display()))
        .map(|e| e.unwrap().path().join(format!("franka-rs-{version}")))
        .find(|p| p.join("Cargo.toml").is_file())
        .unwrap_or_else(|| {
            panic!(
                "franka-rs {version} is not unpacked under {}",
                registry.display()
            )
        })
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let target = to.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &target);
        } else {
            std::fs::copy(e.path(), &target).unwrap();
        }
    }
}

/// The FR3 of task 1, served over FCI on loopback for `sessions` connections.
fn controller(
    sessions: usize,
    inject: Injection,
) -> (
    String,
    std::thread::JoinHandle<std::io::Result<SimFciReport>>,
) {
    let spec = TaskSpec::from_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../tasks/franka/task1_submovements.toml"
    ))
    .unwrap();
    let urdf = served_urdf(&spec).unwrap();
    let mut task = eda_sim::prepare(spec).unwrap();
    let q0 = start_configuration(&mut task).unwrap();
    let sim = simulator(&task, &q0).unwrap();
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let address = listener.local_addr().unwrap().to_string();
    let config = SimFciConfig {
        sessions: Some(sessions),
        accept_timeout: Some(Duration::from_secs(60)),
        inject,
        ..SimFciConfig::loopback(urdf)
    };
    let server = std::thread::spawn(move || serve_linked(listener, sim, &config, None));
    (address, server)
}

/// Run example `name` with `args`, FRANKA_REALTIME=ignore (no real-time kernel here).
fn example(name: &str, args: &[&str]) -> Output {
    Command::new(examples().join(name))
        .args(args)
        .env("FRANKA_REALTIME", "ignore")
        .output()
        .unwrap()
}

fn text(o: &Output) -> String {
    format!(
        "exit {:?}\nstdout:\n{}\nstderr:\n{}",
        o.status.code(),
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// Real-time sessions share two cores: one at a time.
static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

#[test]
fn franka_rs_echo_robot_state_reads_the_simulated_arm() {
    examples();
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let (address, server) = controller(1, Injection::default());
    let o = example("echo_robot_state", &[&address]);
    let robot = server.join().unwrap().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(out.matches("RobotState {").count(), 101, "{}", text(&o));
    assert!(out.contains("Done."), "{}", text(&o));
    // the states carry the simulated arm: its joint 4 (FR3 ready posture, -2.356 rad)
    assert!(out.contains("robot_mode: Idle"), "{}", text(&o));
    assert_eq!(robot.motions, 0, "{robot:?}");
}

#[test]
fn franka_rs_cartesian_impedance_example_drives_the_simulated_arm() {
    examples();
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let (address, server) = controller(1, Injection::default());
    let o = example(
        "cartesian_impedance_figure_eight",
        &[&address, "--duration", "12", "--period", "10", "--yes"],
    );
    let robot = server.join().unwrap().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("Finished after 12."), "{}", text(&o));
    assert!(!out.contains("deviation"), "{}", text(&o));
    assert_eq!((robot.motions, robot.reflexes.len()), (1, 0), "{robot:?}");
    assert!(robot.motion_cycles >= 11990, "{robot:?}");
    assert!(robot.lost_commands < 120, "{robot:?}");
    // The example's own account of how the arm followed its 80 mm figure eight (one lap in
    // 10 s, K = 200 N/m with critical damping): mostly the damper's force at the path's speed,
    // 2·√200 N·s/m × 0.05 m/s ≈ 1.4 N, i.e. 7 mm. Measured: p50 7 mm, max 22.4 mm.
    let figure = |key: &str| -> f64 {
        let at = out
            .find(key)
            .unwrap_or_else(|| panic!("{key}: {}", text(&o)))
            + key.len();
        out[at..]
            .split_whitespace()
            .next()
            .unwrap()
            .parse()
            .unwrap()
    };
    let (p50, max) = (figure("p50 "), figure("max "));
    assert!(
        p50 <= 8.0 && max <= 25.0,
        "p50 {p50} mm, max {max} mm\n{}",
        text(&o)
    );
    assert!(
        p50 >= 4.0,
        "the arm did not lag at all: p50 {p50} mm\n{}",
        text(&o)
    );
}

#[test]
fn after_a_reflex_franka_rs_error_recovery_restarts_the_robot() {
    examples();
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    // the first client stops answering after 1 s of its motion: the communication reflex;
    // the second clears it with FCI's automatic error recovery
    let (address, server) = controller(
        2,
        Injection {
            drop_commands_after: Some(1000),
        },
    );
    let first = example(
        "cartesian_impedance_figure_eight",
        &[&address, "--duration", "6", "--yes"],
    );
    assert!(!first.status.success(), "{}", text(&first));
    assert!(
        String::from_utf8_lossy(&first.stdout).contains("communication_constraints_violation"),
        "{}",
        text(&first)
    );
    let second = example("automatic_error_recovery", &[&address]);
    let robot = server.join().unwrap().unwrap();
    assert!(second.status.success(), "{}", text(&second));
    let out = String::from_utf8_lossy(&second.stdout);
    assert!(
        out.contains("robot mode before: Reflex")
            && out.contains("\"communication_constraints_violation\"")
            && out.contains("robot mode after: Idle, errors: []"),
        "{}",
        text(&second)
    );
    assert_eq!((robot.motions, robot.recoveries), (1, 1), "{robot:?}");
    assert_eq!(robot.reflexes.len(), 1, "{robot:?}");
}
