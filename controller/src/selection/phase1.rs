//! Phase 1: the number K* of actuators, by greedy search over k = 1..n/2.

use serde::Serialize;

/// The greedy set of size k and its total cost J_k = J*(G) + beta k.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Phase1Step {
    pub k: usize,
    /// 0-based, ascending.
    pub set: Vec<usize>,
    /// J*(G), the paper's performance cost of the set.
    pub performance: f64,
    /// J_k = J*(G) + beta k, the cost Phase 1 minimises over k.
    pub total: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Phase1 {
    pub kstar: usize,
    /// k = 1 up to n/2, or fewer when the search stopped early (see `floor`).
    pub steps: Vec<Phase1Step>,
    /// When the search stopped before n/2: a proven lower bound on J*(G) of every larger greedy
    /// set, so that each of their totals exceeds the best one found.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub floor: Option<f64>,
}

/// Largest set Phase 1 considers: n/2, so at least two disjoint sets exist (at least 1).
pub fn kmax(n: usize) -> usize {
    (n / 2).max(1)
}

/// Greedy Phase 1 in one pass. Algorithm 1 restarts the greedy build for every k, but each build
/// repeats the same choices, so the greedy sets are nested and the pass to n/2 yields every k.
/// Ties go to the lowest index, K* = argmin_k J_k (the smallest k on a tie).
pub fn phase1<E>(
    n: usize,
    beta: f64,
    mut cost: impl FnMut(&[usize]) -> Result<f64, E>,
) -> Result<Phase1, E> {
    phase1_batched(
        n,
        beta,
        |trials| trials.iter().map(|t| cost(t)).collect(),
        |_, _| Ok(None),
    )
}

/// [`phase1`] with the candidates of each greedy step costed together by `costs` (one cost per
/// trial set, in order), which may evaluate them in parallel: they are independent. The result
/// is the same whatever the evaluation order; an error is the first in candidate order. `floor`
/// as in [`phase1_search`].
pub fn phase1_batched<E>(
    n: usize,
    beta: f64,
    mut costs: impl FnMut(&[Vec<usize>]) -> Result<Vec<f64>, E>,
    floor: impl FnMut(&[usize], f64) -> Result<Option<f64>, E>,
) -> Result<Phase1, E> {
    let best = |set: &[usize], candidates: &[usize], price: Price<'_>| {
        let trials: Vec<Vec<usize>> = candidates.iter().map(|&i| with(set, i)).collect();
        let js = costs(&trials)?;
        assert_eq!(js.len(), trials.len(), "one cost per trial set");
        let priced = candidates.iter().zip(js).map(|(&i, j)| (i, price(i, j)));
        Ok(lowest(priced).expect("a candidate outside the set"))
    };
    phase1_search(n, beta, best, floor)
}

/// The greedy pass of [`phase1`], each step's choice made by a [`BestAddition`] (Phase 1 prices
/// a candidate at its J*(set + i)).
///
/// `floor(set, needed)` may return a proven lower bound on J*(G) for every G that contains
/// `set` (the greedy set of the step just taken). The greedy sets are nested, so
/// every later step's total is at least floor + beta (k + 1): once that exceeds the best total
/// so far, no later k can be K* (ties go to the smallest k) and the search stops there. The
/// steps computed are exactly those of the full search. `floor` is only asked when it could
/// stop the search (its bound never exceeds `cost` itself), and told the bound it must exceed
/// to stop it, `needed`, so that it may return `None` at once when its bound cannot.
pub fn phase1_search<E>(
    n: usize,
    beta: f64,
    mut best: impl BestAddition<E>,
    mut floor: impl FnMut(&[usize], f64) -> Result<Option<f64>, E>,
) -> Result<Phase1, E> {
    let mut set: Vec<usize> = Vec::new();
    let mut steps: Vec<Phase1Step> = Vec::new();
    let mut best_total = f64::INFINITY;
    for k in 1..=kmax(n) {
        let candidates: Vec<usize> = (0..n).filter(|i| !set.contains(i)).collect();
        let (choice, performance) = best(&set, &candidates, &|_, j| j)?;
        set.push(choice);
        set.sort_unstable();
        let total = performance + beta * k as f64;
        best_total = best_total.min(total);
        steps.push(Phase1Step {
            k,
            set: set.clone(),
            performance,
            total,
        });
        // Every later total is at least floor + beta (k + 1) <= performance + beta (k + 1).
        let next = beta * (k + 1) as f64;
        if k < kmax(n) && performance + next > best_total {
            if let Some(f) = floor(&set, best_total - next)? {
                if f + next > best_total {
                    return Ok(Phase1 {
                        floor: Some(f),
                        ..finish(steps)
                    });
                }
            }
        }
    }
    Ok(finish(steps))
}

/// How a greedy step prices candidate i from J*(set + i): J itself in Phase 1, J plus the
/// price of past use in Phase 2. Non-decreasing in J, so that a lower bound on J bounds it.
pub type Price<'p> = &'p dyn Fn(usize, f64) -> f64;

/// A greedy step's choice: `best(set, candidates, price)` is the candidate i (of `candidates`,
/// ascending, none in `set`) of least `price(i, J*(set + i))`, the lowest index on a tie, and
/// that price. It may be found without costing every candidate (the plan prunes them by
/// bounds on unions), as long as the choice is the same.
pub trait BestAddition<E>: FnMut(&[usize], &[usize], Price<'_>) -> Result<(usize, f64), E> {}
impl<E, F: FnMut(&[usize], &[usize], Price<'_>) -> Result<(usize, f64), E>> BestAddition<E> for F {}

/// The [`BestAddition`] that costs every candidate with `cost`, one after another.
pub fn costing_each<E>(mut cost: impl FnMut(&[usize]) -> Result<f64, E>) -> impl BestAddition<E> {
    move |set: &[usize], candidates: &[usize], price: Price<'_>| {
        let mut priced = Vec::with_capacity(candidates.len());
        for &i in candidates {
            priced.push((i, price(i, cost(&with(set, i))?)));
        }
        Ok(lowest(priced).expect("a candidate outside the set"))
    }
}

/// `set` with `i` added, ascending.
pub(crate) fn with(set: &[usize], i: usize) -> Vec<usize> {
    merged(set, &[i])
}

/// The union of two ascending sets, ascending.
pub(crate) fn merged(set: &[usize], members: &[usize]) -> Vec<usize> {
    let mut union: Vec<usize> = set.iter().chain(members).copied().collect();
    union.sort_unstable();
    union
}

/// The (candidate, cost) with the least cost, the lowest index on a tie, in any order (see
/// [`offer`]).
pub(crate) fn lowest(costed: impl IntoIterator<Item = (usize, f64)>) -> Option<(usize, f64)> {
    let mut best = None;
    for (i, j) in costed {
        offer(&mut best, i, j);
    }
    best
}

/// Makes (i, j) the `best` if it costs less, or as much with a lower index. A NaN cost never
/// displaces another; only a first candidate can hold one.
pub(crate) fn offer(best: &mut Option<(usize, f64)>, i: usize, j: f64) {
    if best.is_none_or(|(b, c)| j < c || (j == c && i < b)) {
        *best = Some((i, j));
    }
}

/// Algorithm 1 as written: for every k, build the set from empty by greedy additions.
pub fn phase1_restart<E>(
    n: usize,
    beta: f64,
    cost: impl FnMut(&[usize]) -> Result<f64, E>,
) -> Result<Phase1, E> {
    let mut best = costing_each(cost);
    let mut steps = Vec::new();
    for k in 1..=kmax(n) {
        let mut set: Vec<usize> = Vec::new();
        let mut performance = f64::NAN;
        while set.len() < k {
            let candidates: Vec<usize> = (0..n).filter(|i| !set.contains(i)).collect();
            let (choice, j) = best(&set, &candidates, &|_, j| j)?;
            set.push(choice);
            set.sort_unstable();
            performance = j;
        }
        steps.push(Phase1Step {
            k,
            set,
            performance,
            total: performance + beta * k as f64,
        });
    }
    Ok(finish(steps))
}

fn finish(steps: Vec<Phase1Step>) -> Phase1 {
    let kstar = steps
        .iter()
        .fold(None::<&Phase1Step>, |best, s| match best {
            Some(b) if b.total <= s.total => Some(b),
            _ => Some(s),
        })
        .map_or(1, |s| s.k);
    Phase1 {
        kstar,
        steps,
        floor: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use std::convert::Infallible;

    fn subsets(n: usize, k: usize) -> Vec<Vec<usize>> {
        (0u32..1 << n)
            .filter(|m| m.count_ones() as usize == k)
            .map(|m| (0..n).filter(|i| m >> i & 1 == 1).collect())
            .collect()
    }

    /// A random set function: modular weights plus random pairwise interactions.
    fn random_cost(rng: &mut ChaCha8Rng, n: usize, pair: f64) -> impl Fn(&[usize]) -> f64 {
        let w: Vec<f64> = (0..n).map(|_| rng.random_range(-1.0..0.0)).collect();
        let p: Vec<f64> = (0..n * n).map(|_| rng.random_range(0.0..=pair)).collect();
        move |s: &[usize]| {
            let mut c = 10.0;
            for &i in s {
                c += w[i];
                for &j in s {
                    if i < j {
                        c += p[i * n + j];
                    }
                }
            }
            c
        }
    }

    #[test]
    fn one_pass_equals_algorithm_1_with_restarts() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for _ in 0..200 {
            let n = rng.random_range(1..12);
            let cost = random_cost(&mut rng, n, 0.5);
            let beta = rng.random_range(0.0..0.3);
            let a = phase1(n, beta, |s| Ok::<_, Infallible>(cost(s))).unwrap();
            let b = phase1_restart(n, beta, |s| Ok::<_, Infallible>(cost(s))).unwrap();
            assert_eq!(a, b);
        }
    }

    #[test]
    fn equals_exhaustive_search_where_greedy_is_exact() {
        // Greedy is exact for k = 1 always, and for every k on a modular cost (no interactions).
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for pair in [0.0, 0.5] {
            for _ in 0..50 {
                let n = rng.random_range(2..9);
                let cost = random_cost(&mut rng, n, pair);
                let res = phase1(n, 0.1, |s| Ok::<_, Infallible>(cost(s))).unwrap();
                for step in &res.steps {
                    if pair > 0.0 && step.k > 1 {
                        continue;
                    }
                    let best = subsets(n, step.k)
                        .into_iter()
                        .map(|s| cost(&s))
                        .fold(f64::INFINITY, f64::min);
                    assert!((step.performance - best).abs() < 1e-12);
                }
            }
        }
    }

    #[test]
    fn kstar_is_the_argmin_and_ties_go_low() {
        // J*(G) = 1/|G|: J_k = 1/k + beta k, minimised at k = 1/sqrt(beta).
        let res = phase1(10, 0.04, |s| Ok::<_, Infallible>(1.0 / s.len() as f64)).unwrap();
        assert_eq!(res.kstar, 5);
        assert_eq!(res.steps.len(), 5);
        assert_eq!(res.steps[2].set, vec![0, 1, 2]);
        let flat = phase1(6, 0.0, |_| Ok::<_, Infallible>(1.0)).unwrap();
        assert_eq!(flat.kstar, 1);
    }

    #[test]
    fn stopping_on_a_floor_keeps_every_computed_step_and_kstar() {
        // The exact floor: the least cost of any superset (exhaustive). The stopped search must be
        // a prefix of the full one with the same K*, and stop whenever the floor allows.
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let mut stopped = 0;
        for _ in 0..200 {
            let n = rng.random_range(2..11);
            let cost = random_cost(&mut rng, n, 0.05);
            let beta = rng.random_range(0.0..1.0);
            let full = phase1(n, beta, |s| Ok::<_, Infallible>(cost(s))).unwrap();
            let floor = |part: &[usize], _| {
                let least = (0u32..1 << n)
                    .map(|m| (0..n).filter(|i| m >> i & 1 == 1).collect::<Vec<_>>())
                    .filter(|g| part.iter().all(|i| g.contains(i)))
                    .map(|g| cost(&g))
                    .fold(f64::INFINITY, f64::min);
                Ok::<_, Infallible>(Some(least))
            };
            let fast = phase1_batched(n, beta, |t| Ok(t.iter().map(|s| cost(s)).collect()), floor)
                .unwrap();
            assert_eq!(fast.kstar, full.kstar);
            assert_eq!(fast.steps[..], full.steps[..fast.steps.len()]);
            if let Some(f) = fast.floor {
                stopped += 1;
                let best = fast
                    .steps
                    .iter()
                    .map(|s| s.total)
                    .fold(f64::INFINITY, f64::min);
                for s in &full.steps[fast.steps.len()..] {
                    assert!(s.performance >= f && s.total > best);
                }
            } else {
                assert_eq!(fast.steps.len(), full.steps.len());
            }
        }
        assert!(stopped > 10, "the floor stopped only {stopped} searches");
    }
}
