#![allow(missing_docs)]
//! One control tick (FK + Jacobians + the three impedances), 1 ms of simulated robot time with
//! the pen pressed on the table, and the whole of task 3 (drawing + erasing, 18 s at 1 kHz).

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use eda::primitives::{Basis, Submovement, VirtualTrajectory};
use eda::robot::{Robot, RobotState};
use eda_sim::TaskSpec;
use eda_sim::{SimConfig, SimRobot, Table, Tool};
use eda_task::build::phase_controller;
use eda_task::{TaskCache, TaskOptions};
use eda_testing::pen_rig;
use nalgebra::Vector3;

fn bench(c: &mut Criterion) {
    let q0 = [0.0, 0.7, 0.0, -1.5, 0.0, 0.94, 0.0];
    let (model, pen, x, mut ctrl) = pen_rig(&q0, |x| {
        let mut x0 = VirtualTrajectory::starting_at(x.translation - Vector3::z() * 0.02);
        x0.add(
            Submovement::displacement(Vector3::new(0.05, 0.02, 0.0), 0.0, 1e6, Basis::MinimumJerk)
                .unwrap(),
        );
        x0
    });
    let qd = [0.1, -0.2, 0.1, 0.05, -0.1, 0.2, 0.3];
    let mut k = 0u64;
    c.bench_function("control_step_iiwa14_joint_position_orientation", |b| {
        b.iter(|| {
            k += 1;
            black_box(ctrl.step(black_box(k as f64 * 1e-6), black_box(&q0), black_box(&qd))[0])
        })
    });
    // the pen pressed 2 cm into its target below the table: about 8 N of contact
    let table = Table {
        height_m: x.translation.z,
        ..Default::default()
    };
    let mut sim = SimRobot::new(
        model.clone(),
        &q0,
        SimConfig {
            table: Some(table),
            ..Default::default()
        },
    )
    .unwrap();
    sim.set_tool(pen, Tool::Pen);
    let mut state = RobotState::new(7);
    let mut tau = [0.0; 7];
    for _ in 0..2000 {
        sim.read(&mut state).unwrap();
        tau.copy_from_slice(ctrl.step(state.time_s, &state.q, &[0.0; 7]));
        sim.command(&tau).unwrap();
    }
    assert!(sim.contact_force().z > 1.0, "pen pressed");
    c.bench_function("sim_1ms_pen_pressed_on_table", |b| {
        b.iter(|| {
            sim.command(black_box(&tau)).unwrap();
        })
    });
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../tasks/task3_draw_erase.toml"
    );
    let spec = TaskSpec::from_file(path).unwrap();
    let mut g = c.benchmark_group("task3");
    g.sample_size(10);
    g.bench_function("whole_task3_draw_erase_18s", |b| {
        b.iter(|| {
            black_box(
                eda_sim::prepare(spec.clone())
                    .and_then(|t| eda_sim::run_task(&t, &TaskOptions::default()))
                    .unwrap()
                    .log
                    .rows(),
            )
        })
    });
    // the same with the counters a progress display reads (a relaxed store per tick)
    let counted = TaskOptions {
        progress: Some(std::sync::Arc::new(eda_task::runner::Progress::default())),
        ..TaskOptions::default()
    };
    g.bench_function("whole_task3_draw_erase_18s_with_progress", |b| {
        b.iter(|| {
            black_box(
                eda_sim::prepare(spec.clone())
                    .and_then(|t| eda_sim::run_task(&t, &counted))
                    .unwrap()
                    .log
                    .rows(),
            )
        })
    });
    // what a phase change costs between two ticks on a real robot: building the erase phase's
    // controller (a reversed DMP and an oscillation) with the task's DMPs prepared, and without
    let mut task = eda_sim::prepare(spec.clone()).unwrap();
    let q0 = eda_sim::task::start_configuration(&mut task).unwrap();
    let model = task.model().clone();
    let mut cache = task.cache().clone();
    g.bench_function("build_erase_controller_prepared", |b| {
        b.iter(|| {
            let c = phase_controller(&spec, &model, 1, &q0, &mut cache);
            black_box(c.unwrap())
        })
    });
    g.bench_function("build_erase_controller_from_scratch", |b| {
        b.iter(|| {
            let mut fresh = TaskCache::default();
            let c = phase_controller(&spec, &model, 1, &q0, &mut fresh);
            black_box(c.unwrap())
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
