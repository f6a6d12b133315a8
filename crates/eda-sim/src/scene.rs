//! The simulated world's section of a task file ([`Scene`]: `[environment]`): the table, the
//! canvas and the simulator's settings, and the tools' contact geometry ([`Tool`]), with their
//! checks, their keys' ranges and a calibration file's merge. `eda-task` parses a task with it
//! ([`eda_task::TaskSpec<Scene>`](eda_task::TaskSpec)); this crate turns it into physics.

use eda_task::environment::{Applied, Contact, Environment, ToolShape, WorldError};
use eda_task::ranges::KeyRange;
use eda_task::TaskError;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::calibration::Calibrated;
use crate::settings::invalid;
pub use crate::settings::{check_value, Payload, PositionServo, SimSpec};

/// The simulated world around the robot: a task file's `[environment]`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// The table.
    #[serde(default)]
    pub table: Option<Table>,
    /// A canvas on the table.
    #[serde(default)]
    pub canvas: Option<CanvasConfig>,
    /// Simulator settings.
    #[serde(default)]
    pub sim: SimSpec,
}

impl Scene {
    /// The keys of `spec` that describe the simulated world, as given (not defaults): what a
    /// real robot leaves out ([`eda_task::PreparedTask::without_world`]).
    pub fn keys_given(spec: &crate::TaskSpec) -> Vec<&'static str> {
        let env = &spec.environment;
        let contact = spec.robot.tools.iter().any(|t| t.contact != Tool::None);
        [
            (env.table.is_some(), "environment.table"),
            (env.canvas.is_some(), "environment.canvas"),
            (env.sim != SimSpec::default(), "environment.sim"),
            (contact, "robot.tools[].contact"),
            (spec.robot.calibration.is_some(), "robot.calibration"),
        ]
        .into_iter()
        .filter_map(|(given, key)| given.then_some(key))
        .collect()
    }
}

impl Environment for Scene {
    type Contact = Tool;
    const RANGES: &'static [KeyRange] = crate::keys::RANGES;

    fn validate(&self) -> Result<(), WorldError> {
        if let Some(t) = &self.table {
            t.validate()
                .map_err(|e| WorldError::new("environment.table", e))?;
        }
        if let Some(c) = &self.canvas {
            c.validate()
                .map_err(|e| WorldError::new("environment.canvas", e))?;
        }
        self.sim
            .validate()
            .map_err(|e| WorldError::new("environment.sim", e))
    }

    fn check_joints(&self, dof: usize) -> Result<(), WorldError> {
        self.sim
            .check_joints(dof)
            .map_err(|e| WorldError::new("environment.sim", e))
    }

    fn calibrate(&mut self, text: &str, shown: &str) -> Result<Applied, TaskError> {
        let (calibrated, fit) = Calibrated::parse_with_fit(text, shown)?;
        let keys = calibrated
            .keys()
            .into_iter()
            .map(|k| format!("environment.sim.{k}"))
            .collect();
        calibrated.apply(&mut self.sim);
        Ok(Applied {
            keys,
            caveat: fit.and_then(|f| f.caveat()),
        })
    }

    fn table_height_m(&self) -> Option<f64> {
        self.table.map(|t| t.height_m)
    }

    fn has_canvas(&self) -> bool {
        self.canvas.is_some()
    }

    /// As the simulated arm sets it: `joint_armature` (else the model's) times
    /// `armature_scale`.
    fn plant_armature(&self, own: &[f64]) -> Option<Vec<f64>> {
        let sim = &self.sim;
        if sim.armature_scale.is_none() && sim.joint_armature.is_none() {
            return None;
        }
        let base = sim.joint_armature.as_deref().unwrap_or(own);
        let scale = |i: usize| sim.armature_scale.as_ref().map_or(1.0, |s| s[i]);
        Some(base.iter().enumerate().map(|(i, a)| a * scale(i)).collect())
    }
}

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
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind", deny_unknown_fields)]
pub enum Tool {
    /// No contact geometry.
    #[default]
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

impl Contact for Tool {
    fn shape(&self) -> ToolShape {
        match *self {
            Tool::None => ToolShape::None,
            Tool::Pen => ToolShape::Pen,
            Tool::Eraser {
                length_m, width_m, ..
            } => ToolShape::Eraser { length_m, width_m },
        }
    }

    /// Check an eraser's size (positive) and sampling (1 to [`MAX_PAD_POINTS`] per side).
    fn validate(&self) -> eda::Result<()> {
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
}

impl Tool {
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
