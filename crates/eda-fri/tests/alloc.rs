//! The client's receive → decode → control → encode → send path allocates nothing.
#![allow(missing_docs)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use eda::control::VelocityEstimator;
use eda::robot::{Robot, RobotState};
use eda_fri::sim_robot::{serve, Injection, SimFriConfig};
use eda_fri::{ClientCommandMode, FriConfig, FriRobot};
use eda_sim::runner::{phase_controller, prepare, simulator};
use eda_sim::task::TaskSpec;

struct Counting;
thread_local! { static COUNT: Cell<usize> = const { Cell::new(0) }; }

// SAFETY: forwards to the system allocator; only counts (per thread).
#[allow(unsafe_code)]
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        let _ = COUNT.try_with(|c| c.set(c.get() + 1));
        System.alloc(l)
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        System.dealloc(p, l)
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        let _ = COUNT.try_with(|c| c.set(c.get() + 1));
        System.realloc(p, l, n)
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn the_fri_control_tick_allocates_nothing() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../tasks/task1_submovements.toml"
    );
    let mut spec = TaskSpec::from_file(path).unwrap();
    spec.control_period_s = 0.003;
    let (model, q0) = prepare(&spec).unwrap();
    let sim = simulator(&spec, &model, &q0).unwrap();
    let mut client = FriRobot::bind(FriConfig {
        bind: "127.0.0.1:0".parse().unwrap(),
        period_s: 0.003,
        ..Default::default()
    })
    .unwrap();
    let config = SimFriConfig {
        client: client.local_addr().unwrap(),
        bind: "127.0.0.1:0".parse().unwrap(),
        send_period_ms: 3,
        receive_multiplier: 1,
        monitoring_s: 0.1,
        commanding_wait_s: 0.03,
        active_s: 1.5,
        client_command_mode: ClientCommandMode::Torque,
        inject: Injection::default(),
    };
    let server = std::thread::spawn(move || serve(sim, &config).unwrap());
    let q = client.wait_for_commanding().unwrap();
    let mut c = phase_controller(&spec, &model, 0, &q).unwrap();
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
    let before = COUNT.with(|c| c.get());
    for k in 10..300 {
        tick(k, &mut client);
    }
    let allocations = COUNT.with(|c| c.get()) - before;
    drop(client);
    server.join().unwrap();
    assert_eq!(allocations, 0, "allocations in 290 FRI control ticks");
}
