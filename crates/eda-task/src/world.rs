//! The [`World`] seam: what a run needs from the world around the robot beyond the
//! [`Robot`](eda::robot::Robot) trait, at fixed points of the phase runner.

use crate::outcome::PhasesRun;
use crate::schema::PhaseSpec;

/// What a run needs from the world around the robot beyond the [`Robot`](eda::robot::Robot) trait, at fixed
/// points of [`run_phases`](crate::runner::run_phases) and [`settle`](crate::runner::settle): the simulator mounts each phase's tool and keeps its
/// canvas; a real robot has nothing to add (`()`: every hook does nothing), like rapier's
/// `PhysicsHooks` for `()`. Per-tick signals (a contact force, say) are the robot's own
/// ([`Robot::signal_quantities`](eda::robot::Robot::signal_quantities)), so no hook runs between two ticks of a phase.
pub trait World<R: ?Sized> {
    /// The robot's configuration now (rad), when the world knows it between ticks without a
    /// read (the simulator does); otherwise a phase is built from the last measured one.
    fn configuration(&self, _robot: &R) -> Option<Vec<f64>> {
        None
    }
    /// Before phase `index` starts (and before the settle, with phase 0): mount the phase's
    /// tool (`phase.tool`, a name of `robot.tools`).
    fn begin_phase(&mut self, _robot: &mut R, _index: usize, _phase: &PhaseSpec) {}
    /// Right after phase `index` ended, between two ticks: record what only the world knows
    /// now (cheap; figures come in `finish`).
    fn end_phase(&mut self, _robot: &R, _index: usize) {}
    /// After the run: add the world's figures to the phases' metrics.
    fn finish(&mut self, _run: &mut PhasesRun) {}
}

impl<R: ?Sized> World<R> for () {}
