//! Tasks in simulation: the simulated world a task file describes, its settled start, and a
//! whole run through `eda-task`'s phase runner.

use eda::Model;
use eda_task::build::build_model;
use eda_task::load::TaskError;
use eda_task::record::task_run;
use eda_task::runner::{
    guarded, plan_approach, position_actuated, run_phases, settle, start_phase, ApproachPlan,
    TaskOptions,
};
use eda_task::schema::{Actuation, TaskSpec};
use eda_task::validate::{start_guess, validate};
use eda_task::{TaskCache, TaskRun};

use crate::{SimConfig, SimRobot, SimWorld};

/// The simulated robot of a task's world at `q`, with its canvas (no tool mounted).
pub fn make_sim(spec: &TaskSpec, model: &Model, q: &[f64]) -> Result<SimRobot, TaskError> {
    let mut sim = arm_and_table(spec, model, q)?;
    if let Some(c) = spec.environment.canvas {
        sim.set_canvas(c)
            .map_err(|e| spec.invalid("environment.canvas", e))?;
    }
    Ok(sim)
}

/// [`make_sim`] without the canvas, which nothing on the arm feels (a settle draws nothing
/// that is kept).
fn arm_and_table(spec: &TaskSpec, model: &Model, q: &[f64]) -> Result<SimRobot, TaskError> {
    refuse_unsimulated_drives(spec)?;
    let config = SimConfig {
        period_s: spec.control_period_s,
        table: spec.environment.table,
        spec: spec.environment.sim.clone(),
    };
    SimRobot::new(model.clone(), q, config).map_err(|e| spec.invalid("environment.sim", e))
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
pub fn simulator(spec: &TaskSpec, model: &Model, q: &[f64]) -> Result<SimRobot, TaskError> {
    let mut sim = make_sim(spec, model, q)?;
    SimWorld::new(spec, model).mount(&mut sim, &spec.phases[0]);
    Ok(sim)
}

/// Where a simulated run starts: `initial_q_rad` when the file gives it, otherwise where the
/// arm settles from `home_q_rad` at phase 0's first virtual pose (`cache`'s settle for the
/// same inputs when it holds one; this one is kept there).
pub fn start_configuration(
    spec: &TaskSpec,
    model: &Model,
    cache: &mut TaskCache,
) -> Result<Vec<f64>, TaskError> {
    let q = start_guess(spec, model)?;
    if spec.robot.initial_q_rad.is_some() {
        return Ok(q);
    }
    if let Some(q) = cache.settled(spec) {
        return Ok(q.to_vec());
    }
    // the canvas is a record, not a force: the settle's would be thrown away
    let mut sim = arm_and_table(spec, model, &q)?;
    let q = settle(
        spec,
        model,
        &mut sim,
        &mut SimWorld::new(spec, model),
        cache,
    )?;
    cache.keep_settled(spec, &q);
    Ok(q)
}

/// The model with its tools and the start configuration of a task (checked and settled in
/// simulation), for driving another robot from the same start (the FRI loopback).
pub fn prepare(spec: &TaskSpec) -> Result<(Model, Vec<f64>), TaskError> {
    validate(spec)?;
    let model = build_model(spec)?;
    let q = start_configuration(spec, &model, &mut TaskCache::default())?;
    Ok((model, q))
}

/// Check a task without running it, refusing all that [`run_task`] would refuse before its
/// first tick: everything `eda_task::check` checks, the simulated world built, the start
/// found (settled, as a run settles), and the first phase started there (its start jump
/// checked, bridged, or approached: the approach is simulated). Returns the model and the
/// approach the run will make.
pub fn check_task(spec: &TaskSpec) -> Result<(Model, Option<ApproachPlan>), TaskError> {
    let model = eda_task::check(spec)?;
    make_sim(spec, &model, &start_guess(spec, &model)?)?;
    let mut cache = TaskCache::default();
    let q = start_configuration(spec, &model, &mut cache)?;
    let mut c = eda_task::build::phase_controller(spec, &model, 0, &q, &mut cache)?;
    let plan = plan_approach(spec, &mut c, &q)?;
    if plan.is_none() {
        start_phase(
            spec,
            &model,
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
        run_task_cached(spec, &options, &mut cache)?;
    }
    Ok((model, plan))
}

/// Run a task in simulation, torque- or position-actuated as the task says.
pub fn run_task(spec: &TaskSpec, options: &TaskOptions) -> Result<TaskRun, TaskError> {
    run_task_cached(spec, options, &mut TaskCache::default())
}

/// [`run_task`] with DMP terms and the settled start from `cache` (put into it when missing):
/// many runs of variants of one task (a tuning sweep) learn each DMP once, and those with the
/// same settle inputs settle once. The same run as without it.
pub fn run_task_cached(
    spec: &TaskSpec,
    options: &TaskOptions,
    cache: &mut TaskCache,
) -> Result<TaskRun, TaskError> {
    validate(spec)?;
    let model = build_model(spec)?;
    let start_q = start_configuration(spec, &model, cache)?;
    let sim = make_sim(spec, &model, &start_q)?;
    let mut world = SimWorld::new(spec, &model);
    let run = match spec.actuation {
        Actuation::Torque => {
            let mut robot = guarded(spec, &model, sim)?;
            run_phases(
                spec, &model, &mut robot, &start_q, options, &mut world, cache,
            )?
        }
        Actuation::Position | Actuation::PositionAdmittance => {
            let robot = position_actuated(spec, &model, sim)?;
            let mut robot = guarded(spec, &model, robot)?;
            run_phases(
                spec, &model, &mut robot, &start_q, options, &mut world, cache,
            )?
        }
    };
    Ok(task_run(spec, &model, start_q, run))
}
