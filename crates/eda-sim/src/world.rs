//! The simulator's [`World`]: it mounts each phase's tool on the simulated arm, keeps the canvas
//! at the end of each phase, and adds the contact and drawing figures after the run.

use crate::scene::Tool;
use eda::control::PositionActuated;
use eda::{FrameId, Model};
use eda_task::runner::{PhasesRun, World};
use eda_task::schema::PhaseSpec;

use crate::TaskSpec;

use crate::metrics::{canvas_metrics, contact_metrics};
use crate::SimRobot;

/// Robots backed by the simulator: directly, or through position actuation.
pub trait Simulated {
    /// The simulator.
    fn sim(&self) -> &SimRobot;
    /// The simulator, mutably.
    fn sim_mut(&mut self) -> &mut SimRobot;
}

impl Simulated for SimRobot {
    fn sim(&self) -> &SimRobot {
        self
    }
    fn sim_mut(&mut self) -> &mut SimRobot {
        self
    }
}

impl Simulated for PositionActuated<SimRobot> {
    fn sim(&self) -> &SimRobot {
        self.inner()
    }
    fn sim_mut(&mut self) -> &mut SimRobot {
        self.inner_mut()
    }
}

/// The canvas at the end of one phase.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CanvasSnapshot {
    /// Inked cells when the phase started.
    pub cells_before: usize,
    /// Inked cells at its end.
    pub cells: usize,
    /// The ink at its end (world x, y of each inked cell, m).
    pub ink: Vec<[f64; 2]>,
}

/// The tools of a task on its model, and what the canvas showed after each phase.
#[derive(Clone, Debug)]
pub struct SimWorld {
    /// Each tool's frame and contact geometry, by name.
    tools: Vec<(String, FrameId, Tool)>,
    /// The contact geometry of each phase's tool.
    phase_tools: Vec<Option<Tool>>,
    tip: FrameId,
    table: bool,
    cells_before: usize,
    /// The canvas at the end of each phase run (empty without a canvas).
    pub canvas_after_phase: Vec<CanvasSnapshot>,
}

impl SimWorld {
    /// For a task's tools on `model` (built by `eda_task::build::build_model`, so that every
    /// tool frame exists).
    pub fn new(spec: &TaskSpec, model: &Model) -> Self {
        Self {
            tools: spec
                .robot
                .tools
                .iter()
                .map(|t| {
                    let frame = model.frame_id(&t.name).expect("tool frames exist");
                    (t.name.clone(), frame, t.contact.clone())
                })
                .collect(),
            phase_tools: phase_tools(spec),
            tip: model.tip(),
            table: spec.environment.table.is_some(),
            cells_before: 0,
            canvas_after_phase: Vec::new(),
        }
    }

    /// Mount the tool of `phase` on `sim` (none: the tip, without contact).
    pub fn mount(&self, sim: &mut SimRobot, phase: &PhaseSpec) {
        match phase
            .tool
            .as_ref()
            .and_then(|t| self.tools.iter().find(|x| &x.0 == t))
        {
            Some((_, frame, tool)) => sim.set_tool(*frame, tool.clone()),
            None => sim.set_tool(self.tip, Tool::None),
        }
    }
}

impl<R: Simulated> World<R> for SimWorld {
    fn configuration(&self, robot: &R) -> Option<Vec<f64>> {
        Some(robot.sim().q().to_vec())
    }
    fn begin_phase(&mut self, robot: &mut R, _index: usize, phase: &PhaseSpec) {
        self.mount(robot.sim_mut(), phase);
        self.cells_before = robot.sim().canvas().map_or(0, |c| c.ink_cells());
    }
    fn end_phase(&mut self, robot: &R, _index: usize) {
        if let Some(canvas) = robot.sim().canvas() {
            self.canvas_after_phase.push(CanvasSnapshot {
                cells_before: self.cells_before,
                cells: canvas.ink_cells(),
                ink: canvas.ink_points(),
            });
        }
    }
    fn finish(&mut self, run: &mut PhasesRun) {
        if self.table {
            for p in &mut run.phases {
                contact_metrics(&run.log, p.rows.0, p.rows.1, &mut p.metrics);
            }
        }
        let snapshots = std::mem::take(&mut self.canvas_after_phase);
        add_canvas_figures(&self.phase_tools, run, snapshots);
    }
}

/// The contact geometry each phase of `spec` holds (`None`: no tool).
pub fn phase_tools(spec: &TaskSpec) -> Vec<Option<Tool>> {
    spec.phases
        .iter()
        .map(|p| spec.tool_of(p).map(|t| t.contact.clone()))
        .collect()
}

/// Add the drawing figures of each phase to `run` from the canvas at its end (`snapshots`, one
/// per phase run, oldest first) with the tool each phase held (`tools`), and keep the ink.
pub fn add_canvas_figures(
    tools: &[Option<Tool>],
    run: &mut PhasesRun,
    snapshots: Vec<CanvasSnapshot>,
) {
    for (i, s) in snapshots.into_iter().enumerate() {
        let (Some(p), Some(&n_paths)) = (run.phases.get_mut(i), run.paths_after_phase.get(i))
        else {
            break;
        };
        canvas_metrics(
            tools.get(i).and_then(Option::as_ref),
            &run.paths[..n_paths],
            s.cells_before,
            &s.ink,
            s.cells,
            &mut p.metrics,
        );
        run.ink_after_phase.push(s.ink);
    }
}
