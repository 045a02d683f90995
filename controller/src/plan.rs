//! Everything decided before the first control tick: Phase 1, the Phase 2 schedule, and a
//! solved tracker for every set that is ever active (each overlap union included).

use crate::selection::{phase1, phase2, Phase1, Schedule, SelectionError};
use crate::solvers::SolveError;
use crate::{Design, InvalidSetting, Mode, Reference, Selection, Tracker, TrackingProblem};
use esaa_model::Lti;
use serde::Serialize;
use std::collections::HashMap;

#[derive(Clone, Debug, thiserror::Error)]
pub enum PlanError {
    #[error(transparent)]
    Setting(#[from] InvalidSetting),
    #[error("tracker for actuators {}: {source}", one_based(set))]
    Solve { set: Vec<usize>, source: SolveError },
    #[error(transparent)]
    Selection(SelectionError<Box<PlanError>>),
}

fn one_based(set: &[usize]) -> String {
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

/// Memo of solved trackers by actuator set.
struct Trackers<'a> {
    problem: &'a TrackingProblem,
    solved: HashMap<Vec<usize>, Tracker>,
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
    Trackers {
        problem: &problem,
        solved: HashMap::new(),
    }
    .phase1(selection.beta)
}

impl Trackers<'_> {
    fn phase1(&mut self, beta: f64) -> Result<Phase1, PlanError> {
        let n = self.problem.actuators();
        phase1(n, beta, |s| self.get(s).map(|t| t.cost))
    }

    fn get(&mut self, set: &[usize]) -> Result<&Tracker, PlanError> {
        if !self.solved.contains_key(set) {
            let t = self.problem.solve(set).map_err(|source| PlanError::Solve {
                set: set.to_vec(),
                source,
            })?;
            self.solved.insert(set.to_vec(), t);
        }
        Ok(&self.solved[set])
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
    design.validate()?;
    let n = lti.inputs();
    selection.validate(n)?;
    let problem = TrackingProblem::new(lti, reference, design);
    let mut memo = Trackers {
        problem: &problem,
        solved: HashMap::new(),
    };
    let phase1 = memo.phase1(selection.beta)?;
    let kstar = selection.kstar.unwrap_or(phase1.kstar);
    let schedule = match selection.mode {
        Mode::Full => Schedule::full(n, duration),
        Mode::Switching => phase2(n, kstar, selection, duration, |s| {
            memo.get(s).map(|t| t.cost).map_err(Box::new)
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
                    Some(memo.get(&set)?.clone())
                };
                trackers.push(tr.unwrap_or_else(|| idle(&problem)));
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
