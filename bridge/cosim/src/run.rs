//! One builder for a run, used by every way of running one: the plan and its controller from a
//! scenario ([`plan_run`], by the in-process run and the controller peer), Phase 1 alone
//! ([`phase1`], by `esaa phase1`), and the report of a finished run ([`Report::new`], by the
//! in-process run and the co-simulation master).

use crate::closed_loop::{self, Outcome};
use crate::inproc::{Delayed, InProcess, ModelPlant};
use crate::summary::{self, PlanSummary};
use crate::trace::Metrics;
use crate::Scenario;
use esaa_controller::{plan_within, Budget, Controller, PlanError};
use esaa_model::Lti;
use serde::Serialize;
use std::time::Instant;

/// Everything `metrics.json` holds.
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    pub scenario: String,
    #[serde(flatten)]
    pub metrics: Metrics,
    #[serde(flatten)]
    pub plan: PlanSummary,
    pub saturations: u64,
    pub wall_time_s: f64,
    /// CPU time of this process over the loop, s: above the wall time when threads spin.
    pub cpu_time_s: f64,
    /// Peak resident memory of this process (the master, or plant and controller in process), MiB.
    pub peak_rss_mib: Option<f64>,
    pub error: Option<String>,
}

impl Report {
    /// The report of a run of `s` that ended with `outcome`, planned as `plan` says.
    pub fn new(s: &Scenario, plan: PlanSummary, outcome: &Outcome, saturations: u64) -> Self {
        Self {
            scenario: s.name.clone(),
            metrics: outcome.trace.metrics(),
            plan,
            saturations,
            wall_time_s: outcome.wall_time_s,
            cpu_time_s: outcome.cpu_time_s,
            peak_rss_mib: peak_rss_mib(),
            error: outcome.error.as_ref().map(|e| e.to_string()),
        }
    }
}

/// A number metrics.json holds for every run: the one list that sweep tables, plots and the
/// paper's claims read runs by. [`Metric::of`] ties each to the [`Report`] field it is, and
/// [`Metric::key`] to that field's name in metrics.json (tested against the serialised report).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Metric {
    MseEst,
    MseTrue,
    PeakTemperature,
    MeanTemperature,
    URms,
    UPeak,
    Kstar,
    Saturations,
    WallTime,
}

impl Metric {
    pub const ALL: [Metric; 9] = [
        Metric::MseEst,
        Metric::MseTrue,
        Metric::PeakTemperature,
        Metric::MeanTemperature,
        Metric::URms,
        Metric::UPeak,
        Metric::Kstar,
        Metric::Saturations,
        Metric::WallTime,
    ];

    /// Its name in metrics.json (and the columns of sweep.csv and summary.json).
    pub fn key(self) -> &'static str {
        match self {
            Metric::MseEst => "mse_est_cm2",
            Metric::MseTrue => "mse_true_cm2",
            Metric::PeakTemperature => "peak_temperature",
            Metric::MeanTemperature => "mean_temperature",
            Metric::URms => "u_rms",
            Metric::UPeak => "u_peak",
            Metric::Kstar => "kstar",
            Metric::Saturations => "saturations",
            Metric::WallTime => "wall_time_s",
        }
    }

    /// Its value in `r`.
    pub fn of(self, r: &Report) -> f64 {
        match self {
            Metric::MseEst => r.metrics.mse_est_cm2,
            Metric::MseTrue => r.metrics.mse_true_cm2,
            Metric::PeakTemperature => r.metrics.peak_temperature,
            Metric::MeanTemperature => r.metrics.mean_temperature,
            Metric::URms => r.metrics.u_rms,
            Metric::UPeak => r.metrics.u_peak,
            Metric::Kstar => r.plan.kstar as f64,
            Metric::Saturations => r.saturations as f64,
            Metric::WallTime => r.wall_time_s,
        }
    }
}

/// Peak resident set size of this process so far (VmHWM), MiB; `None` off Linux.
pub fn peak_rss_mib() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / 1024.0)
}

/// Seconds one plan may take, by default: a controller's (`--plan-budget`) and an in-process
/// run's (a master waits 300 s for a plan).
pub const PLAN_BUDGET_S: f64 = 120.0;

/// A planned run: the controller ready for step 0 and what its plan was.
pub struct Planned {
    pub controller: Controller,
    pub summary: PlanSummary,
}

/// Phase 1, Phase 2, every gain and the Kalman gains of a scenario run for `steps` steps.
pub fn plan_run(s: &Scenario, steps: u64) -> Result<Planned, PlanError> {
    plan_run_within(s, steps, Budget::default())
}

/// [`plan_run`] within a time and memory budget (the controller peer's, per run).
pub fn plan_run_within(s: &Scenario, steps: u64, budget: Budget) -> Result<Planned, PlanError> {
    let start = Instant::now();
    let lti = Lti::new(&s.plant);
    let plan = plan_within(
        &lti,
        &s.reference,
        &s.controller,
        &s.selection,
        s.duration,
        budget,
    )?;
    let controller = Controller::new(
        &plan,
        &lti,
        &s.reference,
        &s.controller,
        s.dt,
        steps,
        &s.plant,
    )
    // The gains ran past the plan's deadline: name the budget, as the plan does.
    .map_err(|e| e.naming(&budget, start))?;
    let summary = PlanSummary {
        kstar: plan.kstar,
        kstar_pinned: s.selection.kstar.is_some(),
        phase1: (&plan.phase1).into(),
        sets: summary::windows(&plan, s.duration),
        plan_time_s: start.elapsed().as_secs_f64(),
    };
    Ok(Planned {
        controller,
        summary,
    })
}

/// Phase 1 as a run's plan computes it. The whole plan is made and certified, within the
/// in-process budget ([`PLAN_BUDGET_S`]): a scenario that `esaa phase1` accepts is one that
/// `esaa run` can plan, and one it refuses fails the same way there.
pub fn phase1(s: &Scenario) -> Result<summary::Phase1, PlanError> {
    plan_run_within(s, s.steps(), Budget::ending_in(default_budget())).map(|p| p.summary.phase1)
}

/// What full actuation with the force weights `weights` does in `s`'s run, in expectation
/// (esaa_controller::prediction). `None` for a scenario whose plant is an `[fmu]`: the
/// prediction is of esaa's own plant model.
pub fn predict_full_actuation(
    s: &Scenario,
    weights: &[f64],
) -> Option<
    Result<esaa_controller::prediction::Prediction, esaa_controller::prediction::PredictionError>,
> {
    if !s.fmu.path.is_empty() {
        return None;
    }
    Some(esaa_controller::prediction::full_actuation(
        &Lti::new(&s.plant),
        &s.reference,
        &s.controller,
        &s.plant,
        s.dt,
        s.steps() as usize,
        weights,
    ))
}

/// The in-process planning budget, [`PLAN_BUDGET_S`].
fn default_budget() -> std::time::Duration {
    std::time::Duration::from_secs_f64(PLAN_BUDGET_S)
}

/// Why `s` cannot run in process, if it cannot: an `[fmu]` plant needs the co-simulation (in
/// process the plant is esaa's own model, so its numbers would silently be another plant's),
/// and so does any other `[fmu]` field set (a mapping or preload in process would be ignored).
pub fn in_process_refusal(s: &Scenario) -> Option<String> {
    if !s.fmu.path.is_empty() {
        return Some(format!(
            "fmu.path: {}: an FMU plant runs only as a co-simulation; drop --in-process",
            s.fmu.path
        ));
    }
    let d = crate::scenario::FmuSection::default();
    let f = &s.fmu;
    let set = [
        ("input", f.input != d.input),
        ("output", f.output != d.output),
        ("true_output", f.true_output != d.true_output),
        ("temperature", f.temperature != d.temperature),
        ("parameters", f.parameters != d.parameters),
        ("preload", f.preload != d.preload),
    ];
    set.iter().find(|(_, differs)| *differs).map(|(field, _)| {
        format!(
            "fmu.{field}: set, but in process the plant is esaa's own model, which it would \
             not apply to; drop it or drop --in-process"
        )
    })
}

/// Runs a scenario with plant and controller in this process.
///
/// Planning has the same budget as a controller's by default ([`PLAN_BUDGET_S`]): a scenario
/// too large to plan in it (n = 200 on a small machine) fails `cannot plan` here as it does
/// co-simulated, instead of running for as long as it takes.
pub fn run_in_process(s: &Scenario) -> Result<(Report, Outcome), PlanError> {
    run_in_process_within(s, default_budget(), 0)
}

/// [`run_in_process`] with each command reaching the plant `input_delay` steps late
/// ([`Delayed`]); the trace records the commands as the controller gave them.
pub fn run_in_process_delayed(
    s: &Scenario,
    input_delay: usize,
) -> Result<(Report, Outcome), PlanError> {
    run_in_process_within(s, default_budget(), input_delay)
}

/// [`run_in_process_delayed`] with planning cancelled once `budget` has passed.
pub fn run_in_process_within(
    s: &Scenario,
    budget: std::time::Duration,
    input_delay: usize,
) -> Result<(Report, Outcome), PlanError> {
    let Planned {
        controller,
        summary,
    } = plan_run_within(s, s.steps(), Budget::ending_in(budget))?;
    let plant = esaa_model::Plant::new(s.plant.clone()).expect("scenario validated");
    let mut plant = Delayed::new(ModelPlant(plant), input_delay);
    let mut link = InProcess::new(controller);
    let outcome = closed_loop::run(&mut plant, &mut link, 0.0, s.dt, s.steps(), &s.name);
    let report = Report::new(s, summary, &outcome, plant.plant.0.saturations());
    Ok((report, outcome))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_in_process_plan_past_its_budget_fails_and_one_within_it_runs() {
        let mut s = crate::scenario::paper_case(3);
        s.duration = 0.5;
        let Err(err) = run_in_process_within(&s, std::time::Duration::ZERO, 0) else {
            panic!("planned with no time at all");
        };
        assert!(matches!(err, PlanError::Budget(_)), "{err}");
        let Ok((report, _)) = run_in_process(&s) else {
            panic!("case 4 did not plan within the default budget");
        };
        assert_eq!(report.metrics.steps, 500);
    }

    #[test]
    fn every_metric_is_the_report_field_of_its_name_in_metrics_json() {
        let mut s = crate::scenario::paper_case(3);
        s.duration = 0.2;
        let (report, _) = run_in_process(&s).unwrap();
        let json = serde_json::to_value(&report).unwrap();
        for m in Metric::ALL {
            assert_eq!(json[m.key()].as_f64(), Some(m.of(&report)), "{m:?}");
        }
    }
}
