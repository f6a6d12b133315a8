//! Running task files over FRI: on a real KUKA robot, or against the simulated FRI robot.

use std::net::SocketAddr;

use anyhow::anyhow;
use eda::control::{Guarded, Limits};
use eda::run::{run, Log, RunOptions, VelocitySource};
use eda_fri::sim_robot::{serve, Injection, SimFriConfig, SimFriReport};
use eda_fri::{FriConfig, FriRobot};
use eda_sim::runner::{
    build_model, log_metrics, phase_controller, prepare, replay_frames, simulator, PhaseResult,
    TaskRun,
};
use eda_sim::task::TaskSpec;

use crate::Failure;

/// Which robot.
pub enum Target {
    /// A robot over FRI; the client binds this address.
    Real(SocketAddr),
    /// The simulated FRI robot on loopback.
    Sim,
}

/// Parse `fri`, `fri:ADDR:PORT` or `fri-sim`.
pub fn target(s: &str) -> Result<Target, Failure> {
    match s {
        "fri-sim" => Ok(Target::Sim),
        "fri" => Ok(Target::Real("0.0.0.0:30200".parse().expect("valid"))),
        other => match other.strip_prefix("fri:") {
            Some(addr) => addr.parse().map(Target::Real).map_err(|e| {
                Failure::Input(anyhow!("--robot {other}: '{addr}' is not ADDR:PORT ({e})"))
            }),
            None => Err(Failure::Input(anyhow!(
                "--robot '{other}': expected sim, fri, fri:ADDR:PORT or fri-sim"
            ))),
        },
    }
}

fn task_error(e: eda_sim::task::TaskError) -> Failure {
    Failure::Input(anyhow!("{e}"))
}

/// Serve a task's simulated world over FRI until the session ends.
pub fn serve_task(
    spec: &TaskSpec,
    client: SocketAddr,
    period_ms: u32,
    active_s: f64,
) -> Result<SimFriReport, Failure> {
    let (model, q0) = prepare(spec).map_err(task_error)?;
    let sim = simulator(spec, &model, &q0).map_err(task_error)?;
    let config = SimFriConfig {
        client,
        bind: "0.0.0.0:0".parse().expect("valid"),
        send_period_ms: period_ms,
        receive_multiplier: 1,
        monitoring_s: 0.1,
        commanding_wait_s: 0.03,
        active_s,
        inject: Injection::default(),
    };
    serve(sim, &config).map_err(|e| Failure::Run(anyhow!("simulated FRI robot: {e}")))
}

/// Run every phase of a task over one FRI session. Controllers are built from the measured pose
/// when commanding starts, so the first virtual pose must be near the robot (the task's
/// `max_start_jump_m`) or bridged (`bridge_s`).
pub fn run_over_fri(spec: &TaskSpec, target: &Target, time_scale: f64) -> Result<TaskRun, Failure> {
    let model = build_model(spec).map_err(task_error)?;
    let period_ms = (spec.control_period_s * 1e3).round().max(1.0) as u32;
    let bind = match target {
        Target::Real(a) => *a,
        Target::Sim => "127.0.0.1:0".parse().expect("valid"),
    };
    let mut client = FriRobot::bind(FriConfig {
        bind,
        joints: model.dof(),
        period_s: period_ms as f64 * 1e-3,
        ..Default::default()
    })
    .map_err(|e| Failure::Input(anyhow!("cannot bind {bind}: {e}")))?;
    let total: f64 = spec.phases.iter().map(|p| p.duration_s * time_scale).sum();
    let server = match target {
        Target::Real(_) => None,
        Target::Sim => {
            let client_addr = client.local_addr().map_err(|e| Failure::Run(e.into()))?;
            let (m, q0) = prepare(spec).map_err(task_error)?;
            let sim = simulator(spec, &m, &q0).map_err(task_error)?;
            let config = SimFriConfig {
                client: client_addr,
                bind: "127.0.0.1:0".parse().expect("valid"),
                send_period_ms: period_ms,
                receive_multiplier: 1,
                monitoring_s: 0.1,
                commanding_wait_s: 0.03,
                active_s: total + 1.0,
                inject: Injection::default(),
            };
            Some(std::thread::spawn(move || serve(sim, &config)))
        }
    };
    let start_q = client
        .wait_for_commanding()
        .map_err(|f| Failure::Run(anyhow!("no FRI session reached COMMANDING_ACTIVE: {f}")))?;
    let mut robot =
        Guarded::new(client, Limits::from_model(&model)).map_err(|e| Failure::Run(e.into()))?;
    let mut log = Log::default();
    let mut phases = Vec::new();
    let mut fault = None;
    let mut q_now = start_q.clone();
    for (i, phase) in spec.phases.iter().enumerate() {
        let mut c = phase_controller(spec, &model, i, &q_now).map_err(task_error)?;
        match phase.bridge_s {
            Some(b) => c
                .bridge_from(
                    0.0,
                    &q_now,
                    b,
                    nalgebra::Vector3::new(0.0, 0.0, phase.bridge_lift_m),
                )
                .map_err(|e| Failure::Input(e.into()))?,
            None => c
                .check_continuity(0.0, &q_now, phase.max_start_jump_m, 0.35, 0.35)
                .map_err(|e| Failure::Input(anyhow!("phases[{i}]: {e}")))?,
        }
        if log.columns.is_empty() {
            log = Log::for_run(&c, &robot);
        }
        let row0 = log.rows();
        let opts = RunOptions {
            duration_s: phase.duration_s * time_scale,
            phase: i,
            velocity: VelocitySource::FiniteDifference {
                alpha: spec.velocity_filter_alpha,
            },
        };
        let out = run(&mut robot, &mut c, &opts, &mut log).map_err(|e| Failure::Input(e.into()))?;
        let t = |k: usize| log.row(k)[0];
        let span = if log.rows() > row0 {
            (t(row0), t(log.rows() - 1))
        } else {
            (0.0, 0.0)
        };
        phases.push(PhaseResult {
            name: phase.name.clone(),
            span_s: span,
            rows: (row0, log.rows()),
            metrics: log_metrics(&log, row0, log.rows(), false),
        });
        if log.rows() > 0 {
            let q0 = log.index("q1_rad").expect("q columns");
            q_now = log.row(log.rows() - 1)[q0..q0 + model.dof()].to_vec();
        }
        if let Some(f) = out.fault {
            fault = Some((f, out.end_time_s));
            break;
        }
    }
    drop(robot);
    if let Some(h) = server {
        let _ = h.join();
    }
    let stride = (0.02 / spec.control_period_s).round().max(1.0) as usize;
    Ok(TaskRun {
        name: spec.name.clone(),
        replay: replay_frames(&model, &log, stride),
        log,
        start_q,
        phases,
        fault,
        demonstrations: Vec::new(),
        reproductions: Vec::new(),
        ink_after_phase: Vec::new(),
        replay_stride: stride,
    })
}
