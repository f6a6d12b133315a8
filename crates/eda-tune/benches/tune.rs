#![allow(missing_docs)]
//! One evaluation of paper task 3 by `eda tune` (parse, validate, settle, 18 s of simulation,
//! metrics; no figures), and a sweep of 8 on all cores.

use criterion::{criterion_group, criterion_main, Criterion};
use eda_task::TaskSpec;
use eda_tune::{search, Constraint, Method, Problem, Shard, Vary};

fn task3() -> Problem {
    let path = std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../tasks"))
        .join("task3_draw_erase.toml");
    let spec = TaskSpec::from_file(path).unwrap();
    Problem::new(
        spec,
        vec![Vary::parse("phases[draw].position[0].stiffness=300..2000:log").unwrap()],
        vec![eda_tune::Objective::parse("draw.ink_to_demo_mean_mm").unwrap()],
        vec![Constraint::parse("draw.contact_force_mean_n=3..15").unwrap()],
    )
    .unwrap()
}

fn bench(c: &mut Criterion) {
    let problem = task3();
    let mut g = c.benchmark_group("tune");
    g.sample_size(10);
    g.bench_function("task3 one evaluation", |b| {
        b.iter(|| std::hint::black_box(problem.evaluate(0, &[400.0])))
    });
    let points = search::candidates(Method::Grid, 1, 8, 0);
    g.bench_function("task3 sweep of 8 on all cores", |b| {
        b.iter(|| std::hint::black_box(search::sweep(&problem, &points, Shard::ALL, &|| {})))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
