//! `eda sim-robot`: serve a task's simulated robot over FRI (the robot side), as a KUKA
//! controller does: from its FRI port, at its own period, stopping at the arm's limits; or,
//! with `--fci`, over FCI as a Franka controller does (its command port 1337, 1 kHz, reflexes).

use std::net::SocketAddr;
use std::path::PathBuf;

use anyhow::{anyhow, Context};
use eda_fri::ClientCommandMode;
use eda_fri_sim::task::{serve_task, ServeOptions};

use crate::output::{load, task_error};
use crate::Failure;

/// Arguments of `eda sim-robot`.
#[derive(clap::Args)]
pub struct SimRobotArgs {
    /// The task whose world to simulate (robot, tools, table; the settled start).
    task: PathBuf,
    /// Serve FCI (a simulated Franka controller: `eda run --robot franka:HOST` and
    /// franka-rs or libfranka clients connect to `--bind`) instead of FRI.
    #[arg(long)]
    fci: bool,
    /// Over FCI: serve this many client connections, then end (default: until stopped).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=1_000_000))]
    sessions: Option<u64>,
    /// Where the FRI client listens (ADDR:PORT; default 127.0.0.1:30201). FRI only.
    #[arg(long)]
    client: Option<SocketAddr>,
    /// The robot side's address and port: over FRI the one it sends from (a KUKA
    /// controller's FRI port is 30200; on one host give the client another port; default
    /// 0.0.0.0:30200), over FCI where its command connection listens (default 0.0.0.0:1337).
    #[arg(long)]
    bind: Option<SocketAddr>,
    /// Send period (ms, 1 to 100; default 1); the simulated robot's time follows it. FRI only
    /// (FCI runs at 1 kHz).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=100))]
    period_ms: Option<u32>,
    /// How long to stay in COMMANDING_ACTIVE (s, default 60). FRI only.
    #[arg(long, allow_negative_numbers = true)]
    active_s: Option<f64>,
    /// The robot application's client command mode (wrench is refused: not simulated);
    /// default the task's actuation's. FRI only.
    #[arg(long, value_enum)]
    mode: Option<Mode>,
    /// Start at this joint configuration (rad, comma-separated) instead of the task's
    /// settled start.
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
    start_q: Option<Vec<f64>>,
    /// Write the session's log (one row per cycle) into this folder (default out/sim-robot).
    /// FRI only.
    #[arg(long)]
    out: Option<PathBuf>,
    /// TORQUE mode: the stiffness of the robot application's joint impedance under the
    /// overlay (N·m/rad, 0 to 5000; one value, or one per joint), added to the client's
    /// torque about the joint position it sends, as KUKA's controller adds it. Default 0, as
    /// in robot/kuka's application. FRI only.
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
    joint_stiffness: Option<Vec<f64>>,
    /// TORQUE mode: that joint impedance's damping ratio (KUKA's: 0.1 to 1; one value, or
    /// one per joint; default 0.7, no effect at stiffness 0). FRI only.
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
    joint_damping: Option<Vec<f64>>,
}

/// FRI's client command modes, as `--mode` names them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
enum Mode {
    /// Joint torques (beside the joint positions the drives hold).
    Torque,
    /// Joint positions.
    Position,
    /// A Cartesian wrench (not simulated: refused).
    Wrench,
}

/// `eda sim-robot`: exit 1 when a limit stopped the robot or no client ever answered.
pub fn sim_robot(a: &SimRobotArgs) -> Result<(), Failure> {
    if a.fci {
        return sim_fci(a);
    }
    if a.sessions.is_some() {
        return Err(Failure::Input(anyhow!(
            "--sessions is for --fci (an FRI robot serves one session)"
        )));
    }
    let active_s = a.active_s.unwrap_or(60.0);
    if !(active_s.is_finite() && active_s > 0.0) {
        return Err(Failure::Input(anyhow!(
            "--active-s {active_s} must be positive"
        )));
    }
    let out = a.out.clone().unwrap_or_else(|| "out/sim-robot".into());
    let bind = a
        .bind
        .unwrap_or_else(|| "0.0.0.0:30200".parse().expect("valid"));
    let client = a
        .client
        .unwrap_or_else(|| "127.0.0.1:30201".parse().expect("valid"));
    let mode = match a.mode {
        None => None,
        Some(Mode::Torque) => Some(ClientCommandMode::Torque),
        Some(Mode::Position) => Some(ClientCommandMode::Position),
        Some(Mode::Wrench) => {
            return Err(Failure::Input(anyhow!(
                "--mode wrench: the WRENCH client command mode is not simulated; use torque or position"
            )))
        }
    };
    let mut task = eda_sim::prepare(load(&a.task, None)?).map_err(task_error)?;
    let defaults = eda_fri_sim::JointImpedance::default();
    let joint_impedance = eda_fri_sim::JointImpedance {
        stiffness_nm_per_rad: a
            .joint_stiffness
            .clone()
            .unwrap_or(defaults.stiffness_nm_per_rad),
        damping_ratio: a.joint_damping.clone().unwrap_or(defaults.damping_ratio),
    };
    if a.joint_stiffness.is_some() || a.joint_damping.is_some() {
        let torque = mode.unwrap_or(eda_fri::task::command_mode(task.spec().actuation))
            == ClientCommandMode::Torque;
        if !torque {
            return Err(Failure::Input(anyhow!(
                "--joint-stiffness and --joint-damping set the joint impedance under a TORQUE \
                 overlay; this session runs POSITION mode"
            )));
        }
        // the values' bounds, before anything is served
        let n = task.model().dof();
        joint_impedance
            .gains(&vec![1.0; n])
            .map_err(|e| Failure::Input(anyhow!("--joint-stiffness / --joint-damping: {e}")))?;
    }
    // the session log goes where no input is (checked before the session, not after)
    let path = out.join("session.csv");
    crate::output::not_an_input(&task.spec().inputs(), "the session log", &path)?;
    let options = ServeOptions {
        client,
        bind,
        period_ms: a.period_ms.unwrap_or(1),
        active_s,
        mode,
        start_q: a.start_q.clone(),
        stop: eda_fri_sim::Stop(Some(crate::output::stop_flag())),
        joint_impedance,
    };
    let report = serve_task(&mut task, &options)
        .map_err(task_error)?
        .map_err(|e| Failure::Run(anyhow!("simulated FRI robot on {bind}: {e}")))?;
    crate::output::out_dir(&out)?;
    let file = eda::output::create_fresh(&path)
        .with_context(|| format!("cannot write {}", path.display()))?;
    report
        .log
        .write_csv(std::io::BufWriter::new(file))
        .with_context(|| format!("writing {}", path.display()))?;
    println!(
        "session ended: {} ({} active cycles, {} missed replies)",
        report.ended, report.active_cycles, report.missed
    );
    let q: Vec<String> = report.final_q.iter().map(|q| format!("{q:.4}")).collect();
    println!("final joint positions (rad): [{}]", q.join(", "));
    println!("session log: {}", path.display());
    if crate::signals::received() {
        return Err(Failure::Interrupted(anyhow!(
            "stopped by {}; the session log is in {}",
            crate::signals::name(),
            path.display()
        )));
    }
    if let Some(limit) = &report.limit {
        return Err(Failure::Run(anyhow!("the robot stopped: {limit}")));
    }
    if !report.answered {
        return Err(Failure::Run(anyhow!("no client answered at {client}")));
    }
    Ok(())
}

/// `eda sim-robot --fci`: exit 1 when a reflex stopped a motion.
fn sim_fci(a: &SimRobotArgs) -> Result<(), Failure> {
    for (given, flag) in [
        (a.client.is_some(), "--client"),
        (a.period_ms.is_some(), "--period-ms"),
        (a.active_s.is_some(), "--active-s"),
        (a.mode.is_some(), "--mode"),
        (a.out.is_some(), "--out"),
        (a.joint_stiffness.is_some(), "--joint-stiffness"),
        (a.joint_damping.is_some(), "--joint-damping"),
    ] {
        if given {
            return Err(Failure::Input(anyhow!(
                "{flag} is for FRI: a simulated Franka controller runs 1 kHz torque control \
                 until its clients are done (--sessions) or it is stopped"
            )));
        }
    }
    let bind = a
        .bind
        .unwrap_or_else(|| "0.0.0.0:1337".parse().expect("valid"));
    let mut task = eda_sim::prepare(load(&a.task, None)?).map_err(task_error)?;
    let options = eda_franka_sim::task::ServeOptions {
        bind,
        sessions: a.sessions.map(|k| k as usize),
        start_q: a.start_q.clone(),
        stop: eda_franka_sim::Stop(Some(crate::output::stop_flag())),
    };
    println!(
        "simulated Franka controller for '{}' on {bind} (FCI; Ctrl-C stops)",
        task.spec().name
    );
    let report = eda_franka_sim::task::serve_task(&mut task, &options)
        .map_err(task_error)?
        .map_err(|e| Failure::Run(anyhow!("simulated Franka controller on {bind}: {e}")))?;
    println!(
        "served {} connection(s), {} motion(s), {} motion cycles, {} commands lost; last: {}",
        report.sessions, report.motions, report.motion_cycles, report.lost_commands, report.ended
    );
    for r in &report.refused {
        println!("refused: {r}");
    }
    let q: Vec<String> = report.final_q.iter().map(|q| format!("{q:.4}")).collect();
    println!("final joint positions (rad): [{}]", q.join(", "));
    if crate::signals::received() {
        return Err(Failure::Interrupted(anyhow!(
            "stopped by {}",
            crate::signals::name()
        )));
    }
    if !report.reflexes.is_empty() {
        return Err(Failure::Run(anyhow!(
            "the robot stopped: {}",
            report.reflexes.join("; ")
        )));
    }
    Ok(())
}
