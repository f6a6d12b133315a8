//! The prepared task: the one thing a back end runs. [`PreparedTask::new`] is the only way to
//! make one, and it does every check that needs no robot: every value and size bounded
//! ([`crate::validate`]) before anything is allocated, the model and its tools built, every DMP
//! term learned, every phase's controller built at the start guess, and, for a robot with a
//! live session, every phase's sampled loop checked with that robot's delay. What is left to
//! refuse depends on where the arm stands (a simulated settle, a measured pose: the approach,
//! phase 0's start bounds), and is refused before the task's first tick.

use eda::Model;

use crate::build::{build_model, phase_controller};
use crate::dmp_term::TaskCache;
use crate::environment::{Environment, NoEnvironment, WorldError};
use crate::error::TaskError;
use crate::schema::TaskSpec;
use crate::stability::{applies, phase_stability, refuse_unstable, PhaseStability};
use crate::validate::{start_guess, validate};

/// What a task is prepared for: the loop delay its stability is checked with, and when.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Backend {
    /// eda's simulator: a torque acts in the period it is computed for (no delay). Each
    /// phase's loop is checked when the phase starts, at the configuration it starts from
    /// (the simulator may take a millisecond between two ticks).
    Simulator,
    /// A robot with a live session (FRI, FCI): a torque acts `delay_periods` (at least one)
    /// after the state it answers. Every phase's loop is checked here, at the start guess,
    /// before any session: between two ticks of a session nothing heavy may run.
    Robot {
        /// Whole control periods from a measurement to its torque taking effect (≥ 1).
        delay_periods: usize,
    },
}

impl Backend {
    /// A robot over a network with one period of delay (FRI's, at least).
    pub const NETWORK: Self = Self::Robot { delay_periods: 1 };

    /// The loop delay the stability check uses (periods).
    pub fn delay_periods(self) -> usize {
        match self {
            Self::Simulator => 0,
            Self::Robot { delay_periods } => delay_periods.max(1),
        }
    }

    /// Whether each phase's loop is checked when it starts (in the simulator) rather than
    /// all at once before the session (on a robot).
    pub fn checks_at_phase_start(self) -> bool {
        self == Self::Simulator
    }
}

/// A task validated once, its model built and its DMP terms learned, for one [`Backend`].
/// Everything that runs a task takes one: the simulator, FRI, the simulated FRI robot, the
/// Python package, tune, calibrate, sensitivity and check.
#[derive(Clone, Debug)]
pub struct PreparedTask<E: Environment> {
    spec: TaskSpec<E>,
    model: Model,
    cache: TaskCache,
    start_guess: Vec<f64>,
    backend: Backend,
}

impl<E: Environment> PreparedTask<E> {
    /// Prepare `spec` for `backend`: see the module's documentation for what is checked.
    pub fn new(spec: TaskSpec<E>, backend: Backend) -> Result<Self, TaskError> {
        Self::with_cache(spec, backend, TaskCache::default())
    }

    /// [`PreparedTask::new`] reusing `cache`'s DMP terms and settled starts (a tuning sweep's
    /// candidates share their base task's): a term is learned only when `cache` lacks it.
    pub fn with_cache(
        spec: TaskSpec<E>,
        backend: Backend,
        mut cache: TaskCache,
    ) -> Result<Self, TaskError> {
        validate(&spec)?;
        let model = build_model(&spec)?;
        // the world's per-joint values against the arm they are for
        spec.environment
            .check_joints(model.dof())
            .map_err(|e: WorldError| spec.world_invalid(&e.key, e.message))?;
        cache.learn(&spec)?;
        let q = start_guess(&spec, &model)?;
        for i in 0..spec.phases.len() {
            crate::reach::check_phase(&spec, &model, i, &mut cache)?;
            let mut c = phase_controller(&spec, &model, i, &q, &mut cache)?;
            if !backend.checks_at_phase_start() {
                refuse_unstable(&spec, i, &mut c, &q, backend.delay_periods())?;
            }
        }
        Ok(Self {
            spec,
            model,
            cache,
            start_guess: q,
            backend,
        })
    }

    /// The task file's values (validated).
    pub fn spec(&self) -> &TaskSpec<E> {
        &self.spec
    }

    /// The robot's model with the task's tool frames.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// What the task was prepared for.
    pub fn backend(&self) -> Backend {
        self.backend
    }

    /// Where a run starts before any settle or measurement: `initial_q_rad`, else
    /// `home_q_rad`, else zeros (checked against the joint limits).
    pub fn start_guess(&self) -> &[f64] {
        &self.start_guess
    }

    /// The learned DMP terms and kept settled starts (a run works on a clone, or on this one
    /// through [`PreparedTask::cache_mut`]).
    pub fn cache(&self) -> &TaskCache {
        &self.cache
    }

    /// The cache, to keep a settled start in it.
    pub fn cache_mut(&mut self) -> &mut TaskCache {
        &mut self.cache
    }

    /// Every phase's loop built at `q` (a start configuration): its radius and worst margin,
    /// with `delay_periods` of delay. Empty when the check does not apply
    /// ([`crate::stability::applies`]).
    pub fn stability(
        &self,
        q: &[f64],
        delay_periods: usize,
    ) -> Result<Vec<PhaseStability>, TaskError> {
        let (spec, model) = (&self.spec, &self.model);
        if !applies(spec) {
            return Ok(Vec::new());
        }
        let mut cache = self.cache.clone();
        (0..spec.phases.len())
            .map(|i| {
                let mut c = phase_controller(spec, model, i, q, &mut cache)?;
                phase_stability(spec, i, &mut c, q, delay_periods)
            })
            .collect()
    }

    /// This task for a robot with a live session: itself when it was prepared for one,
    /// otherwise prepared again for [`Backend::NETWORK`] (its loops checked with a period of
    /// delay; the learned DMP terms reused).
    pub fn for_robot(self) -> Result<Self, TaskError> {
        match self.backend {
            Backend::Simulator => Self::with_cache(self.spec, Backend::NETWORK, self.cache),
            Backend::Robot { .. } => Ok(self),
        }
    }

    /// This task for a real robot with a live session: its world's section left out (a real
    /// robot has none: [`TaskSpec::in_world`]) and prepared again for a robot
    /// ([`Backend::NETWORK`] unless it was prepared for one), the learned DMP terms reused.
    pub fn without_world(self) -> Result<PreparedTask<NoEnvironment>, TaskError> {
        let backend = match self.backend {
            Backend::Simulator => Backend::NETWORK,
            robot => robot,
        };
        PreparedTask::with_cache(self.spec.in_world(NoEnvironment), backend, self.cache)
    }
}
