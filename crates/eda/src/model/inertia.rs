use nalgebra::{Matrix3, Vector3};

use crate::spatial::{skew, Pose, Twist, Wrench};

/// The spatial inertia of a rigid body about the origin of the frame it is expressed in:
/// mass m (kg), first moment h = m·c (kg·m, c the centre of mass) and the rotational inertia
/// I_o about the origin (kg·m²).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigidInertia {
    /// Mass (kg).
    pub mass: f64,
    /// First moment of mass h = m·c (kg·m).
    pub first_moment: Vector3<f64>,
    /// Rotational inertia about the frame's origin (kg·m²), symmetric.
    pub rotational: Matrix3<f64>,
}

impl Default for RigidInertia {
    fn default() -> Self {
        Self::zero()
    }
}

impl RigidInertia {
    /// No mass.
    pub fn zero() -> Self {
        Self {
            mass: 0.0,
            first_moment: Vector3::zeros(),
            rotational: Matrix3::zeros(),
        }
    }

    /// From a mass, its centre of mass and the inertia about the centre of mass (same axes).
    pub fn from_com(mass: f64, com: Vector3<f64>, inertia_about_com: Matrix3<f64>) -> Self {
        // Parallel axis theorem: I_o = I_c + m ([c]×ᵀ [c]×).
        let c = skew(&com);
        Self {
            mass,
            first_moment: com * mass,
            rotational: inertia_about_com - c * c * mass,
        }
    }

    /// Centre of mass (m); the origin for a massless body.
    pub fn com(&self) -> Vector3<f64> {
        if self.mass > 0.0 {
            self.first_moment / self.mass
        } else {
            Vector3::zeros()
        }
    }

    /// Rotational inertia about the centre of mass (kg·m²).
    pub fn inertia_about_com(&self) -> Matrix3<f64> {
        let c = skew(&self.com());
        self.rotational + c * c * self.mass
    }

    /// This inertia, given in frame B, expressed in frame A where `pose = X_AB`.
    #[inline]
    pub fn transformed(&self, pose: &Pose) -> Self {
        let r = pose.rotation.matrix();
        let p = &pose.translation;
        let h = r * self.first_moment;
        // I_o' = R I_o Rᵀ − [h]×[p]× − [p]×[h]× − m [p]×², expanded with
        // [a]×[b]× = b aᵀ − (a·b) I into outer products; symmetric, so the upper triangle is
        // computed and mirrored (R I_o: 27 products, then 6 entries of (R I_o) Rᵀ: 18)
        let ri = r * self.rotational;
        let diag = 2.0 * h.dot(p) + self.mass * p.norm_squared();
        let mp = p * self.mass;
        let mut rotational = Matrix3::zeros();
        for a in 0..3 {
            for b in a..3 {
                let rir = ri[(a, 0)] * r[(b, 0)] + ri[(a, 1)] * r[(b, 1)] + ri[(a, 2)] * r[(b, 2)];
                let x = rir - h[a] * p[b] - h[b] * p[a] - mp[a] * p[b];
                rotational[(a, b)] = x;
                rotational[(b, a)] = x;
            }
            rotational[(a, a)] += diag;
        }
        Self {
            mass: self.mass,
            first_moment: h + p * self.mass,
            rotational,
        }
    }

    /// The momentum wrench `I v` of this body moving with twist v (same frame).
    #[inline]
    pub fn apply(&self, v: &Twist) -> Wrench {
        Wrench::new(
            v.linear * self.mass + v.angular.cross(&self.first_moment),
            self.rotational * v.angular + self.first_moment.cross(&v.linear),
        )
    }
}

impl std::ops::AddAssign for RigidInertia {
    fn add_assign(&mut self, rhs: Self) {
        self.mass += rhs.mass;
        self.first_moment += rhs.first_moment;
        self.rotational += rhs.rotational;
    }
}
