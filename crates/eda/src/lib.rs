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
//! - [`dynamics`]: RNEA, CRBA, ABA, gravity and Coriolis torques, energies;
//! - [`primitives`] and [`dmp`]: submovements, oscillations, orientation submovements, sampled
//!   trajectories, DMPs learned by imitation, and their sum, the virtual trajectory;
//! - [`control`]: the impedance controller and the safety guard; [`robot`]: the `Robot`
//!   boundary; [`run`]: the control loop and its log.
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
//! ## Drive a pen with superimposed impedances
//! ```
//! use eda::{Data, Model, Pose};
//! use eda::control::{Controller, DampingMode, OrientationReference};
//! use eda::primitives::{Basis, Oscillation, Plane, Submovement, VirtualTrajectory};
//! use eda::kinematics::{forward_kinematics, frame_pose};
//! use nalgebra::{DMatrix, Matrix3, Vector3};
//!
//! let mut model = Model::iiwa14();
//! let pen = model.add_frame("pen", "flange", Pose::from_translation(Vector3::new(0.0, 0.0, 0.2)))?;
//! let q = [0.0, 0.7, 0.0, -1.5, 0.0, 0.94, 0.0];
//! let mut data = Data::new(&model);
//! forward_kinematics(&model, &mut data, &q);
//! let x = frame_pose(&model, &data, pen);
//!
//! // x0(t): a submovement plus a circle, superimposed (Eq. 5)
//! let mut x0 = VirtualTrajectory::starting_at(x.translation);
//! x0.add(Submovement::displacement(Vector3::new(0.0, 0.2, 0.1), 0.5, 2.0, Basis::MinimumJerk)?);
//! x0.add(Oscillation::circle(Plane::axes(1, 2)?, 0.03, 3.0 * std::f64::consts::PI)?);
//!
//! let mut c = Controller::new(model);
//! c.add_joint_damping(DMatrix::identity(7, 7))?;
//! c.add_position(pen, Matrix3::identity() * 800.0, Matrix3::identity() * 80.0, DampingMode::VelocityError, x0)?;
//! c.add_orientation(pen, Matrix3::identity() * 50.0, Matrix3::identity() * 5.0, DampingMode::Absolute, OrientationReference::Constant(x.rotation))?;
//! let tau = c.step(0.0, &q, &[0.0; 7]);
//! // at t = 0 the circle's start puts p0 3 cm from the pen: the spring pulls with 24 N
//! assert!(tau.iter().all(|t| t.is_finite()) && tau.iter().any(|t| t.abs() > 1.0));
//! # Ok::<(), eda::Error>(())
//! ```
//!
//! Algorithms are free functions that write into [`Data`] and allocate nothing once it is built.

pub mod control;
pub mod dmp;
pub mod dynamics;
pub mod error;
pub mod io;
pub mod kinematics;
pub mod log;
pub mod model;
pub mod output;
pub mod primitives;
pub mod quantity;
pub mod robot;
pub mod run;
pub mod spatial;

pub use error::{Error, Result};
pub use model::{Data, FrameId, Jacobian, Model};
pub use spatial::{Pose, Twist, Wrench};
