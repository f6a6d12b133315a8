//! Shared helpers: a tiny deterministic RNG and random states in the joint ranges.

use eda::Model;

/// SplitMix64: deterministic, dependency-free.
pub struct Rng(pub u64);

impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((self.next_u64() >> 11) as f64 / (1u64 << 53) as f64)
    }
    pub fn vec(&mut self, n: usize, lo: f64, hi: f64) -> Vec<f64> {
        (0..n).map(|_| self.uniform(lo, hi)).collect()
    }
    /// A configuration in 90% of the joint ranges (±3 rad where unlimited).
    pub fn config(&mut self, model: &Model) -> Vec<f64> {
        model
            .joints()
            .iter()
            .map(|j| {
                let (lo, hi) = (j.lower.max(-3.0), j.upper.min(3.0));
                let mid = 0.5 * (lo + hi);
                let half = 0.45 * (hi - lo);
                self.uniform(mid - half, mid + half)
            })
            .collect()
    }
}

pub fn planar2() -> Model {
    Model::from_urdf_file(
        concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/planar2.urdf"),
        &Default::default(),
    )
    .unwrap()
}
