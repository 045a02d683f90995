//! Everything decided before the first control tick: Phase 1, the Phase 2 schedule, and a
//! solved tracker for every set that is ever active (each overlap union included).

use crate::crew::{with_crew, Crew};
use crate::selection::{kmax, phase1_batched, phase2, Phase1, Schedule, SelectionError};
use crate::solvers::SolveError;
use crate::{Design, InvalidSetting, Mode, Reference, Selection, Tracker, TrackingProblem};
use esaa_model::Lti;
use serde::Serialize;
use std::collections::HashMap;
use std::time::Instant;

#[derive(Clone, Debug, thiserror::Error)]
pub enum PlanError {
    #[error("planning took longer than its budget of {0:.1} s and was cancelled")]
    Budget(f64),
    /// Refused up front: Phase 1 alone would outlast the budget (see [`plan_within`]).
    #[error("Phase 1 needs at least {solves} tracker solves of {each_s:.2} s each on {threads} thread(s), at least {:.0} s, and {left_s:.0} s of the plan's budget are left: refused before it started", each_s * solves.div_ceil(*threads) as f64)]
    Forecast {
        solves: usize,
        each_s: f64,
        threads: usize,
        left_s: f64,
    },
    #[error(transparent)]
    Setting(#[from] InvalidSetting),
    #[error("tracker for actuators {}: {source}", one_based(set))]
    Solve { set: Vec<usize>, source: SolveError },
    #[error(transparent)]
    Selection(SelectionError<Box<PlanError>>),
    /// The gains are designed in continuous time; sampled at `h` they must still make every
    /// loop contract (docs/numerics.md, "The sampled closed loop").
    #[error("the sampled closed loop at dt = {h} s is unstable {what} (spectral radius {radius:.4} >= 1): take a shorter dt")]
    Unstable { what: String, radius: f64, h: f64 },
}

pub(crate) fn one_based(set: &[usize]) -> String {
    let v: Vec<String> = set.iter().map(|i| (i + 1).to_string()).collect();
    format!("[{}]", v.join(", "))
}

/// A span of constant active set, from `t_start` to the next segment.
#[derive(Clone, Debug, Serialize)]
pub struct Segment {
    pub t_start: f64,
    pub set: Vec<usize>,
    /// Index into [`Plan::trackers`].
    pub tracker: usize,
}

#[derive(Clone, Debug)]
pub struct Plan {
    /// Phase 1 as computed (reported even when K* is pinned or the mode is full).
    pub phase1: Phase1,
    /// The K* the schedule uses: the pinned one, else Phase 1's.
    pub kstar: usize,
    pub schedule: Schedule,
    pub segments: Vec<Segment>,
    pub trackers: Vec<Tracker>,
}

/// What one plan may cost: wall time, and the bytes of solved trackers kept for reuse.
#[derive(Clone, Copy, Debug)]
pub struct Budget {
    /// Cancel the plan (between two tracker solves) once this instant has passed.
    pub deadline: Option<Instant>,
    /// Trackers beyond this many bytes are solved again when needed instead of kept: Phase 1
    /// at n = 100 solves thousands of sets of 1.3 MB each; their costs are always kept.
    pub memo_bytes: usize,
}

impl Default for Budget {
    fn default() -> Self {
        Self {
            deadline: None,
            memo_bytes: 256 << 20,
        }
    }
}

impl Budget {
    /// The default budget with a deadline `wall` from now.
    pub fn ending_in(wall: std::time::Duration) -> Self {
        Self {
            deadline: Some(Instant::now() + wall),
            ..Self::default()
        }
    }
}

/// Memo of solved sets: every cost, and the trackers themselves within the budget's bytes.
struct Trackers<'a> {
    problem: &'a TrackingProblem,
    budget: Budget,
    costs: HashMap<Vec<usize>, f64>,
    solved: HashMap<Vec<usize>, Tracker>,
    bytes: usize,
    /// Wall time of one tracker solve, as last measured (the forecast's unit).
    solve_s: Option<f64>,
}

/// One tracker solve, refused once past `deadline`.
fn solve_within(
    problem: &TrackingProblem,
    deadline: Option<Instant>,
    set: &[usize],
) -> Result<Tracker, PlanError> {
    if deadline.is_some_and(|d| Instant::now() > d) {
        return Err(PlanError::Budget(0.0));
    }
    problem.solve(set).map_err(|source| PlanError::Solve {
        set: set.to_vec(),
        source,
    })
}

/// Phase 1 alone (what `esaa phase1` reports), by the same code path as [`plan`].
pub fn plan_phase1(
    lti: &Lti,
    reference: &Reference,
    design: &Design,
    selection: &Selection,
) -> Result<Phase1, PlanError> {
    design.validate()?;
    selection.validate(lti.inputs())?;
    let problem = TrackingProblem::new(lti, reference, design);
    Trackers::new(&problem, Budget::default()).phase1(selection.beta)
}

impl<'a> Trackers<'a> {
    fn new(problem: &'a TrackingProblem, budget: Budget) -> Self {
        Self {
            problem,
            budget,
            costs: HashMap::new(),
            solved: HashMap::new(),
            bytes: 0,
            solve_s: None,
        }
    }

    /// Times one tracker solve (the full set's, which Phase 1 needs anyway and keeps) and
    /// refuses a Phase 1 whose first greedy step alone, one solve per actuator, could not end
    /// by the deadline.
    fn forecast(&mut self) -> Result<(), PlanError> {
        let n = self.problem.actuators();
        let all: Vec<usize> = (0..n).collect();
        let started = Instant::now();
        self.tracker(&all)?;
        self.solve_s = Some(started.elapsed().as_secs_f64());
        self.affordable(n)
    }

    /// Whether `solves` more tracker solves, at the last measured time per solve and one per
    /// thread at a time, can end by the deadline. Every candidate set has the state of the
    /// full one and costs about as much; solves in parallel contend for memory, so the
    /// estimate is a lower bound.
    fn affordable(&self, solves: usize) -> Result<(), PlanError> {
        let (Some(deadline), Some(each_s)) = (self.budget.deadline, self.solve_s) else {
            return Ok(());
        };
        let threads = rayon::current_num_threads().max(1);
        let left_s = deadline
            .saturating_duration_since(Instant::now())
            .as_secs_f64();
        if each_s * solves.div_ceil(threads) as f64 > left_s {
            return Err(PlanError::Forecast {
                solves,
                each_s,
                threads,
                left_s,
            });
        }
        Ok(())
    }

    /// Phase 1, each greedy step's candidates solved in parallel by a [`Crew`] on rayon's pool
    /// (every core), stopped once [`TrackingProblem::floor`] proves no larger k can win. The
    /// floor needs the full set's tracker: it is solved with the first step's candidates (a
    /// free slot when their number is odd, one solve's time otherwise, never worse than alone),
    /// unless [`Self::forecast`] solved it already.
    fn phase1(&mut self, beta: f64) -> Result<Phase1, PlanError> {
        let n = self.problem.actuators();
        let all: Vec<usize> = (0..n).collect();
        let mut alongside = (kmax(n) > 1).then_some(all);
        let (problem, deadline) = (self.problem, self.budget.deadline);
        let solve = |set: Vec<usize>| solve_within(problem, deadline, &set);
        with_crew(&solve, |crew| {
            let memo = std::cell::RefCell::new(self);
            phase1_batched(
                n,
                beta,
                |trials| memo.borrow_mut().costs(crew, trials, alongside.take()),
                |set, needed| memo.borrow_mut().floor(set, needed),
            )
        })
    }

    /// The lower bound on J*(G) for every G ⊇ `set` (see [`TrackingProblem::floor`]), or
    /// `None` when it cannot exceed `needed`: it is at most J*(full), so the eigenvalue work is
    /// skipped whenever J*(full) itself falls short.
    fn floor(&mut self, set: &[usize], needed: f64) -> Result<Option<f64>, PlanError> {
        let all: Vec<usize> = (0..self.problem.actuators()).collect();
        let full = self.tracker(&all)?;
        if full.cost <= needed {
            return Ok(None);
        }
        let part = self.tracker(set)?;
        Ok(Some(self.problem.floor(&part, &full)))
    }

    fn solve(&self, set: &[usize]) -> Result<Tracker, PlanError> {
        solve_within(self.problem, self.budget.deadline, set)
    }

    /// The costs of `sets`, those not solved yet solved by `crew`, with `alongside` (kept,
    /// not costed); the first error in order, `alongside`'s first. `alongside` (the full set)
    /// costs the most and goes first, so that the batch ends on a cheaper solve; the
    /// candidates of one step are all of one size.
    fn costs(
        &mut self,
        crew: &Crew<'_, Vec<usize>, Result<Tracker, PlanError>>,
        sets: &[Vec<usize>],
        alongside: Option<Vec<usize>>,
    ) -> Result<Vec<f64>, PlanError> {
        let missing: Vec<Vec<usize>> = alongside
            .iter()
            .chain(sets)
            .filter(|s| !self.costs.contains_key(s.as_slice()))
            .cloned()
            .collect();
        if missing.is_empty() {
            return Ok(sets.iter().map(|s| self.costs[s.as_slice()]).collect());
        }
        self.affordable(missing.len())?;
        let threads = rayon::current_num_threads().max(1);
        let (started, rounds) = (Instant::now(), missing.len().div_ceil(threads));
        for t in crew.map(missing) {
            self.keep(t?);
        }
        self.solve_s = Some(started.elapsed().as_secs_f64() / rounds as f64);
        Ok(sets.iter().map(|s| self.costs[s.as_slice()]).collect())
    }

    /// J*(G) of a set, solved once.
    fn cost(&mut self, set: &[usize]) -> Result<f64, PlanError> {
        if let Some(&c) = self.costs.get(set) {
            return Ok(c);
        }
        let t = self.solve(set)?;
        let cost = t.cost;
        self.keep(t);
        Ok(cost)
    }

    fn keep(&mut self, t: Tracker) {
        self.costs.insert(t.set.clone(), t.cost);
        let size = 8 * (t.p11.len() + t.p12.len() + t.p22.len() + t.gain.len());
        if self.bytes + size <= self.budget.memo_bytes {
            self.bytes += size;
            self.solved.insert(t.set.clone(), t);
        }
    }

    /// The tracker of a set: kept, or solved (again).
    fn tracker(&mut self, set: &[usize]) -> Result<Tracker, PlanError> {
        if let Some(t) = self.solved.get(set) {
            return Ok(t.clone());
        }
        let t = self.solve(set)?;
        self.keep(t.clone());
        Ok(t)
    }
}

/// Runs Phase 1 and Phase 2 and solves the tracker of every active set over [0, duration).
pub fn plan(
    lti: &Lti,
    reference: &Reference,
    design: &Design,
    selection: &Selection,
    duration: f64,
) -> Result<Plan, PlanError> {
    plan_within(
        lti,
        reference,
        design,
        selection,
        duration,
        Budget::default(),
    )
}

/// [`plan`] within a [`Budget`]: cancelled with [`PlanError::Budget`] once past its deadline,
/// and with a deadline refused as soon as it is foreseen ([`PlanError::Forecast`]): up front when
/// one tracker solve, timed, shows that Phase 1's first step alone would outlast it, and before
/// any later step that would.
pub fn plan_within(
    lti: &Lti,
    reference: &Reference,
    design: &Design,
    selection: &Selection,
    duration: f64,
    budget: Budget,
) -> Result<Plan, PlanError> {
    let started = Instant::now();
    design.validate()?;
    let n = lti.inputs();
    selection.validate(n)?;
    let problem = TrackingProblem::new(lti, reference, design);
    let mut memo = Trackers::new(&problem, budget);
    let result = match budget.deadline {
        Some(_) => memo.forecast(),
        None => Ok(()),
    }
    .and_then(|()| plan_with(&problem, &mut memo, selection, duration));
    // Name the budget that was exceeded.
    result.map_err(|e| match e {
        PlanError::Budget(_) => PlanError::Budget(
            budget
                .deadline
                .map_or(0.0, |d| d.saturating_duration_since(started).as_secs_f64()),
        ),
        other => other,
    })
}

fn plan_with(
    problem: &TrackingProblem,
    memo: &mut Trackers<'_>,
    selection: &Selection,
    duration: f64,
) -> Result<Plan, PlanError> {
    let n = problem.actuators();
    let phase1 = memo.phase1(selection.beta)?;
    let kstar = selection.kstar.unwrap_or(phase1.kstar);
    let schedule = match selection.mode {
        Mode::Full => Schedule::full(n, duration),
        Mode::Switching => phase2(n, kstar, selection, duration, |s| {
            memo.cost(s).map_err(Box::new)
        })
        .map_err(PlanError::from)?,
    };
    let mut segments = Vec::new();
    let mut trackers = Vec::new();
    let mut index: HashMap<Vec<usize>, usize> = HashMap::new();
    for t in schedule.breakpoints() {
        if t >= duration {
            break;
        }
        let set = schedule.active_at(t);
        if segments.last().is_some_and(|s: &Segment| s.set == set) {
            continue;
        }
        let tracker = match index.get(&set) {
            Some(&i) => i,
            None => {
                let tr = if set.is_empty() {
                    None
                } else {
                    Some(memo.tracker(&set)?)
                };
                trackers.push(tr.unwrap_or_else(|| idle(problem)));
                index.insert(set.clone(), trackers.len() - 1);
                trackers.len() - 1
            }
        };
        segments.push(Segment {
            t_start: t,
            set,
            tracker,
        });
    }
    Ok(Plan {
        phase1,
        kstar,
        schedule,
        segments,
        trackers,
    })
}

/// No actuator on (a gap in the schedule): zero gain.
fn idle(problem: &TrackingProblem) -> Tracker {
    let (ns, p) = problem.dims();
    let z = nalgebra::DMatrix::zeros;
    Tracker {
        set: Vec::new(),
        p11: z(ns, ns),
        p12: z(ns, p),
        p22: z(p, p),
        gain: z(problem.actuators(), ns + p),
        cost: f64::NAN,
        residual: 0.0,
    }
}

impl From<SelectionError<Box<PlanError>>> for PlanError {
    fn from(e: SelectionError<Box<PlanError>>) -> Self {
        match e {
            SelectionError::Cost(inner) => *inner,
            other => PlanError::Selection(other),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    fn problem(n: usize) -> TrackingProblem {
        let lti = Lti::new(&esaa_model::Params {
            actuators: n,
            ..Default::default()
        });
        TrackingProblem::new(&lti, &Reference::default(), &Design::default())
    }

    #[test]
    fn solves_that_cannot_end_by_the_deadline_are_refused_with_the_estimate() {
        let problem = problem(2);
        let budget = Budget::ending_in(Duration::from_secs(3600));
        let mut memo = Trackers::new(&problem, budget);
        // Nothing timed yet: nothing to refuse on.
        assert!(memo.affordable(usize::MAX).is_ok());
        memo.solve_s = Some(10.0);
        let threads = rayon::current_num_threads();
        // One round of solves per thread fits in an hour; a thousand rounds do not.
        assert!(memo.affordable(threads).is_ok());
        let Err(e) = memo.affordable(1000 * threads) else {
            panic!("10 000 s of solves fit in an hour");
        };
        assert!(matches!(e, PlanError::Forecast { each_s: 10.0, .. }), "{e}");
        assert!(e.to_string().contains("at least 10000 s"), "{e}");
    }

    #[test]
    fn a_plan_with_a_deadline_is_the_plan_without_one() {
        // The forecast's timing solve is kept: the plan is the same.
        let (lti, reference, design) = (
            Lti::new(&esaa_model::Params::default()),
            Reference::default(),
            Design::default(),
        );
        let selection = Selection::default();
        let free = plan(&lti, &reference, &design, &selection, 30.0).unwrap();
        let budget = Budget::ending_in(Duration::from_secs(3600));
        let timed = plan_within(&lti, &reference, &design, &selection, 30.0, budget).unwrap();
        assert_eq!(free.phase1, timed.phase1);
        assert_eq!(free.kstar, timed.kstar);
        assert_eq!(free.segments.len(), timed.segments.len());
    }
}
