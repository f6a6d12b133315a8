//! The bounds a task's values are held to, shared by the checks that say what a key means
//! ([`crate::validate`]) and the envelope of every key's range ([`crate::ranges`]).

/// The longest phase or settle (s) a run accepts (its log is kept in memory).
pub const MAX_PHASE_S: f64 = 600.0;

/// The farthest a tool's point may sit from the frame it is mounted on (m).
pub const MAX_TOOL_OFFSET_M: f64 = 2.0;

/// The approach's peak speeds (m/s, rad/s) and its hold (s) are bounded: (0, 0.5], (0, 1],
/// [0, 10].
pub const APPROACH_BOUNDS: (f64, f64, f64) = (0.5, 1.0, 10.0);

/// The most samples a DMP term may resample its demonstration to.
pub const MAX_DMP_SAMPLES: usize = 1_000_000;

/// The largest stiffness entries a task may give: translational (N/m) and rotational or joint
/// (N·m/rad), twenty and thirty times KUKA's own Cartesian impedance limits (5000 N/m, 300
/// N·m/rad). Beyond them no arm is stable at the control periods eda accepts.
pub const MAX_STIFFNESS: (f64, f64) = (1e5, 1e4);

/// The largest damping entries: translational (N·s/m) and rotational or joint (N·m·s/rad).
pub const MAX_DAMPING: (f64, f64) = (1e4, 1e3);

/// The range of one key: `key` is its path with the array indices left out
/// (`phases[].position[].stiffness` for every phase's every element, and for every entry of
/// a diagonal or a matrix).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KeyRange {
    /// The key's path, indices left out.
    pub key: &'static str,
    /// The least value accepted.
    pub min: f64,
    /// The largest value accepted.
    pub max: f64,
    /// Its unit ("" for a pure number).
    pub unit: &'static str,
}

impl KeyRange {
    /// `key`'s range: `min` to `max`, in `unit`.
    pub const fn new(key: &'static str, min: f64, max: f64, unit: &'static str) -> Self {
        Self {
            key,
            min,
            max,
            unit,
        }
    }
}
