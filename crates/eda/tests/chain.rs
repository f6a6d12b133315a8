//! The revolute-chain path against the general path on the arms it serves: equal to 1e-13 of
//! the result's size, at random states (inertias changed after loading included).

use eda::dynamics::{forward_dynamics, inverse_dynamics, mass_matrix};
use eda::model::{RigidInertia, UrdfOptions};
use eda::{Data, Model};
use nalgebra::{Matrix3, Vector3};

use crate::common::{planar2, Rng};

fn arms() -> Vec<Model> {
    let models = concat!(env!("CARGO_MANIFEST_DIR"), "/../../models");
    let urdf = |f: &str| Model::from_urdf_file(format!("{models}/{f}"), &UrdfOptions::default());
    let mut loaded = Model::iiwa14();
    // a payload after loading: the chain path reads the bodies as they are now
    let flange = loaded.frame_id("flange").unwrap();
    let payload = RigidInertia::from_com(
        2.5,
        Vector3::new(0.01, -0.02, 0.08),
        Matrix3::from_diagonal(&Vector3::new(0.01, 0.012, 0.008)),
    );
    loaded.add_payload(flange, payload).unwrap();
    vec![
        Model::iiwa14(),
        loaded,
        urdf("fr3.urdf").unwrap(),
        urdf("ur5.urdf").unwrap(),
    ]
}

/// The largest difference between two vectors over the larger of 1 and the reference's size.
fn rel(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().fold(1.0_f64, |m, x| m.max(x.abs()));
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
        / scale
}

#[test]
fn the_loader_selects_the_chain_path_where_it_applies() {
    for m in arms() {
        assert!(m.revolute_chain(), "{}", m.name);
    }
    assert!(!planar2().revolute_chain());
    let mut m = Model::iiwa14();
    m.use_general_path();
    assert!(!m.revolute_chain());
}

/// q̈ of both paths at 200 random states per arm, and each q̈'s backward error (the general
/// RNEA of it against τ): the chain path's at most 10× the general path's, as it rounds in
/// another order, not worse (measured: 2.4e-15 and 1.2e-14 on the UR5).
#[test]
fn chain_aba_equals_the_general_path() {
    let mut rng = Rng(0x5eed_c4a1);
    for chain in arms() {
        let mut general = chain.clone();
        general.use_general_path();
        let (mut dc, mut dg) = (Data::new(&chain), Data::new(&general));
        let n = chain.dof();
        let (mut worst, mut bc, mut bg) = (0.0_f64, 0.0_f64, 0.0_f64);
        for _ in 0..200 {
            let q = rng.config(&chain);
            let qd = rng.vec(n, -2.0, 2.0);
            let tau = rng.vec(n, -60.0, 60.0);
            forward_dynamics(&chain, &mut dc, &q, &qd, &tau);
            forward_dynamics(&general, &mut dg, &q, &qd, &tau);
            let e = rel(dc.ddq.as_slice(), dg.ddq.as_slice());
            assert!(
                e <= 1e-13,
                "{}: q̈ differs by {e:e} at q = {q:?}",
                chain.name
            );
            worst = worst.max(e);
            let (qc, qg) = (dc.ddq.as_slice().to_vec(), dg.ddq.as_slice().to_vec());
            inverse_dynamics(&general, &mut dg, &q, &qd, &qc);
            bc = bc.max(rel(dg.tau.as_slice(), &tau));
            inverse_dynamics(&general, &mut dg, &q, &qd, &qg);
            bg = bg.max(rel(dg.tau.as_slice(), &tau));
        }
        eprintln!(
            "{} ABA: {worst:e}, backward errors {bc:e} and {bg:e}",
            chain.name
        );
        assert!(
            bc <= 10.0 * bg.max(1e-15),
            "{}: {bc:e} against {bg:e}",
            chain.name
        );
    }
}

#[test]
fn chain_crba_equals_the_general_path() {
    let mut rng = Rng(0x5eed_c4b2);
    for chain in arms() {
        let mut general = chain.clone();
        general.use_general_path();
        let (mut dc, mut dg) = (Data::new(&chain), Data::new(&general));
        let mut worst = 0.0_f64;
        for _ in 0..200 {
            let q = rng.config(&chain);
            mass_matrix(&chain, &mut dc, &q);
            mass_matrix(&general, &mut dg, &q);
            let e = rel(dc.mass_matrix.as_slice(), dg.mass_matrix.as_slice());
            assert!(
                e <= 1e-13,
                "{}: M differs by {e:e} at q = {q:?}",
                chain.name
            );
            assert_eq!(dc.mass_matrix, dc.mass_matrix.transpose());
            worst = worst.max(e);
        }
        eprintln!("{} CRBA: {worst:e}", chain.name);
    }
}
