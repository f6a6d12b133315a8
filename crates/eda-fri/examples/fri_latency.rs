//! Latency of the client's receive → compute → send path over loopback at 1 kHz.
//!
//! `cargo run --release -p eda-fri --example fri_latency -- [SECONDS]` (default 60): the
//! simulated FRI robot serves task 1 of the paper; the client runs the paper's controller. For
//! every control tick it measures the time from the monitoring message's arrival (read returns)
//! to the command's send returning, and prints p50 / p99 / p99.9 / max and the missed cycles.

use std::time::Instant;

use eda::robot::{Robot, RobotState};
use eda_fri::sim_robot::{serve, Injection, SimFriConfig};
use eda_fri::{FriConfig, FriRobot};
use eda_sim::runner::{phase_controller, prepare, simulator};
use eda_sim::task::TaskSpec;

fn main() {
    let seconds: f64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(60.0);
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../tasks/task1_submovements.toml"
    );
    let spec = TaskSpec::from_file(path).expect("task 1");
    let (model, q0) = prepare(&spec).expect("settles");
    let sim = simulator(&spec, &model, &q0).expect("simulator");
    let mut client = FriRobot::bind(FriConfig {
        bind: "127.0.0.1:0".parse().unwrap(),
        ..Default::default()
    })
    .expect("bind");
    let config = SimFriConfig {
        client: client.local_addr().unwrap(),
        bind: "127.0.0.1:0".parse().unwrap(),
        send_period_ms: 1,
        receive_multiplier: 1,
        monitoring_s: 0.1,
        commanding_wait_s: 0.03,
        active_s: seconds + 0.5,
        inject: Injection::default(),
    };
    let server = std::thread::spawn(move || serve(sim, &config).expect("serve"));
    let q = client.wait_for_commanding().expect("commanding");
    let mut c = phase_controller(&spec, &model, 0, &q).expect("controller");
    let mut state = RobotState::new(7);
    let mut est = eda::control::VelocityEstimator::new(7, 0.001, 1.0).unwrap();
    let ticks = (seconds * 1000.0) as usize;
    let mut lat = Vec::with_capacity(ticks);
    let mut tau = [0.0; 7];
    for k in 0..ticks {
        if client.read(&mut state).is_err() {
            eprintln!("session ended at tick {k}");
            break;
        }
        let t0 = Instant::now();
        let qd = est.update(&state.q);
        tau.copy_from_slice(c.step(k as f64 * 1e-3, &state.q, qd));
        if client.command(&tau).is_err() {
            break;
        }
        lat.push(t0.elapsed().as_secs_f64() * 1e6);
    }
    drop(client);
    let report = server.join().unwrap();
    lat.sort_by(f64::total_cmp);
    let p = |q: f64| lat[((lat.len() as f64 - 1.0) * q).round() as usize];
    println!("{} ticks at 1 kHz over loopback: receive→send latency p50 {:.1} µs, p99 {:.1} µs, p99.9 {:.1} µs, max {:.1} µs; missed cycles (robot side) {}", lat.len(), p(0.5), p(0.99), p(0.999), lat[lat.len() - 1], report.missed);
}
