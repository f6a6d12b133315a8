//! The physical range of every numeric key of a task file, declared once.
//!
//! Validation checks each key's meaning where it is read (a positive duration, a stiffness
//! that is positive semi-definite, a start inside the joint limits); this table is the
//! envelope around all of them: a value outside its key's range is refused, whatever the key,
//! before anything is built. `docs/task-files.md` shows the table ([`markdown_table`], held to
//! it by a test), and a test holds every numeric key of a task file to an entry.

use crate::environment::Environment;
use crate::error::{invalid, num, TaskError};
use crate::limits::{
    APPROACH_BOUNDS, MAX_DAMPING, MAX_DMP_SAMPLES, MAX_PHASE_S, MAX_STIFFNESS, MAX_TOOL_OFFSET_M,
};
use crate::schema::TaskSpec;

pub use crate::limits::KeyRange;

const fn r(key: &'static str, min: f64, max: f64, unit: &'static str) -> KeyRange {
    KeyRange::new(key, min, max, unit)
}

/// The longest span of time a key may name (s): a phase's or a settle's longest.
const T: f64 = MAX_PHASE_S;
/// The farthest a canvas may be from the robot's base, and the largest start jump (m).
const L: f64 = 10.0;
/// The farthest a trajectory term's point may be, and its largest displacement or size (m): a
/// kilometre, so that a figure in millimetres meets the reach check, which names the unit slip.
const P: f64 = 1000.0;
/// The largest joint angle (rad), continuous joints included.
const Q: f64 = 100.0;
/// The largest angle of a rotation's parameters (rad).
const A: f64 = 4.0 * std::f64::consts::PI;
/// The largest stiffness and damping entries: translational, and rotational or joint.
const KT: f64 = MAX_STIFFNESS.0;
const KR: f64 = MAX_STIFFNESS.1;
const BT: f64 = MAX_DAMPING.0;
const BR: f64 = MAX_DAMPING.1;

/// Every numeric key of the task's own and its range (a world's section brings its own:
/// [`Environment::RANGES`]).
pub const RANGES: &[KeyRange] = &[
    r("control_period_s", 1e-5, 0.1, "s"),
    r("velocity_filter_alpha", 0.0, 1.0, ""),
    r("checks[].min", -1e12, 1e12, "(the metric's unit)"),
    r("checks[].max", -1e12, 1e12, "(the metric's unit)"),
    // the robot
    r("robot.initial_q_rad[]", -Q, Q, "rad"),
    r("robot.home_q_rad[]", -Q, Q, "rad"),
    r("robot.settle_s", 0.0, T, "s"),
    r("robot.approach_speed_m_s", 0.0, APPROACH_BOUNDS.0, "m/s"),
    r(
        "robot.approach_speed_rad_s",
        0.0,
        APPROACH_BOUNDS.1,
        "rad/s",
    ),
    r("robot.approach_hold_s", 0.0, APPROACH_BOUNDS.2, "s"),
    r(
        "robot.joint_limits.barrier_zone_rad",
        0.0,
        std::f64::consts::PI,
        "rad",
    ),
    r("robot.joint_limits.barrier_stiffness_nm", 0.0, 1e4, "N·m"),
    r(
        "robot.joint_limits.barrier_damping_nms_per_rad",
        0.0,
        1e4,
        "N·m·s/rad",
    ),
    r(
        "robot.tools[].offset_m[]",
        -MAX_TOOL_OFFSET_M,
        MAX_TOOL_OFFSET_M,
        "m",
    ),
    r("robot.tools[].rpy_rad[]", -A, A, "rad"),
    // a phase
    r("phases[].duration_s", 0.0, T, "s"),
    r("phases[].max_start_jump_m", 0.0, L, "m"),
    r("phases[].max_start_angle_rad", 0.0, A, "rad"),
    r("phases[].max_start_joint_rad", 0.0, A, "rad"),
    r("phases[].bridge_s", 0.0, T, "s"),
    r("phases[].bridge_lift_m", 0.0, 1.0, "m"),
    r("phases[].joint_damping", -BR, BR, "N·m·s/rad"),
    r("phases[].metrics_window_s[]", 0.0, T, "s"),
    // joint impedance
    r("phases[].joint_impedance[].stiffness", -KR, KR, "N·m/rad"),
    r("phases[].joint_impedance[].damping", -BR, BR, "N·m·s/rad"),
    r("phases[].joint_impedance[].damping_ratio", 0.0, 10.0, ""),
    r("phases[].joint_impedance[].moves[].start_s", -T, T, "s"),
    r("phases[].joint_impedance[].moves[].duration_s", 0.0, T, "s"),
    r(
        "phases[].joint_impedance[].moves[].amplitude_rad[]",
        -Q,
        Q,
        "rad",
    ),
    r("phases[].joint_impedance[].moves[].to_rad[]", -Q, Q, "rad"),
    // task-space position
    r("phases[].position[].stiffness", -KT, KT, "N/m"),
    r("phases[].position[].damping", -BT, BT, "N·s/m"),
    r("phases[].position[].damping_ratio", 0.0, 10.0, ""),
    r("phases[].position[].trajectory[].position_m[]", -P, P, "m"),
    r("phases[].position[].trajectory[].from_m[]", -P, P, "m"),
    r("phases[].position[].trajectory[].to_m[]", -P, P, "m"),
    r("phases[].position[].trajectory[].amplitude_m[]", -P, P, "m"),
    r("phases[].position[].trajectory[].start_s", -T, T, "s"),
    r("phases[].position[].trajectory[].duration_s", 0.0, T, "s"),
    r("phases[].position[].trajectory[].radius_m", 0.0, P, "m"),
    r("phases[].position[].trajectory[].radius2_m", 0.0, P, "m"),
    r(
        "phases[].position[].trajectory[].omega_rad_s",
        -1e3,
        1e3,
        "rad/s",
    ),
    r(
        "phases[].position[].trajectory[].phase_rad",
        -1e3,
        1e3,
        "rad",
    ),
    r("phases[].position[].trajectory[].stop_s", -T, T, "s"),
    r("phases[].position[].trajectory[].ramp_s", 0.0, T, "s"),
    r("phases[].position[].trajectory[].speed", 0.0, 100.0, ""),
    r("phases[].position[].trajectory[].size_m", 0.0, P, "m"),
    r("phases[].position[].trajectory[].centre_m[]", -P, P, "m"),
    r(
        "phases[].position[].trajectory[].samples",
        2.0,
        MAX_DMP_SAMPLES as f64,
        "",
    ),
    r(
        "phases[].position[].trajectory[].smooth_window_s",
        0.0,
        T,
        "s",
    ),
    r(
        "phases[].position[].trajectory[].dmp.alpha_z",
        0.0,
        1e5,
        "1/s",
    ),
    r(
        "phases[].position[].trajectory[].dmp.beta_z",
        0.0,
        1e5,
        "1/s",
    ),
    r(
        "phases[].position[].trajectory[].dmp.alpha_s",
        0.0,
        1e3,
        "1/s",
    ),
    r(
        "phases[].position[].trajectory[].dmp.n_basis",
        1.0,
        eda::dmp::MAX_BASIS as f64,
        "",
    ),
    r("phases[].position[].trajectory[].dmp.ridge", 0.0, 1e6, ""),
    r(
        "phases[].position[].trajectory[].dmp.min_scaling_ratio",
        0.0,
        1.0,
        "",
    ),
    // orientation
    r("phases[].orientation[].stiffness", -KR, KR, "N·m/rad"),
    r("phases[].orientation[].damping", -BR, BR, "N·m·s/rad"),
    r("phases[].orientation[].damping_ratio", 0.0, 10.0, ""),
    r("phases[].orientation[].matrix[]", -1.01, 1.01, ""),
    r("phases[].orientation[].rpy_rad[]", -A, A, "rad"),
    r("phases[].orientation[].quaternion[]", -1e3, 1e3, ""),
    r("phases[].orientation[].turn.to_rpy_rad[]", -A, A, "rad"),
    r("phases[].orientation[].turn.to_quaternion[]", -1e3, 1e3, ""),
    r("phases[].orientation[].turn.to_matrix[]", -1.01, 1.01, ""),
    r("phases[].orientation[].turn.start_s", -T, T, "s"),
    r("phases[].orientation[].turn.duration_s", 0.0, T, "s"),
    // null-space posture
    r("phases[].null_space.stiffness", -KR, KR, "N·m/rad"),
    r("phases[].null_space.damping", -BR, BR, "N·m·s/rad"),
    r("phases[].null_space.posture_q_rad[]", -Q, Q, "rad"),
];

/// Every range of a task in world `W`: the task's own, then its world's.
pub fn all<E: Environment>() -> impl Iterator<Item = &'static KeyRange> {
    RANGES.iter().chain(E::RANGES)
}

/// The range of `key` (its path with indices left out) in a task for world `W`, when it has
/// one.
pub fn lookup<E: Environment>(key: &str) -> Option<&'static KeyRange> {
    all::<E>().find(|r| r.key == key)
}

/// The range of a key path with its indices or names (`phases[draw].position[0].stiffness[2]`,
/// as `eda tune --vary` names keys): its selectors read as `[]`, a gain's entry as the gain.
pub fn for_key<E: Environment>(key: &str) -> Option<&'static KeyRange> {
    let mut pattern = String::new();
    let mut inside = false;
    for ch in key.chars() {
        match ch {
            '[' => {
                inside = true;
                pattern.push_str("[]");
            }
            ']' => inside = false,
            c if !inside => pattern.push(c),
            _ => {}
        }
    }
    lookup::<E>(strip_gain(&pattern))
}

/// Refuse the first numeric value of `spec` outside its key's range, naming the key with its
/// indices (`phases[2].position[0].trajectory[1].radius_m`). A key without an entry is left to
/// its own checks (a test holds every key of a task file to an entry).
pub fn check<E: Environment>(spec: &TaskSpec<E>) -> Result<(), TaskError> {
    // the spec as values; a spec that cannot be written as TOML (a u64 seed past i64, from a
    // program) is checked key by key by validation alone
    let Ok(value) = toml::Value::try_from(spec) else {
        return Ok(());
    };
    match outside::<E>(&value, "") {
        None => Ok(()),
        Some((key, message)) => Err(invalid(spec, key, message)),
    }
}

/// The first numeric leaf of `value` (its keys under `root`, "" for a whole task) outside its
/// key's range in a task for world `E`: the key with its indices, and why.
pub fn outside<E: Environment>(value: &toml::Value, root: &str) -> Option<(String, String)> {
    first_outside(value, root, lookup::<E>)
}

/// [`outside`] against `ranges` alone (a file that holds one section, such as a calibration
/// file's `[environment.sim]`).
pub fn outside_of(
    ranges: &'static [KeyRange],
    value: &toml::Value,
    root: &str,
) -> Option<(String, String)> {
    first_outside(value, root, |key| ranges.iter().find(|r| r.key == key))
}

fn first_outside(
    value: &toml::Value,
    root: &str,
    range_of: impl Fn(&str) -> Option<&'static KeyRange>,
) -> Option<(String, String)> {
    let mut found = None;
    let (mut key, mut pattern) = (root.to_owned(), root.to_owned());
    walk(value, &mut key, &mut pattern, &mut |key, pattern, v| {
        if found.is_some() {
            return;
        }
        if let Some(range) = range_of(pattern).filter(|r| !(r.min..=r.max).contains(&v)) {
            let why = format!(
                "{} is outside its range, {} (docs/task-files.md, \"Ranges\")",
                num(v),
                describe(range)
            );
            found = Some((key.to_owned(), why));
        }
    });
    found
}

/// "0 to 600 s".
pub fn describe(range: &KeyRange) -> String {
    let unit = if range.unit.is_empty() {
        String::new()
    } else {
        format!(" {}", range.unit)
    };
    format!("{} to {}{unit}", short(range.min), short(range.max))
}

fn short(v: f64) -> String {
    if v != 0.0 && (v.abs() >= 1e5 || v.abs() < 1e-3) {
        format!("{v:e}")
    } else {
        format!("{}", (v * 1e6).round() / 1e6)
    }
}

/// Every numeric leaf of `value`: `key` its path with indices, `pattern` without.
pub fn walk(
    value: &toml::Value,
    key: &mut String,
    pattern: &mut String,
    visit: &mut dyn FnMut(&str, &str, f64),
) {
    let (k, p) = (key.len(), pattern.len());
    match value {
        toml::Value::Table(t) => {
            for (name, v) in t {
                if !key.is_empty() {
                    key.push('.');
                    pattern.push('.');
                }
                key.push_str(name);
                pattern.push_str(name);
                walk(v, key, pattern, visit);
                key.truncate(k);
                pattern.truncate(p);
            }
        }
        toml::Value::Array(a) => {
            for (i, v) in a.iter().enumerate() {
                key.push_str(&format!("[{i}]"));
                pattern.push_str("[]");
                walk(v, key, pattern, visit);
                key.truncate(k);
                pattern.truncate(p);
            }
        }
        toml::Value::Float(x) => visit(key, strip_gain(pattern), *x),
        toml::Value::Integer(x) => visit(key, strip_gain(pattern), *x as f64),
        _ => {}
    }
}

/// A gain's key for its every form: a scalar, a diagonal (`[]`) or a matrix (`[][]`) share
/// the range of `…stiffness` or `…damping`, and a rotation matrix's entries that of
/// `…matrix[]`.
fn strip_gain(pattern: &str) -> &str {
    let bare = pattern.trim_end_matches("[]");
    if bare.ends_with("stiffness") || bare.ends_with("damping") {
        bare
    } else if bare.ends_with("matrix") {
        &pattern[..bare.len() + 2]
    } else {
        pattern
    }
}

/// The table of ranges of a task for world `W` in Markdown (docs/task-files.md holds the
/// simulated world's).
pub fn markdown_table<E: Environment>() -> String {
    let mut s = String::from("| Key | Range |\n|---|---|\n");
    for range in all::<E>() {
        s.push_str(&format!("| `{}` | {} |\n", range.key, describe(range)));
    }
    s
}
