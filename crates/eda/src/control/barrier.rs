//! A repulsive barrier at the joint limits: inside a zone of width z next to a limit, the
//! joint is pushed back with
//!
//! τᵢ = ∓ k (z/dᵢ − 1) − b q̇ᵢ (the damping only while it moves toward the limit),
//!
//! dᵢ the distance to the limit (floored at z/100). It is zero at the zone's edge and grows
//! without bound toward the limit (k·99 at the floor, where the drives' effort limits clip
//! it), so a task that pushes a joint past its limit meets a rising torque and stops short.

/// The barrier's settings and the model's limits.
#[derive(Clone, Debug, PartialEq)]
pub struct JointLimitBarrier {
    lower: Vec<f64>,
    upper: Vec<f64>,
    zone: f64,
    stiffness: f64,
    damping: f64,
}

impl JointLimitBarrier {
    /// A barrier of `zone_rad` (the zone's width inside each limit), `stiffness_nm` (k, N·m)
    /// and `damping_nms_per_rad` (b) at limits `lower`, `upper` (rad). The zone must be
    /// positive and smaller than half of every joint's range.
    pub fn new(
        lower: Vec<f64>,
        upper: Vec<f64>,
        zone_rad: f64,
        stiffness_nm: f64,
        damping_nms_per_rad: f64,
    ) -> crate::Result<Self> {
        let bad = |message: String| crate::Error::InvalidValue {
            what: "joint-limit barrier".into(),
            message,
        };
        let narrowest = lower
            .iter()
            .zip(&upper)
            .map(|(l, u)| u - l)
            .fold(f64::INFINITY, f64::min);
        if !(zone_rad > 0.0 && 2.0 * zone_rad < narrowest) {
            return Err(bad(format!(
                "zone {zone_rad} rad must be positive and under half the narrowest joint range ({narrowest:.4} rad)"
            )));
        }
        for (what, v) in [
            ("stiffness", stiffness_nm),
            ("damping", damping_nms_per_rad),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(bad(format!("{what} {v} must be finite and not negative")));
            }
        }
        Ok(Self {
            lower,
            upper,
            zone: zone_rad,
            stiffness: stiffness_nm,
            damping: damping_nms_per_rad,
        })
    }

    /// Add the barrier's torque at q, q̇ to `tau` (allocation-free).
    pub fn add_torque(&self, q: &[f64], qd: &[f64], tau: &mut [f64]) {
        let z = self.zone;
        let floor = z / 100.0;
        for i in 0..q.len() {
            let to_upper = self.upper[i] - q[i];
            let to_lower = q[i] - self.lower[i];
            if to_upper < z {
                let d = to_upper.max(floor);
                tau[i] -= self.stiffness * (z / d - 1.0) + self.damping * qd[i].max(0.0);
            } else if to_lower < z {
                let d = to_lower.max(floor);
                tau[i] += self.stiffness * (z / d - 1.0) - self.damping * qd[i].min(0.0);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zero_outside_the_zone_rising_toward_the_limit_and_pushing_back() {
        let b = JointLimitBarrier::new(vec![-1.0], vec![1.0], 0.1, 10.0, 2.0).unwrap();
        let tau = |q: f64, qd: f64| {
            let mut t = [0.0];
            b.add_torque(&[q], &[qd], &mut t);
            t[0]
        };
        assert_eq!(tau(0.0, 5.0), 0.0);
        assert_eq!(tau(0.89, 0.0), 0.0);
        assert!((tau(0.95, 0.0) + 10.0).abs() < 1e-9); // half the zone: k (2 − 1)
        assert!(tau(0.99, 0.0) < tau(0.95, 0.0));
        assert!((tau(1.5, 0.0) + 990.0).abs() < 1e-9); // floored at z/100 past the limit
        assert!((tau(-0.95, 0.0) - 10.0).abs() < 1e-9);
        // damping only toward the limit
        assert!((tau(0.95, 1.0) + 12.0).abs() < 1e-9);
        assert!((tau(0.95, -1.0) + 10.0).abs() < 1e-9);
        assert!(JointLimitBarrier::new(vec![-1.0], vec![1.0], 1.0, 1.0, 1.0).is_err());
        assert!(JointLimitBarrier::new(vec![-1.0], vec![1.0], 0.1, f64::NAN, 1.0).is_err());
    }
}
