//! The scene a task describes around the robot: the table, the tools' contact geometry, the
//! canvas and the simulator's settings. Plain values with their checks; `eda-sim` turns them
//! into physics, a real robot ignores them.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// A horizontal table top at height `height_m` with compliant contact.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Table {
    /// Height of the surface (m, world z).
    pub height_m: f64,
    /// Normal stiffness of the contact (N/m), shared by a tool's contact points.
    pub stiffness_n_per_m: f64,
    /// Normal damping of the contact (N·s/m), shared by a tool's contact points.
    pub damping_n_s_per_m: f64,
    /// Coulomb friction coefficient μ.
    pub friction: f64,
    /// Velocity scale of the regularised friction (m/s): F_t = −μ F_n v_t / √(|v_t|² + ε²).
    pub friction_velocity_m_s: f64,
}

fn invalid(what: &str, message: String) -> eda::Error {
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

impl Table {
    /// Check the values: a finite height, positive stiffness and friction velocity,
    /// non-negative damping and friction.
    pub fn validate(&self) -> eda::Result<()> {
        if !self.height_m.is_finite() {
            return Err(invalid(
                "table",
                format!("height_m = {} must be finite", self.height_m),
            ));
        }
        check_value("table", "stiffness_n_per_m", self.stiffness_n_per_m, false)?;
        check_value("table", "damping_n_s_per_m", self.damping_n_s_per_m, true)?;
        check_value("table", "friction", self.friction, true)?;
        check_value(
            "table",
            "friction_velocity_m_s",
            self.friction_velocity_m_s,
            false,
        )
    }
}

impl Default for Table {
    fn default() -> Self {
        Self {
            height_m: 0.0,
            stiffness_n_per_m: 2.0e4,
            damping_n_s_per_m: 200.0,
            friction: 0.2,
            friction_velocity_m_s: 0.01,
        }
    }
}

/// The contact geometry of the tool at the end of the arm, in the tool frame's coordinates.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind", deny_unknown_fields)]
pub enum Tool {
    /// No contact geometry.
    None,
    /// A point at the tool frame's origin.
    Pen,
    /// A rectangular pad in the tool frame's xy plane, centred at its origin, sampled by
    /// `points_x × points_y` contact points.
    Eraser {
        /// Pad length along the frame's x (m).
        length_m: f64,
        /// Pad width along the frame's y (m).
        width_m: f64,
        /// Contact points along x.
        points_x: usize,
        /// Contact points along y.
        points_y: usize,
    },
}

/// The most contact points along one side of an eraser pad.
pub const MAX_PAD_POINTS: usize = 100;

impl Tool {
    /// Check an eraser's size (positive) and sampling (1 to [`MAX_PAD_POINTS`] per side).
    pub fn validate(&self) -> eda::Result<()> {
        if let Tool::Eraser {
            length_m,
            width_m,
            points_x,
            points_y,
        } = *self
        {
            check_value("eraser", "length_m", length_m, false)?;
            check_value("eraser", "width_m", width_m, false)?;
            for (name, n) in [("points_x", points_x), ("points_y", points_y)] {
                if !(1..=MAX_PAD_POINTS).contains(&n) {
                    return Err(invalid(
                        "eraser",
                        format!("{name} = {n} must be 1 to {MAX_PAD_POINTS}"),
                    ));
                }
            }
        }
        Ok(())
    }

    /// The contact points in the tool frame (m).
    pub fn points(&self) -> Vec<Vector3<f64>> {
        match *self {
            Tool::None => Vec::new(),
            Tool::Pen => vec![Vector3::zeros()],
            Tool::Eraser {
                length_m,
                width_m,
                points_x,
                points_y,
            } => {
                let mut v = Vec::new();
                for i in 0..points_x.max(1) {
                    for j in 0..points_y.max(1) {
                        let fx = if points_x > 1 {
                            i as f64 / (points_x - 1) as f64 - 0.5
                        } else {
                            0.0
                        };
                        let fy = if points_y > 1 {
                            j as f64 / (points_y - 1) as f64 - 0.5
                        } else {
                            0.0
                        };
                        v.push(Vector3::new(fx * length_m, fy * width_m, 0.0));
                    }
                }
                v
            }
        }
    }
}

/// Where the canvas lies on the table and how ink is made.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CanvasConfig {
    /// World x, y of the canvas corner with the smallest coordinates (m).
    pub origin_m: [f64; 2],
    /// Extent along world x and y (m).
    pub size_m: [f64; 2],
    /// Cell size (m).
    pub resolution_m: f64,
    /// Radius of the pen's stroke (m).
    pub pen_radius_m: f64,
    /// Normal force above which the pen leaves ink and the eraser removes it (N).
    pub threshold_n: f64,
}

impl Default for CanvasConfig {
    fn default() -> Self {
        Self {
            origin_m: [0.3, -0.3],
            size_m: [0.6, 0.6],
            resolution_m: 0.0005,
            pen_radius_m: 0.001,
            threshold_n: 0.5,
        }
    }
}

/// The most cells a canvas may have (one byte each).
pub const MAX_CANVAS_CELLS: f64 = 1e8;

impl CanvasConfig {
    /// Check the values: finite, a positive size, resolution and pen radius, a non-negative
    /// threshold, and at most [`MAX_CANVAS_CELLS`] cells.
    pub fn validate(&self) -> eda::Result<()> {
        let bad = |message: String| eda::Error::InvalidValue {
            what: "canvas".into(),
            message,
        };
        let all = [
            self.origin_m[0],
            self.origin_m[1],
            self.size_m[0],
            self.size_m[1],
        ];
        if all.iter().any(|x| !x.is_finite()) {
            return Err(bad("origin_m and size_m must be finite".into()));
        }
        for (what, v) in [
            ("size_m[0]", self.size_m[0]),
            ("size_m[1]", self.size_m[1]),
            ("resolution_m", self.resolution_m),
            ("pen_radius_m", self.pen_radius_m),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(bad(format!("{what} = {v} must be positive")));
            }
        }
        if !(self.threshold_n.is_finite() && self.threshold_n >= 0.0) {
            return Err(bad(format!(
                "threshold_n = {} must be non-negative",
                self.threshold_n
            )));
        }
        let cells = (self.size_m[0] / self.resolution_m).ceil()
            * (self.size_m[1] / self.resolution_m).ceil();
        if cells > MAX_CANVAS_CELLS {
            return Err(bad(format!(
                "{:.3} m × {:.3} m at {} m is {cells:.3e} cells, more than {MAX_CANVAS_CELLS:e}",
                self.size_m[0], self.size_m[1], self.resolution_m
            )));
        }
        Ok(())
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
            ("armature_scale", &self.armature_scale),
            ("joint_armature", &self.joint_armature),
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
        }
    }
}
