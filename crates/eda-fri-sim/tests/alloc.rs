//! The client's receive → decode → control → encode → send path allocates nothing.
#![allow(missing_docs)]

use eda::control::VelocityEstimator;
use eda::robot::{Robot, RobotState};
use eda_fri::{FriConfig, FriRobot};
use eda_fri_sim::{serve, SimFriConfig};
use eda_sim::task::simulator;
use eda_sim::TaskSpec;
use eda_task::build::phase_controller;
use eda_task::TaskCache;

use eda_testing::allocations_in;

#[test]
fn the_fri_control_tick_allocates_nothing() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../tasks/task1_submovements.toml"
    );
    let mut spec = TaskSpec::from_file(path).unwrap();
    spec.control_period_s = 0.003;
    let mut task = eda_sim::prepare(spec.clone()).unwrap();
    let q0 = eda_sim::task::start_configuration(&mut task).unwrap();
    let model = task.model().clone();
    let sim = simulator(&task, &q0).unwrap();
    let mut client = FriRobot::bind(FriConfig {
        bind: "127.0.0.1:0".parse().unwrap(),
        period_s: 0.003,
        ..Default::default()
    })
    .unwrap();
    let config = SimFriConfig::loopback(client.local_addr().unwrap(), 3, 1.5);
    let server = std::thread::spawn(move || serve(sim, &config).unwrap());
    let q = client.wait_for_commanding().unwrap();
    let mut c = phase_controller(&spec, &model, 0, &q, &mut TaskCache::default()).unwrap();
    let mut state = RobotState::new(7);
    let mut est = VelocityEstimator::new(7, 0.003, 1.0).unwrap();
    let mut tau = [0.0; 7];
    let mut tick = |k: usize, client: &mut FriRobot| {
        client.read(&mut state).unwrap();
        let qd = est.update(&state.q);
        tau.copy_from_slice(c.step(k as f64 * 0.003, &state.q, qd));
        client.command(&tau).unwrap();
    };
    for k in 0..10 {
        tick(k, &mut client);
    }
    let allocations = allocations_in(|| {
        for k in 10..300 {
            tick(k, &mut client);
        }
    });
    drop(client);
    server.join().unwrap();
    assert_eq!(allocations, 0, "allocations in 290 FRI control ticks");
}
