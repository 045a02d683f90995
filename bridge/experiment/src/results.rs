//! A run's results on disk: trace.csv, metrics.json and the plots.

use crate::plot;
use esaa_cosim::closed_loop::Outcome;
use esaa_cosim::run::Report;
use esaa_cosim::Scenario;
use std::path::Path;

/// Writes trace.csv, metrics.json and (when `plots`) the plots into `dir` (created if needed).
pub fn write_results(
    dir: &Path,
    s: &Scenario,
    report: &Report,
    outcome: &Outcome,
    plots: bool,
) -> Result<(), String> {
    let ctx = |what: &str, e: &dyn std::fmt::Display| format!("{}: {what}: {e}", dir.display());
    std::fs::create_dir_all(dir).map_err(|e| ctx("cannot create", &e))?;
    outcome
        .trace
        .write_csv(&dir.join("trace.csv"))
        .map_err(|e| ctx("trace.csv", &e))?;
    let json = serde_json::to_string_pretty(report).expect("report serialises");
    std::fs::write(dir.join("metrics.json"), json + "\n").map_err(|e| ctx("metrics.json", &e))?;
    if plots {
        plot::all(dir, &s.name, &outcome.trace).map_err(|e| ctx("plots", &e))?;
    }
    Ok(())
}
