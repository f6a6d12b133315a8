#![allow(missing_docs)]
//! One closed-loop evaluation of a 10 s log at a 3 ms period, and a fit of 15 such logs
//! (armature, viscous friction, payload: 15 parameters).

use criterion::{criterion_group, criterion_main, Criterion};
use eda_calibrate::{fit, FitOptions, Measurement, Param, Weights};
use eda_sim::TaskSpec;
use eda_task::TaskOptions;

fn task(k: usize) -> TaskSpec {
    let a = 0.2 + 0.01 * k as f64;
    let text = format!(
        r#"
name = "excite"
control_period_s = 0.003
[robot]
initial_q_rad = [0.0, 0.6, 0.0, -1.4, 0.0, 0.9, 0.0]
[[phases]]
name = "move"
duration_s = 10.0
[[phases.joint_impedance]]
stiffness = 80.0
damping = 6.0
moves = [
  {{ start_s = 0.5, duration_s = 2.0, amplitude_rad = [{a}, 0.2, -{a}, 0.3, 0.2, -0.2, {a}] }},
  {{ start_s = 4.0, duration_s = 2.0, amplitude_rad = [-{a}, -0.2, {a}, -0.3, -0.2, 0.2, -{a}] }},
]
"#
    );
    TaskSpec::from_toml(&text, "excite.toml").unwrap()
}

fn measured(k: usize) -> Measurement {
    let mut truth = task(k);
    truth.environment.sim.armature_scale = Some(vec![0.6; 7]);
    truth.environment.sim.joint_viscous_friction = Some(vec![2.0, 2.0, 2.0, 2.0, 0.0, 0.0, 0.0]);
    let run = eda_sim::prepare(truth.clone())
        .and_then(|t| eda_sim::run_task(&t, &TaskOptions::default()))
        .unwrap();
    let mut log = run.log;
    let w = log.layout.names().len();
    log.data = log.data.chunks(w).step_by(5).flatten().copied().collect();
    Measurement::from_log(task(k), &log).unwrap()
}

fn bench(c: &mut Criterion) {
    let mut params = Param::group("armature", 7).unwrap();
    params.extend(Param::group("viscous", 7).unwrap());
    params.extend(Param::group("payload", 7).unwrap());
    let one = measured(0);
    let x = vec![1.0; params.len()];
    let mut g = c.benchmark_group("calibrate");
    g.sample_size(10);
    g.bench_function("one evaluation of a 10 s log at 3 ms", |b| {
        b.iter(|| std::hint::black_box(one.fit_residuals(&params, &x, &Weights::default())))
    });
    let logs: Vec<Measurement> = (0..15).map(measured).collect();
    g.bench_function("fit of 15 such logs", |b| {
        b.iter(|| {
            std::hint::black_box(
                fit(
                    &logs,
                    &params,
                    &FitOptions {
                        max_iterations: 30,
                        ..FitOptions::default()
                    },
                )
                .unwrap(),
            )
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
