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
pub(crate) fn check_value(what: &str, name: &str, v: f64, zero_ok: bool) -> eda::Result<()> {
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

impl Table {
    /// The force on a single contact point at `p` moving at `v` (world), zero above the surface.
    #[inline]
    pub fn force(&self, p: &Vector3<f64>, v: &Vector3<f64>) -> Vector3<f64> {
        let depth = self.height_m - p.z;
        if depth <= 0.0 {
            return Vector3::zeros();
        }
        let fn_ = (self.stiffness_n_per_m * depth - self.damping_n_s_per_m * v.z).max(0.0);
        let vt2 = v.x * v.x + v.y * v.y;
        let k = -self.friction * fn_
            / (vt2 + self.friction_velocity_m_s * self.friction_velocity_m_s).sqrt();
        Vector3::new(k * v.x, k * v.y, fn_)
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
