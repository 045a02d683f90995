//! One scenario from file to results: plan, closed loop, trace, metrics, plots.

use crate::closed_loop::{self, Outcome};
use crate::inproc::{InProcess, ModelPlant};
use crate::trace::Metrics;
use crate::{plot, protocol, Scenario};
use esaa_controller::{plan, Controller, Plan, PlanError};
use esaa_model::Lti;
use serde::Serialize;
use std::path::Path;

/// Everything `metrics.json` holds.
#[derive(Serialize)]
pub struct Report {
    pub scenario: String,
    #[serde(flatten)]
    pub metrics: Metrics,
    /// The K* the run used.
    pub kstar: usize,
    pub kstar_pinned: bool,
    pub phase1: protocol::Phase1,
    pub sets: Vec<protocol::Window>,
    pub saturations: u64,
    pub wall_time_s: f64,
    /// Time spent before the first tick (Phase 1, Phase 2, gains, Kalman gains), s.
    pub plan_time_s: f64,
    /// Peak resident memory of this process (the master, or plant and controller in process), MiB.
    pub peak_rss_mib: Option<f64>,
    pub error: Option<String>,
}

/// Peak resident set size of this process so far (VmHWM), MiB; `None` off Linux.
pub fn peak_rss_mib() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / 1024.0)
}

/// Phase 1, Phase 2 and every gain of a scenario.
pub fn plan_scenario(s: &Scenario) -> Result<Plan, PlanError> {
    plan(
        &Lti::new(&s.plant),
        &s.reference,
        &s.controller,
        &s.selection,
        s.duration,
    )
}

/// Runs a scenario with plant and controller in this process.
pub fn run_in_process(s: &Scenario) -> Result<(Report, Outcome), PlanError> {
    let start = std::time::Instant::now();
    let lti = Lti::new(&s.plant);
    let plan = plan_scenario(s)?;
    let controller = Controller::new(
        &plan,
        &lti,
        &s.reference,
        &s.controller,
        s.dt,
        s.steps(),
        s.plant.u_max,
    );
    let plan_time_s = start.elapsed().as_secs_f64();
    let plant = esaa_model::Plant::new(s.plant.clone()).expect("scenario validated");
    let mut plant = ModelPlant(plant);
    let mut link = InProcess(controller);
    let outcome = closed_loop::run(&mut plant, &mut link, 0.0, s.dt, s.steps(), &s.name);
    let report = Report {
        scenario: s.name.clone(),
        metrics: Metrics::of(&outcome.trace),
        kstar: plan.kstar,
        kstar_pinned: s.selection.kstar.is_some(),
        phase1: (&plan.phase1).into(),
        sets: protocol::windows(&plan, s.duration),
        saturations: plant.0.saturations(),
        wall_time_s: outcome.wall_time_s,
        plan_time_s,
        peak_rss_mib: peak_rss_mib(),
        error: outcome.error.as_ref().map(|e| e.to_string()),
    };
    Ok((report, outcome))
}

/// Writes trace.csv, metrics.json and the plots into `dir` (created if needed).
pub fn write_results(
    dir: &Path,
    s: &Scenario,
    report: &Report,
    outcome: &Outcome,
) -> Result<(), String> {
    let ctx = |what: &str, e: &dyn std::fmt::Display| format!("{}: {what}: {e}", dir.display());
    std::fs::create_dir_all(dir).map_err(|e| ctx("cannot create", &e))?;
    outcome
        .trace
        .write_csv(&dir.join("trace.csv"))
        .map_err(|e| ctx("trace.csv", &e))?;
    let json = serde_json::to_string_pretty(report).expect("report serialises");
    std::fs::write(dir.join("metrics.json"), json + "\n").map_err(|e| ctx("metrics.json", &e))?;
    plot::all(dir, &s.name, &outcome.trace).map_err(|e| ctx("plots", &e))?;
    Ok(())
}
