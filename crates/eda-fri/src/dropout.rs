//! The client's dropout policy: what it commands while monitoring messages are lost in
//! COMMANDING_ACTIVE, and until the stream has been back long enough.

/// Consecutive gap-free monitoring messages after a dropout before the controller's torque is
/// commanded again.
pub const DROPOUT_RECOVERY_CYCLES: u32 = 20;

/// The joint damping (N·m·s/rad, every joint) commanded alone during a dropout and its
/// recovery.
pub const DROPOUT_DAMPING_NMS_PER_RAD: f64 = 5.0;

/// A dropout's state: the robot's last sequence counter, the gap-free messages still needed,
/// q̇ from the measured positions over the last gap, and the damping torque on it.
#[derive(Debug)]
pub(crate) struct Dropout {
    last_sequence: Option<u32>,
    recovering: u32,
    q_previous: Vec<f64>,
    qd: Vec<f64>,
    damping: Vec<f64>,
    signal: [f64; 1],
}

/// What one message's sequence counter said.
pub(crate) struct Gap {
    /// Messages lost before it.
    pub lost: u64,
    /// Whether a new dropout began with it (not one still recovering).
    pub new_dropout: bool,
}

impl Dropout {
    /// No dropout, for `n` joints.
    pub(crate) fn new(n: usize) -> Self {
        Self {
            last_sequence: None,
            recovering: 0,
            q_previous: vec![0.0; n],
            qd: vec![0.0; n],
            damping: vec![0.0; n],
            signal: [0.0],
        }
    }

    /// Commanding starts at `q`.
    pub(crate) fn start(&mut self, q: &[f64]) {
        self.q_previous.copy_from_slice(q);
    }

    /// A message with the robot's `sequence` counter and measured `q`, a send period `period_s`
    /// after the last: a gap in the counter starts (or restarts) the recovery, a gap-free
    /// message counts it down; q̇ is the measured positions' finite difference over the gap.
    pub(crate) fn track(&mut self, sequence: u32, q: &[f64], period_s: f64) -> Gap {
        let gap = self.last_sequence.map_or(1, |s| sequence.wrapping_sub(s));
        self.last_sequence = Some(sequence);
        let mut out = Gap {
            lost: 0,
            new_dropout: false,
        };
        if gap > 1 && gap < 1 << 20 {
            out.lost = u64::from(gap - 1);
            out.new_dropout = self.recovering == 0;
            self.recovering = DROPOUT_RECOVERY_CYCLES;
        } else if self.recovering > 0 {
            self.recovering -= 1;
        }
        let dt = f64::from(gap.clamp(1, 1 << 20)) * period_s;
        for ((v, q), p) in self.qd.iter_mut().zip(q).zip(&self.q_previous) {
            *v = (q - p) / dt;
        }
        self.q_previous.copy_from_slice(q);
        self.signal[0] = if self.recovering > 0 { 1.0 } else { 0.0 };
        out
    }

    /// Whether the controller is replaced now (a dropout or its recovery).
    pub(crate) fn active(&self) -> bool {
        self.recovering > 0
    }

    /// The damping alone, −b q̇ on every joint.
    pub(crate) fn damping(&mut self) -> &[f64] {
        for (d, v) in self.damping.iter_mut().zip(&self.qd) {
            *d = -DROPOUT_DAMPING_NMS_PER_RAD * v;
        }
        &self.damping
    }

    /// The log's `dropout` signal: 1 while the controller is replaced.
    pub(crate) fn signal(&self) -> &[f64] {
        &self.signal
    }
}
