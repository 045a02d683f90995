//! Everything decided before the first control tick: Phase 1, the Phase 2 schedule, and a
//! solved tracker for every set that is ever active (each overlap union included).

use crate::crew::{with_crew, Crew};
use crate::selection::{
    kmax, lowest, merged, offer, phase1_search, phase2_search, with, Phase1, Price, Schedule,
    SelectionError,
};
use crate::solvers::SolveError;
use crate::{Design, InvalidSetting, Mode, Reference, Selection, Tracker, TrackingProblem};
use esaa_model::Lti;
use serde::Serialize;
use std::collections::HashMap;
use std::sync::Arc;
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
    /// The estimator's gains did not converge within their memory bound.
    #[error("the Kalman gains have not converged after {steps} steps ({mib} MiB, their memory bound): give the estimator measurement noise (controller.V > 0) or the plant damping")]
    Gains { steps: usize, mib: usize },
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

impl PlanError {
    /// The error, a [`PlanError::Budget`] naming the budget exceeded: `budget`'s length from
    /// `started`, when the work began.
    pub fn naming(self, budget: &Budget, started: Instant) -> Self {
        match self {
            Self::Budget(_) => Self::Budget(
                budget
                    .deadline
                    .map_or(0.0, |d| d.saturating_duration_since(started).as_secs_f64()),
            ),
            other => other,
        }
    }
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
    /// The deadline of the budget it was made within, by which [`crate::Controller::new`]
    /// must also have computed its Kalman gains (part of the plan's work).
    pub deadline: Option<Instant>,
    /// The bytes those Kalman gains may take (the budget's).
    pub gain_bytes: usize,
    /// The selection it was made for (the thermal mode's weight law).
    pub selection: Selection,
}

/// What one plan may cost: wall time, and the bytes of solved trackers kept for reuse.
#[derive(Clone, Copy, Debug)]
pub struct Budget {
    /// Cancel the plan (between two tracker solves) once this instant has passed.
    pub deadline: Option<Instant>,
    /// Trackers beyond this many bytes are solved again when needed instead of kept: Phase 1
    /// at n = 100 solves thousands of sets of 1.3 MB each; their costs are always kept.
    pub memo_bytes: usize,
    /// The Kalman gains (one vector a step until they converge) may take this many bytes;
    /// gains that have not converged by then are refused ([`PlanError::Gains`]).
    pub gain_bytes: usize,
}

impl Default for Budget {
    fn default() -> Self {
        Self {
            deadline: None,
            memo_bytes: 256 << 20,
            gain_bytes: 256 << 20,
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
    /// Each union's bound on the costs of its members (as [`Solved::Union`]), by the greedy
    /// set and the union: Phase 2's windows build the same sets again and again, and a union
    /// costs a solve and a floor where its bound is all the search needs.
    bounds: HashMap<(Vec<usize>, Vec<usize>), Option<f64>>,
    bytes: usize,
    /// Sets and unions the crew has solved.
    jobs: usize,
    /// Wall time of one tracker solve, as last measured (the forecast's unit).
    solve_s: Option<f64>,
    /// Greedy steps with at most this many candidates cost them all; larger ones search
    /// unions ([`Trackers::best_addition`]). [`COSTED_ALL`], smaller in tests.
    costed_all: usize,
}

/// Up to this many candidates a greedy step costs every one in parallel batches: at n = 25 a
/// search by unions took as long on two threads (its rounds are pairs of solves, and it
/// bounds each union), and from n = 50 it is twice as fast.
const COSTED_ALL: usize = 32;

/// One set for the crew to solve. A union of candidates is solved for its bounds alone
/// (unrefined), with the floor from the greedy set `below` when there is one
/// ([`TrackingProblem::floor`]).
struct Job {
    set: Vec<usize>,
    union: bool,
    below: Option<Arc<Tracker>>,
}

/// A solved [`Job`].
enum Solved {
    /// The tracker of a set.
    Set(Tracker),
    /// A proven lower bound on J*(set + i) for every member i of a union, or `None` when the
    /// union could not be solved: it is then split, never dropped.
    Union(Option<f64>),
}

/// The sets one round of [`Trackers::best_addition`] solves: the union of `set` with each of
/// `parts`, and `alongside` (kept, not costed) when given.
struct Round<'r> {
    set: &'r [usize],
    /// The tracker of `set`, to bound the unions by.
    below: &'r Option<Arc<Tracker>>,
    parts: Vec<Part>,
    alongside: Option<Vec<usize>>,
    price: Price<'r>,
}

/// Candidates of a greedy step, those of the actuators `lo..hi`.
struct Part {
    lo: usize,
    hi: usize,
    members: Vec<usize>,
}

impl Part {
    /// The members split at the middle of the index range, the range narrowed until both
    /// halves hold some (a part has two members at least). A range splits the same way in every
    /// greedy step, so Phase 2's windows, whose candidates differ only by the actuators still
    /// resting, meet the same unions again, and find their bounds kept.
    fn halves(self) -> [Part; 2] {
        let (mut lo, mut hi) = (self.lo, self.hi);
        loop {
            let mid = lo + (hi - lo) / 2;
            let (left, right): (Vec<usize>, Vec<usize>) =
                self.members.iter().partition(|&&i| i < mid);
            match (left.is_empty(), right.is_empty()) {
                (false, false) => {
                    return [
                        Part {
                            lo,
                            hi: mid,
                            members: left,
                        },
                        Part {
                            lo: mid,
                            hi,
                            members: right,
                        },
                    ]
                }
                (true, _) => lo = mid,
                (_, true) => hi = mid,
            }
        }
    }
}

/// A part whose union with the greedy set is solved: each of its members, added alone, costs
/// at least `bound`.
struct Union {
    part: Part,
    bound: f64,
}

/// The relative margin on the bounds of a union solved unrefined at plant-CARE `residual`: 1e-9
/// (the floor's own, for rounding) or, where the doubling stopped short of that, 1e4 times the
/// residual. The far unions of the first step at n = 200 stop at 1e-11 and exceed the best
/// candidate by 3x; the bounds that decide later steps exceed it by 2e-7 to 1e-4 of J.
fn union_margin(residual: f64) -> f64 {
    (1e4 * residual).max(1e-9)
}

/// The fewest tracker solves a greedy step over `candidates` can take: all of them when they
/// are costed one by one, else one pair of unions per halving down to a single candidate.
fn least_solves(candidates: usize, costed_all: usize) -> usize {
    if candidates <= costed_all {
        candidates
    } else {
        2 * candidates.next_power_of_two().trailing_zeros() as usize
    }
}

/// One tracker solve, refused once past `deadline`; unrefined for a bound only
/// ([`TrackingProblem::solve_unrefined`]).
fn solve_within(
    problem: &TrackingProblem,
    deadline: Option<Instant>,
    set: &[usize],
    refine: bool,
) -> Result<Tracker, PlanError> {
    if deadline.is_some_and(|d| Instant::now() > d) {
        return Err(PlanError::Budget(0.0));
    }
    let solved = if refine {
        problem.solve(set)
    } else {
        problem.solve_unrefined(set)
    };
    solved.map_err(|source| PlanError::Solve {
        set: set.to_vec(),
        source,
    })
}

/// A [`Job`] done on one of the crew's threads: a set's solve, or a union's bound, the larger
/// of its Tr(Q~ P) and the floor from `below`, less [`union_margin`].
fn solve_job(
    problem: &TrackingProblem,
    deadline: Option<Instant>,
    job: Job,
) -> Result<Solved, PlanError> {
    if !job.union {
        return solve_within(problem, deadline, &job.set, true).map(Solved::Set);
    }
    let t = match solve_within(problem, deadline, &job.set, false) {
        Ok(t) => t,
        Err(PlanError::Solve { .. }) => return Ok(Solved::Union(None)),
        Err(e) => return Err(e),
    };
    let floor = job.below.map(|below| problem.floor(&below, &t));
    let cost = floor.map_or(t.tracking, |f| f.max(t.tracking));
    Ok(Solved::Union(Some(
        cost - union_margin(t.residual) * cost.abs(),
    )))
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
    Trackers::new(&problem, Budget::default())
        .crewed(|memo, crew| memo.phase1(crew, selection.beta))
}

/// The crew that solves the sets of a plan's selection.
type SolvingCrew<'c, 'f> = &'c Crew<'f, Job, Result<Solved, PlanError>>;

impl<'a> Trackers<'a> {
    fn new(problem: &'a TrackingProblem, budget: Budget) -> Self {
        Self {
            problem,
            budget,
            costs: HashMap::new(),
            solved: HashMap::new(),
            bounds: HashMap::new(),
            bytes: 0,
            jobs: 0,
            solve_s: None,
            costed_all: COSTED_ALL,
        }
    }

    /// Times one tracker solve (the full set's, which Phase 1 needs anyway and keeps) and
    /// refuses a Phase 1 whose first greedy step alone ([`least_solves`] over every actuator)
    /// could not end by the deadline.
    fn forecast(&mut self) -> Result<(), PlanError> {
        let n = self.problem.actuators();
        let all: Vec<usize> = (0..n).collect();
        let started = Instant::now();
        self.tracker(&all)?;
        self.solve_s = Some(started.elapsed().as_secs_f64());
        self.affordable(least_solves(n, self.costed_all))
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

    /// `f` with a [`Crew`] on rayon's pool (every core) that solves this memo's sets.
    fn crewed<O: Send>(&mut self, f: impl FnOnce(&mut Self, SolvingCrew<'_, '_>) -> O + Send) -> O {
        let (problem, deadline) = (self.problem, self.budget.deadline);
        let work = |job: Job| solve_job(problem, deadline, job);
        with_crew(&work, |crew| f(self, crew))
    }

    /// Phase 1, each greedy step's sets solved in parallel by `crew`, its choice made by
    /// [`Self::best_addition`], stopped once [`TrackingProblem::floor`] proves no larger k can
    /// win. The floor needs the full set's tracker: it is solved with the first step's first
    /// batch (a free slot when its size is odd, one solve's time otherwise, never worse than
    /// alone), unless [`Self::forecast`] solved it already.
    fn phase1(&mut self, crew: SolvingCrew<'_, '_>, beta: f64) -> Result<Phase1, PlanError> {
        let n = self.problem.actuators();
        let all: Vec<usize> = (0..n).collect();
        let mut alongside = (kmax(n) > 1).then_some(all);
        let memo = std::cell::RefCell::new(self);
        phase1_search(
            n,
            beta,
            |set, candidates, price| {
                memo.borrow_mut()
                    .best_addition(crew, set, candidates, price, alongside.take())
            },
            |set, needed| memo.borrow_mut().floor(set, needed),
        )
    }

    /// Phase 1, K* (the pinned one, else Phase 1's) and the schedule (Phase 2's, or all
    /// actuators on), every greedy addition by [`Self::best_addition`].
    fn select(
        &mut self,
        selection: &Selection,
        duration: f64,
    ) -> Result<(Phase1, usize, Schedule), PlanError> {
        let n = self.problem.actuators();
        self.crewed(|memo, crew| {
            let phase1 = memo.phase1(crew, selection.beta)?;
            let kstar = selection.kstar.unwrap_or(phase1.kstar);
            let schedule = match selection.mode {
                Mode::Full | Mode::Thermal => Schedule::full(n, duration),
                Mode::Switching => {
                    let best = |set: &[usize], candidates: &[usize], price: Price<'_>| {
                        memo.best_addition(crew, set, candidates, price, None)
                            .map_err(Box::new)
                    };
                    phase2_search(n, kstar, selection, duration, best).map_err(PlanError::from)?
                }
            };
            Ok((phase1, kstar, schedule))
        })
    }

    /// The candidate whose addition to `set` is priced least (the lowest index on a tie) and
    /// that price, the choice costing every candidate would make ([`BestAddition`]). Up to
    /// [`Self::costed_all`] candidates are costed in one batch. More are searched by unions,
    /// best first: the candidates are halved by index ([`Part::halves`]), and the union of `set`
    /// with each half is solved, or its bound found kept from an earlier step.
    /// Every candidate of a half then costs at least the larger of two bounds, and is priced
    /// at least the least price of a member at that cost. One is the union's
    /// Tr(Q~ P) ([`Tracker::tracking`]). The other is the floor over the sets between `set` and
    /// the union ([`TrackingProblem::floor`]). A half whose bound exceeds the best candidate
    /// costed so far is dropped whole; the others are halved again, down to single
    /// candidates. Each bound carries a margin of 1e-9 of its size, so a dropped candidate's
    /// computed cost exceeds the choice's too. That is why the choice is the exhaustive one.
    fn best_addition(
        &mut self,
        crew: SolvingCrew<'_, '_>,
        set: &[usize],
        candidates: &[usize],
        price: Price<'_>,
        alongside: Option<Vec<usize>>,
    ) -> Result<(usize, f64), PlanError> {
        if candidates.len() <= self.costed_all {
            let trials: Vec<Vec<usize>> = candidates.iter().map(|&i| with(set, i)).collect();
            let js = self.costs(crew, &trials, alongside)?;
            let priced = candidates.iter().zip(js).map(|(&i, j)| (i, price(i, j)));
            return Ok(lowest(priced).expect("a candidate"));
        }
        // The empty set has no tracker (no stabilising input): the first step bounds by
        // Tr(Q~ P) alone.
        let below = match set {
            [] => None,
            _ => Some(Arc::new(self.tracker(set)?)),
        };
        let mut best: Option<(usize, f64)> = None;
        let mut open: Vec<Union> = Vec::new();
        let all = Part {
            lo: 0,
            hi: self.problem.actuators(),
            members: candidates.to_vec(),
        };
        let mut parts = all.halves().into();
        let mut alongside = alongside;
        loop {
            let round = Round {
                set,
                below: &below,
                parts,
                alongside: alongside.take(),
                price,
            };
            self.search_round(crew, round, &mut best, &mut open)?;
            // The union of least bound next: once it exceeds the best cost, so do all others.
            let next = (0..open.len()).min_by(|&a, &b| {
                let key = |u: &Union| (u.bound, u.part.members[0]);
                let ((ba, ia), (bb, ib)) = (key(&open[a]), key(&open[b]));
                ba.total_cmp(&bb).then(ia.cmp(&ib))
            });
            let best_cost = best.map(|(_, cost)| cost);
            match next.map(|at| open.swap_remove(at)) {
                Some(union) if !best_cost.is_some_and(|cost| union.bound > cost) => {
                    parts = union.part.halves().into();
                }
                _ => return Ok(best.expect("a candidate costed")),
            }
        }
    }

    /// Solves one [`Round`] of the search: a part of one candidate is costed and offered as
    /// the `best`, a larger one joins `open` with its bound.
    fn search_round(
        &mut self,
        crew: SolvingCrew<'_, '_>,
        round: Round<'_>,
        best: &mut Option<(usize, f64)>,
        open: &mut Vec<Union>,
    ) -> Result<(), PlanError> {
        // What each job is: `None` for the full set (kept for the floor), else its part.
        let mut parts: Vec<Option<Part>> = Vec::new();
        let mut jobs = Vec::new();
        if let Some(all) = round.alongside.filter(|all| !self.costs.contains_key(all)) {
            parts.push(None);
            jobs.push(Job {
                set: all,
                union: false,
                below: None,
            });
        }
        let bounded = |part: Part, cost: Option<f64>| {
            let bound = cost.map_or(f64::NEG_INFINITY, |cost| {
                part.members
                    .iter()
                    .map(|&i| (round.price)(i, cost))
                    .fold(f64::INFINITY, f64::min)
            });
            Union { part, bound }
        };
        for mut part in round.parts {
            // Members costed already with this set (in an earlier window) are offered at their
            // cost; only the others need a bound.
            part.members
                .retain(|&i| match self.costs.get(&with(round.set, i)) {
                    Some(&cost) => {
                        offer(best, i, (round.price)(i, cost));
                        false
                    }
                    None => true,
                });
            if part.members.is_empty() {
                continue;
            }
            let union = merged(round.set, &part.members);
            let is_union = part.members.len() > 1;
            let key = (round.set.to_vec(), union);
            if let Some(&cost) = is_union.then(|| self.bounds.get(&key)).flatten() {
                open.push(bounded(part, cost));
                continue;
            }
            let below = is_union.then(|| round.below.clone()).flatten();
            jobs.push(Job {
                set: key.1,
                union: is_union,
                below,
            });
            parts.push(Some(part));
        }
        for (part, solved) in parts.into_iter().zip(self.solve_all(crew, jobs)?) {
            match (part, solved) {
                (part, Solved::Set(t)) => {
                    if let Some(&[i]) = part.as_ref().map(|p| p.members.as_slice()) {
                        offer(best, i, (round.price)(i, t.cost));
                    }
                    self.keep(t);
                }
                (Some(part), Solved::Union(cost)) => {
                    let union = merged(round.set, &part.members);
                    self.keep_bound(round.set, union, cost);
                    open.push(bounded(part, cost));
                }
                // The full set is solved as a set, never as a union.
                (None, Solved::Union(_)) => {}
            }
        }
        Ok(())
    }

    /// `jobs` solved by `crew`, in order (the first error in order), within the budget.
    fn solve_all(
        &mut self,
        crew: SolvingCrew<'_, '_>,
        jobs: Vec<Job>,
    ) -> Result<Vec<Solved>, PlanError> {
        if jobs.is_empty() {
            return Ok(Vec::new());
        }
        self.affordable(jobs.len())?;
        self.jobs += jobs.len();
        let threads = rayon::current_num_threads().max(1);
        let (started, rounds) = (Instant::now(), jobs.len().div_ceil(threads));
        let solved = crew.map(jobs).into_iter().collect::<Result<Vec<_>, _>>()?;
        self.solve_s = Some(started.elapsed().as_secs_f64() / rounds as f64);
        Ok(solved)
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
        solve_within(self.problem, self.budget.deadline, set, true)
    }

    /// The costs of `sets`, those not solved yet solved by `crew`, with `alongside` (kept,
    /// not costed); the first error in order, `alongside`'s first. `alongside` (the full set)
    /// costs the most and goes first, so that the batch ends on a cheaper solve; the
    /// candidates of one step are all of one size.
    fn costs(
        &mut self,
        crew: SolvingCrew<'_, '_>,
        sets: &[Vec<usize>],
        alongside: Option<Vec<usize>>,
    ) -> Result<Vec<f64>, PlanError> {
        let missing: Vec<Job> = alongside
            .iter()
            .chain(sets)
            .filter(|s| !self.costs.contains_key(s.as_slice()))
            .map(|s| Job {
                set: s.clone(),
                union: false,
                below: None,
            })
            .collect();
        for s in self.solve_all(crew, missing)? {
            if let Solved::Set(t) = s {
                self.keep(t);
            }
        }
        Ok(sets.iter().map(|s| self.costs[s.as_slice()]).collect())
    }

    fn keep(&mut self, t: Tracker) {
        self.costs.insert(t.set.clone(), t.cost);
        let size = 8 * (t.p11.len() + t.p12.len() + t.p22.len() + t.gain.len());
        if self.bytes + size <= self.budget.memo_bytes {
            self.bytes += size;
            self.solved.insert(t.set.clone(), t);
        }
    }

    /// Keeps a union's bound within the memo's bytes, as [`Self::keep`] keeps trackers: its two
    /// sets' entries and about 64 bytes of entry (two vector headers and the bound).
    fn keep_bound(&mut self, set: &[usize], union: Vec<usize>, cost: Option<f64>) {
        let size = 8 * (set.len() + union.len() + 8);
        if self.bytes + size <= self.budget.memo_bytes {
            self.bytes += size;
            self.bounds.insert((set.to_vec(), union), cost);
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
    result.map_err(|e| e.naming(&budget, started))
}

fn plan_with(
    problem: &TrackingProblem,
    memo: &mut Trackers<'_>,
    selection: &Selection,
    duration: f64,
) -> Result<Plan, PlanError> {
    let (phase1, kstar, schedule) = memo.select(selection, duration)?;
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
        deadline: memo.budget.deadline,
        gain_bytes: memo.budget.gain_bytes,
        selection: selection.clone(),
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
        tracking: f64::NAN,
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

    /// Phase 1 by the plan's search with every step of more than `costed_all` candidates
    /// searched by unions, against the greedy that costs every candidate; returns how many sets
    /// the search solved.
    fn searched_as_costed(lti: &Lti, reference: &Reference, beta: f64, costed_all: usize) -> usize {
        let problem = TrackingProblem::new(lti, reference, &Design::default());
        let mut memo = Trackers::new(&problem, Budget::default());
        memo.costed_all = costed_all;
        let searched = memo.crewed(|m, crew| m.phase1(crew, beta)).unwrap();
        let n = lti.inputs();
        let costed =
            crate::selection::phase1(n, beta, |s| problem.solve(s).map(|t| t.cost)).unwrap();
        // The same sets, and the same costs to the bit: the choice's cost is its own solve.
        assert_eq!(searched.kstar, costed.kstar);
        assert_eq!(searched.steps[..], costed.steps[..searched.steps.len()]);
        memo.costs.len()
    }

    #[test]
    fn the_search_by_unions_chooses_what_costing_every_candidate_chooses() {
        use rand::{Rng, SeedableRng};
        let sinusoid = Reference::Sinusoid {
            amplitude: 1.0,
            frequency: 0.2,
        };
        let paper = |n| {
            Lti::new(&esaa_model::Params {
                actuators: n,
                ..Default::default()
            })
        };
        // Every step searched, from two candidates up.
        searched_as_costed(&paper(10), &sinusoid, 0.004, 1);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(17);
        for (n, reference, beta) in [
            (9, Reference::Step { amplitude: 1.0 }, 0.015),
            (12, sinusoid.clone(), 0.01),
            (7, sinusoid.clone(), 0.0),
        ] {
            let lti = Lti::new(&esaa_model::Params {
                actuators: n,
                k1: rng.random_range(1.0..8.0),
                k2: rng.random_range(0.1..1.0),
                c1: rng.random_range(0.1..0.5),
                c2: rng.random_range(0.01..0.1),
                m: rng.random_range(1e-3..5e-3),
                ..Default::default()
            });
            searched_as_costed(&lti, &reference, beta, 1);
        }
        // At n = 40 the search solves far fewer sets than the 40 + 39 + ... + 36 candidates.
        let solved = searched_as_costed(&paper(40), &sinusoid, 0.004, COSTED_ALL);
        assert!(solved < 100, "{solved} sets solved");
    }

    #[test]
    fn a_part_splits_at_the_middle_of_its_range_narrowed_until_both_halves_hold_some() {
        let halves = |lo, hi, members: &[usize]| {
            let [a, b] = Part {
                lo,
                hi,
                members: members.to_vec(),
            }
            .halves();
            ((a.lo, a.hi, a.members), (b.lo, b.hi, b.members))
        };
        assert_eq!(
            halves(0, 10, &[0, 1, 2, 5, 9]),
            ((0, 5, vec![0, 1, 2]), (5, 10, vec![5, 9]))
        );
        // Both members high: [5, 10) then [7, 10) hold both, [7, 8) and [8, 10) split them.
        assert_eq!(halves(0, 10, &[7, 9]), ((7, 8, vec![7]), (8, 10, vec![9])));
        // The split of a range does not follow its members: one member less, the same ranges.
        assert_eq!(
            halves(0, 10, &[0, 2, 5, 9]),
            ((0, 5, vec![0, 2]), (5, 10, vec![5, 9]))
        );
    }

    #[test]
    fn a_greedy_step_met_again_at_other_prices_solves_nothing_new() {
        // Phase 2 meets a greedy step's set and candidates again in a later window, with the
        // prices of more past use: the unions' bounds and the costs are kept, not solved again.
        let problem = problem(12);
        let mut memo = Trackers::new(&problem, Budget::default());
        memo.costed_all = 1;
        let candidates: Vec<usize> = (0..12).filter(|&i| i != 4 && i != 7).collect();
        let once = |i: usize, j: f64| j + 0.004 * (i % 3) as f64;
        let twice = |i: usize, j: f64| j + 0.004 * (i % 5) as f64;
        let first = memo
            .crewed(|m, crew| m.best_addition(crew, &[], &candidates, &once, None))
            .unwrap();
        assert!(!memo.bounds.is_empty(), "the step searched by unions");
        let solved = memo.jobs;
        let again = memo
            .crewed(|m, crew| m.best_addition(crew, &[], &candidates, &once, None))
            .unwrap();
        assert_eq!((again, memo.jobs), (first, solved));
        // Other prices may open other unions, once.
        memo.crewed(|m, crew| m.best_addition(crew, &[], &candidates, &twice, None))
            .unwrap();
        let solved = memo.jobs;
        memo.crewed(|m, crew| m.best_addition(crew, &[], &candidates, &twice, None))
            .unwrap();
        assert_eq!(memo.jobs, solved);
        // Every candidate costed (as a window that met them all): new prices solve nothing.
        let trials: Vec<Vec<usize>> = candidates.iter().map(|&i| vec![i]).collect();
        memo.crewed(|m, crew| m.costs(crew, &trials, None)).unwrap();
        let solved = memo.jobs;
        let thrice = |i: usize, j: f64| j + 0.004 * (i % 7) as f64;
        let choice = memo
            .crewed(|m, crew| m.best_addition(crew, &[], &candidates, &thrice, None))
            .unwrap();
        assert_eq!(memo.jobs, solved);
        let costed = candidates
            .iter()
            .map(|&i| (i, thrice(i, memo.costs[&vec![i]])));
        assert_eq!(Some(choice), lowest(costed));
    }

    #[test]
    fn phase2_by_the_search_is_phase2_costing_every_candidate() {
        // Case 4's switching over 30 s: windows whose candidates carry different prices of
        // past use, every addition searched by unions.
        let lti = Lti::new(&esaa_model::Params {
            actuators: 12,
            ..Default::default()
        });
        let reference = Reference::Sinusoid {
            amplitude: 1.0,
            frequency: 0.2,
        };
        let problem = TrackingProblem::new(&lti, &reference, &Design::default());
        let selection = Selection {
            beta: 0.004,
            ..Selection::default()
        };
        let mut memo = Trackers::new(&problem, Budget::default());
        memo.costed_all = 1;
        let (_, kstar, searched) = memo.select(&selection, 30.0).unwrap();
        let costed = crate::selection::phase2(12, kstar, &selection, 30.0, |s| {
            problem.solve(s).map(|t| t.cost)
        })
        .unwrap();
        assert!(searched.windows.len() > 3);
        assert_eq!(searched, costed);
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
