#![allow(missing_docs)]
//! Rigid-body algorithms on the iiwa14: FK + tool Jacobian, RNEA, CRBA, ABA.
//! States are cycled from a fixed set of 64 random states in 90% of the joint ranges.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use eda::dynamics::{forward_dynamics, inverse_dynamics, mass_matrix};
use eda::kinematics::{forward_kinematics, frame_jacobian, frame_pose};
use eda::{Data, Jacobian, Model, Pose};
use nalgebra::Vector3;

fn states(model: &Model) -> Vec<[[f64; 7]; 3]> {
    let mut s = 0x2545_F491_4F6C_DD1Du64;
    let mut next = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..64)
        .map(|_| {
            let mut st = [[0.0; 7]; 3];
            for (i, j) in model.joints().iter().enumerate() {
                st[0][i] = 0.9 * (j.lower + (j.upper - j.lower) * next());
                st[1][i] = 2.0 * next() - 1.0;
                st[2][i] = 2.0 * next() - 1.0;
            }
            st
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let mut model = Model::iiwa14();
    let tool = model
        .add_frame(
            "pen",
            "flange",
            Pose::from_translation(Vector3::new(0.0, 0.0, 0.2)),
        )
        .unwrap();
    let mut data = Data::new(&model);
    let mut jac = Jacobian::zeros(7);
    let st = states(&model);
    let mut k = 0;
    let mut g = c.benchmark_group("iiwa14");
    g.bench_function("fk_tool_pose_jacobian", |b| {
        b.iter(|| {
            k = (k + 1) & 63;
            forward_kinematics(&model, &mut data, &st[k][0]);
            let x = frame_pose(&model, &data, tool);
            frame_jacobian(&model, &data, tool, &mut jac);
            black_box((x, &jac));
        })
    });
    g.bench_function("rnea", |b| {
        b.iter(|| {
            k = (k + 1) & 63;
            inverse_dynamics(&model, &mut data, &st[k][0], &st[k][1], &st[k][2]);
            black_box(&data.tau);
        })
    });
    g.bench_function("crba", |b| {
        b.iter(|| {
            k = (k + 1) & 63;
            mass_matrix(&model, &mut data, &st[k][0]);
            black_box(&data.mass_matrix);
        })
    });
    g.bench_function("aba", |b| {
        b.iter(|| {
            k = (k + 1) & 63;
            forward_dynamics(&model, &mut data, &st[k][0], &st[k][1], &st[k][2]);
            black_box(&data.ddq);
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
