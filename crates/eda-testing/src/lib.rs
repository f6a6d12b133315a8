//! Test support shared by eda's crates (not published): a counting global allocator for the
//! zero-allocation tests, one seeded random stream, the pen rig of task 3, and a phase that
//! cannot start after task 1's.
//!
//! Linking this crate installs [`alloc::Counting`] as the test binary's global allocator: it
//! forwards to the system allocator and counts, per thread, the allocations made.
#![allow(missing_docs)]

pub mod alloc;
pub mod mutate;

pub use alloc::allocations_in;

use eda::Model;

/// SplitMix64 (Steele, Lea, Flood 2014): a seeded, reproducible stream for tests.
pub struct Rng(pub u64);

impl Rng {
    /// The next 64 random bits.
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
    /// n values uniform in [lo, hi).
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

/// A task file with one phase, "far": an impedance holding the flange at (0.6735, 0.1396,
/// 0.7) m, some 0.3 m above where task 1 ends and beyond the phase's 0.02 m start bound. Its
/// phase appended to task 1 is one refused at its start.
pub const FAR_PHASE_TOML: &str = r#"
name = "x"
[robot]
[[phases]]
name = "far"
duration_s = 1.0
max_start_jump_m = 0.02
joint_damping = 1.0
[[phases.position]]
frame = "flange"
stiffness = 400.0
damping = 40.0
trajectory = [{ type = "constant", position_m = [0.6735, 0.1396, 0.7] }]
"#;

/// The repository's folder (for its `models/`, `tasks/` and `data/`).
pub fn repository() -> std::path::PathBuf {
    std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

/// The iiwa14 with a pen 0.2 m beyond the flange at `q`, and task 3's drawing controller on it
/// (joint damping 1 N·m·s/rad, K_p = 400 N/m with B_p = 40 N·s/m on the velocity error,
/// K_r = 50 N·m/rad with B_r = 5 N·m·s/rad holding the pen's orientation at `q`) following the
/// virtual trajectory `x0(pen pose at q)`. Returns the model, the pen frame, its pose at `q` and
/// the controller.
pub fn pen_rig(
    q: &[f64],
    x0: impl FnOnce(&eda::Pose) -> eda::primitives::VirtualTrajectory<3>,
) -> (
    eda::Model,
    eda::FrameId,
    eda::Pose,
    eda::control::Controller,
) {
    use eda::control::{Controller, DampingMode, OrientationReference};
    use nalgebra::{DMatrix, Matrix3, Vector3};
    let mut model = eda::Model::iiwa14();
    let pen = model
        .add_frame(
            "pen",
            "flange",
            eda::Pose::from_translation(Vector3::new(0.0, 0.0, 0.2)),
        )
        .unwrap();
    let mut data = eda::Data::new(&model);
    eda::kinematics::forward_kinematics(&model, &mut data, q);
    let x = eda::kinematics::frame_pose(&model, &data, pen);
    let mut c = Controller::new(model.clone());
    c.add_joint_damping(DMatrix::identity(7, 7)).unwrap();
    c.add_position(
        pen,
        Matrix3::identity() * 400.0,
        Matrix3::identity() * 40.0,
        DampingMode::VelocityError,
        x0(&x),
    )
    .unwrap();
    c.add_orientation(
        pen,
        Matrix3::identity() * 50.0,
        Matrix3::identity() * 5.0,
        DampingMode::Absolute,
        OrientationReference::Constant(x.rotation),
    )
    .unwrap();
    (model, pen, x, c)
}
