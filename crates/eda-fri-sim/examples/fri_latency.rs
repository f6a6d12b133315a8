//! Latency of the client's receive → decode → control → encode → send path over loopback at
//! 1 kHz, and the cycles the robot side counted as missed.
//!
//! `cargo run --release -p eda-fri-sim --example fri_latency -- [SECONDS] [--busy-poll] [--rt] [--view]`
//! (default 60 s):
//! the simulated FRI robot serves task 1 of the paper; the client runs the paper's controller.
//! For every control tick it takes the time from the monitoring datagram's arrival (`recv`
//! returning) to the command's `send` returning, and prints p50 / p99 / p99.9 / max. With
//! `--rt` both threads run under SCHED_FIFO with locked memory (`eda_fri::realtime`), as a
//! robot PC's control thread should; without, under the default scheduler. With `--busy-poll`
//! the client spins on its socket instead of sleeping in `recv`. Missed cycles are those the
//! robot side counted while the client ran (after it stops, the robot side sees the session
//! die, which is not counted). With `--view` the client also feeds a live view as `eda run
//! --view` does (each tick's row into the log and the view's [`eda::run::Watch`], before the
//! command is sent), and one viewer, a WebSocket client on a thread of its own, takes every
//! frame the view's server thread sends: the control loop's latency with the view's load on
//! the same two cores.

use std::time::Instant;

use eda::log::{Log, LogLayout, Quantity};
use eda::robot::{Robot, RobotState};
use eda::run::Watch;
use eda_fri::realtime::make_current_thread_realtime;
use eda_fri::{FriConfig, FriRobot};
use eda_fri_sim::{serve, SimFriConfig};
use eda_sim::task::simulator;
use eda_sim::TaskSpec;
use eda_task::build::phase_controller;
use eda_task::TaskCache;

/// The live view of `--view`, showing `spec`, with one viewer taking its frames; the viewer's
/// thread returns how many it got.
fn live_view(
    spec: &TaskSpec,
    model: &eda::Model,
) -> (
    eda_view::LiveView,
    std::sync::Arc<eda_view::Feed>,
    std::thread::JoinHandle<usize>,
) {
    let feed = std::sync::Arc::new(eda_view::Feed::new(20));
    let view = eda_view::LiveView::start("127.0.0.1:0".parse().unwrap(), feed.clone())
        .expect("the live view");
    view.show(eda_view::LiveTask::of(spec, model));
    let url = format!("ws://{}/live", view.addr());
    let viewer = std::thread::spawn(move || {
        let (mut ws, _) = tungstenite::connect(url).expect("the viewer connects");
        let mut frames = 0;
        while let Ok(m) = ws.read() {
            let tungstenite::Message::Text(text) = m else {
                continue;
            };
            let v: serde_json::Value = serde_json::from_str(&text).expect("JSON");
            frames += v["frames"].as_array().map_or(0, Vec::len);
            if v.get("end").is_some() {
                break;
            }
        }
        frames
    });
    (view, feed, viewer)
}

fn session(seconds: f64, realtime: bool, busy_poll: bool, with_view: bool) {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../tasks/task1_submovements.toml"
    );
    let spec = TaskSpec::from_file(path).expect("task 1");
    let mut task = eda_sim::prepare(spec.clone()).unwrap();
    let q0 = eda_sim::task::start_configuration(&mut task).unwrap();
    let model = task.model().clone();
    let sim = simulator(&task, &q0).expect("simulator");
    let mut client = FriRobot::bind(FriConfig {
        bind: "127.0.0.1:0".parse().unwrap(),
        busy_poll,
        ..Default::default()
    })
    .expect("bind");
    let config = SimFriConfig::loopback(client.local_addr().unwrap(), 1, seconds + 0.5);
    let view = with_view.then(|| live_view(&spec, &model));
    let feed = view.as_ref().map(|(_, feed, _)| feed.clone());
    let server = std::thread::spawn(move || {
        if realtime {
            if let Err(e) = make_current_thread_realtime(80) {
                eprintln!("robot side: {e}");
            }
        }
        serve(sim, &config).expect("serve")
    });
    let client_thread = std::thread::spawn(move || {
        if realtime {
            if let Err(e) = make_current_thread_realtime(90) {
                eprintln!("client: {e}");
            }
        }
        let q = client.wait_for_commanding().expect("commanding");
        let mut c =
            phase_controller(&spec, &model, 0, &q, &mut TaskCache::default()).expect("controller");
        let mut state = RobotState::new(7);
        let mut est = eda::control::VelocityEstimator::new(7, 0.001, 1.0).unwrap();
        let ticks = (seconds * 1000.0) as usize;
        let mut lat = Vec::with_capacity(ticks);
        let mut compute = Vec::with_capacity(ticks);
        let mut tau = [0.0; 7];
        // the rows the watch reads, as the run loop logs them
        let mut quantities = vec![Quantity::Time, Quantity::Phase];
        quantities.extend((0..7).map(Quantity::JointPosition));
        let mut log = Log {
            layout: LogLayout::from_quantities(&quantities),
            data: Vec::with_capacity(ticks * 9),
        };
        let start = Instant::now();
        for k in 0..ticks {
            if let Err(f) = client.read(&mut state) {
                println!(
                    "  the session ended at tick {k}: {f} ({})",
                    client.report().ended.as_deref().unwrap_or("?")
                );
                break;
            }
            let qd = est.update(&state.q);
            tau.copy_from_slice(c.step(k as f64 * 1e-3, &state.q, qd));
            if let Some(feed) = &feed {
                log.data.push(state.time_s);
                log.data.push(0.0);
                log.data.extend_from_slice(&state.q);
                feed.tick(&log);
            }
            if client.command(&tau).is_err() {
                break;
            }
            if let (Some(l), Some(c)) = (client.last_latency(), client.last_compute()) {
                lat.push(l.as_secs_f64() * 1e6);
                compute.push(c.as_secs_f64() * 1e6);
            }
        }
        eprintln!("{:.1} s of wall time", start.elapsed().as_secs_f64());
        (lat, compute)
    });
    let (mut lat, mut compute) = client_thread.join().unwrap();
    let report = server.join().unwrap();
    if let Some((view, feed, viewer)) = view {
        view.finish();
        println!(
            "live view: {} frames to one viewer, {} samples dropped",
            viewer.join().unwrap(),
            feed.dropped()
        );
    }
    // the client answered active cycles 0..=ticks (wait_for_commanding answers cycle 0)
    let ran = lat.len() as u64 + 1;
    let missed: Vec<u64> = report
        .missed_cycles
        .iter()
        .copied()
        .filter(|c| *c < ran)
        .collect();
    let stats = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        let p = |q: f64| v[((v.len() as f64 - 1.0) * q).round() as usize];
        format!(
            "p50 {:.1} µs, p99 {:.1} µs, p99.9 {:.1} µs, max {:.1} µs",
            p(0.5),
            p(0.99),
            p(0.999),
            v[v.len() - 1]
        )
    };
    let mode = match (realtime, busy_poll) {
        (true, true) => "SCHED_FIFO, memory locked, busy-polling",
        (true, false) => "SCHED_FIFO, memory locked",
        (false, true) => "default scheduler, busy-polling",
        (false, false) => "default scheduler",
    };
    let view = if with_view {
        ", live view with one viewer"
    } else {
        ""
    };
    println!(
        "{} ticks at 1 kHz over loopback ({mode}{view}):\n  receive→send returned: {}\n  receive→send called (decode, control, encode): {}\n  missed cycles while the client ran (robot side): {} {:?}",
        lat.len(),
        stats(&mut lat),
        stats(&mut compute),
        missed.len(),
        missed
    );
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let seconds: f64 = args.iter().find_map(|s| s.parse().ok()).unwrap_or(60.0);
    let rt = args.iter().any(|a| a == "--rt");
    let busy = args.iter().any(|a| a == "--busy-poll");
    let view = args.iter().any(|a| a == "--view");
    session(seconds, rt, busy, view);
}
