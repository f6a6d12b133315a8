//! What the control thread hands the live view: every `stride`-th tick's time, phase, joint
//! positions, the first position element's virtual position and the contact signal, pushed
//! into a preallocated lock-free queue. Nothing here allocates, locks or blocks; a full queue
//! drops the sample and counts it.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

use crossbeam_queue::ArrayQueue;
use eda::log::{Axis, Log, Quantity, Spatial};
use eda::run::Watch;

/// The most joints a live view shows (a sample is a fixed-size value).
pub const MAX_JOINTS: usize = 32;

/// Samples the queue holds before the server thread takes them (about 80 s at 20 ms).
const QUEUE_SAMPLES: usize = 4096;

/// One tick's state for the view.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// Robot time (s).
    pub t: f64,
    /// The phase's index (the log's phase column).
    pub phase: usize,
    /// Joint positions (rad), the first `joints` of them.
    pub q: [f64; MAX_JOINTS],
    /// How many joints.
    pub joints: usize,
    /// The first position element's virtual position (m, world), when the log has one.
    pub virtual_m: Option<[f64; 3]>,
    /// Whether the tool touches the table (the log's contact signal).
    pub contact: bool,
}

/// The control thread's side of a live view: a [`Watch`] that keeps every `stride`-th tick
/// (the report's replay rate) and pushes it into a bounded lock-free queue.
#[derive(Debug)]
pub struct Feed {
    queue: ArrayQueue<Sample>,
    stride: AtomicU64,
    ticks: AtomicU64,
    dropped: AtomicU64,
    /// Pace the ticks to the wall clock (a simulated run, which would otherwise be over
    /// before a viewer saw it): see [`Feed::paced`].
    pace: Option<Pace>,
    ended: AtomicBool,
}

/// The wall clock against which a paced run's ticks wait.
#[derive(Debug)]
struct Pace {
    epoch: Instant,
    /// The wall time (ns since `epoch`) of the run's first kept tick; `u64::MAX`: none yet.
    wall0_ns: AtomicU64,
    /// That tick's robot time (s, as bits).
    t0_bits: AtomicU64,
}

impl Pace {
    /// Wait until the wall clock is `t` − t0 after the first kept tick's (the first sets it).
    fn wait_for(&self, t: f64) {
        let now = self.epoch.elapsed();
        let wall0 = self.wall0_ns.load(Ordering::Acquire);
        if wall0 == u64::MAX {
            self.t0_bits.store(t.to_bits(), Ordering::Relaxed);
            self.wall0_ns
                .store(now.as_nanos() as u64, Ordering::Release);
            return;
        }
        let t0 = f64::from_bits(self.t0_bits.load(Ordering::Relaxed));
        let due = Duration::from_nanos(wall0) + Duration::from_secs_f64((t - t0).max(0.0));
        if let Some(wait) = due.checked_sub(now) {
            std::thread::sleep(wait);
        }
    }
}

impl Feed {
    /// A feed that keeps one tick in `stride` (at least 1; [`Feed::restart`] changes it).
    pub fn new(stride: usize) -> Self {
        Self {
            queue: ArrayQueue::new(QUEUE_SAMPLES),
            stride: AtomicU64::new(stride.max(1) as u64),
            ticks: AtomicU64::new(0),
            dropped: AtomicU64::new(0),
            pace: None,
            ended: AtomicBool::new(false),
        }
    }

    /// This feed, and the run it watches held to the wall clock: a kept tick whose robot time
    /// is ahead of the time since the first kept tick waits for it. Only for a simulated
    /// robot, whose ticks have no clock of their own; never on a real robot's control path.
    pub fn paced(mut self) -> Self {
        self.pace = Some(Pace {
            epoch: Instant::now(),
            wall0_ns: AtomicU64::new(u64::MAX),
            t0_bits: AtomicU64::new(0),
        });
        self
    }

    /// The next sample, when the control thread has pushed one (the server thread's side).
    pub fn pop(&self) -> Option<Sample> {
        self.queue.pop()
    }

    /// Samples dropped because the queue was full.
    pub fn dropped(&self) -> u64 {
        self.dropped.load(Ordering::Relaxed)
    }

    /// Say that the run is over (the view tells its viewers).
    pub fn end(&self) {
        self.ended.store(true, Ordering::Release);
    }

    /// Whether [`Feed::end`] was called.
    pub fn is_ended(&self) -> bool {
        self.ended.load(Ordering::Acquire)
    }

    /// Start counting ticks anew, keeping one in `stride` (a new task's run).
    pub fn restart(&self, stride: usize) {
        self.stride.store(stride.max(1) as u64, Ordering::Relaxed);
        self.ticks.store(0, Ordering::Relaxed);
        if let Some(pace) = &self.pace {
            pace.wall0_ns.store(u64::MAX, Ordering::Release);
        }
        self.ended.store(false, Ordering::Release);
    }
}

impl Watch for Feed {
    fn tick(&self, log: &Log) {
        let k = self.ticks.fetch_add(1, Ordering::Relaxed);
        if !k.is_multiple_of(self.stride.load(Ordering::Relaxed)) {
            return;
        }
        let Some(sample) = sample_of(log) else {
            return;
        };
        if self.queue.push(sample).is_err() {
            self.dropped.fetch_add(1, Ordering::Relaxed);
        }
        if let Some(pace) = &self.pace {
            pace.wait_for(sample.t);
        }
    }
}

/// The last row of `log` as a sample (`None`: no rows, or no joint columns).
fn sample_of(log: &Log) -> Option<Sample> {
    let rows = log.rows();
    let row = log.row(rows.checked_sub(1)?);
    let q0 = log.find(Quantity::JointPosition(0))?;
    let joints = log.layout.joints().min(MAX_JOINTS);
    let mut q = [0.0; MAX_JOINTS];
    q[..joints].copy_from_slice(&row[q0..q0 + joints]);
    let axis = |axis| {
        log.find(Quantity::Spatial {
            signal: Spatial::VirtualPosition,
            element: 0,
            axis,
        })
    };
    let virtual_m = match (axis(Axis::X), axis(Axis::Y), axis(Axis::Z)) {
        (Some(x), Some(y), Some(z)) => Some([row[x], row[y], row[z]]),
        _ => None,
    };
    let contact = log.find(Quantity::Contact).is_some_and(|c| row[c] > 0.0);
    let phase = log.find(Quantity::Phase).map_or(0, |p| row[p] as usize);
    let t = log.find(Quantity::Time).map_or(0.0, |c| row[c]);
    Some(Sample {
        t,
        phase,
        q,
        joints,
        virtual_m,
        contact,
    })
}
