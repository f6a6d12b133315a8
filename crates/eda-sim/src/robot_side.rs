//! What every simulated robot side (the simulated KUKA controller over FRI, the simulated
//! Franka controller over FCI) shares: a stop flag, the link to a client's task phases in the
//! same process, the client's world that waits for the robot side and draws its ink, where a
//! served arm starts, and the words of a joint's broken limit.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;

use eda_task::runner::{PhasesRun, World};

use crate::world::{add_canvas_figures, CanvasSnapshot};
use crate::{SimRobot, Tool};

/// A flag that ends a robot side's session when set (compared by identity).
#[derive(Clone, Debug, Default)]
pub struct Stop(pub Option<Arc<AtomicBool>>);

impl Stop {
    /// Whether it is set.
    pub fn is_set(&self) -> bool {
        self.0.as_ref().is_some_and(|f| f.load(Ordering::Relaxed))
    }
}

impl PartialEq for Stop {
    fn eq(&self, other: &Self) -> bool {
        match (&self.0, &other.0) {
            (None, None) => true,
            (Some(a), Some(b)) => Arc::ptr_eq(a, b),
            _ => false,
        }
    }
}

/// Which of a joint's limits the simulated arm's state breaks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StateLimit {
    /// Past its position limits.
    Position,
    /// Past its velocity limit.
    Velocity,
}

/// Whether joint `i` of `sim` stands past its position limits or moves past its velocity
/// limit, and the words a robot side stops with ("joint 4 at 2.1000 rad is past …").
pub fn broken_joint_limit(sim: &SimRobot, i: usize) -> Option<(StateLimit, String)> {
    let j = &sim.model().joints()[i];
    let (q, qd) = (sim.q()[i], sim.qd()[i]);
    if q < j.lower || q > j.upper {
        Some((
            StateLimit::Position,
            format!(
                "joint {} at {q:.4} rad is past its position limits [{}, {}] rad",
                i + 1,
                j.lower,
                j.upper
            ),
        ))
    } else if qd.abs() > j.velocity_limit {
        Some((
            StateLimit::Velocity,
            format!(
                "joint {} at {qd:.4} rad/s is past its velocity limit {} rad/s",
                i + 1,
                j.velocity_limit
            ),
        ))
    } else {
        None
    }
}

/// Mounts a phase's tool on the simulator.
pub type Mount = Box<dyn FnMut(usize, &mut SimRobot) + Send>;

/// For a client in the same process: which task phase runs now. When it changes the simulated
/// robot snapshots its canvas (the ink at the end of the phase) and calls `mount` (to mount the
/// next phase's tool) before its next step.
pub struct PhaseLink {
    /// The phase index, set by the client when a phase starts.
    pub phase: Arc<AtomicUsize>,
    /// Called with the new phase index.
    pub mount: Mount,
}

impl std::fmt::Debug for PhaseLink {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PhaseLink")
            .field("phase", &self.phase)
            .finish_non_exhaustive()
    }
}

/// The robot side's end of a [`PhaseLink`]: the phase it has set the world up for.
#[derive(Debug)]
pub struct PhaseFollower {
    link: Option<PhaseLink>,
    phase: usize,
    /// The ink (cells, world x, y points in m) at the end of each phase so far.
    pub ink_after_phase: Vec<(usize, Vec<[f64; 2]>)>,
}

impl PhaseFollower {
    /// Follow `link` (none: a client in another process; nothing is followed).
    pub fn new(link: Option<PhaseLink>) -> Self {
        Self {
            phase: link.as_ref().map_or(0, |l| l.phase.load(Ordering::Acquire)),
            link,
            ink_after_phase: Vec::new(),
        }
    }

    /// When the client's phase changed: keep the canvas, mount the new phase's tool.
    pub fn follow(&mut self, sim: &mut SimRobot) {
        let Some(l) = self.link.as_mut() else { return };
        let now = l.phase.load(Ordering::Acquire);
        if now != self.phase {
            if let Some(c) = sim.canvas() {
                self.ink_after_phase.push((c.ink_cells(), c.ink_points()));
            }
            (l.mount)(now, sim);
            self.phase = now;
        }
    }

    /// At the session's end: the last phase's ink (with a link), and all of it.
    pub fn finish(mut self, sim: &SimRobot) -> Vec<(usize, Vec<[f64; 2]>)> {
        if self.link.is_some() {
            if let Some(c) = sim.canvas() {
                self.ink_after_phase.push((c.ink_cells(), c.ink_points()));
            }
        }
        self.ink_after_phase
    }
}

/// A client's world that only tells a robot side in the same process which phase runs (an
/// FCI client ends its motion and its connection after the phases, and only then can it wait
/// for the robot side: [`Linked::join_and_draw`]).
#[derive(Debug)]
pub struct PhaseIndex(pub Arc<AtomicUsize>);

impl<R> World<R> for PhaseIndex {
    fn begin_phase(&mut self, _robot: &mut R, index: usize, _phase: &eda_task::schema::PhaseSpec) {
        self.0.store(index, Ordering::Release);
    }
}

/// What a robot side reports that the client's world draws: the ink after each phase.
pub trait InkReport {
    /// The ink (cells, world x, y points in m) at the end of each phase.
    fn ink_after_phase(&self) -> &[(usize, Vec<[f64; 2]>)];
}

/// The client's world against a robot side in a thread of the same process: tells it which
/// phase runs and, after the run, waits for it to end its session and draws the ink figures
/// from its canvas snapshots.
pub struct Linked<T> {
    phase: Arc<AtomicUsize>,
    server: Option<JoinHandle<std::io::Result<T>>>,
    tools: Vec<Option<Tool>>,
    /// The robot side's report, once it ended (none when its thread failed).
    pub report: Option<T>,
}

impl<T> std::fmt::Debug for Linked<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Linked")
            .field("phase", &self.phase)
            .finish_non_exhaustive()
    }
}

impl<T: InkReport> Linked<T> {
    /// The world of a client whose robot side runs `server`, following `phase`; `tools` are
    /// the task's phase tools (for the ink figures).
    pub fn new(
        phase: Arc<AtomicUsize>,
        server: JoinHandle<std::io::Result<T>>,
        tools: Vec<Option<Tool>>,
    ) -> Self {
        Self {
            phase,
            server: Some(server),
            tools,
            report: None,
        }
    }

    /// Wait for the robot side's session to end (it notices the client stopped).
    pub fn join(&mut self) {
        if let Some(h) = self.server.take() {
            self.report = h.join().ok().and_then(Result::ok);
        }
    }
}

impl<R, T: InkReport> World<R> for Linked<T> {
    fn begin_phase(&mut self, _robot: &mut R, index: usize, _phase: &eda_task::schema::PhaseSpec) {
        self.phase.store(index, Ordering::Release);
    }
    fn finish(&mut self, run: &mut PhasesRun) {
        self.join_and_draw(run);
    }
}

impl<T: InkReport> Linked<T> {
    /// Wait for the robot side to end, then add its ink's figures and metrics to `run`.
    pub fn join_and_draw(&mut self, run: &mut PhasesRun) {
        self.join();
        let Some(r) = &self.report else { return };
        let mut before = 0;
        let snapshots = r
            .ink_after_phase()
            .iter()
            .map(|(cells, ink)| {
                let s = CanvasSnapshot {
                    cells_before: before,
                    cells: *cells,
                    ink: ink.clone(),
                };
                before = *cells;
                s
            })
            .collect();
        add_canvas_figures(&self.tools, run, snapshots);
    }
}
