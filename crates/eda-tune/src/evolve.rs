//! CMA-ES (the `cmaes` crate, Hansen's covariance matrix adaptation) over the varied keys, for
//! one objective under the constraints: a search where a grid would need too many points.
//!
//! The search runs in the unit cube (one u ∈ [0, 1] per key, mapped onto each key's range in
//! its scale) from its centre with step 0.3. A sample outside the cube is evaluated at its
//! nearest point inside and pays the squared distance (Hansen's repair-and-penalise). What the
//! search ranks: a feasible candidate by its objective; an infeasible one after every feasible
//! one, by its summed constraint violations; a refused, unstable or faulting one last. Each
//! generation is evaluated in parallel; its candidates are numbered in a fixed order (by their
//! points), so a seed repeats the whole search.

use std::sync::Mutex;

use cmaes::{CMAESOptions, DVector};

use crate::evaluate::{Evaluation, Problem, Status};

/// Ranks above every feasible objective value (the search sees only the ranking's order and
/// its spread).
const INFEASIBLE: f64 = 1e12;
const FAILED: f64 = 1e13;

/// What a CMA-ES search did.
#[derive(Clone, Debug)]
pub struct Evolved {
    /// Every evaluation, by index (generation by generation).
    pub evaluations: Vec<Evaluation>,
    /// Generations run.
    pub generations: usize,
    /// Why it stopped (the crate's termination reasons, or the budget).
    pub stopped: String,
}

/// Minimise the problem's one objective under its constraints with at most about `budget`
/// evaluations (whole generations: the last may pass it by less than a generation).
pub fn cmaes(
    problem: &Problem,
    budget: usize,
    seed: u64,
    done: &(dyn Fn() + Sync),
) -> Result<Evolved, String> {
    let [objective] = problem.objectives.as_slice() else {
        return Err(format!(
            "CMA-ES minimises one objective ({} given); a front needs --method grid or random",
            problem.objectives.len()
        ));
    };
    let keys = problem.vary.len();
    let population = 4 + (3.0 * (keys as f64).ln()).floor() as usize;
    if budget < 2 * population {
        return Err(format!(
            "CMA-ES over {keys} key(s) needs a budget of at least two generations ({})",
            2 * population
        ));
    }
    let generation: Mutex<Vec<(Vec<f64>, Evaluation)>> = Mutex::new(Vec::new());
    let fitness = |x: &DVector<f64>| -> f64 {
        let u: Vec<f64> = x.iter().map(|u| u.clamp(0.0, 1.0)).collect();
        let outside: f64 = x.iter().zip(&u).map(|(a, b)| (a - b) * (a - b)).sum();
        let values: Vec<f64> = problem.vary.iter().zip(&u).map(|(v, u)| v.at(*u)).collect();
        let e = problem.evaluate(0, &values);
        done();
        let rank = if e.status != Status::Ok || !e.objectives[0].is_finite() {
            FAILED
        } else if !e.feasible {
            let miss: f64 = problem
                .constraints
                .iter()
                .map(|c| c.violation(e.metrics.get(&c.metric.0).copied().unwrap_or(f64::NAN)))
                .sum();
            INFEASIBLE * (1.0 + miss.min(1e3))
        } else {
            objective.cost(e.objectives[0])
        };
        generation.lock().map(|mut g| g.push((u, e))).ok();
        rank + outside * (1.0 + rank.abs())
    };
    let mut search = CMAESOptions::new(vec![0.5; keys], 0.3)
        .population_size(population)
        .max_function_evals(budget)
        .seed(seed)
        .build(fitness)
        .map_err(|e| format!("CMA-ES options: {e:?}"))?;
    let mut evaluations: Vec<Evaluation> = Vec::new();
    let stopped = loop {
        let end = search.next_parallel();
        let mut batch = std::mem::take(&mut *generation.lock().map_err(|e| e.to_string())?);
        batch.sort_by(|a, b| {
            a.0.iter()
                .zip(&b.0)
                .map(|(x, y)| x.total_cmp(y))
                .find(|o| o.is_ne())
                .unwrap_or(std::cmp::Ordering::Equal)
        });
        for (_, mut e) in batch {
            if e.status == Status::Interrupted {
                continue;
            }
            e.index = evaluations.len();
            evaluations.push(e);
        }
        if problem.stopped() {
            break "interrupted (SIGINT or SIGTERM)".to_owned();
        }
        if let Some(end) = end {
            break format!("{:?}", end.reasons);
        }
    };
    Ok(Evolved {
        evaluations,
        generations: search.generation(),
        stopped,
    })
}
