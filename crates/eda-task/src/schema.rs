//! Tasks as values: the robot, its tools, the environment, and phases of impedances with
//! their virtual trajectories, as read from a TOML task file (`docs/task-files.md`). Parsing
//! is strict (an unknown key is an error); [`crate::load`] reads files, [`crate::validate`]
//! checks what parsing cannot.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::environment::Environment;
pub use crate::gain::Gain;
pub use crate::schema_robot::{Approach, JointLimitsSpec, RobotSpec, ToolSpec};
use eda::control::DampingMode;
use eda::dmp::DmpConfig;
use eda::primitives::Basis;

/// A whole task file, for a world whose section (`[environment]`, a tool's `contact`) is `W`:
/// `eda_sim::Scene` for the simulator, [`crate::environment::NoEnvironment`] for a real robot.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, bound = "E: Environment")]
pub struct TaskSpec<E: Environment> {
    /// Short name.
    pub name: String,
    /// What it shows.
    #[serde(default)]
    pub description: String,
    /// Control period (s); the paper's robot ran at about 3 ms.
    #[serde(default = "default_period")]
    pub control_period_s: f64,
    /// Low-pass α of the finite-difference q̇ (1: unfiltered, the paper's).
    #[serde(default = "one")]
    pub velocity_filter_alpha: f64,
    /// How the controller's torque reaches the robot.
    #[serde(default)]
    pub actuation: Actuation,
    /// The robot.
    pub robot: RobotSpec<E::Contact>,
    /// The world around it: its world's own section.
    #[serde(default)]
    pub environment: E,
    /// The phases, run one after the other.
    pub phases: Vec<PhaseSpec>,
    /// Claims the run should bear out, each a bound on a metric of a phase (the report's
    /// verdicts).
    #[serde(default)]
    pub checks: Vec<CheckSpec>,
    /// Paths in this file are relative to this directory (set by the loader).
    #[serde(skip)]
    pub base_dir: PathBuf,
    /// Where the task came from (the file, or the origin given to `from_toml`), for errors.
    #[serde(skip)]
    pub origin: String,
    /// The keys a calibration file gave (paths from the root, set by
    /// [`TaskSpec::apply_calibration`]): an error in one of them names that file.
    #[serde(skip)]
    pub calibrated_keys: Vec<String>,
    /// What every run on the calibration file should say of it (set by
    /// [`TaskSpec::apply_calibration`]; [`crate::environment::Applied::caveat`]).
    #[serde(skip)]
    pub calibration_caveat: Option<String>,
}

impl<E: Environment> TaskSpec<E> {
    /// The tool `phase` holds, from `robot.tools` (`None`: no tool, or a name not there, which
    /// validation refuses).
    pub fn tool_of(&self, phase: &PhaseSpec) -> Option<&ToolSpec<E::Contact>> {
        let name = phase.tool.as_ref()?;
        self.robot.tools.iter().find(|t| &t.name == name)
    }

    /// This task in another world, whose section is `environment`: every tool's contact that
    /// world's default (none) and no calibration file ([`RobotSpec::without_contact`]); the
    /// phases, checks and everything else as they are.
    pub fn in_world<F: Environment>(self, environment: F) -> TaskSpec<F> {
        TaskSpec {
            name: self.name,
            description: self.description,
            control_period_s: self.control_period_s,
            velocity_filter_alpha: self.velocity_filter_alpha,
            actuation: self.actuation,
            robot: self.robot.without_contact(),
            environment,
            phases: self.phases,
            checks: self.checks,
            base_dir: self.base_dir,
            origin: self.origin,
            calibrated_keys: Vec::new(),
            calibration_caveat: None,
        }
    }
}

/// A claim a run should bear out: a metric of a phase within bounds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CheckSpec {
    /// What is claimed, and where it comes from (shown beside the verdict).
    pub claim: String,
    /// The phase whose metric is checked (a phase name).
    pub phase: String,
    /// The metric, e.g. `tracking_final_m` (the names of `metrics.json`).
    pub metric: String,
    /// The lowest passing value.
    #[serde(default)]
    pub min: Option<f64>,
    /// The highest passing value.
    #[serde(default)]
    pub max: Option<f64>,
}

/// How the controller's torque reaches the robot.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Actuation {
    /// Joint torques (the paper's torque-controlled iiwa).
    #[default]
    Torque,
    /// Joint positions: each torque becomes the position the model reaches in one period (paper
    /// Sec. V; `eda::control::PositionActuation`).
    Position,
    /// Joint positions as in `Position`, with the measured external joint torque added to the
    /// model's (M q̈ = τ + τ_ext − c): a stiff position-controlled arm then yields to contact
    /// with the impedance's compliance (admittance).
    PositionAdmittance,
}

fn default_period() -> f64 {
    0.001
}

fn one() -> f64 {
    1.0
}

/// One phase: a controller with its virtual trajectories, for a duration, with a tool.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhaseSpec {
    /// Name (e.g. "draw").
    pub name: String,
    /// Duration (s).
    pub duration_s: f64,
    /// The tool in contact during this phase (a tool name).
    #[serde(default)]
    pub tool: Option<String>,
    /// Largest allowed jump of the virtual trajectory at the start (m); default 0.02.
    #[serde(default = "max_jump")]
    pub max_start_jump_m: f64,
    /// Largest allowed jump of an orientation reference at the start (rad); default 0.35.
    #[serde(default = "max_turn")]
    pub max_start_angle_rad: f64,
    /// Largest allowed jump of a joint reference at the start (rad); default 0.35.
    #[serde(default = "max_turn")]
    pub max_start_joint_rad: f64,
    /// Bridge a larger jump with a submovement of this duration (s) instead of refusing.
    #[serde(default)]
    pub bridge_s: Option<f64>,
    /// Lift the tool by this much (m, world z) while bridging (a pen moving between letters).
    #[serde(default)]
    pub bridge_lift_m: f64,
    /// Joint damping B_q (N·m·s/rad).
    #[serde(default)]
    pub joint_damping: Option<Gain>,
    /// Joint impedance elements.
    #[serde(default)]
    pub joint_impedance: Vec<JointImpedanceSpec>,
    /// Task-space position elements.
    #[serde(default)]
    pub position: Vec<PositionSpec>,
    /// Orientation elements.
    #[serde(default)]
    pub orientation: Vec<OrientationSpec>,
    /// A posture impedance in the null space of a frame's pose (a redundant arm's elbow).
    #[serde(default)]
    pub null_space: Option<NullSpaceSpec>,
    /// Also compute the phase's metrics over this window of phase time [from, to] (s), named
    /// `window_…`.
    #[serde(default)]
    pub metrics_window_s: Option<[f64; 2]>,
}

fn max_jump() -> f64 {
    0.02
}

fn max_turn() -> f64 {
    0.35
}

/// Nᵀ [K_n (q_n − q) − B_n q̇] with the dynamically consistent projector of `frame`'s pose.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NullSpaceSpec {
    /// The frame whose pose task the posture leaves alone (the task's tool or flange).
    pub frame: String,
    /// K_n (N·m/rad).
    pub stiffness: Gain,
    /// B_n (N·m·s/rad).
    pub damping: Gain,
    /// The posture q_n (rad); the configuration at the phase's start when absent.
    #[serde(default)]
    pub posture_q_rad: Option<Vec<f64>>,
}

/// K_q (q0 − q) + B_q (q̇0 − q̇), q0 starting at the measured q plus displacements.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointImpedanceSpec {
    /// K_q (N·m/rad).
    pub stiffness: Gain,
    /// B_q (N·m·s/rad); or give `damping_ratio`.
    #[serde(default)]
    pub damping: Option<Gain>,
    /// ζ: B_q from K_q and the arm's M(q) at the phase's start (every mode damped at ζ).
    #[serde(default)]
    pub damping_ratio: Option<f64>,
    /// Joint submovements superimposed on the measured start.
    #[serde(default)]
    pub moves: Vec<JointMoveSpec>,
}

/// A joint-space submovement (a displacement).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointMoveSpec {
    /// Start (s).
    pub start_s: f64,
    /// Duration (s).
    pub duration_s: f64,
    /// Displacement per joint (rad); or give `to_rad`.
    #[serde(default)]
    pub amplitude_rad: Option<Vec<f64>>,
    /// Absolute goal per joint (rad): the reference reaches it when the move ends (earlier
    /// moves included).
    #[serde(default)]
    pub to_rad: Option<Vec<f64>>,
    /// Basis.
    #[serde(default)]
    pub basis: Basis,
}

/// J_pᵀ [K_p (p0 − p) + B_p (ṗ0 − ṗ)] on a frame, p0 the sum of `trajectory`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PositionSpec {
    /// Frame name.
    pub frame: String,
    /// K_p (N/m).
    pub stiffness: Gain,
    /// B_p (N·s/m); or give `damping_ratio`.
    #[serde(default)]
    pub damping: Option<Gain>,
    /// ζ: B_p from K_p and the frame's task-space inertia Λ(q) at the phase's start.
    #[serde(default)]
    pub damping_ratio: Option<f64>,
    /// Damping on the velocity error (default) or on the velocity alone.
    #[serde(default)]
    pub damping_mode: DampingMode,
    /// The primitives whose sum is p0(t); none for a pure damper (zero stiffness: p0 holds
    /// where the frame is when the phase starts).
    #[serde(default)]
    pub trajectory: Vec<TermSpec>,
}

/// J_rᵀ [K_r R Log(Rᵀ R0) − B_r ω] on a frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OrientationSpec {
    /// Frame name.
    pub frame: String,
    /// K_r (N·m/rad).
    pub stiffness: Gain,
    /// B_r (N·m·s/rad); or give `damping_ratio`.
    #[serde(default)]
    pub damping: Option<Gain>,
    /// ζ: B_r from K_r and the frame's rotational inertia Λ_r(q) at the phase's start.
    #[serde(default)]
    pub damping_ratio: Option<f64>,
    /// Default `absolute` (−B_r ω, the paper's).
    #[serde(default = "absolute")]
    pub damping_mode: DampingMode,
    /// R0 as roll-pitch-yaw (rad); the measured orientation at the start when absent.
    #[serde(default)]
    pub rpy_rad: Option<[f64; 3]>,
    /// R0 as a rotation matrix (rows), orthonormalised when within 1e-3 of a rotation.
    #[serde(default)]
    pub matrix: Option<[[f64; 3]; 3]>,
    /// R0 as a unit quaternion [w, x, y, z], normalised when its norm is within 1e-3 of 1.
    #[serde(default)]
    pub quaternion: Option<[f64; 4]>,
    /// A turn to this orientation (rpy, rad) during the phase.
    #[serde(default)]
    pub turn: Option<TurnSpec>,
}

fn absolute() -> DampingMode {
    DampingMode::Absolute
}

/// An orientation submovement.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TurnSpec {
    /// Goal orientation, roll-pitch-yaw (rad); or `to_matrix`, or `to_quaternion`.
    #[serde(default)]
    pub to_rpy_rad: Option<[f64; 3]>,
    /// Goal orientation as a rotation matrix (rows).
    #[serde(default)]
    pub to_matrix: Option<[[f64; 3]; 3]>,
    /// Goal orientation as a unit quaternion [w, x, y, z].
    #[serde(default)]
    pub to_quaternion: Option<[f64; 4]>,
    /// Start (s).
    pub start_s: f64,
    /// Duration (s).
    pub duration_s: f64,
    /// Basis.
    #[serde(default)]
    pub basis: Basis,
}

/// One term of a virtual trajectory.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum TermSpec {
    /// A constant position (m).
    Constant {
        /// Position (m).
        position_m: [f64; 3],
    },
    /// A submovement: `from_m` → `to_m`, or a displacement `amplitude_m`.
    Submovement {
        /// Start (s).
        start_s: f64,
        /// Duration (s).
        duration_s: f64,
        /// Start position (m) (with `to_m`).
        #[serde(default)]
        from_m: Option<[f64; 3]>,
        /// Goal position (m) (with `from_m`).
        #[serde(default)]
        to_m: Option<[f64; 3]>,
        /// Displacement (m).
        #[serde(default)]
        amplitude_m: Option<[f64; 3]>,
        /// Basis.
        #[serde(default)]
        basis: Basis,
    },
    /// A circle or ellipse.
    Oscillation {
        /// Radius (m).
        radius_m: f64,
        /// Second radius for an ellipse (m).
        #[serde(default)]
        radius2_m: Option<f64>,
        /// Angular velocity (rad/s).
        omega_rad_s: f64,
        /// The plane it turns in.
        plane: PlaneSpec,
        /// Phase (rad).
        #[serde(default)]
        phase_rad: f64,
        /// Start (s).
        #[serde(default)]
        start_s: f64,
        /// Stop (s); runs on when absent.
        #[serde(default)]
        stop_s: Option<f64>,
        /// Smooth amplitude onset/offset (s); 0 is the paper's form (a jump of r at the start).
        #[serde(default)]
        ramp_s: f64,
        /// Accept the step of the virtual position where it starts or stops inside the phase
        /// without a ramp (refused otherwise when larger than the phase's
        /// `max_start_jump_m`).
        #[serde(default)]
        allow_step: bool,
    },
    /// A shape learned by a DMP from a 2-D demonstration, drawn in the table's xy plane.
    Dmp(DmpTermSpec),
    /// A recorded trajectory: CSV with columns t, x, y, z (s, m).
    Sampled {
        /// The CSV, relative to the task file.
        file: String,
        /// Playback speed.
        #[serde(default = "one")]
        speed: f64,
        /// Start (s): the phase time at which the file's first row plays (`times =
        /// "from_first_row"`) or at which its time 0 plays (`times = "as_in_file"`).
        #[serde(default)]
        start_s: f64,
        /// How the file's time column is read.
        #[serde(default)]
        times: SampledTimes,
    },
}

/// How a sampled term's time column is played.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SampledTimes {
    /// The first row plays at `start_s`, later rows after it by their time differences (a
    /// recording whose clock started anywhere).
    #[default]
    FromFirstRow,
    /// The file's own times: the row at time τ plays at `start_s + τ / speed` (rows before
    /// the phase starts are already passed; before its first row the term holds it).
    AsInFile,
}

/// A virtual-trajectory term learned by a DMP from a 2-D demonstration (`type = "dmp"`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DmpTermSpec {
    /// The demonstration CSV (t, x, y), relative to the task file.
    pub demo: String,
    /// Scale the demonstration so its larger extent is this many metres.
    pub size_m: f64,
    /// Where the centre of the demonstration's bounding box goes (m); z is the height.
    pub centre_m: [f64; 3],
    /// Resample the demonstration to this many samples (the paper: 2331).
    #[serde(default)]
    pub samples: Option<usize>,
    /// τ (s): the duration it is stretched to (the paper: 7 s).
    pub duration_s: f64,
    /// Gaussian smoothing window (s) of velocity and acceleration (the paper: 0.165).
    #[serde(default)]
    pub smooth_window_s: Option<f64>,
    /// DMP parameters (defaults are the paper's).
    #[serde(default)]
    pub dmp: DmpConfig,
    /// Play it backwards (erasing retraces the drawing).
    #[serde(default)]
    pub reversed: bool,
    /// Start (s).
    #[serde(default)]
    pub start_s: f64,
}

/// A world plane an oscillation turns in: `"xy"`, `"yz"` or `"xz"` (the first axis is the
/// cosine's).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PlaneSpec {
    /// World x then y.
    Xy,
    /// World y then z.
    Yz,
    /// World x then z.
    Xz,
}

impl PlaneSpec {
    /// The world axes it spans, in order.
    pub const fn axes(self) -> (usize, usize) {
        match self {
            PlaneSpec::Xy => (0, 1),
            PlaneSpec::Yz => (1, 2),
            PlaneSpec::Xz => (0, 2),
        }
    }
}

impl TermSpec {
    /// Whether the term places the trajectory somewhere (rather than adding a displacement
    /// from 0).
    pub fn places(&self) -> bool {
        match self {
            TermSpec::Constant { .. } | TermSpec::Dmp(_) | TermSpec::Sampled { .. } => true,
            TermSpec::Submovement { from_m, .. } => from_m.is_some(),
            TermSpec::Oscillation { .. } => false,
        }
    }

    /// The span of phase time over which the term moves the virtual position (s): none for a
    /// constant; a sampled term's end is its file's, taken as open here.
    pub fn moving_s(&self) -> Option<(f64, f64)> {
        match self {
            TermSpec::Constant { .. } => None,
            TermSpec::Submovement {
                start_s,
                duration_s,
                ..
            } => Some((*start_s, start_s + duration_s)),
            TermSpec::Oscillation {
                start_s, stop_s, ..
            } => Some((*start_s, stop_s.unwrap_or(f64::INFINITY))),
            TermSpec::Dmp(d) => Some((d.start_s, d.start_s + d.duration_s)),
            TermSpec::Sampled { start_s, .. } => Some((*start_s, f64::INFINITY)),
        }
    }

    /// What the term is, in words ("a submovement").
    pub fn kind(&self) -> &'static str {
        match self {
            TermSpec::Constant { .. } => "a constant",
            TermSpec::Submovement { .. } => "a submovement",
            TermSpec::Oscillation { .. } => "an oscillation",
            TermSpec::Dmp(_) => "a DMP",
            TermSpec::Sampled { .. } => "a sampled trajectory",
        }
    }
}
