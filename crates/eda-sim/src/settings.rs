//! The simulator's settings (`[environment.sim]`): friction, noise, drives, rotor inertia,
//! payload and the position servo, with their checks.

use serde::{Deserialize, Serialize};

pub(crate) fn invalid(what: &str, message: String) -> eda::Error {
    eda::Error::InvalidValue {
        what: what.into(),
        message,
    }
}

/// `v` must be finite and > 0 (or ≥ 0 when `zero_ok`).
pub fn check_value(what: &str, name: &str, v: f64, zero_ok: bool) -> eda::Result<()> {
    let ok = v.is_finite() && (v > 0.0 || (zero_ok && v == 0.0));
    if ok {
        Ok(())
    } else {
        let bound = if zero_ok { "non-negative" } else { "positive" };
        Err(invalid(
            what,
            format!("{name} = {v} must be finite and {bound}"),
        ))
    }
}

/// How the simulated robot behaves (the task file's `[environment.sim]`; the control period
/// and the table come from the task's own keys).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimSpec {
    /// Physics substeps per control period (semi-implicit Euler).
    pub substeps: usize,
    /// Viscous joint friction (N·m·s/rad), every joint.
    pub viscous_friction: f64,
    /// Coulomb joint friction (N·m), every joint, regularised over `coulomb_velocity_rad_s`.
    pub coulomb_friction: f64,
    /// Velocity scale of the regularised Coulomb friction (rad/s).
    pub coulomb_velocity_rad_s: f64,
    /// The robot's built-in gravity compensation of the modelled arm and tool.
    pub gravity_compensation: bool,
    /// Standard deviation of the noise on measured q (rad).
    pub q_noise_rad: f64,
    /// Seed of the noise.
    pub seed: u64,
    /// Clamp commanded torques to the model's effort limits, as the drives do.
    pub torque_limits: bool,
    /// How joint position commands are followed: `None`, an ideal position-controlled arm (it
    /// is at the command a period later; no contact); or a drive-side servo on the simulated
    /// dynamics (contact, friction and canvas included).
    pub position_servo: Option<PositionServo>,
    /// The simulated arm's rotor inertia as a factor of the model's, per joint (the
    /// controller's model keeps the model's): an arm whose apparent inertia differs.
    pub armature_scale: Option<Vec<f64>>,
    /// The simulated arm's rotor inertia per joint (kg·m², reflected to the joint), instead of
    /// the model's; `armature_scale` then scales these.
    pub joint_armature: Option<Vec<f64>>,
    /// Viscous friction per joint (N·m·s/rad), instead of `viscous_friction` for every joint.
    pub joint_viscous_friction: Option<Vec<f64>>,
    /// Coulomb friction per joint (N·m), instead of `coulomb_friction` for every joint.
    pub joint_coulomb_friction: Option<Vec<f64>>,
    /// An unmodelled payload on the tip's body: the simulated arm carries it, the robot's
    /// gravity compensation does not know it.
    pub payload: Option<Payload>,
    /// The drives' torque loop as a first-order lag of this time constant (s, 0 to 0.1; 0:
    /// the commanded torque acts at once): τ_applied follows τ_cmd by dτ/dt = (τ_cmd − τ)/T.
    /// Position actuation lags the servo's torque; the ideal position source refuses it.
    pub torque_lag_s: f64,
    /// A pure delay of the commanded torque (s, 0 to 0.1; torque actuation only, refused with
    /// position actuation): the drives apply
    /// the command of `torque_delay_s` ago (before the lag, if both), each substep the mean
    /// of the delayed command over it, so the delay need not be a whole number of substeps.
    pub torque_delay_s: f64,
    /// Stribeck friction per joint (N·m): static friction's excess over the Coulomb level at
    /// rest, fading with speed as exp(−(q̇/v_s)²) (v_s = `stribeck_velocity_rad_s`).
    pub joint_stribeck_friction: Option<Vec<f64>>,
    /// The Stribeck velocity v_s (rad/s).
    pub stribeck_velocity_rad_s: f64,
    /// Position-dependent friction per joint (N·m, ±1000): the Coulomb level's first
    /// harmonic in the joint's angle, level(q) = max(0, c + a cos q + b sin q), with c the
    /// joint's Coulomb friction, a from this list and b from `joint_coulomb_friction_sin`
    /// (either alone: the other 0). Friction that varies with where the joint is, as a
    /// gravity-loaded joint's gears or a worn bearing's do; the level never goes below 0, so
    /// the friction never drives the joint.
    pub joint_coulomb_friction_cos: Option<Vec<f64>>,
    /// The sine term b of the position-dependent Coulomb level (N·m, ±1000).
    pub joint_coulomb_friction_sin: Option<Vec<f64>>,
    /// A constant torque per joint (N·m, −50 to 50) the drives add to every command: an
    /// offset of the torque loop (a sensor's zero, say) the controller does not know.
    pub joint_torque_offset: Option<Vec<f64>>,
    /// Joint elasticity between rotor and link (N·m/rad per joint, 100 to 1e6): the rotors'
    /// inertia moves to the motor side and drives the links through K (θ − q) + D (θ̇ − q̇);
    /// the encoders read the rotors. `None`: rigid joints.
    pub joint_elasticity_nm_per_rad: Option<Vec<f64>>,
    /// The elasticity's damping D per joint (N·m·s/rad, 0 to 1e3; none: 0).
    pub joint_elasticity_damping_nms_per_rad: Option<Vec<f64>>,
}

/// A point mass fixed to the tip frame's body.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Payload {
    /// Its mass (kg), 0 to 50.
    pub mass_kg: f64,
    /// Where it sits in the tip frame (m).
    #[serde(default)]
    pub com_m: [f64; 3],
}

/// A drive-side joint position servo, as a position-controlled robot runs it: each command is
/// interpolated linearly over the control period, and every substep the drives apply
/// τ = K (q_ref − q) + D (q̇_ref − q̇) on top of the gravity compensation.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PositionServo {
    /// K (N·m/rad), every joint.
    pub stiffness_nm_per_rad: f64,
    /// D (N·m·s/rad), every joint.
    pub damping_nms_per_rad: f64,
}

impl SimSpec {
    /// Check that every per-joint list has `n` entries (the arm's joints), in the order the
    /// simulator reads them.
    pub fn check_joints(&self, n: usize) -> eda::Result<()> {
        let lists = [
            ("joint_viscous_friction", &self.joint_viscous_friction),
            ("joint_coulomb_friction", &self.joint_coulomb_friction),
            ("joint_stribeck_friction", &self.joint_stribeck_friction),
            (
                "joint_coulomb_friction_cos",
                &self.joint_coulomb_friction_cos,
            ),
            (
                "joint_coulomb_friction_sin",
                &self.joint_coulomb_friction_sin,
            ),
            ("armature_scale", &self.armature_scale),
            ("joint_armature", &self.joint_armature),
            ("joint_torque_offset", &self.joint_torque_offset),
            (
                "joint_elasticity_nm_per_rad",
                &self.joint_elasticity_nm_per_rad,
            ),
            (
                "joint_elasticity_damping_nms_per_rad",
                &self.joint_elasticity_damping_nms_per_rad,
            ),
        ];
        for (key, v) in lists {
            if let Some(v) = v.as_ref().filter(|v| v.len() != n) {
                return Err(eda::Error::DimensionMismatch {
                    what: format!("sim {key}"),
                    got: v.len(),
                    expected: n,
                });
            }
        }
        Ok(())
    }

    /// Check the values: 1 to 1000 substeps, non-negative friction and noise, a positive
    /// Coulomb velocity, and the servo's own values.
    pub fn validate(&self) -> eda::Result<()> {
        if !(1..=1000).contains(&self.substeps) {
            return Err(eda::Error::InvalidValue {
                what: "sim".into(),
                message: format!("substeps = {} must be 1 to 1000", self.substeps),
            });
        }
        check_value("sim", "viscous_friction", self.viscous_friction, true)?;
        check_value("sim", "coulomb_friction", self.coulomb_friction, true)?;
        check_value(
            "sim",
            "coulomb_velocity_rad_s",
            self.coulomb_velocity_rad_s,
            false,
        )?;
        check_value("sim", "q_noise_rad", self.q_noise_rad, true)?;
        let per_joint = [
            ("armature_scale", &self.armature_scale, 10.0, false),
            ("joint_armature", &self.joint_armature, 100.0, true),
            (
                "joint_viscous_friction",
                &self.joint_viscous_friction,
                1e3,
                true,
            ),
            (
                "joint_coulomb_friction",
                &self.joint_coulomb_friction,
                1e3,
                true,
            ),
            (
                "joint_stribeck_friction",
                &self.joint_stribeck_friction,
                1e3,
                true,
            ),
        ];
        for (key, values, max, zero) in per_joint {
            for v in values.iter().flatten() {
                check_value("sim", key, *v, zero)?;
                if *v > max {
                    return Err(eda::Error::InvalidValue {
                        what: "sim".into(),
                        message: format!("{key} entry {v} is more than {max}"),
                    });
                }
            }
        }
        check_value(
            "sim",
            "stribeck_velocity_rad_s",
            self.stribeck_velocity_rad_s,
            false,
        )?;
        for (key, v) in [
            ("torque_lag_s", self.torque_lag_s),
            ("torque_delay_s", self.torque_delay_s),
        ] {
            check_value("sim", key, v, true)?;
            if v > 0.1 {
                return Err(eda::Error::InvalidValue {
                    what: "sim".into(),
                    message: format!("{key} = {v} s is more than 0.1 s"),
                });
            }
        }
        self.check_elasticity_and_offset()?;
        if let Some(p) = &self.payload {
            check_value("sim", "payload.mass_kg", p.mass_kg, true)?;
            if p.mass_kg > 50.0 || p.com_m.iter().any(|x| !(x.is_finite() && x.abs() <= 2.0)) {
                return Err(eda::Error::InvalidValue {
                    what: "sim".into(),
                    message: "payload: mass_kg at most 50, com_m within 2 m of the tip".into(),
                });
            }
        }
        if let Some(servo) = self.position_servo {
            check_value(
                "position_servo",
                "stiffness_nm_per_rad",
                servo.stiffness_nm_per_rad,
                false,
            )?;
            check_value(
                "position_servo",
                "damping_nms_per_rad",
                servo.damping_nms_per_rad,
                true,
            )?;
        }
        Ok(())
    }
}

impl SimSpec {
    /// The elastic joints' springs and dampers (a damper needs its spring), the
    /// position-dependent friction and the torque offsets.
    fn check_elasticity_and_offset(&self) -> eda::Result<()> {
        for v in self.joint_elasticity_nm_per_rad.iter().flatten() {
            if !(v.is_finite() && (100.0..=1e6).contains(v)) {
                return Err(eda::Error::InvalidValue {
                    what: "sim".into(),
                    message: format!(
                        "joint_elasticity_nm_per_rad entry {v} must be 100 to 1e6 N·m/rad"
                    ),
                });
            }
        }
        for v in self.joint_elasticity_damping_nms_per_rad.iter().flatten() {
            check_value("sim", "joint_elasticity_damping_nms_per_rad", *v, true)?;
            if *v > 1e3 {
                return Err(eda::Error::InvalidValue {
                    what: "sim".into(),
                    message: format!(
                        "joint_elasticity_damping_nms_per_rad entry {v} is more than 1000"
                    ),
                });
            }
        }
        if self.joint_elasticity_damping_nms_per_rad.is_some()
            && self.joint_elasticity_nm_per_rad.is_none()
        {
            return Err(eda::Error::InvalidValue {
                what: "sim".into(),
                message: "joint_elasticity_damping_nms_per_rad needs joint_elasticity_nm_per_rad (a damper without its spring)".into(),
            });
        }
        for (key, values) in [
            (
                "joint_coulomb_friction_cos",
                &self.joint_coulomb_friction_cos,
            ),
            (
                "joint_coulomb_friction_sin",
                &self.joint_coulomb_friction_sin,
            ),
        ] {
            for v in values.iter().flatten() {
                if !(v.is_finite() && v.abs() <= 1e3) {
                    return Err(eda::Error::InvalidValue {
                        what: "sim".into(),
                        message: format!("{key} entry {v} must be finite, within ±1000 N·m"),
                    });
                }
            }
        }
        for v in self.joint_torque_offset.iter().flatten() {
            if !(v.is_finite() && v.abs() <= 50.0) {
                return Err(eda::Error::InvalidValue {
                    what: "sim".into(),
                    message: format!(
                        "joint_torque_offset entry {v} must be finite, within ±50 N·m"
                    ),
                });
            }
        }
        Ok(())
    }
}

impl Default for SimSpec {
    fn default() -> Self {
        Self {
            substeps: 1,
            viscous_friction: 0.0,
            coulomb_friction: 0.0,
            coulomb_velocity_rad_s: 0.01,
            gravity_compensation: true,
            q_noise_rad: 0.0,
            seed: 1,
            torque_limits: true,
            position_servo: None,
            armature_scale: None,
            joint_armature: None,
            joint_viscous_friction: None,
            joint_coulomb_friction: None,
            payload: None,
            torque_lag_s: 0.0,
            torque_delay_s: 0.0,
            joint_stribeck_friction: None,
            stribeck_velocity_rad_s: 0.05,
            joint_coulomb_friction_cos: None,
            joint_coulomb_friction_sin: None,
            joint_torque_offset: None,
            joint_elasticity_nm_per_rad: None,
            joint_elasticity_damping_nms_per_rad: None,
        }
    }
}
