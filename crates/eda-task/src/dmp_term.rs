//! DMP terms of a task's virtual trajectories: a demonstration loaded, resampled, stretched to
//! its duration, scaled and centred on the table, smoothed, learned (paper Eq. 6–9) and rolled
//! out at the control period; and the [`TaskCache`] that builds each term once per run.

use std::collections::HashMap;
use std::path::PathBuf;

use eda::dmp::{Demonstration, Dmp, Preprocess, Regression, RolloutOptions};
use eda::primitives::{InPlane, SampledTrajectory};
use nalgebra::Vector3;

use crate::environment::Environment;
use crate::error::{invalid, TaskError};
use crate::limits::MAX_PHASE_S;
use crate::schema::{DmpTermSpec, TaskSpec, TermSpec};

/// A DMP term's demonstration and its reproduction (world x, y in m).
pub type DrawnPath = (Vec<[f64; 2]>, Vec<[f64; 2]>);

/// A built DMP term: the trajectory, the demonstrated path and its rollout (world xy).
#[derive(Clone, Debug)]
pub(crate) struct DmpTerm {
    pub(crate) trajectory: InPlane<SampledTrajectory<2>>,
    pub(crate) demo: Vec<[f64; 2]>,
    pub(crate) rollout: Vec<[f64; 2]>,
}

/// What building a task's controllers costs most, done once: the DMP terms (demonstration
/// loaded, shaped, smoothed, learned and rolled out), shared by the phases and the settle that
/// use the same term. Prepare it before a real robot starts commanding, so that building a
/// phase's controller between two ticks takes microseconds, not milliseconds.
///
/// It also keeps the settled starts of simulated runs ([`TaskCache::settled`]): a sweep
/// whose candidates differ only after the first phase settles once.
#[derive(Clone, Debug, Default)]
pub struct TaskCache {
    dmps: HashMap<DmpKey, DmpTerm>,
    /// Settled start configurations by their settle's inputs, the latest last (at most
    /// `SETTLED_KEPT`).
    settled: Vec<(SettleKey, Vec<f64>)>,
}

/// How many settled starts a cache keeps.
const SETTLED_KEPT: usize = 4;

/// Everything a settle depends on, as text (reals exactly, −0 apart from 0): the task without
/// its later phases, its checks, name and description, and the folder its paths are in. The
/// settle holds phase 0's elements at their first virtual pose from `robot.home_q_rad` in the
/// task's world (its whole section); nothing else enters it.
#[derive(Clone, Debug, PartialEq, Eq)]
struct SettleKey(String);

impl SettleKey {
    /// `spec`'s settle inputs; `None` when the task does not serialise.
    fn of<E: Environment>(spec: &TaskSpec<E>) -> Option<Self> {
        let mut key = spec.clone();
        key.phases.truncate(1);
        key.checks.clear();
        key.name.clear();
        key.description.clear();
        let text = toml::to_string(&key).ok()?;
        Some(Self(format!("{}\n{text}", spec.base_dir.display())))
    }
}

impl TaskCache {
    /// DMP terms held.
    pub fn len(&self) -> usize {
        self.dmps.len()
    }

    /// Whether no term is held.
    pub fn is_empty(&self) -> bool {
        self.dmps.is_empty()
    }

    /// Learn every DMP term of every phase of `spec` that this cache does not hold yet
    /// ([`crate::PreparedTask::new`] does it once per task).
    pub(crate) fn learn<E: Environment>(&mut self, spec: &TaskSpec<E>) -> Result<(), TaskError> {
        for (i, phase) in spec.phases.iter().enumerate() {
            for (k, p) in phase.position.iter().enumerate() {
                for (j, term) in p.trajectory.iter().enumerate() {
                    if let TermSpec::Dmp(d) = term {
                        let key = format!("phases[{i}].position[{k}].trajectory[{j}]");
                        self.dmp(spec, &key, d, spec.control_period_s)?;
                    }
                }
            }
        }
        Ok(())
    }

    /// The start a simulated settle of a task with `spec`'s settle inputs reached, if this
    /// cache holds one ([`TaskCache::keep_settled`]).
    pub fn settled<E: Environment>(&self, spec: &TaskSpec<E>) -> Option<&[f64]> {
        let key = SettleKey::of(spec)?;
        self.settled
            .iter()
            .find(|(k, _)| *k == key)
            .map(|(_, q)| &q[..])
    }

    /// Keep where `spec`'s settle ended, for tasks with the same settle inputs.
    pub fn keep_settled<E: Environment>(&mut self, spec: &TaskSpec<E>, q: &[f64]) {
        let Some(key) = SettleKey::of(spec) else {
            return;
        };
        self.settled.retain(|(k, _)| *k != key);
        if self.settled.len() == SETTLED_KEPT {
            self.settled.remove(0);
        }
        self.settled.push((key, q.to_vec()));
    }

    /// The DMP term `term` (its key names it in errors), built on first use.
    pub(crate) fn dmp<E: Environment>(
        &mut self,
        spec: &TaskSpec<E>,
        key: &str,
        term: &DmpTermSpec,
        period: f64,
    ) -> Result<DmpTerm, TaskError> {
        let id = DmpKey::new(spec, term, period);
        if let Some(d) = self.dmps.get(&id) {
            return Ok(d.clone());
        }
        let d = build_dmp(spec, key, term, period)?;
        self.dmps.insert(id, d.clone());
        Ok(d)
    }
}

/// Everything a built DMP term depends on: the term without its start time and direction,
/// and the control period it is rolled out at. Reals are compared by their bits (the same
/// text in the file gives the same bits).
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
struct DmpKey {
    demo: PathBuf,
    samples: Option<usize>,
    n_basis: usize,
    regression: Regression,
    /// size, centre (3), duration, smoothing window (NaN when absent), α_z, β_z, α_s, ridge,
    /// minimum scaling ratio, control period.
    reals: [u64; 12],
}

impl DmpKey {
    fn new<E: Environment>(spec: &TaskSpec<E>, term: &DmpTermSpec, period: f64) -> Self {
        let (c, dmp) = (term.centre_m, &term.dmp);
        let reals = [
            term.size_m,
            c[0],
            c[1],
            c[2],
            term.duration_s,
            term.smooth_window_s.unwrap_or(f64::NAN),
            dmp.alpha_z,
            dmp.beta_z,
            dmp.alpha_s,
            dmp.ridge,
            dmp.min_scaling_ratio,
            period,
        ]
        .map(f64::to_bits);
        Self {
            demo: spec.resolve(&term.demo),
            samples: term.samples,
            n_basis: dmp.n_basis,
            regression: dmp.regression,
            reals,
        }
    }
}

fn build_dmp<E: Environment>(
    spec: &TaskSpec<E>,
    key: &str,
    term: &DmpTermSpec,
    period: f64,
) -> Result<DmpTerm, TaskError> {
    let DmpTermSpec {
        demo,
        size_m,
        centre_m,
        samples,
        duration_s,
        smooth_window_s,
        dmp,
        ..
    } = term;
    let err = |e: eda::Error| invalid(spec, key.to_owned(), e);
    let raw = Demonstration::from_csv(spec.resolve(demo))
        .map_err(|e| invalid(spec, format!("{key}.demo"), spec.file_error(demo, e)))?;
    if raw.dim() != 2 {
        return Err(invalid(
            spec,
            key.into(),
            format!(
                "the demonstration has {} coordinates; a drawing needs 2 (t, x, y)",
                raw.dim()
            ),
        ));
    }
    // resample to the requested count, stretch to τ, scale and centre on the table
    let resampled = match samples {
        Some(p) if *p >= 5 => raw
            .preprocess(&Preprocess {
                resample_dt_s: Some(raw.duration_s() / (*p - 1) as f64),
                ..Default::default()
            })
            .map_err(err)?,
        Some(p) => {
            return Err(invalid(
                spec,
                format!("{key}.samples"),
                format!("{p} is fewer than 5"),
            ))
        }
        None => raw.clone(),
    };
    eda::primitives::check_positive(&format!("{key}.duration_s"), *duration_s).map_err(err)?;
    if *duration_s > MAX_PHASE_S
        || samples.is_some_and(|p| p > 1_000_000)
        || duration_s / period > 1e7
    {
        return Err(invalid(spec, key.into(), format!("duration_s must be at most {MAX_PHASE_S} s (and 1e7 control periods), samples at most 1e6")));
    }
    eda::primitives::check_positive(&format!("{key}.size_m"), *size_m).map_err(err)?;
    let stretch = duration_s / resampled.duration_s();
    let t0 = resampled.times[0];
    let times: Vec<f64> = resampled.times.iter().map(|t| (t - t0) * stretch).collect();
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in &resampled.positions {
        for d in 0..2 {
            lo[d] = lo[d].min(p[d]);
            hi[d] = hi[d].max(p[d]);
        }
    }
    let factor = size_m / (hi[0] - lo[0]).max(hi[1] - lo[1]);
    let pos: Vec<Vec<f64>> = resampled
        .positions
        .iter()
        .map(|p| {
            (0..2)
                .map(|d| (p[d] - 0.5 * (lo[d] + hi[d])) * factor + centre_m[d])
                .collect()
        })
        .collect();
    let demo_world: Vec<[f64; 2]> = pos.iter().map(|p| [p[0], p[1]]).collect();
    let shaped = Demonstration::from_samples(resampled.names.clone(), times, pos).map_err(err)?;
    let pre = shaped
        .preprocess(&Preprocess {
            smooth_window_s: *smooth_window_s,
            ..Default::default()
        })
        .map_err(err)?;
    let learned = Dmp::learn(&pre, dmp).map_err(err)?;
    let r = learned
        .rollout(&RolloutOptions::at_step(period))
        .map_err(err)?;
    let rollout: Vec<[f64; 2]> = r.positions.chunks_exact(2).map(|c| [c[0], c[1]]).collect();
    let trajectory = InPlane {
        inner: r.to_trajectory::<2>().map_err(err)?,
        origin: Vector3::new(0.0, 0.0, centre_m[2]),
        u: Vector3::x(),
        v: Vector3::y(),
    };
    Ok(DmpTerm {
        trajectory,
        demo: demo_world,
        rollout,
    })
}
