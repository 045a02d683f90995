//! Phase 2: switching between sets of K* actuators with rest times and overlap.

use super::phase1::{costing_each, BestAddition};
use crate::Selection;
use serde::Serialize;

/// One set's time on: active on [t_on, t_off).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Window {
    pub t_on: f64,
    pub t_off: f64,
    /// 0-based, ascending.
    pub set: Vec<usize>,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Schedule {
    pub windows: Vec<Window>,
}

#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SelectionError<E> {
    #[error("overlap T^ = {overlap} s is longer than allowed: min(T, T~) = {limit} s")]
    OverlapTooLong { overlap: f64, limit: f64 },
    #[error("at t = {time} s only {rested} actuators have rested T~ = {rest} s, but {needed} are needed; lengthen T, shorten T~ or lower K*")]
    TooFewRested {
        time: f64,
        rested: usize,
        needed: usize,
        rest: f64,
    },
    #[error("the switching period T - T^ = {0} s must be > 0")]
    NoPeriod(f64),
    #[error(transparent)]
    Cost(E),
}

/// Rest times are compared with this slack, so that a rest of exactly T~ on a grid counts.
const SLACK: f64 = 1e-9;

/// Builds the Phase 2 schedule over [0, duration).
///
/// Every Delta = T - T^ seconds a set of K* actuators is chosen among those that have rested at
/// least T~ (one still on has rested 0), minimising J*(G) + beta sum_i W_i g_i where W_i counts
/// the actuator's earlier selections (paper eq. 28), built greedily one actuator at a time as in
/// Phase 1, lowest index on a tie. With overlap each set stays on for T, so consecutive sets share
/// T^; without, each is on for exactly Delta.
pub fn phase2<E>(
    n: usize,
    kstar: usize,
    selection: &Selection,
    duration: f64,
    cost: impl FnMut(&[usize]) -> Result<f64, E>,
) -> Result<Schedule, SelectionError<E>> {
    phase2_search(n, kstar, selection, duration, costing_each(cost))
}

/// [`phase2`] with each greedy addition made by `best` (see [`BestAddition`]), which prices a
/// candidate i at J*(set + i) + beta (the past use of set + i).
pub fn phase2_search<E>(
    n: usize,
    kstar: usize,
    selection: &Selection,
    duration: f64,
    mut best: impl BestAddition<E>,
) -> Result<Schedule, SelectionError<E>> {
    let (t_active, t_rest) = (selection.active_time, selection.rest_time);
    let overlap = selection.overlap_duration();
    let limit = t_active.min(t_rest);
    if overlap > limit + SLACK {
        return Err(SelectionError::OverlapTooLong { overlap, limit });
    }
    let period = selection.switch_period();
    if period.is_nan() || period <= 0.0 {
        return Err(SelectionError::NoPeriod(period));
    }
    let on_time = selection.on_time();
    let mut usage = vec![0u32; n];
    let mut last_off = vec![f64::NEG_INFINITY; n];
    let mut windows: Vec<Window> = Vec::new();
    for j in 0.. {
        let t = j as f64 * period;
        if t >= duration - SLACK {
            break;
        }
        let rested: Vec<usize> = (0..n)
            .filter(|&i| t - last_off[i] >= t_rest - SLACK)
            .collect();
        if rested.len() < kstar {
            return Err(SelectionError::TooFewRested {
                time: t,
                rested: rested.len(),
                needed: kstar,
                rest: t_rest,
            });
        }
        let mut set: Vec<usize> = Vec::with_capacity(kstar);
        while set.len() < kstar {
            let used: u32 = set.iter().map(|&i| usage[i]).sum();
            let price = |i: usize, j: f64| j + selection.beta * (used + usage[i]) as f64;
            let candidates: Vec<usize> = rested
                .iter()
                .copied()
                .filter(|i| !set.contains(i))
                .collect();
            let (i, _) = best(&set, &candidates, &price).map_err(SelectionError::Cost)?;
            set.push(i);
            set.sort_unstable();
        }
        let t_off = t + on_time;
        for &i in &set {
            usage[i] += 1;
            last_off[i] = t_off;
        }
        windows.push(Window {
            t_on: t,
            t_off,
            set,
        });
    }
    Ok(Schedule { windows })
}

impl Schedule {
    /// All actuators on for the whole run (full actuation).
    pub fn full(n: usize, duration: f64) -> Self {
        Self {
            windows: vec![Window {
                t_on: 0.0,
                t_off: duration,
                set: (0..n).collect(),
            }],
        }
    }

    /// Actuators on at time t: the union of the windows open then, ascending.
    pub fn active_at(&self, t: f64) -> Vec<usize> {
        let mut set: Vec<usize> = self
            .windows
            .iter()
            .filter(|w| w.t_on <= t + SLACK && t + SLACK < w.t_off)
            .flat_map(|w| w.set.iter().copied())
            .collect();
        set.sort_unstable();
        set.dedup();
        set
    }

    /// Times at which the active set may change, ascending, from 0.
    pub fn breakpoints(&self) -> Vec<f64> {
        let mut t: Vec<f64> = self
            .windows
            .iter()
            .flat_map(|w| [w.t_on, w.t_off])
            .collect();
        t.push(0.0);
        t.sort_by(f64::total_cmp);
        t.dedup_by(|a, b| (*a - *b).abs() < SLACK);
        t
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::convert::Infallible;

    fn cost(s: &[usize]) -> Result<f64, Infallible> {
        // Prefers actuators near the free end, so the choice is not trivially by index.
        Ok(s.iter().map(|&i| 1.0 / (1.0 + i as f64)).sum())
    }

    fn paper(overlap: bool) -> Selection {
        Selection {
            overlap,
            ..Selection::default()
        }
    }

    /// Every rest between two windows of one actuator is at least T~, every set has K*.
    fn check_invariants(s: &Schedule, n: usize, kstar: usize, rest: f64) {
        for w in &s.windows {
            assert_eq!(w.set.len(), kstar);
        }
        for i in 0..n {
            let mine: Vec<&Window> = s.windows.iter().filter(|w| w.set.contains(&i)).collect();
            for pair in mine.windows(2) {
                let gap = pair[1].t_on - pair[0].t_off;
                assert!(gap >= rest - 1e-9, "actuator {i} rested only {gap}");
            }
        }
    }

    #[test]
    fn overlapping_schedule_has_the_papers_timing() {
        let sel = paper(true);
        let s = phase2(10, 3, &sel, 30.0, cost).unwrap();
        assert_eq!(sel.overlap_duration(), 2.5);
        let starts: Vec<f64> = s.windows.iter().map(|w| w.t_on).collect();
        assert_eq!(starts, vec![0.0, 5.0, 10.0, 15.0, 20.0, 25.0]);
        for pair in s.windows.windows(2) {
            assert_eq!(pair[0].t_off - pair[1].t_on, 2.5); // overlap T^ = (T - T~)/2
            assert!(pair[0].set.iter().all(|i| !pair[1].set.contains(i)));
        }
        check_invariants(&s, 10, 3, 2.5);
        // During an overlap both sets drive the array.
        assert_eq!(s.active_at(6.0).len(), 6);
        assert_eq!(s.active_at(4.0).len(), 3);
    }

    #[test]
    fn non_overlapping_sets_are_on_for_delta() {
        let s = phase2(10, 4, &paper(false), 30.0, cost).unwrap();
        for w in &s.windows {
            assert_eq!(w.t_off - w.t_on, 5.0);
        }
        assert_eq!(s.active_at(5.0).len(), 4);
        check_invariants(&s, 10, 4, 2.5);
    }

    #[test]
    fn usage_penalty_spreads_the_work() {
        // With a large beta the rested actuators used least are preferred.
        let sel = Selection {
            beta: 100.0,
            ..paper(true)
        };
        let s = phase2(10, 3, &sel, 30.0, cost).unwrap();
        let mut count = [0; 10];
        for w in &s.windows {
            for &i in &w.set {
                count[i] += 1;
            }
        }
        let (lo, hi) = (count.iter().min().unwrap(), count.iter().max().unwrap());
        assert!(hi - lo <= 1, "{count:?}");
    }

    #[test]
    fn too_long_overlap_is_an_error() {
        let sel = Selection {
            overlap_time: Some(3.0),
            ..paper(true)
        };
        let err = phase2(10, 3, &sel, 30.0, cost).unwrap_err();
        assert!(matches!(err, SelectionError::OverlapTooLong { limit, .. } if limit == 2.5));
    }

    #[test]
    fn too_few_rested_is_an_error() {
        let err = phase2(5, 3, &paper(true), 30.0, cost).unwrap_err();
        assert!(matches!(
            err,
            SelectionError::TooFewRested {
                rested: 2,
                needed: 3,
                ..
            }
        ));
    }

    #[test]
    fn random_timings_keep_the_invariants() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut built = 0;
        for _ in 0..300 {
            let n = rng.random_range(2..14);
            let kstar = rng.random_range(1..=n / 2);
            let active_time = rng.random_range(0.5..10.0);
            let sel = Selection {
                active_time,
                rest_time: rng.random_range(0.0..active_time),
                overlap: rng.random_bool(0.5),
                ..Selection::default()
            };
            match phase2(n, kstar, &sel, 40.0, cost) {
                Ok(s) => {
                    built += 1;
                    check_invariants(&s, n, kstar, sel.rest_time);
                }
                Err(
                    SelectionError::TooFewRested { .. }
                    | SelectionError::NoPeriod(_)
                    | SelectionError::OverlapTooLong { .. },
                ) => {}
                Err(e) => panic!("{e}"),
            }
        }
        assert!(built > 100);
    }
}
