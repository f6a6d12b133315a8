use nalgebra::{DMatrix, DVector, Dyn, Matrix3, OMatrix, U6};

use super::{Model, RigidInertia};
use crate::spatial::{Pose, Twist, Wrench};

/// A 6×n world-aligned frame Jacobian: rows 0–2 map q̇ to the linear velocity of the frame's
/// origin (J_p), rows 3–5 to the angular velocity (J_r), both in world axes.
pub type Jacobian = OMatrix<f64, U6, Dyn>;

/// An articulated-body inertia in 3×3 blocks: n = A ω + B v, f = Bᵀ ω + C v.
#[derive(Clone, Copy, Debug, Default)]
pub struct ArticulatedInertia {
    /// Angular-angular block.
    pub a: Matrix3<f64>,
    /// Angular-linear block.
    pub b: Matrix3<f64>,
    /// Linear-linear block.
    pub c: Matrix3<f64>,
}

/// Preallocated scratch for the algorithms of one [`Model`]. Build once with [`Data::new`];
/// no algorithm allocates after that.
///
/// Every field says which function fills it. Body quantities are in body frames (joint axis
/// along z) unless they say "world".
#[derive(Clone, Debug)]
pub struct Data {
    /// Pose of body i in its parent body's frame (`X_λi`) at the last q; `forward_kinematics`.
    pub local_pose: Vec<Pose>,
    /// World pose of body i (`X_Wi`); `forward_kinematics`.
    pub body_pose: Vec<Pose>,
    /// Body twists in body frames; `inverse_dynamics` (`forward_dynamics` uses it as scratch).
    pub velocity: Vec<Twist>,
    /// Body spatial accelerations (gravity included as a base acceleration); `inverse_dynamics`
    /// (`forward_dynamics` uses it as scratch).
    pub acceleration: Vec<Twist>,
    /// Body wrenches transmitted through each joint; `inverse_dynamics`.
    pub force: Vec<Wrench>,
    /// Joint torques (N·m or N); `inverse_dynamics`.
    pub tau: DVector<f64>,
    /// Gravity torques g(q); `gravity_torques`.
    pub gravity: DVector<f64>,
    /// Coriolis and centrifugal torques c(q, q̇); `coriolis_torques`.
    pub coriolis: DVector<f64>,
    /// Joint-space mass matrix M(q), n×n symmetric, armature included; `mass_matrix`.
    pub mass_matrix: DMatrix<f64>,
    /// Joint accelerations q̈; `forward_dynamics`.
    pub ddq: DVector<f64>,
    /// A frame Jacobian; `frame_jacobian` can write here (`data.jacobian`) or into any matrix.
    pub jacobian: Jacobian,
    pub(crate) composite: Vec<RigidInertia>,
    pub(crate) articulated: Vec<ArticulatedInertia>,
    pub(crate) bias_force: Vec<Wrench>,
    pub(crate) bias_accel: Vec<Twist>,
    pub(crate) u_ang: Vec<nalgebra::Vector3<f64>>,
    pub(crate) u_lin: Vec<nalgebra::Vector3<f64>>,
    pub(crate) d_inv: Vec<f64>,
    pub(crate) u_joint: Vec<f64>,
}

impl Data {
    /// Allocate scratch for `model`.
    pub fn new(model: &Model) -> Self {
        let n = model.dof();
        Self {
            local_pose: vec![Pose::identity(); n],
            body_pose: vec![Pose::identity(); n],
            velocity: vec![Twist::default(); n],
            acceleration: vec![Twist::default(); n],
            force: vec![Wrench::default(); n],
            tau: DVector::zeros(n),
            gravity: DVector::zeros(n),
            coriolis: DVector::zeros(n),
            mass_matrix: DMatrix::zeros(n, n),
            ddq: DVector::zeros(n),
            jacobian: Jacobian::zeros(n),
            composite: vec![RigidInertia::zero(); n],
            articulated: vec![ArticulatedInertia::default(); n],
            bias_force: vec![Wrench::default(); n],
            bias_accel: vec![Twist::default(); n],
            u_ang: vec![nalgebra::Vector3::zeros(); n],
            u_lin: vec![nalgebra::Vector3::zeros(); n],
            d_inv: vec![0.0; n],
            u_joint: vec![0.0; n],
        }
    }
}
