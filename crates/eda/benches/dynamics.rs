#![allow(missing_docs)]
//! Rigid-body algorithms on the iiwa14, the FR3 and the UR5: FK + tool pose + tool Jacobian,
//! RNEA, CRBA, ABA, with a pen 0.2 m beyond each arm's tip. States are cycled from a fixed set
//! of 64 random states (q at 0.9 of a uniform draw over each joint's range, q̇ and q̈ in ±1).
//! Each on the loader's model (the revolute-chain path) and on the general path
//! (`general_…`). `bench/compare_pinocchio.sh` sets these beside Pinocchio's C++ on the same URDFs.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use eda::dynamics::{forward_dynamics, inverse_dynamics, mass_matrix};
use eda::kinematics::{forward_kinematics, frame_jacobian, frame_pose};
use eda::model::UrdfOptions;
use eda::{Data, Jacobian, Model, Pose};
use nalgebra::Vector3;

/// (q, q̇, q̈) of 64 states.
fn states(model: &Model) -> Vec<[Vec<f64>; 3]> {
    let mut s = 0x2545_F491_4F6C_DD1Du64;
    let mut next = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    let n = model.dof();
    (0..64)
        .map(|_| {
            let mut st = [vec![0.0; n], vec![0.0; n], vec![0.0; n]];
            for (i, j) in model.joints().iter().enumerate() {
                st[0][i] = 0.9 * (j.lower + (j.upper - j.lower) * next());
                st[1][i] = 2.0 * next() - 1.0;
                st[2][i] = 2.0 * next() - 1.0;
            }
            st
        })
        .collect()
}

/// The arms: the built-in iiwa14 and two of `models/`, each with the name of its tip frame.
fn arms() -> Vec<(&'static str, Model, &'static str)> {
    let models = concat!(env!("CARGO_MANIFEST_DIR"), "/../../models");
    let urdf = |file: &str| {
        Model::from_urdf_file(format!("{models}/{file}"), &UrdfOptions::default()).unwrap()
    };
    vec![
        ("iiwa14", Model::iiwa14(), "flange"),
        ("fr3", urdf("fr3.urdf"), "link8"),
        ("ur5", urdf("ur5.urdf"), "tool0"),
    ]
}

fn bench(c: &mut Criterion) {
    for (name, mut model, tip) in arms() {
        let tool = model
            .add_frame(
                "pen",
                tip,
                Pose::from_translation(Vector3::new(0.0, 0.0, 0.2)),
            )
            .unwrap();
        let mut general = model.clone();
        general.use_general_path();
        let st = states(&model);
        let mut g = c.benchmark_group(name);
        // the loader's model (the revolute-chain path where it applies), then the general path
        for (prefix, model) in [("", &model), ("general_", &general)] {
            let mut data = Data::new(model);
            let mut jac = Jacobian::zeros(model.dof());
            let mut k = 0;
            g.bench_function(format!("{prefix}fk_tool_pose_jacobian"), |b| {
                b.iter(|| {
                    k = (k + 1) & 63;
                    forward_kinematics(model, &mut data, &st[k][0]);
                    let x = frame_pose(model, &data, tool);
                    frame_jacobian(model, &data, tool, &mut jac);
                    black_box((x, &jac));
                })
            });
            g.bench_function(format!("{prefix}rnea"), |b| {
                b.iter(|| {
                    k = (k + 1) & 63;
                    inverse_dynamics(model, &mut data, &st[k][0], &st[k][1], &st[k][2]);
                    black_box(&data.tau);
                })
            });
            g.bench_function(format!("{prefix}crba"), |b| {
                b.iter(|| {
                    k = (k + 1) & 63;
                    mass_matrix(model, &mut data, &st[k][0]);
                    black_box(&data.mass_matrix);
                })
            });
            g.bench_function(format!("{prefix}aba"), |b| {
                b.iter(|| {
                    k = (k + 1) & 63;
                    forward_dynamics(model, &mut data, &st[k][0], &st[k][1], &st[k][2]);
                    black_box(&data.ddq);
                })
            });
        }
        g.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
