//! How a task is run ([`TaskOptions`]), and what a run tells the world while it goes: its
//! progress for a display on another thread, and notices for a person.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicUsize};
use std::sync::Arc;

use eda::run::TickCounter;

/// How to run a task.
#[derive(Clone, Debug)]
pub struct TaskOptions {
    /// Multiply every phase duration by this (< 1 for short test runs; phases of a shortened
    /// run that start away from their virtual trajectory are bridged over 0.5 s).
    pub time_scale: f64,
    /// Where to show how far the run has got (read by another thread).
    pub progress: Option<Arc<Progress>>,
    /// When this becomes true (a signal handler sets it), the run stops before its next tick:
    /// the robot gets [`STOP_DAMPING_NMS_PER_RAD`] of joint damping alone for `stop_ramp_s`
    /// (not logged), and the run ends with [`Fault::Interrupted`](eda::robot::Fault::Interrupted), its log kept.
    pub stop: Option<Arc<AtomicBool>>,
    /// How long the damping-only command lasts after a stop (s).
    pub stop_ramp_s: f64,
    /// Write the log's rows to this file as the run goes, flushed every `stream_every_s` of
    /// robot time (a killed process leaves a valid CSV up to there).
    pub log_path: Option<PathBuf>,
    /// Robot time between two flushes of the streamed log (s).
    pub stream_every_s: f64,
    /// Write every this-many-th tick's row to the log files (1: every tick; the run's metrics
    /// and figures use every tick whatever this is).
    pub log_every: usize,
    /// After the last phase, keep commanding its final impedance (every reference held where it
    /// ended) for up to this long (s), until the robot ends the session or the run is stopped
    /// (0: end with the last phase).
    pub hold_s: f64,
    /// Stop when phase 0 has started, before its first tick: all that a run does before it
    /// (the settle, the approach, phase 0's checks) and nothing after (`eda check`; nothing is
    /// written).
    pub stop_before_phases: bool,
    /// Told what the run is about to do that the task file does not say (the approach).
    pub notices: Option<Notices>,
    /// Told every tick of the approach, the phases and the hold (a live view:
    /// [`eda::run::Watch`]).
    pub watch: Option<Arc<dyn eda::run::Watch>>,
}

/// A callback for messages to a person, called from the run's thread between ticks.
#[derive(Clone)]
pub struct Notices(pub Arc<dyn Fn(&str) + Send + Sync>);

impl std::fmt::Debug for Notices {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Notices(..)")
    }
}

/// The joint damping (N·m·s/rad, every joint) commanded alone for `stop_ramp_s` after a run is
/// stopped from outside, before the session ends: the arm is slowed, not pushed.
pub const STOP_DAMPING_NMS_PER_RAD: f64 = 5.0;

impl TaskOptions {
    /// Phase durations scaled by `time_scale`; no progress display, no stop flag, no stream;
    /// a 0.2 s damping ramp after a stop, flushes every 0.1 s of robot time when streaming.
    pub fn scaled(time_scale: f64) -> Self {
        Self {
            time_scale,
            progress: None,
            stop: None,
            stop_ramp_s: 0.2,
            log_path: None,
            stream_every_s: 0.1,
            log_every: 1,
            hold_s: 0.0,
            stop_before_phases: false,
            notices: None,
            watch: None,
        }
    }
}

/// How far a task's run has got, for a display on another thread: the phase running and the
/// control ticks done in it. The control loop only stores into atomics (no lock, no
/// allocation).
#[derive(Debug)]
pub struct Progress {
    /// The phase running ([`Progress::SETTLING`] before the first).
    pub phase: AtomicUsize,
    /// Ticks done in the phase running.
    pub ticks: TickCounter,
}

impl Progress {
    /// The value of `phase` before the first phase starts.
    pub const SETTLING: usize = usize::MAX;
}

impl Default for Progress {
    fn default() -> Self {
        Self {
            phase: AtomicUsize::new(Self::SETTLING),
            ticks: TickCounter::default(),
        }
    }
}

impl Default for TaskOptions {
    fn default() -> Self {
        Self::scaled(1.0)
    }
}
