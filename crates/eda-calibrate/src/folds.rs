//! Cross-validation: fit on all logs but a fold's, judge on the fold's, for every fold; and
//! the parameter groups the same judge keeps.

use crate::{fit, FitOptions, Measurement, Param};

/// One fold: the logs held out, each one's tool error (RMS, m) with the model's values and
/// with the values fitted on the other logs.
#[derive(Clone, Debug, PartialEq)]
pub struct Fold {
    /// Indices of the held-out logs (into the logs given).
    pub held_out: Vec<usize>,
    /// Their tool error with the model's values.
    pub before: Vec<f64>,
    /// With the values fitted on the other logs (NaN where that fit failed).
    pub after: Vec<f64>,
}

impl Fold {
    /// Whether the fit made a held-out log worse than the model's values.
    pub fn worse(&self) -> bool {
        use std::cmp::Ordering::{Equal, Less};
        self.before
            .iter()
            .zip(&self.after)
            .any(|(b, a)| !matches!(a.partial_cmp(b), Some(Less | Equal)))
    }
}

/// `k` folds of `ms` (log i in fold i mod k), each fitted on the others with `params` and
/// judged on its own logs. Needs 2 ≤ k ≤ the number of logs.
pub fn cross_validate(
    ms: &[Measurement],
    params: &[Param],
    options: &FitOptions,
    k: usize,
) -> Result<Vec<Fold>, String> {
    if k < 2 || k > ms.len() {
        return Err(format!(
            "{k} folds of {} logs: give 2 to {} folds (each fold holds a log out)",
            ms.len(),
            ms.len()
        ));
    }
    (0..k)
        .map(|fold| {
            let (held, trained): (Vec<usize>, Vec<usize>) =
                (0..ms.len()).partition(|i| i % k == fold);
            let train: Vec<Measurement> = trained.iter().map(|&i| ms[i].clone()).collect();
            let values = if params.is_empty() {
                Vec::new()
            } else {
                fit(&train, params, options)?.values
            };
            let error = |m: &Measurement, p: &[Param], x: &[f64]| {
                m.tool_error(p, x).map_or(f64::NAN, |(rms, _)| rms)
            };
            Ok(Fold {
                before: held.iter().map(|&i| error(&ms[i], &[], &[])).collect(),
                after: held
                    .iter()
                    .map(|&i| error(&ms[i], params, &values))
                    .collect(),
                held_out: held,
            })
        })
        .collect()
}

/// The order `--params auto` tries the groups in: one rotor scale, then per joint; friction
/// shared, then per joint; the payload; the drives; the joints' elasticity; friction that
/// depends on the joints' angles last (two parameters per joint).
pub const AUTO_ORDER: &[&str] = &[
    "armature_all",
    "armature",
    "viscous_all",
    "viscous",
    "payload",
    "coulomb_all",
    "stribeck",
    "lag",
    "delay",
    "offset",
    "elasticity_all",
    "coulomb_position",
];

/// One set of groups `--params auto` judged.
#[derive(Clone, Debug, PartialEq)]
pub struct Trial {
    /// The groups fitted.
    pub groups: Vec<&'static str>,
    /// The mean held-out tool error (m).
    pub mean_after: f64,
    /// Whether a fold got worse than the model's values.
    pub worse: bool,
    /// Whether the set was kept.
    pub kept: bool,
}

/// What `--params auto` chose: the groups, their folds, and every set it judged on the way.
#[derive(Clone, Debug, PartialEq)]
pub struct Choice {
    /// The groups kept.
    pub kept: Vec<&'static str>,
    /// Their folds.
    pub folds: Vec<Fold>,
    /// Every set judged, in order.
    pub trials: Vec<Trial>,
}

/// The mean held-out tool error over every fold's logs.
fn mean_after(folds: &[Fold]) -> f64 {
    let all: Vec<f64> = folds.iter().flat_map(|f| f.after.iter().copied()).collect();
    all.iter().sum::<f64>() / all.len().max(1) as f64
}

/// `--params auto`: the groups of [`AUTO_ORDER`] kept one by one, each only when, with it, no
/// fold's held-out log is worse than the model's values and the mean held-out error falls by
/// more than 2 % (a per-joint group replaces its tied form); then, last kept first and
/// again until none goes, each group dropped (a per-joint one tied instead) when that costs
/// at most 2 % of the held-out error and no fold gets worse. The groups kept and their folds.
pub fn choose_groups(
    ms: &[Measurement],
    n: usize,
    options: &FitOptions,
    k: usize,
) -> Result<Choice, String> {
    let params_of = |groups: &[&str]| Param::groups(groups, n);
    let mut kept: Vec<&'static str> = Vec::new();
    let mut best = cross_validate(ms, &[], options, k)?;
    let mut trials = Vec::new();
    let mut judge = |groups: Vec<&'static str>, keep: &dyn Fn(&[Fold]) -> bool| {
        let folds = cross_validate(ms, &params_of(&groups), options, k)?;
        let worse = folds.iter().any(Fold::worse);
        let kept = !worse && keep(&folds);
        trials.push(Trial {
            groups,
            mean_after: mean_after(&folds),
            worse,
            kept,
        });
        Ok::<_, String>((kept, folds))
    };
    for &group in AUTO_ORDER {
        let mut trial: Vec<&'static str> = kept
            .iter()
            .copied()
            .filter(|g| g.strip_suffix("_all") != Some(group))
            .collect();
        trial.push(group);
        let bar = 0.98 * mean_after(&best);
        let (keep, folds) = judge(trial.clone(), &|f| mean_after(f) < bar)?;
        if keep {
            kept = trial;
            best = folds;
        }
    }
    // then the smallest set that does as well: each kept group dropped, or a per-joint group
    // tied, when the held-out error grows by at most 2 % and no fold gets worse
    let mut changed = true;
    while changed {
        changed = false;
        for group in kept.clone().into_iter().rev() {
            let tied = AUTO_ORDER
                .iter()
                .find(|g| g.strip_suffix("_all") == Some(group));
            let smaller: Vec<&'static str> = kept
                .iter()
                .filter(|g| **g != group)
                .copied()
                .chain(tied.copied())
                .collect();
            let bar = 1.02 * mean_after(&best);
            let (keep, folds) = judge(smaller.clone(), &|f| mean_after(f) <= bar)?;
            if keep {
                kept = smaller;
                best = folds;
                changed = true;
                break;
            }
        }
    }
    Ok(Choice {
        kept,
        folds: best,
        trials,
    })
}
