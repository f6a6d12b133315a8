//! Tasks in simulation: the simulated world a task file describes, its settled start, and a
//! whole run through `eda-task`'s phase runner. Everything here takes a [`PreparedTask`]: a
//! task validated, built and learned once by [`PreparedTask::new`].

use eda_task::load::TaskError;
use eda_task::record::task_run;
use eda_task::runner::{
    guarded, plan_approach, position_actuated, run_phases, settle, start_phase, ApproachPlan,
    TaskOptions,
};
use eda_task::schema::Actuation;
use eda_task::{Backend, TaskCache, TaskRun};

use crate::{PreparedTask, TaskSpec};

use crate::{SimConfig, SimRobot, SimWorld};

/// Prepare a task for eda's simulator ([`PreparedTask::new`] with [`Backend::Simulator`]).
pub fn prepare(spec: TaskSpec) -> Result<PreparedTask, TaskError> {
    PreparedTask::new(spec, Backend::Simulator)
}

/// The simulated robot of a task's world at `q`, with its canvas (no tool mounted).
pub fn make_sim(task: &PreparedTask, q: &[f64]) -> Result<SimRobot, TaskError> {
    let spec = task.spec();
    let mut sim = arm_and_table(task, q)?;
    if let Some(c) = spec.environment.canvas {
        sim.set_canvas(c)
            .map_err(|e| spec.invalid("environment.canvas", e))?;
    }
    Ok(sim)
}

/// [`make_sim`] without the canvas, which nothing on the arm feels (a settle draws nothing
/// that is kept).
fn arm_and_table(task: &PreparedTask, q: &[f64]) -> Result<SimRobot, TaskError> {
    let spec = task.spec();
    refuse_unsimulated_drives(spec)?;
    let config = SimConfig {
        period_s: spec.control_period_s,
        table: spec.environment.table,
        spec: spec.environment.sim.clone(),
    };
    SimRobot::new(task.model().clone(), q, config)
        .map_err(|e| spec.world_invalid("environment.sim", e))
}

/// Refuse the drive settings a position-actuated simulated arm would not apply: its drives
/// take positions, so a torque command's delay has nothing to delay, and the ideal position
/// source (no `position_servo`) has no torque loop to lag either.
fn refuse_unsimulated_drives(spec: &TaskSpec) -> Result<(), TaskError> {
    if spec.actuation == Actuation::Torque {
        return Ok(());
    }
    let sim = &spec.environment.sim;
    if sim.torque_delay_s > 0.0 {
        return Err(spec.invalid(
            "environment.sim.torque_delay_s",
            format!(
                "a delay of the commanded torque ({} s) is simulated with torque actuation only; \
                 a position-actuated arm's drives take positions (set it to 0, or run \
                 torque-actuated)",
                sim.torque_delay_s
            ),
        ));
    }
    if sim.torque_lag_s > 0.0 && sim.position_servo.is_none() {
        return Err(spec.invalid(
            "environment.sim.torque_lag_s",
            format!(
                "the ideal position source (no environment.sim.position_servo) is at each \
                 command a period later and has no torque loop to lag ({} s); give a \
                 position_servo, or set it to 0",
                sim.torque_lag_s
            ),
        ));
    }
    Ok(())
}

/// A simulator of the task's world at `q`, with the first phase's tool mounted.
pub fn simulator(task: &PreparedTask, q: &[f64]) -> Result<SimRobot, TaskError> {
    let mut sim = make_sim(task, q)?;
    SimWorld::new(task.spec(), task.model()).mount(&mut sim, &task.spec().phases[0]);
    Ok(sim)
}

/// Where a served robot side starts: `start_q` (checked within the model's limits, named as
/// the flag `--start-q`) or the task's settled start.
pub fn served_start(
    task: &mut PreparedTask,
    start_q: Option<&[f64]>,
) -> Result<Vec<f64>, TaskError> {
    let settled = start_configuration(task)?;
    match start_q {
        Some(q) => {
            eda_task::validate::within_limits(task.spec(), task.model(), "--start-q", q)?;
            Ok(q.to_vec())
        }
        None => Ok(settled),
    }
}

/// Where a simulated run starts: `initial_q_rad` when the file gives it, otherwise where the
/// arm settles from `home_q_rad` at phase 0's first virtual pose (the task's cache's settle
/// for the same inputs when it holds one; this one is kept there).
pub fn start_configuration(task: &mut PreparedTask) -> Result<Vec<f64>, TaskError> {
    on_own_cache(task, start_in)
}

/// `f` on the task with its own cache (taken out while `f` runs, then put back).
fn on_own_cache<T>(
    task: &mut PreparedTask,
    f: impl FnOnce(&PreparedTask, &mut TaskCache) -> T,
) -> T {
    let mut cache = std::mem::take(task.cache_mut());
    let out = f(task, &mut cache);
    *task.cache_mut() = cache;
    out
}

/// [`start_configuration`] with `cache` (the task's own, or a clone of it).
fn start_in(task: &PreparedTask, cache: &mut TaskCache) -> Result<Vec<f64>, TaskError> {
    let spec = task.spec();
    let q = task.start_guess().to_vec();
    if spec.robot.initial_q_rad.is_some() {
        return Ok(q);
    }
    if let Some(q) = cache.settled(spec) {
        return Ok(q.to_vec());
    }
    // the canvas is a record, not a force: the settle's would be thrown away
    let mut sim = arm_and_table(task, &q)?;
    let mut world = SimWorld::new(spec, task.model());
    let q = settle(task, &mut sim, &mut world, cache)?;
    cache.keep_settled(spec, &q);
    Ok(q)
}

/// Check a task without running it, refusing all that [`run_task`] would refuse before its
/// first tick: everything [`PreparedTask::new`] checks, the simulated world built, the start
/// found (settled, as a run settles; kept in the task's cache), and the first phase started
/// there (its start jump checked, bridged, or approached: the approach is simulated). Returns
/// the approach the run will make.
pub fn check_task(task: &mut PreparedTask) -> Result<Option<ApproachPlan>, TaskError> {
    make_sim(task, task.start_guess())?;
    let q = start_configuration(task)?;
    let mut cache = task.cache().clone();
    let (spec, model) = (task.spec(), task.model());
    let mut c = eda_task::build::phase_controller(spec, model, 0, &q, &mut cache)?;
    let plan = plan_approach(spec, &mut c, &q)?;
    if plan.is_none() {
        start_phase(
            task,
            0,
            &q,
            &TaskOptions::default(),
            &mut Vec::new(),
            &mut cache,
            false,
        )?;
    } else {
        // the approach runs before phase 0's first tick: run it (its stability checked first,
        // as the run checks it), and start phase 0 where it ends, as the run will
        let options = TaskOptions {
            stop_before_phases: true,
            ..TaskOptions::default()
        };
        run_in(task, &options, &mut cache)?;
    }
    Ok(plan)
}

/// Run a task in simulation, torque- or position-actuated as the task says, on a clone of its
/// cache (its settle is not kept: see [`run_task_cached`]).
pub fn run_task(task: &PreparedTask, options: &TaskOptions) -> Result<TaskRun, TaskError> {
    run_in(task, options, &mut task.cache().clone())
}

/// [`run_task`] keeping the settled start in the task's cache: many runs of one task, or of
/// variants prepared with one cache ([`PreparedTask::with_cache`], a tuning sweep), settle
/// once when their settle inputs are the same. The same run as without it.
pub fn run_task_cached(
    task: &mut PreparedTask,
    options: &TaskOptions,
) -> Result<TaskRun, TaskError> {
    on_own_cache(task, |task, cache| run_in(task, options, cache))
}

fn run_in(
    task: &PreparedTask,
    options: &TaskOptions,
    cache: &mut TaskCache,
) -> Result<TaskRun, TaskError> {
    let (spec, model) = (task.spec(), task.model());
    let start_q = start_in(task, cache)?;
    let sim = make_sim(task, &start_q)?;
    let mut world = SimWorld::new(spec, model);
    let run = match spec.actuation {
        Actuation::Torque => {
            let mut robot = guarded(task, sim)?;
            run_phases(task, &mut robot, &start_q, options, &mut world, cache)?
        }
        Actuation::Position | Actuation::PositionAdmittance => {
            let robot = position_actuated(task, sim)?;
            let mut robot = guarded(task, robot)?;
            run_phases(task, &mut robot, &start_q, options, &mut world, cache)?
        }
    };
    Ok(task_run(spec, model, start_q, run))
}
