//! Shared helpers: the seeded random stream and the planar test arm.

pub use eda_testing::Rng;

use eda::Model;

pub fn planar2() -> Model {
    Model::from_urdf_file(
        concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/planar2.urdf"),
        &Default::default(),
    )
    .unwrap()
}
