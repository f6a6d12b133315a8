#![allow(missing_docs)]
//! One evaluation of paper task 3 by `eda tune` (parse, validate, settle, 18 s of simulation,
//! metrics; no figures), one whose candidates share the settle (the erasing phase varied), and
//! a sweep of 8 on all cores.

use criterion::{criterion_group, criterion_main, Criterion};
use eda_sim::TaskSpec;
use eda_tune::{search, Constraint, Method, Problem, Shard, Vary};

fn task3(vary: &str) -> Problem {
    let path = std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../tasks"))
        .join("task3_draw_erase.toml");
    let spec = TaskSpec::from_file(path).unwrap();
    Problem::new(
        spec,
        vec![Vary::parse(vary).unwrap()],
        vec![eda_tune::Objective::parse("draw.ink_to_demo_mean_mm").unwrap()],
        vec![Constraint::parse("draw.contact_force_mean_n=3..15").unwrap()],
    )
    .unwrap()
}

fn bench(c: &mut Criterion) {
    // a candidate other than the base task (which would reuse the base's settle)
    let problem = task3("phases[draw].position[0].stiffness=300..2000:log");
    let mut g = c.benchmark_group("tune");
    g.sample_size(10);
    g.bench_function("task3 one evaluation", |b| {
        b.iter(|| std::hint::black_box(problem.evaluate(0, &[450.0])))
    });
    // the erasing phase's stiffness varied: the candidates share the base task's settle
    let erase = task3("phases[erase].position[0].stiffness=400..3000:log");
    g.bench_function("task3 one evaluation, settle shared", |b| {
        b.iter(|| std::hint::black_box(erase.evaluate(0, &[900.0])))
    });
    let points = search::candidates(Method::Grid, 1, 8, 0);
    g.bench_function("task3 sweep of 8 on all cores", |b| {
        b.iter(|| std::hint::black_box(search::sweep(&problem, &points, Shard::ALL, &|| {})))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
