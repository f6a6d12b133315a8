//! # eda: modular robot control with Elementary Dynamic Actions
//!
//! eda implements "On the Modularity of Elementary Dynamic Actions" (Nah, Lachner, Tessari,
//! Hogan, IROS 2024): motion is a virtual trajectory built as a sum of kinematic primitives, and
//! interaction is a sum of mechanical impedances mapped to joint torque through Jacobian
//! transposes only.
//!
//! This crate is the deterministic core:
//! - [`spatial`]: SO(3) exp/log that are robust at θ = 0 and θ = π, poses, twists, wrenches;
//! - [`model`]: a constant [`Model`] from a URDF (or the built-in KUKA LBR iiwa14) and its
//!   preallocated [`Data`];
//! - [`kinematics`]: forward kinematics, frame poses and world-aligned Jacobians;
//! - [`dynamics`]: RNEA, CRBA, ABA, gravity and Coriolis torques, energies.
//!
//! ## Check a robot model
//! ```
//! use eda::{Data, Model};
//! use eda::dynamics::gravity_torques;
//!
//! let model = Model::iiwa14();
//! let mut data = Data::new(&model);
//! // Arm stretched horizontally: joint 2 at 90°.
//! let q = [0.0, std::f64::consts::FRAC_PI_2, 0.0, 0.0, 0.0, 0.0, 0.0];
//! gravity_torques(&model, &mut data, &q);
//! assert!((data.gravity[1].abs() - 80.6).abs() < 0.1);
//! ```
//!
//! Algorithms are free functions that write into [`Data`] and allocate nothing once it is built.

pub mod control;
pub mod dmp;
pub mod dynamics;
pub mod error;
pub mod kinematics;
pub mod model;
pub mod primitives;
pub mod robot;
pub mod run;
pub mod spatial;

pub use error::{Error, Result};
pub use model::{Data, FrameId, Jacobian, Model};
pub use spatial::{Pose, Twist, Wrench};
