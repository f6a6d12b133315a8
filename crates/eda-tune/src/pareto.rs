//! The Pareto front of the feasible candidates: those no other candidate beats in every
//! objective (all minimised; maximised ones negated).

use crate::evaluate::Evaluation;
use crate::space::Objective;

/// The indices (into `evals`) of the non-dominated feasible candidates, by their first cost.
pub fn front(evals: &[Evaluation], objectives: &[Objective]) -> Vec<usize> {
    let cost = |e: &Evaluation| -> Vec<f64> {
        objectives
            .iter()
            .zip(&e.objectives)
            .map(|(o, x)| o.cost(*x))
            .collect()
    };
    let feasible: Vec<(usize, Vec<f64>)> = evals
        .iter()
        .enumerate()
        .filter(|(_, e)| e.feasible)
        .map(|(i, e)| (i, cost(e)))
        .collect();
    let dominates = |a: &[f64], b: &[f64]| {
        a.iter().zip(b).all(|(x, y)| x <= y) && a.iter().zip(b).any(|(x, y)| x < y)
    };
    if objectives.is_empty() {
        // nothing to rank by: every feasible candidate, in index order
        return feasible.into_iter().map(|(i, _)| i).collect();
    }
    let mut out: Vec<(usize, &Vec<f64>)> = feasible
        .iter()
        .filter(|(_, c)| !feasible.iter().any(|(_, d)| dominates(d, c)))
        .map(|(i, c)| (*i, c))
        .collect();
    out.sort_by(|a, b| a.1[0].total_cmp(&b.1[0]).then(a.0.cmp(&b.0)));
    out.dedup_by(|a, b| a.1 == b.1);
    out.into_iter().map(|(i, _)| i).collect()
}
