//! The run loop: at every control period read the robot, estimate q̇, step the controller,
//! command the robot and record one log row. Nothing in the loop allocates once the log's
//! capacity is reserved.

use std::cell::RefCell;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use crate::control::{Controller, ElementKind, VelocityEstimator};
pub use crate::log::{Log, LogStream};
use crate::robot::{Fault, Robot, RobotState};

/// Where the controller's q̇ comes from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum VelocitySource {
    /// First-order finite difference of q at the control period, low-pass α (1 = none): the
    /// paper's robot.
    FiniteDifference {
        /// Filter coefficient in (0, 1].
        alpha: f64,
    },
    /// The robot's measured q̇ when it reports one (finite differences otherwise).
    Measured,
}

/// How one run (one phase of a task) goes.
#[derive(Clone, Copy, Debug)]
pub struct RunOptions<'a> {
    /// How long (s).
    pub duration_s: f64,
    /// The phase number written to the log.
    pub phase: usize,
    /// q̇ source.
    pub velocity: VelocitySource,
    /// Where to count the ticks done, for a progress display on another thread.
    pub progress: Option<&'a TickCounter>,
    /// When this becomes true (a signal handler sets it), the run ends before its next tick
    /// with [`Fault::Interrupted`].
    pub stop: Option<&'a AtomicBool>,
    /// Where to write the log's rows as the run goes (see [`LogStream`]).
    pub stream: Option<&'a RefCell<LogStream>>,
    /// Continue the q̇ estimate of a run that ended one period before this one's first tick:
    /// its last measured q and q̇ (the next phase of a task). Without it the first tick's q̇ is
    /// zero.
    pub continue_from: Option<(&'a [f64], &'a [f64])>,
    /// Told every tick once its row is in the log (a live view; see [`Watch`]).
    pub watch: Option<&'a dyn Watch>,
}

/// What watches a run as it goes (a live view on another thread): told every tick, once the
/// tick's row is the log's last, before the command is sent. It is called on the control
/// path, so it must return at once: allocate nothing, take no lock, block on nothing (a
/// live view pushes into a preallocated lock-free queue, and drops a sample when it is
/// full). The one exception is a simulated robot, which has no clock of its own: its
/// watch may hold the run to the wall clock (`eda_view::Feed::paced`).
pub trait Watch: Send + Sync + std::fmt::Debug {
    /// The tick whose row is `log`'s last.
    fn tick(&self, log: &Log);
}

impl RunOptions<'_> {
    /// A run of `duration_s` written to the log as `phase`, q̇ by finite differences with
    /// low-pass `alpha` (1: none); no progress counter, stop flag, stream or watch.
    pub fn new(duration_s: f64, phase: usize, alpha: f64) -> Self {
        Self {
            duration_s,
            phase,
            velocity: VelocitySource::FiniteDifference { alpha },
            progress: None,
            stop: None,
            stream: None,
            continue_from: None,
            watch: None,
        }
    }
}

/// A tick counter that another thread may read while a run goes on (a progress display): the
/// loop stores the number of ticks done after each tick, a relaxed atomic store (no lock, no
/// allocation).
#[derive(Debug, Default)]
pub struct TickCounter(AtomicU64);

impl TickCounter {
    /// Ticks done in the current run.
    pub fn get(&self) -> u64 {
        self.0.load(Ordering::Relaxed)
    }

    /// Back to zero (a new run starts).
    pub fn reset(&self) {
        self.set(0);
    }

    fn set(&self, ticks: usize) {
        self.0.store(ticks as u64, Ordering::Relaxed);
    }
}

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunOutcome {
    /// Ticks completed.
    pub ticks: usize,
    /// Robot time at the end (s).
    pub end_time_s: f64,
    /// The fault that stopped it, if any.
    pub fault: Option<Fault>,
}

/// Run `controller` on `robot` for `options.duration_s`; the controller sees time since the
/// start of this run. Appends rows to `log` (its columns from [`Log::for_run`], in that order).
pub fn run(
    robot: &mut dyn Robot,
    controller: &mut Controller,
    options: &RunOptions,
    log: &mut Log,
) -> crate::Result<RunOutcome> {
    let n = robot.dof();
    if controller.model().dof() != n {
        return Err(crate::Error::DimensionMismatch {
            what: "controller model joints".into(),
            got: controller.model().dof(),
            expected: n,
        });
    }
    crate::primitives::check_positive("run duration_s", options.duration_s)?;
    let alpha = match options.velocity {
        VelocitySource::FiniteDifference { alpha } => alpha,
        VelocitySource::Measured => 1.0,
    };
    // a real robot reports its period with its first message: count ticks after that read
    let mut estimator = VelocityEstimator::new(n, robot.period_s(), alpha)?;
    let mut state = RobotState::new(n);
    // a simulator's own poses stand in for the controller's kinematics when its joints are the
    // controller's (checked once, when it first offers them) and its q is the one read (every
    // tick)
    let mut shares_kinematics: Option<bool> = None;
    let mut t0 = None;
    let mut end = 0.0;
    let mut ticks = usize::MAX;
    let mut k = 0;
    while k < ticks {
        if options.stop.is_some_and(|s| s.load(Ordering::Relaxed)) {
            return Ok(RunOutcome {
                ticks: k,
                end_time_s: end,
                fault: Some(Fault::Interrupted),
            });
        }
        if let Err(f) = robot.read(&mut state) {
            return Ok(RunOutcome {
                ticks: k,
                end_time_s: end,
                fault: Some(f),
            });
        }
        if k == 0 {
            let period = robot.period_s();
            ticks = (options.duration_s / period).round() as usize;
            estimator = VelocityEstimator::new(n, period, alpha)?;
            if let Some((q, qd)) = options.continue_from {
                if q.len() == n && qd.len() == n {
                    estimator.prime(q, qd);
                }
            }
            log.data.reserve(ticks * log.width());
        }
        let start = *t0.get_or_insert(state.time_s);
        let t = state.time_s - start;
        end = state.time_s;
        let estimated = estimator.update(&state.q);
        let qd: &[f64] =
            if matches!(options.velocity, VelocitySource::Measured) && state.has_velocity {
                &state.qd
            } else {
                estimated
            };
        let tau = match robot.body_poses() {
            Some(b)
                if b.q == &state.q[..]
                    && *shares_kinematics
                        .get_or_insert_with(|| b.model.same_kinematics(controller.model())) =>
            {
                controller.step_with_body_poses(t, &state.q, qd, b.poses)
            }
            _ => controller.step(t, &state.q, qd),
        };
        // record before commanding, so that a fault still leaves this tick in the log
        log.data.push(state.time_s);
        log.data.push(options.phase as f64);
        log.data.extend_from_slice(&state.q);
        log.data.extend_from_slice(qd);
        log.data.extend_from_slice(tau);
        for (e, (kind, r)) in controller
            .element_kinds()
            .zip(controller.readings())
            .enumerate()
        {
            match kind {
                ElementKind::Position => {
                    for v in [
                        &r.position,
                        &r.reference,
                        &r.velocity,
                        &r.reference_velocity,
                    ] {
                        log.data.extend_from_slice(v.as_slice());
                    }
                }
                ElementKind::Orientation => log.data.push(r.orientation_error_rad),
                ElementKind::JointImpedance => {
                    log.data
                        .extend_from_slice(controller.joint_reference(e).unwrap_or(&[]));
                }
                ElementKind::JointDamping
                | ElementKind::JointLimitBarrier
                | ElementKind::NullSpacePosture => {}
            }
        }
        log.data.extend_from_slice(robot.signals());
        if let Some(stream) = options.stream {
            stream.borrow_mut().append(log);
        }
        if let Some(watch) = options.watch {
            watch.tick(log);
        }
        let tau = controller.last_torque();
        if let Err(f) = robot.command(tau) {
            return Ok(RunOutcome {
                ticks: k + 1,
                end_time_s: end,
                fault: Some(f),
            });
        }
        k += 1;
        if let Some(p) = options.progress {
            p.set(k);
        }
    }
    Ok(RunOutcome {
        ticks: k,
        end_time_s: end,
        fault: None,
    })
}
