use nalgebra::Vector3;

/// Spatial motion of a frame: angular velocity (rad/s) and the linear velocity (m/s) of the point
/// at the frame's origin, both in the frame's axes unless a function says otherwise.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Twist {
    /// Angular velocity ω (rad/s).
    pub angular: Vector3<f64>,
    /// Linear velocity v of the reference point (m/s).
    pub linear: Vector3<f64>,
}

/// Spatial force: a force (N) and the torque (N·m) about the reference point.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Wrench {
    /// Force f (N).
    pub force: Vector3<f64>,
    /// Torque n about the reference point (N·m).
    pub torque: Vector3<f64>,
}

impl Twist {
    /// A twist from angular (rad/s) and linear (m/s) parts.
    pub fn new(angular: Vector3<f64>, linear: Vector3<f64>) -> Self {
        Self { angular, linear }
    }

    /// Motion cross product `self × m` (the derivative of m carried by this motion).
    pub fn cross_motion(&self, m: &Twist) -> Twist {
        Twist::new(
            self.angular.cross(&m.angular),
            self.angular.cross(&m.linear) + self.linear.cross(&m.angular),
        )
    }

    /// Force cross product `self ×* f`.
    pub fn cross_force(&self, f: &Wrench) -> Wrench {
        Wrench::new(
            self.angular.cross(&f.force),
            self.angular.cross(&f.torque) + self.linear.cross(&f.force),
        )
    }

    /// The power (W) of a wrench on this motion: f·v + n·ω.
    pub fn power(&self, f: &Wrench) -> f64 {
        self.linear.dot(&f.force) + self.angular.dot(&f.torque)
    }
}

impl Wrench {
    /// A wrench from force (N) and torque (N·m).
    pub fn new(force: Vector3<f64>, torque: Vector3<f64>) -> Self {
        Self { force, torque }
    }
}
