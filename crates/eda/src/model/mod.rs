//! The robot model: a constant [`Model`] (joints, bodies, frames, limits) and its preallocated
//! scratch [`Data`].
//!
//! A model is built from a URDF ([`Model::from_urdf_file`]) or is the built-in KUKA LBR iiwa14
//! ([`Model::iiwa14`]). Internally every joint moves about (or along) the z axis of its body
//! frame: the loader rotates each body frame so that the URDF axis becomes z, which keeps the
//! algorithms branch-free; URDF link frames are kept as named [`Frame`]s.

mod data;
mod inertia;
mod urdf;
mod urdf_build;
pub mod visual;

pub use data::{ArticulatedInertia, Data, Jacobian};
pub use inertia::RigidInertia;
pub use urdf::{LockedMass, UrdfOptions};
pub use visual::{Shape, Visual};

use nalgebra::Vector3;

use crate::error::{Error, Result};
use crate::spatial::Pose;

/// Standard gravity (m/s²).
pub const STANDARD_GRAVITY: f64 = 9.81;

/// How a joint moves its body.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum JointKind {
    /// Rotation about the body's z axis (URDF `revolute` and `continuous`), q in rad.
    Revolute,
    /// Translation along the body's z axis (URDF `prismatic`), q in m.
    Prismatic,
}

/// One degree of freedom: joint `i` moves body `i`.
#[derive(Clone, Debug)]
pub struct Joint {
    /// The URDF joint name.
    pub name: String,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// The parent body, or `None` when the parent is fixed to the world.
    pub parent: Option<usize>,
    /// Pose of the joint frame (at q = 0) in the parent body frame (in the world for a root).
    pub placement: Pose,
    /// Lower position limit (rad or m); `-inf` for a continuous joint.
    pub lower: f64,
    /// Upper position limit (rad or m); `+inf` for a continuous joint.
    pub upper: f64,
    /// Velocity limit (rad/s or m/s); `+inf` when the URDF gives none.
    pub velocity_limit: f64,
    /// Effort limit (N·m or N); `+inf` when the URDF gives none.
    pub effort_limit: f64,
    /// Reflected rotor inertia G²·J_rotor (kg·m²), added to M(q)'s diagonal.
    pub armature: f64,
    /// Viscous damping from the URDF `<dynamics damping>` (N·m·s/rad); informative, the
    /// simulator takes its friction from its own configuration.
    pub damping: f64,
    /// Coulomb friction from the URDF `<dynamics friction>` (N·m); informative.
    pub friction: f64,
}

/// A rigid body moved by the joint of the same index, with everything fixed to it merged in.
#[derive(Clone, Debug)]
pub struct Body {
    /// The URDF link that the joint moves.
    pub name: String,
    /// Inertia in the body frame, including merged fixed (and locked) links.
    pub inertia: RigidInertia,
}

/// A named frame rigidly attached to a body (or to the world).
#[derive(Clone, Debug)]
pub struct Frame {
    /// The frame's name (a URDF link name or a user tool name).
    pub name: String,
    /// The body it is attached to; `None` for the world.
    pub body: Option<usize>,
    /// Its pose in the body frame (`X_BF`).
    pub placement: Pose,
}

/// An index into [`Model::frames`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct FrameId(pub usize);

/// The constant description of a robot: kinematic tree, inertias, limits and frames.
#[derive(Clone, Debug)]
pub struct Model {
    /// The robot's name.
    pub name: String,
    /// Gravity in the world frame (m/s²); default (0, 0, −9.81).
    pub gravity: Vector3<f64>,
    joints: Vec<Joint>,
    bodies: Vec<Body>,
    frames: Vec<Frame>,
    tip: FrameId,
    /// Mass rigidly attached to the world (base links): counted in the total, not in dynamics.
    fixed_mass: f64,
    /// Mass of locked links dropped by [`LockedMass::Drop`].
    dropped_mass: f64,
    /// How the links look (the URDF's `<visual>`s): drawn, never in the dynamics.
    visuals: Vec<Visual>,
    /// The algorithms take the revolute-chain path ([`Model::revolute_chain`]).
    chain: bool,
}

/// The URDF text of the built-in KUKA LBR iiwa14.
pub const IIWA14_URDF: &str = include_str!("../../../../models/iiwa14.urdf");

impl Model {
    /// The built-in KUKA LBR iiwa14 R820 (Drake's parameters, `models/iiwa14.urdf`), with rotor
    /// inertia (armature) and the `flange` frame as its tip.
    pub fn iiwa14() -> Self {
        Self::from_urdf_str(IIWA14_URDF, "models/iiwa14.urdf", &UrdfOptions::default())
            .expect("the built-in iiwa14 URDF is valid")
    }

    /// How the links look: the URDF's `<visual>`s in their bodies' frames (for drawing only).
    pub fn visuals(&self) -> &[Visual] {
        &self.visuals
    }

    /// Number of degrees of freedom (n = nq = nv).
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// Whether the algorithms take their revolute-chain path: every joint revolute, each the
    /// child of the one before, the first on the world, and 6 or 7 of them (the iiwa, the
    /// Franka arms, the UR arms). The path's sizes are known at build time and it gives the
    /// general path's results to within rounding (1e-13 relative, `tests/chain.rs`). The loader
    /// selects it; [`Model::use_general_path`] turns it off.
    pub fn revolute_chain(&self) -> bool {
        self.chain
    }

    /// Run every algorithm on the general path (any tree of revolute and prismatic joints),
    /// even where the revolute-chain path applies: for comparing the two.
    pub fn use_general_path(&mut self) {
        self.chain = false;
    }

    /// Whether forward kinematics gives the same poses on both models at every q: the same
    /// joints (kind, parent, placement bit for bit), whatever the bodies' inertias and frames.
    pub fn same_kinematics(&self, other: &Model) -> bool {
        self.joints.len() == other.joints.len()
            && self.joints.iter().zip(&other.joints).all(|(a, b)| {
                a.kind == b.kind && a.parent == b.parent && a.placement == b.placement
            })
    }

    /// Whether the joints form a revolute chain of a size the specialised path is built for.
    pub(crate) fn is_revolute_chain(&self) -> bool {
        matches!(self.joints.len(), 6 | 7)
            && self
                .joints
                .iter()
                .enumerate()
                .all(|(i, j)| j.kind == JointKind::Revolute && j.parent == i.checked_sub(1))
    }

    /// The joints, in an order where every parent precedes its children.
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    /// The bodies; body `i` is moved by joint `i`.
    pub fn bodies(&self) -> &[Body] {
        &self.bodies
    }

    /// All named frames.
    pub fn frames(&self) -> &[Frame] {
        &self.frames
    }

    /// One frame.
    pub fn frame(&self, id: FrameId) -> &Frame {
        &self.frames[id.0]
    }

    /// The tip frame: the URDF link chosen with [`UrdfOptions::tip`], or the last leaf link.
    pub fn tip(&self) -> FrameId {
        self.tip
    }

    /// Look a frame up by name; the error suggests a close name.
    pub fn frame_id(&self, name: &str) -> Result<FrameId> {
        self.frames
            .iter()
            .position(|f| f.name == name)
            .map(FrameId)
            .ok_or_else(|| Error::UnknownFrame {
                name: name.to_owned(),
                hint: crate::error::frames_hint(name, self.frames.iter().map(|f| f.name.as_str())),
            })
    }

    /// Attach a new frame (a tool point such as a pen tip) to an existing frame with an offset
    /// `X_PF` (its pose in the parent frame P).
    pub fn add_frame(&mut self, name: &str, parent: &str, offset: Pose) -> Result<FrameId> {
        if self.frames.iter().any(|f| f.name == name) {
            return Err(Error::DuplicateFrame(name.to_owned()));
        }
        if !(offset.translation.iter().all(|x| x.is_finite())
            && offset.rotation.matrix().iter().all(|x| x.is_finite()))
        {
            return Err(Error::InvalidValue {
                what: format!("offset of frame '{name}'"),
                message: "not finite".into(),
            });
        }
        let p = self.frame(self.frame_id(parent)?).clone();
        self.frames.push(Frame {
            name: name.to_owned(),
            body: p.body,
            placement: p.placement * offset,
        });
        Ok(FrameId(self.frames.len() - 1))
    }

    /// Use (or disable, with zeros) the given armature per joint (kg·m²).
    pub fn set_armature(&mut self, armature: &[f64]) -> Result<()> {
        if armature.len() != self.dof() {
            return Err(Error::DimensionMismatch {
                what: "armature".into(),
                got: armature.len(),
                expected: self.dof(),
            });
        }
        if let Some(a) = armature.iter().find(|a| !(a.is_finite() && **a >= 0.0)) {
            return Err(Error::InvalidValue {
                what: "armature".into(),
                message: format!("{a} is not a finite non-negative inertia"),
            });
        }
        for (j, a) in self.joints.iter_mut().zip(armature) {
            j.armature = *a;
        }
        Ok(())
    }

    /// The armature of every joint (kg·m²).
    pub fn armature(&self) -> Vec<f64> {
        self.joints.iter().map(|j| j.armature).collect()
    }

    /// Total mass (kg): moving bodies plus links fixed to the world, without dropped links.
    pub fn total_mass(&self) -> f64 {
        self.moving_mass() + self.fixed_mass
    }

    /// Mass of the moving bodies (kg).
    pub fn moving_mass(&self) -> f64 {
        self.bodies.iter().map(|b| b.inertia.mass).sum()
    }

    /// Mass of locked links left out of the dynamics by [`LockedMass::Drop`] (kg).
    pub fn dropped_mass(&self) -> f64 {
        self.dropped_mass
    }

    /// Check that a joint vector has n finite entries.
    pub fn check_vector(&self, what: &str, v: &[f64]) -> Result<()> {
        if v.len() != self.dof() {
            return Err(Error::DimensionMismatch {
                what: what.into(),
                got: v.len(),
                expected: self.dof(),
            });
        }
        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            return Err(Error::InvalidValue {
                what: what.into(),
                message: format!("entry {i} is {}", v[i]),
            });
        }
        Ok(())
    }

    /// Attach `payload` (in the frame `frame`'s coordinates) to that frame's body, e.g. a tool.
    pub fn add_payload(&mut self, frame: FrameId, payload: RigidInertia) -> Result<()> {
        let f = self.frame(frame).clone();
        let body = f.body.ok_or_else(|| Error::InvalidValue {
            what: "payload".into(),
            message: format!("frame '{}' is fixed to the world", f.name),
        })?;
        self.bodies[body].inertia += payload.transformed(&f.placement);
        Ok(())
    }
}
