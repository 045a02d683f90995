//! What a plan decided, as a run reports it: the controller sends it in `ready`, metrics.json
//! holds it, and the in-process run builds it from the same plan.

use crate::Scenario;
use serde::{Deserialize, Serialize};

/// A `ready` no honest controller sends for the scenario: what does not fit.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct Implausible(pub String);

/// A window of the switching schedule, 1-based actuators.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Window {
    pub t_on: f64,
    pub t_off: f64,
    pub set: Vec<usize>,
}

/// Phase 1's result: its own K* (which a pinned scenario overrides) and the greedy steps.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Phase1 {
    pub kstar: usize,
    /// k = 1..n/2, or fewer when the search stopped early on `floor`.
    pub steps: Vec<Phase1Step>,
    /// The proven lower bound on J*(G) of every larger greedy set, when the search stopped.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub floor: Option<f64>,
}

/// Phase 1's greedy step k: its set (1-based), performance J*(G) and total J_k = J*(G) + beta k.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Phase1Step {
    pub k: usize,
    pub set: Vec<usize>,
    pub performance: f64,
    /// Read as `jstar` too, the name version 1 peers before this change sent.
    #[serde(alias = "jstar")]
    pub total: f64,
}

/// What a plan decided, as the controller reports it in `ready` and metrics.json holds it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlanSummary {
    /// The K* the run uses.
    pub kstar: usize,
    pub kstar_pinned: bool,
    pub phase1: Phase1,
    pub sets: Vec<Window>,
    /// Time spent before the first tick (Phase 1, Phase 2, gains, Kalman gains), s.
    pub plan_time_s: f64,
}

impl From<&esaa_controller::selection::Phase1> for Phase1 {
    fn from(p: &esaa_controller::selection::Phase1) -> Self {
        Self {
            kstar: p.kstar,
            steps: p
                .steps
                .iter()
                .map(|s| Phase1Step {
                    k: s.k,
                    set: one_based(&s.set),
                    performance: s.performance,
                    total: s.total,
                })
                .collect(),
            floor: p.floor,
        }
    }
}

/// The switching schedule of a plan as the protocol and metrics.json give it: 1-based sets,
/// windows cut at the end of the run.
pub fn windows(plan: &esaa_controller::Plan, duration: f64) -> Vec<Window> {
    plan.schedule
        .windows
        .iter()
        .map(|w| Window {
            t_on: w.t_on,
            t_off: w.t_off.min(duration),
            set: one_based(&w.set),
        })
        .collect()
}

/// 0-based actuator indices as users read them.
pub fn one_based(set: &[usize]) -> Vec<usize> {
    set.iter().map(|i| i + 1).collect()
}

/// A `ready` that could be the plan of `scenario` on `n` actuators: K* and every set within
/// the array, Phase 1 reported for k = 1..m (m = n/2, or less with a finite floor), windows ordered and of the size the mode gives.
pub fn plausible(plan: &PlanSummary, scenario: &Scenario) -> Result<(), Implausible> {
    let n = scenario.plant.actuators;
    let kmax = esaa_controller::selection::kmax(n);
    let in_array = |set: &[usize]| !set.is_empty() && set.iter().all(|&i| (1..=n).contains(&i));
    if !(1..=n).contains(&plan.kstar) {
        return Err(Implausible(format!(
            "K* = {} for {n} actuators",
            plan.kstar
        )));
    }
    if scenario.selection.kstar.is_some_and(|k| k != plan.kstar) {
        return Err(Implausible(format!(
            "K* = {}, the scenario pins {:?}",
            plan.kstar, scenario.selection.kstar
        )));
    }
    let steps = plan.phase1.steps.len();
    let complete = match plan.phase1.floor {
        None => steps == kmax,
        Some(f) => (1..kmax).contains(&steps) && f.is_finite(),
    };
    if !complete
        || plan
            .phase1
            .steps
            .iter()
            .enumerate()
            .any(|(i, st)| st.k != i + 1 || st.set.len() != st.k || !in_array(&st.set))
    {
        return Err(Implausible(
            "Phase 1 is not a greedy pass over k = 1..n/2 (or 1..m with a floor)".into(),
        ));
    }
    let size = match scenario.selection.mode {
        esaa_controller::Mode::Full | esaa_controller::Mode::Thermal => n,
        esaa_controller::Mode::Switching => plan.kstar,
    };
    let ordered = plan.windows_ordered();
    if plan.sets.is_empty()
        || !ordered
        || plan
            .sets
            .iter()
            .any(|w| w.set.len() != size || !in_array(&w.set))
    {
        return Err(Implausible(format!(
            "the switching windows are not sets of {size} in time order"
        )));
    }
    Ok(())
}

impl PlanSummary {
    /// Windows with finite edges, each on before off, in time order.
    pub fn windows_ordered(&self) -> bool {
        self.sets
            .iter()
            .all(|w| w.t_on.is_finite() && w.t_off.is_finite() && w.t_on <= w.t_off)
            && self.sets.windows(2).all(|p| p[0].t_on <= p[1].t_on)
    }
}
