//! The `[robot]` table of a task file: the model, its start, its tools, the approach to phase
//! 0's start and the joint limits' policy and barrier (re-exported by [`crate::schema`]).

use serde::{Deserialize, Serialize};

use crate::environment::Contact;

/// The robot and its tools, whose contact geometry is `C` (its world's).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, bound = "C: Contact")]
pub struct RobotSpec<C: Contact> {
    /// `"iiwa14"` (built in) or a URDF path.
    #[serde(default = "iiwa")]
    pub model: String,
    /// Chain tip link for URDFs with branches.
    #[serde(default)]
    pub tip: Option<String>,
    /// Use the model's rotor inertia (armature).
    #[serde(default = "yes")]
    pub armature: bool,
    /// Start here (rad); otherwise settle from `home_q_rad`.
    #[serde(default)]
    pub initial_q_rad: Option<Vec<f64>>,
    /// Posture to settle from (rad) when `initial_q_rad` is not given.
    #[serde(default)]
    pub home_q_rad: Option<Vec<f64>>,
    /// How long the controller settles the tool at the first virtual pose (s).
    #[serde(default = "settle_default")]
    pub settle_s: f64,
    /// Tool frames.
    #[serde(default)]
    pub tools: Vec<ToolSpec<C>>,
    /// The joint limits: what a joint past one does, and an optional barrier before them.
    #[serde(default)]
    pub joint_limits: JointLimitsSpec,
    /// A calibration file written by `eda calibrate` (relative to the task file): its
    /// `[environment.sim]` values replace the task's for the simulated arm.
    #[serde(default)]
    pub calibration: Option<String>,
    /// When phase 0's virtual pose starts away from where the robot stands: move there first
    /// (`"move"`, a minimum-jerk approach with phase 0's gains) or refuse (`"refuse"`).
    #[serde(default)]
    pub approach: Approach,
    /// The approach's peak speed of the tool (m/s).
    #[serde(default = "approach_speed")]
    pub approach_speed_m_s: f64,
    /// The approach's peak angular and joint speed (rad/s).
    #[serde(default = "approach_turn")]
    pub approach_speed_rad_s: f64,
    /// How long the approach holds at phase 0's start before the phase begins (s).
    #[serde(default = "approach_hold")]
    pub approach_hold_s: f64,
}

impl<C: Contact> RobotSpec<C> {
    /// The robot for a world whose contact is `D`: every tool's frame kept, its contact that
    /// world's default (none), and no calibration file (a calibration fits one world's arm).
    pub fn without_contact<D: Contact>(self) -> RobotSpec<D> {
        let Self {
            model,
            tip,
            armature,
            initial_q_rad,
            home_q_rad,
            settle_s,
            tools,
            joint_limits,
            calibration: _,
            approach,
            approach_speed_m_s,
            approach_speed_rad_s,
            approach_hold_s,
        } = self;
        let tools = tools
            .into_iter()
            .map(|t| ToolSpec {
                name: t.name,
                parent: t.parent,
                offset_m: t.offset_m,
                rpy_rad: t.rpy_rad,
                contact: D::default(),
            })
            .collect();
        RobotSpec {
            model,
            tip,
            armature,
            initial_q_rad,
            home_q_rad,
            settle_s,
            tools,
            joint_limits,
            calibration: None,
            approach,
            approach_speed_m_s,
            approach_speed_rad_s,
            approach_hold_s,
        }
    }
}

/// `[robot.joint_limits]`: the policy at the model's position limits and a repulsive barrier
/// inside them (`eda::control::JointLimitBarrier`), added to every phase when
/// `barrier_zone_rad` is given.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointLimitsSpec {
    /// `"fault"` (a joint past its limit stops the run) or `"warn"` (the run goes on; the
    /// ticks past a limit are counted in `joint_limit_excursions`).
    #[serde(default)]
    pub policy: eda::control::LimitPolicy,
    /// The barrier's zone inside each limit (rad); no barrier when absent.
    #[serde(default)]
    pub barrier_zone_rad: Option<f64>,
    /// The barrier's k (N·m): its torque is k (z/d − 1) at distance d from the limit.
    #[serde(default = "barrier_k")]
    pub barrier_stiffness_nm: f64,
    /// The barrier's damping toward the limit (N·m·s/rad).
    #[serde(default = "barrier_b")]
    pub barrier_damping_nms_per_rad: f64,
}

impl Default for JointLimitsSpec {
    fn default() -> Self {
        Self {
            policy: eda::control::LimitPolicy::Fault,
            barrier_zone_rad: None,
            barrier_stiffness_nm: barrier_k(),
            barrier_damping_nms_per_rad: barrier_b(),
        }
    }
}

fn barrier_k() -> f64 {
    10.0
}

fn barrier_b() -> f64 {
    2.0
}

/// What to do when phase 0's virtual pose starts away from the robot.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Approach {
    /// Move there first: phase 0's controller holding its first virtual pose, bridged from the
    /// measured pose by a minimum-jerk submovement whose duration keeps the peak speeds under
    /// `approach_speed_m_s` and `approach_speed_rad_s` (at least 0.5 s).
    #[default]
    Move,
    /// Refuse to start (`max_start_jump_m`, `max_start_angle_rad`, `max_start_joint_rad`).
    Refuse,
}

fn approach_speed() -> f64 {
    0.05
}

fn approach_turn() -> f64 {
    0.2
}

fn approach_hold() -> f64 {
    0.5
}

fn iiwa() -> String {
    "iiwa14".into()
}

fn yes() -> bool {
    true
}

fn settle_default() -> f64 {
    3.0
}

/// A tool frame attached to a link, with its contact geometry `C` (its world's).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, bound = "C: Contact")]
pub struct ToolSpec<C: Contact> {
    /// Frame name.
    pub name: String,
    /// Frame it hangs from.
    #[serde(default = "flange")]
    pub parent: String,
    /// Offset in the parent frame (m).
    #[serde(default)]
    pub offset_m: [f64; 3],
    /// Rotation in the parent frame, roll-pitch-yaw (rad).
    #[serde(default)]
    pub rpy_rad: [f64; 3],
    /// Contact geometry (none by default).
    #[serde(default)]
    pub contact: C,
}

fn flange() -> String {
    "flange".into()
}
