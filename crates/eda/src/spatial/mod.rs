//! Rigid-body math: rotations on SO(3) with a robust exponential and logarithm, poses on SE(3),
//! and spatial motion (twists) and force (wrenches) as distinct types.
//!
//! Conventions: a [`Pose`] `X_AB` maps coordinates in frame B to frame A
//! (`p_A = X_AB * p_B`). Rotations are [`nalgebra::Rotation3`]: a rotation is never a plain 3×3
//! matrix in this crate's API.

mod motion;
mod pose;
pub mod so3;
pub mod trig;

pub use motion::{Twist, Wrench};
pub use pose::Pose;

/// The skew-symmetric matrix `[v]×` such that `[v]× w = v × w`.
#[inline]
pub fn skew(v: &nalgebra::Vector3<f64>) -> nalgebra::Matrix3<f64> {
    nalgebra::Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}
