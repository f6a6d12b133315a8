//! The revolute-chain path against the general path, alternating in one process: 30 rounds,
//! each timing 20 000 calls of a kernel on the loader's model (the chain path) and then on the
//! same model on the general path; medians and the median of the rounds' ratios. Criterion times
//! one function after the other, minutes apart on a noisy machine; this holds the two within
//! milliseconds of each other.
//!
//! `cargo run --release -p eda --example chain_vs_general -- [iiwa14|fr3|ur5] [KERNEL]`
//! (KERNEL: fk_tool_pose_jacobian, rnea, crba or aba; all by default).

use std::time::Instant;

use eda::dynamics::{forward_dynamics, inverse_dynamics, mass_matrix};
use eda::kinematics::{forward_kinematics, frame_jacobian, frame_pose};
use eda::model::UrdfOptions;
use eda::{Data, Jacobian, Model, Pose};
use nalgebra::Vector3;

const KERNELS: [&str; 4] = ["fk_tool_pose_jacobian", "rnea", "crba", "aba"];
const CALLS: usize = 20_000;
const ROUNDS: usize = 30;

fn main() {
    let mut args = std::env::args().skip(1);
    let arm = args.next().unwrap_or_else(|| "iiwa14".into());
    let only = args.next();
    let models = concat!(env!("CARGO_MANIFEST_DIR"), "/../../models");
    let (mut model, tip) = match arm.as_str() {
        "iiwa14" => (Model::iiwa14(), "flange"),
        "fr3" | "ur5" => {
            let m = Model::from_urdf_file(format!("{models}/{arm}.urdf"), &UrdfOptions::default())
                .expect("the repository's URDF");
            (m, if arm == "fr3" { "link8" } else { "tool0" })
        }
        _ => panic!("arm: iiwa14, fr3 or ur5"),
    };
    let pen = Pose::from_translation(Vector3::new(0.0, 0.0, 0.2));
    let tool = model.add_frame("pen", tip, pen).expect("the tip frame");
    assert!(model.revolute_chain(), "{arm} is a revolute chain");
    let mut general = model.clone();
    general.use_general_path();
    let states = states(&model);
    for (k, name) in KERNELS.iter().enumerate() {
        if only.as_deref().is_some_and(|o| o != *name) {
            continue;
        }
        let (mut times, mut ratios) = ([Vec::new(), Vec::new()], Vec::new());
        for _ in 0..ROUNDS {
            for (side, m) in [&model, &general].into_iter().enumerate() {
                let mut data = Data::new(m);
                let mut jac = Jacobian::zeros(m.dof());
                let start = Instant::now();
                for c in 0..CALLS {
                    let [q, qd, x] = &states[c & 63];
                    match k {
                        0 => {
                            forward_kinematics(m, &mut data, q);
                            let pose = frame_pose(m, &data, tool);
                            frame_jacobian(m, &data, tool, &mut jac);
                            std::hint::black_box((pose, &jac));
                        }
                        1 => {
                            inverse_dynamics(m, &mut data, q, qd, x);
                            std::hint::black_box(&data.tau);
                        }
                        2 => {
                            mass_matrix(m, &mut data, q);
                            std::hint::black_box(&data.mass_matrix);
                        }
                        _ => {
                            forward_dynamics(m, &mut data, q, qd, x);
                            std::hint::black_box(&data.ddq);
                        }
                    }
                }
                times[side].push(start.elapsed().as_secs_f64() / CALLS as f64 * 1e9);
            }
            ratios.push(times[0][times[0].len() - 1] / times[1][times[1].len() - 1]);
        }
        let median = |v: &mut Vec<f64>| {
            v.sort_by(f64::total_cmp);
            v[v.len() / 2]
        };
        let (c, g) = (median(&mut times[0]), median(&mut times[1]));
        println!(
            "{arm} {name}: chain {c:.0} ns, general {g:.0} ns, chain / general {:.3}",
            median(&mut ratios)
        );
    }
}

/// 64 states: q in ±1 rad, q̇ in ±1 rad/s, q̈ (RNEA) or τ (ABA) in ±10.
fn states(model: &Model) -> Vec<[Vec<f64>; 3]> {
    let mut rng = eda_testing::Rng(0x2545_F491_4F6C_DD1D);
    let n = model.dof();
    (0..64)
        .map(|_| {
            [
                rng.vec(n, -1.0, 1.0),
                rng.vec(n, -1.0, 1.0),
                rng.vec(n, -10.0, 10.0),
            ]
        })
        .collect()
}
