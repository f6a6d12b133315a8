#![allow(missing_docs)]
//! DMP learning and rollout: a 2-D demonstration resampled to P = 2331 samples (the paper's
//! drawing) learned with N = 100 bases, and a 7 s rollout at 1 ms.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use eda::dmp::{Demonstration, Dmp, DmpConfig, Preprocess, RolloutOptions};

fn demo() -> Demonstration {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/lasa/Angle_1.csv");
    let raw = Demonstration::from_csv(path).unwrap();
    // resample to 2331 samples over the demonstration, then give it the paper's τ = 7 s
    let dt = raw.duration_s() / 2330.0;
    let d = raw
        .preprocess(&Preprocess {
            resample_dt_s: Some(dt),
            ..Default::default()
        })
        .unwrap();
    let scale = 7.0 / d.duration_s();
    let times: Vec<f64> = d.times.iter().map(|t| t * scale).collect();
    Demonstration::from_samples(d.names.clone(), times, d.positions.clone())
        .unwrap()
        .preprocess(&Preprocess::default())
        .unwrap()
}

fn bench(c: &mut Criterion) {
    let demo = demo();
    assert_eq!(demo.len(), 2331);
    let config = DmpConfig::default();
    let mut g = c.benchmark_group("dmp");
    g.bench_function("learn_2d_p2331_n100", |b| {
        b.iter(|| black_box(Dmp::learn(black_box(&demo), &config).unwrap()))
    });
    let dmp = Dmp::learn(&demo, &config).unwrap();
    let opts = RolloutOptions::at_step(0.001);
    g.bench_function("rollout_7s_at_1ms", |b| {
        b.iter(|| black_box(dmp.rollout(black_box(&opts)).unwrap()))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
