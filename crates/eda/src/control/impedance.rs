use nalgebra::{DMatrix, DVector, Matrix3, Rotation3, Vector3};

use super::check_gain;
use crate::kinematics::{forward_kinematics, frame_jacobian, frame_pose, frame_velocity};
use crate::primitives::{Basis, OrientationSubmovement, Primitive, Submovement, VirtualTrajectory};
use crate::spatial::so3;
use crate::{Data, Error, FrameId, Jacobian, Model, Result};

/// What a damping term acts on.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DampingMode {
    /// B (ẋ0 − ẋ): damping on the velocity error (the paper's task-space position term).
    #[default]
    VelocityError,
    /// −B ẋ: damping on the measured velocity alone (the paper's orientation term, and many
    /// real-robot applications).
    Absolute,
}

/// The reference orientation R0(t) of an orientation impedance.
#[derive(Clone, Debug, PartialEq)]
pub enum OrientationReference {
    /// A constant R0 (the paper's).
    Constant(Rotation3<f64>),
    /// A turn on SO(3).
    Submovement(OrientationSubmovement),
}

impl OrientationReference {
    fn eval(&self, t: f64) -> (Rotation3<f64>, Vector3<f64>) {
        match self {
            OrientationReference::Constant(r) => (*r, Vector3::zeros()),
            OrientationReference::Submovement(m) => {
                let s = m.eval(t);
                (s.rotation, s.angular_velocity)
            }
        }
    }
}

/// The kinds of impedance element a [`Controller`] sums.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ElementKind {
    /// −B_q q̇.
    JointDamping,
    /// K_q (q0 − q) + B_q (q̇0 − q̇).
    JointImpedance,
    /// J_pᵀ [K_p (p0 − p) + B_p (ṗ0 − ṗ)] on a frame.
    Position,
    /// J_rᵀ [K_r R Log(Rᵀ R0) − B_r ω] on a frame.
    Orientation,
    /// The repulsive barrier at the joint limits ([`super::JointLimitBarrier`]).
    JointLimitBarrier,
    /// Nᵀ [K_n (q_n − q) − B_n q̇] in a frame's null space ([`super::NullSpacePosture`]).
    NullSpacePosture,
}

#[derive(Debug)]
pub(super) enum Element {
    JointDamping {
        b: DMatrix<f64>,
    },
    Barrier(super::JointLimitBarrier),
    NullSpace(Box<super::NullSpacePosture>),
    JointImpedance {
        k: DMatrix<f64>,
        b: DMatrix<f64>,
        reference: Vec<VirtualTrajectory<1>>,
        /// q0 at the last step (rad), logged.
        q_ref: DVector<f64>,
        /// The errors q0 − q and q̇0 − q̇ at the last step.
        q0: DVector<f64>,
        qd0: DVector<f64>,
    },
    Position {
        frame: FrameId,
        k: Matrix3<f64>,
        b: Matrix3<f64>,
        mode: DampingMode,
        reference: VirtualTrajectory<3>,
    },
    Orientation {
        frame: FrameId,
        k: Matrix3<f64>,
        b: Matrix3<f64>,
        mode: DampingMode,
        reference: OrientationReference,
    },
}

/// What one impedance element saw at the last step (for logs).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ElementReading {
    /// Frame position p (m, world); zero for joint elements.
    pub position: Vector3<f64>,
    /// Reference p0 (m).
    pub reference: Vector3<f64>,
    /// ṗ (m/s).
    pub velocity: Vector3<f64>,
    /// ṗ0 (m/s).
    pub reference_velocity: Vector3<f64>,
    /// |Log(Rᵀ R0)| (rad) for orientation elements.
    pub orientation_error_rad: f64,
    /// The element's force (N) or moment (N·m) in world axes.
    pub wrench: Vector3<f64>,
}

/// A Norton-equivalent impedance controller (paper Sec. III-A):
///
/// τ = Σ_joint [−B_q q̇] + Σ_joint-impedance [K_q (q0 − q) + B_q (q̇0 − q̇)]
///   + Σ_position J_pᵀ [K_p (p0 − p) + B_p (ṗ0 − ṗ)]
///   + Σ_orientation J_rᵀ [K_r R Log(Rᵀ R0) − B_r ω]
///
/// with q (rad), q̇ (rad/s), p (m) the frame origin in the world, R its orientation, J_p and J_r
/// its world-aligned linear and angular Jacobians, ω = J_r q̇; K_p (N/m), B_p (N·s/m), K_r
/// (N·m/rad), B_r (N·m·s/rad), K_q (N·m/rad), B_q (N·m·s/rad) symmetric positive semi-definite.
/// The paper's task gains: B_q = 1·I, K_p = 800·I (400 for drawing), B_p = K_p/10,
/// K_r = 50·I, B_r = 5·I. Only Jacobian transposes appear: no inverse kinematics, no
/// pseudo-inverse. Gravity is not part of τ: the robot compensates it.
///
/// In closed loop with a constant reference and no contact, the controller is passive: the
/// springs store energy and the dampers dissipate it.
///
/// [`Controller::step`] is infallible and allocates nothing; gains are validated when added.
#[derive(Debug)]
pub struct Controller {
    pub(super) model: Model,
    pub(super) data: Data,
    pub(super) elements: Vec<Element>,
    pub(super) jacobian: Jacobian,
    tau: Vec<f64>,
    readings: Vec<ElementReading>,
}

fn matrix3(what: &str, m: &Matrix3<f64>) -> Result<Matrix3<f64>> {
    let d = DMatrix::from_fn(3, 3, |i, j| m[(i, j)]);
    check_gain(what, &d, false)?;
    Ok(*m)
}

impl Controller {
    /// A controller with no elements for `model` (which carries the tool frames).
    pub fn new(model: Model) -> Self {
        let n = model.dof();
        let data = Data::new(&model);
        Self {
            model,
            data,
            elements: Vec::new(),
            jacobian: Jacobian::zeros(n),
            tau: vec![0.0; n],
            readings: Vec::new(),
        }
    }

    /// The model.
    pub fn model(&self) -> &Model {
        &self.model
    }

    fn check_square(&self, what: &str, m: &DMatrix<f64>) -> Result<()> {
        let n = self.model.dof();
        if m.nrows() != n || m.ncols() != n {
            return Err(Error::DimensionMismatch {
                what: format!("{what} ({}×{})", m.nrows(), m.ncols()),
                got: m.nrows(),
                expected: n,
            });
        }
        check_gain(what, m, false)
    }

    fn push(&mut self, e: Element) {
        self.elements.push(e);
        self.readings.push(ElementReading::default());
    }

    /// Joint damping Z_q = −B_q q̇ (B_q n×n, N·m·s/rad).
    pub fn add_joint_damping(&mut self, b: DMatrix<f64>) -> Result<&mut Self> {
        self.check_square("joint damping B_q", &b)?;
        self.push(Element::JointDamping { b });
        Ok(self)
    }

    /// Joint impedance K_q (q0 − q) + B_q (q̇0 − q̇) with one 1-D virtual trajectory per joint.
    pub fn add_joint_impedance(
        &mut self,
        k: DMatrix<f64>,
        b: DMatrix<f64>,
        reference: Vec<VirtualTrajectory<1>>,
    ) -> Result<&mut Self> {
        self.check_square("joint stiffness K_q", &k)?;
        self.check_square("joint damping B_q", &b)?;
        let n = self.model.dof();
        if reference.len() != n {
            return Err(Error::DimensionMismatch {
                what: "joint virtual trajectories".into(),
                got: reference.len(),
                expected: n,
            });
        }
        self.push(Element::JointImpedance {
            k,
            b,
            reference,
            q_ref: DVector::zeros(n),
            q0: DVector::zeros(n),
            qd0: DVector::zeros(n),
        });
        Ok(self)
    }

    /// The repulsive barrier at the joint limits (built on the model's limits).
    pub fn add_joint_limit_barrier(&mut self, barrier: super::JointLimitBarrier) -> &mut Self {
        self.push(Element::Barrier(barrier));
        self
    }

    /// A posture impedance Nᵀ [K_n (q_n − q) − B_n q̇] in the null space of `frame`'s pose
    /// (K_n, B_n n×n; q_n the posture, rad): it moves the arm's self-motion only.
    pub fn add_null_space_posture(
        &mut self,
        frame: FrameId,
        k: DMatrix<f64>,
        b: DMatrix<f64>,
        posture: nalgebra::DVector<f64>,
    ) -> Result<&mut Self> {
        self.check_square("null-space stiffness K_n", &k)?;
        self.check_square("null-space damping B_n", &b)?;
        let e = super::NullSpacePosture::new(&self.model, frame, k, b, posture)?;
        self.push(Element::NullSpace(Box::new(e)));
        Ok(self)
    }

    /// Task-space position impedance on `frame`: J_pᵀ [K_p (p0 − p) + B_p (ṗ0 − ṗ)].
    pub fn add_position(
        &mut self,
        frame: FrameId,
        k: Matrix3<f64>,
        b: Matrix3<f64>,
        mode: DampingMode,
        reference: VirtualTrajectory<3>,
    ) -> Result<&mut Self> {
        let k = matrix3("position stiffness K_p", &k)?;
        let b = matrix3("position damping B_p", &b)?;
        self.push(Element::Position {
            frame,
            k,
            b,
            mode,
            reference,
        });
        Ok(self)
    }

    /// Orientation impedance on `frame`: J_rᵀ [K_r R Log(Rᵀ R0) − B_r ω] (`Absolute`, the
    /// paper's) or with B_r (ω0 − ω) (`VelocityError`).
    pub fn add_orientation(
        &mut self,
        frame: FrameId,
        k: Matrix3<f64>,
        b: Matrix3<f64>,
        mode: DampingMode,
        reference: OrientationReference,
    ) -> Result<&mut Self> {
        let k = matrix3("orientation stiffness K_r", &k)?;
        let b = matrix3("orientation damping B_r", &b)?;
        self.push(Element::Orientation {
            frame,
            k,
            b,
            mode,
            reference,
        });
        Ok(self)
    }

    /// The readings of every element at the last step, in the order they were added.
    pub fn readings(&self) -> &[ElementReading] {
        &self.readings
    }

    /// Element `e`'s joint reference q0 (rad) at the last [`Controller::step`], when it is a
    /// joint impedance.
    pub fn joint_reference(&self, e: usize) -> Option<&[f64]> {
        match self.elements.get(e)? {
            Element::JointImpedance { q_ref, .. } => Some(q_ref.as_slice()),
            _ => None,
        }
    }

    /// The kind of each element, in the order they were added (allocation-free).
    pub fn element_kinds(&self) -> impl Iterator<Item = ElementKind> + '_ {
        self.elements.iter().map(|e| match e {
            Element::JointDamping { .. } => ElementKind::JointDamping,
            Element::Barrier(_) => ElementKind::JointLimitBarrier,
            Element::NullSpace(_) => ElementKind::NullSpacePosture,
            Element::JointImpedance { .. } => ElementKind::JointImpedance,
            Element::Position { .. } => ElementKind::Position,
            Element::Orientation { .. } => ElementKind::Orientation,
        })
    }

    /// The torque computed by the last [`Controller::step`].
    pub fn last_torque(&self) -> &[f64] {
        &self.tau
    }

    /// The torque τ (N·m) for measured q (rad), q̇ (rad/s) at time t (s). Infallible and
    /// allocation-free. The inputs must be finite (a guard checks this on a real robot).
    pub fn step(&mut self, t: f64, q: &[f64], qd: &[f64]) -> &[f64] {
        forward_kinematics(&self.model, &mut self.data, q);
        self.step_after_kinematics(t, q, qd)
    }

    /// [`Controller::step`] with the bodies' world poses at q given (`poses[i]` body i's, as
    /// [`forward_kinematics`] computes them on a model of the same joints) instead of computed:
    /// a simulator's, through [`crate::robot::Robot::body_poses`]. The same torque.
    pub fn step_with_body_poses(
        &mut self,
        t: f64,
        q: &[f64],
        qd: &[f64],
        poses: &[crate::Pose],
    ) -> &[f64] {
        self.data.body_pose.copy_from_slice(poses);
        self.step_after_kinematics(t, q, qd)
    }

    /// The step once `self.data.body_pose` holds q's poses (nothing below reads `local_pose`).
    fn step_after_kinematics(&mut self, t: f64, q: &[f64], qd: &[f64]) -> &[f64] {
        let n = self.model.dof();
        self.tau.fill(0.0);
        // the frame whose Jacobian `self.jacobian` holds at this q (a position and an
        // orientation element on one frame share it)
        let mut held: Option<FrameId> = None;
        for (e, reading) in self.elements.iter_mut().zip(&mut self.readings) {
            match e {
                Element::JointDamping { b } => {
                    for i in 0..n {
                        let mut s = 0.0;
                        for j in 0..n {
                            s += b[(i, j)] * qd[j];
                        }
                        self.tau[i] -= s;
                    }
                }
                Element::Barrier(barrier) => barrier.add_torque(q, qd, &mut self.tau),
                Element::NullSpace(ns) => {
                    ns.add_torque(&self.model, &mut self.data, q, qd, &mut self.tau);
                    // the CRBA ran kinematics again at q: the poses are the same
                }
                Element::JointImpedance {
                    k,
                    b,
                    reference,
                    q_ref,
                    q0,
                    qd0,
                } => {
                    for i in 0..n {
                        let s = reference[i].eval(t);
                        q_ref[i] = s.position[0];
                        q0[i] = s.position[0] - q[i];
                        qd0[i] = s.velocity[0] - qd[i];
                    }
                    for i in 0..n {
                        let mut s = 0.0;
                        for j in 0..n {
                            s += k[(i, j)] * q0[j] + b[(i, j)] * qd0[j];
                        }
                        self.tau[i] += s;
                    }
                }
                Element::Position {
                    frame,
                    k,
                    b,
                    mode,
                    reference,
                } => {
                    let x = frame_pose(&self.model, &self.data, *frame);
                    if held != Some(*frame) {
                        frame_jacobian(&self.model, &self.data, *frame, &mut self.jacobian);
                        held = Some(*frame);
                    }
                    let v = frame_velocity(&self.jacobian, qd).linear;
                    let r = reference.eval(t);
                    let dv = match mode {
                        DampingMode::VelocityError => r.velocity - v,
                        DampingMode::Absolute => -v,
                    };
                    let f = *k * (r.position - x.translation) + *b * dv;
                    for j in 0..n {
                        self.tau[j] += self.jacobian.fixed_view::<3, 1>(0, j).dot(&f);
                    }
                    *reading = ElementReading {
                        position: x.translation,
                        reference: r.position,
                        velocity: v,
                        reference_velocity: r.velocity,
                        orientation_error_rad: 0.0,
                        wrench: f,
                    };
                }
                Element::Orientation {
                    frame,
                    k,
                    b,
                    mode,
                    reference,
                } => {
                    let x = frame_pose(&self.model, &self.data, *frame);
                    if held != Some(*frame) {
                        frame_jacobian(&self.model, &self.data, *frame, &mut self.jacobian);
                        held = Some(*frame);
                    }
                    let w = frame_velocity(&self.jacobian, qd).angular;
                    let (r0, w0) = reference.eval(t);
                    // R Log(Rᵀ R0): the rotation error as a world-frame rotation vector
                    let log_body = so3::log(&(x.rotation.inverse() * r0));
                    let e = x.rotation * log_body;
                    let dw = match mode {
                        DampingMode::Absolute => -w,
                        DampingMode::VelocityError => w0 - w,
                    };
                    let m = *k * e + *b * dw;
                    for j in 0..n {
                        self.tau[j] += self.jacobian.fixed_view::<3, 1>(3, j).dot(&m);
                    }
                    *reading = ElementReading {
                        position: x.translation,
                        reference: x.translation,
                        velocity: w,
                        reference_velocity: w0,
                        orientation_error_rad: log_body.norm(),
                        wrench: m,
                    };
                }
            }
        }
        &self.tau
    }

    /// Hold every reference where it is at time t: each virtual trajectory becomes the constant
    /// x0(t) (zero velocity), each orientation reference R0(t) (a hold at the end of a task).
    pub fn freeze_at(&mut self, t: f64) {
        for e in &mut self.elements {
            match e {
                Element::JointDamping { .. } | Element::Barrier(_) | Element::NullSpace(_) => {}
                Element::JointImpedance { reference, .. } => {
                    for r in reference.iter_mut() {
                        *r = VirtualTrajectory::starting_at(r.eval(t).position);
                    }
                }
                Element::Position { reference, .. } => {
                    *reference = VirtualTrajectory::starting_at(reference.eval(t).position);
                }
                Element::Orientation { reference, .. } => {
                    *reference = OrientationReference::Constant(reference.eval(t).0);
                }
            }
        }
    }

    /// The largest jump between the measured configuration q and the virtual trajectories at
    /// time t: (position m, angle rad, joint rad).
    pub fn mismatch(&mut self, t: f64, q: &[f64]) -> (f64, f64, f64) {
        forward_kinematics(&self.model, &mut self.data, q);
        let (mut dp, mut da, mut dq) = (0.0f64, 0.0f64, 0.0f64);
        for e in &self.elements {
            match e {
                Element::Position {
                    frame, reference, ..
                } => {
                    let x = frame_pose(&self.model, &self.data, *frame);
                    dp = dp.max((reference.eval(t).position - x.translation).norm());
                }
                Element::Orientation {
                    frame, reference, ..
                } => {
                    let x = frame_pose(&self.model, &self.data, *frame);
                    da = da.max(so3::angle(&(x.rotation.inverse() * reference.eval(t).0)));
                }
                Element::JointImpedance { reference, .. } => {
                    for (i, r) in reference.iter().enumerate() {
                        dq = dq.max((r.eval(t).position[0] - q[i]).abs());
                    }
                }
                Element::JointDamping { .. } | Element::Barrier(_) | Element::NullSpace(_) => {}
            }
        }
        (dp, da, dq)
    }

    /// Refuse to start when the virtual trajectories at t jump away from the measured pose by
    /// more than `max_position_m` (or `max_angle_rad`, or `max_joint_rad`).
    pub fn check_continuity(
        &mut self,
        t: f64,
        q: &[f64],
        max_position_m: f64,
        max_angle_rad: f64,
        max_joint_rad: f64,
    ) -> Result<()> {
        let (dp, da, dq) = self.mismatch(t, q);
        if dp > max_position_m || da > max_angle_rad || dq > max_joint_rad {
            return Err(Error::InvalidValue {
                what: "start of the virtual trajectory".into(),
                message: format!(
                    "it is {dp:.4} m in position, {da:.4} rad in orientation and {dq:.4} rad in the joints away from the measured pose; the bounds are {max_position_m} m (max_start_jump_m), {max_angle_rad} rad (max_start_angle_rad), {max_joint_rad} rad (max_start_joint_rad) (bridge it with a submovement from the measured pose, or start from the first virtual pose)"
                ),
            });
        }
        Ok(())
    }

    /// Bridge the gap: superimpose on every position (and joint) trajectory a minimum-jerk
    /// submovement that starts at the measured offset at t and fades to zero over `duration_s`,
    /// plus a lift (m, world; zero for none) out and back over the same time (a pen moving to the
    /// next letter); orientation references that start elsewhere are turned from the measured
    /// orientation.
    pub fn bridge_from(
        &mut self,
        t: f64,
        q: &[f64],
        duration_s: f64,
        lift: Vector3<f64>,
    ) -> Result<()> {
        forward_kinematics(&self.model, &mut self.data, q);
        for e in &mut self.elements {
            match e {
                Element::Position {
                    frame, reference, ..
                } => {
                    let x = frame_pose(&self.model, &self.data, *frame);
                    let gap = x.translation - reference.eval(t).position;
                    reference.add(Submovement::from_to(
                        gap,
                        Vector3::zeros(),
                        t,
                        duration_s,
                        Basis::MinimumJerk,
                    )?);
                    if lift != Vector3::zeros() {
                        let half = 0.5 * duration_s;
                        reference.add(Submovement::displacement(
                            lift,
                            t,
                            half,
                            Basis::MinimumJerk,
                        )?);
                        reference.add(Submovement::displacement(
                            -lift,
                            t + half,
                            half,
                            Basis::MinimumJerk,
                        )?);
                    }
                }
                Element::JointImpedance { reference, .. } => {
                    for (i, r) in reference.iter_mut().enumerate() {
                        let gap = q[i] - r.eval(t).position[0];
                        r.add(Submovement::from_to(
                            nalgebra::Vector1::new(gap),
                            nalgebra::Vector1::zeros(),
                            t,
                            duration_s,
                            Basis::MinimumJerk,
                        )?);
                    }
                }
                Element::Orientation {
                    frame, reference, ..
                } => {
                    if let OrientationReference::Constant(r0) = reference {
                        let x = frame_pose(&self.model, &self.data, *frame);
                        *reference =
                            OrientationReference::Submovement(OrientationSubmovement::new(
                                x.rotation,
                                *r0,
                                t,
                                duration_s,
                                Basis::MinimumJerk,
                            )?);
                    }
                }
                Element::JointDamping { .. } | Element::Barrier(_) | Element::NullSpace(_) => {}
            }
        }
        Ok(())
    }
}
