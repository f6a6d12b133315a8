use std::ops::Mul;

use nalgebra::{Point3, Rotation3, Vector3};

use super::{so3, Twist, Wrench};

/// A rigid transform on SE(3): `X_AB` holds the orientation `R_AB` and the position `p_AB` of
/// frame B in frame A, and maps B coordinates to A coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// `R_AB`: the axes of B expressed in A.
    pub rotation: Rotation3<f64>,
    /// `p_AB`: the origin of B expressed in A (m).
    pub translation: Vector3<f64>,
}

impl Default for Pose {
    fn default() -> Self {
        Self::identity()
    }
}

impl Pose {
    /// The identity transform.
    pub fn identity() -> Self {
        Self {
            rotation: Rotation3::identity(),
            translation: Vector3::zeros(),
        }
    }

    /// A pose from a rotation and a translation (m).
    pub fn new(rotation: Rotation3<f64>, translation: Vector3<f64>) -> Self {
        Self {
            rotation,
            translation,
        }
    }

    /// A pure translation (m).
    pub fn from_translation(translation: Vector3<f64>) -> Self {
        Self::new(Rotation3::identity(), translation)
    }

    /// URDF's `<origin xyz rpy>`: translation (m) and fixed-axis roll, pitch, yaw (rad).
    pub fn from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Self {
        Self::new(so3::from_rpy(rpy[0], rpy[1], rpy[2]), Vector3::from(xyz))
    }

    /// The inverse transform `X_BA = X_AB⁻¹`.
    pub fn inverse(&self) -> Self {
        let rt = self.rotation.inverse();
        Self::new(rt, -(rt * self.translation))
    }

    /// A point given in B, expressed in A.
    pub fn transform_point(&self, p: &Point3<f64>) -> Point3<f64> {
        Point3::from(self.rotation * p.coords + self.translation)
    }

    /// A position vector of a point given in B, expressed in A.
    pub fn transform_position(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rotation * p + self.translation
    }

    /// A twist given in B (at B's origin, B's axes), expressed in A (at A's origin, A's axes).
    pub fn act_twist(&self, v: &Twist) -> Twist {
        let angular = self.rotation * v.angular;
        Twist::new(
            angular,
            self.rotation * v.linear + self.translation.cross(&angular),
        )
    }

    /// A wrench given in B (about B's origin), expressed in A (about A's origin).
    pub fn act_wrench(&self, f: &Wrench) -> Wrench {
        let force = self.rotation * f.force;
        Wrench::new(
            force,
            self.rotation * f.torque + self.translation.cross(&force),
        )
    }

    /// Largest absolute difference of rotation matrix entries and translation components.
    pub fn max_abs_diff(&self, other: &Pose) -> f64 {
        let dr = (self.rotation.matrix() - other.rotation.matrix()).amax();
        let dp = (self.translation - other.translation).amax();
        dr.max(dp)
    }
}

impl Mul for Pose {
    type Output = Pose;
    /// Composition: `X_AC = X_AB * X_BC`.
    fn mul(self, rhs: Pose) -> Pose {
        Pose::new(
            self.rotation * rhs.rotation,
            self.rotation * rhs.translation + self.translation,
        )
    }
}

impl Mul<&Pose> for &Pose {
    type Output = Pose;
    fn mul(self, rhs: &Pose) -> Pose {
        *self * *rhs
    }
}
