//! Which candidates a sweep evaluates: a grid, seeded random points, or, for the common
//! question "the lowest value of one key that meets the constraints", a grid followed by
//! bisection. Candidates are numbered the same way whatever the shard, so shards merged equal
//! an unsharded run; evaluations run in parallel on all cores.

use rayon::prelude::*;

use crate::evaluate::{Evaluation, Problem, Status};

/// How to choose candidates.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// ⌊budget^(1/d)⌋ points per key (at least 2), every combination.
    Grid,
    /// `budget` points drawn uniformly (in the key's scale) from a seeded generator.
    Random,
}

/// One shard of a sweep split across machines: candidates whose index is `index` modulo
/// `count`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// This shard, 0 ≤ index < count.
    pub index: usize,
    /// How many shards.
    pub count: usize,
}

impl Shard {
    /// The whole sweep.
    pub const ALL: Shard = Shard { index: 0, count: 1 };

    /// `I/N` with 0 ≤ I < N.
    pub fn parse(s: &str) -> Result<Self, String> {
        let (i, n) = s.split_once('/').ok_or("give I/N, e.g. 0/4")?;
        let (i, n) = (
            i.parse::<usize>().map_err(|e| e.to_string())?,
            n.parse::<usize>().map_err(|e| e.to_string())?,
        );
        if n == 0 || i >= n || n > 100_000 {
            return Err(format!("{s}: needs 0 ≤ I < N ≤ 100000"));
        }
        Ok(Self { index: i, count: n })
    }

    fn takes(&self, k: usize) -> bool {
        k % self.count == self.index
    }
}

/// The largest budget accepted.
pub const MAX_BUDGET: usize = 1_000_000;

/// The unit-cube points (one u ∈ [0, 1] per key) of a sweep, in index order.
pub fn candidates(method: Method, keys: usize, budget: usize, seed: u64) -> Vec<Vec<f64>> {
    let budget = budget.clamp(1, MAX_BUDGET);
    match method {
        Method::Grid => {
            let m = ((budget as f64).powf(1.0 / keys.max(1) as f64) + 1e-9)
                .floor()
                .max(2.0) as usize;
            let total = m.pow(keys as u32);
            (0..total)
                .map(|mut k| {
                    (0..keys)
                        .map(|_| {
                            let i = k % m;
                            k /= m;
                            i as f64 / (m - 1) as f64
                        })
                        .collect()
                })
                .collect()
        }
        Method::Random => {
            let mut rng = SplitMix64(seed);
            (0..budget)
                .map(|_| (0..keys).map(|_| rng.unit()).collect())
                .collect()
        }
    }
}

/// Evaluate the candidates of `shard` (unit-cube points mapped onto the ranges) in parallel;
/// `done` is called after each (for a progress bar). A stopped sweep ([`Problem::stop`])
/// returns the candidates it finished.
pub fn sweep(
    problem: &Problem,
    points: &[Vec<f64>],
    shard: Shard,
    done: &(dyn Fn() + Sync),
) -> Vec<Evaluation> {
    let mine: Vec<usize> = (0..points.len()).filter(|k| shard.takes(*k)).collect();
    mine.par_iter()
        .map(|&k| {
            let values: Vec<f64> = problem
                .vary
                .iter()
                .zip(&points[k])
                .map(|(v, u)| v.at(*u))
                .collect();
            let e = problem.evaluate(k, &values);
            done();
            e
        })
        .filter(|e| e.status != Status::Interrupted)
        .collect()
}

/// The lowest value of the one varied key at which a candidate is feasible, when feasibility
/// rises with the value: `coarse` points over the range (in its scale), then bisection between
/// the lowest feasible point and the one below it until `budget` is spent. Returns every
/// evaluation and the index of the lowest feasible one.
pub fn lowest(
    problem: &Problem,
    budget: usize,
    done: &(dyn Fn() + Sync),
) -> (Vec<Evaluation>, Option<usize>) {
    let budget = budget.clamp(3, MAX_BUDGET);
    let coarse = (budget / 2).clamp(2, 32);
    let points: Vec<Vec<f64>> = (0..coarse)
        .map(|i| vec![i as f64 / (coarse - 1) as f64])
        .collect();
    let mut evals = sweep(problem, &points, Shard::ALL, done);
    let Some(first) = evals.iter().position(|e| e.feasible) else {
        return (evals, None);
    };
    let mut best = first;
    if first > 0 {
        let (mut lo, mut hi) = (points[first - 1][0], points[first][0]);
        while evals.len() < budget {
            let mid = 0.5 * (lo + hi);
            let e = problem.evaluate(evals.len(), &[problem.vary[0].at(mid)]);
            done();
            if e.status == Status::Interrupted {
                break;
            }
            if e.feasible {
                hi = mid;
                best = evals.len();
            } else {
                lo = mid;
            }
            evals.push(e);
        }
    }
    (evals, Some(best))
}

/// Sebastiano Vigna's SplitMix64: a small seeded generator, the same on every machine.
struct SplitMix64(u64);

impl SplitMix64 {
    fn unit(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grids_cover_the_corners_and_random_points_repeat_with_their_seed() {
        let g = candidates(Method::Grid, 2, 16, 0);
        assert_eq!(g.len(), 16);
        assert!(g.contains(&vec![0.0, 0.0]) && g.contains(&vec![1.0, 1.0]));
        let a = candidates(Method::Random, 3, 50, 7);
        assert_eq!(a, candidates(Method::Random, 3, 50, 7));
        assert_ne!(a, candidates(Method::Random, 3, 50, 8));
        assert!(a.iter().flatten().all(|u| (0.0..1.0).contains(u)));
        let s = Shard::parse("1/3").unwrap();
        assert!(s.takes(4) && !s.takes(3));
        for bad in ["3/3", "1", "a/2", "0/0"] {
            assert!(Shard::parse(bad).is_err(), "{bad}");
        }
    }
}
