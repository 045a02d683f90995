//! A run's results on disk: trace.csv, metrics.json and the plots.

use crate::{folder, plot};
use esaa_cosim::closed_loop::Outcome;
use esaa_cosim::contract::Failure;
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

/// Why [`run_into`] gave no results, or only a failed run's.
#[derive(thiserror::Error)]
pub enum RunError {
    /// The folder is refused (a file, a FIFO, a link, files of the user's: bad input) or
    /// could not be prepared.
    #[error("{0}")]
    Folder(std::io::Error),
    /// The run did not start or could not be planned.
    #[error("{0}")]
    Run(Failure),
    /// The results could not be written.
    #[error("{0}")]
    Write(String),
    /// The run failed partway (or was stopped); the trace up to the failure is in the folder,
    /// and here.
    #[error("{}: {error} (trace up to the failure in {})", report.scenario, dir.display())]
    Failed {
        report: Box<Report>,
        outcome: Box<Outcome>,
        error: String,
        dir: std::path::PathBuf,
    },
}

/// As its message: a trace is no debugging aid.
impl std::fmt::Debug for RunError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        std::fmt::Display::fmt(self, f)
    }
}

/// Runs `s` with `run` and writes its results folder `dir` (`esaa run`'s): refused before the
/// run if `dir` is not a folder esaa may write, locked meanwhile (two runs into one folder take
/// turns), written into a staging folder beside it and renamed over it once whole, with its
/// done.json; a failed run's trace so far is kept. Returns the report and the outcome.
pub fn run_into(
    dir: &Path,
    s: &Scenario,
    run: impl FnOnce(&Scenario) -> Result<(Report, Outcome), Failure>,
) -> Result<(Report, Outcome), RunError> {
    // Refused before the run, not after it: a folder of the user's, a file, a FIFO or a link
    // is never written into, and two runs into one folder take turns.
    folder::check_results_dir(dir).map_err(RunError::Folder)?;
    let made = std::fs::symlink_metadata(dir).is_err();
    let _lock = folder::Lock::take(dir).map_err(RunError::Folder)?;
    folder::check_results_dir(dir).map_err(RunError::Folder)?;
    let (report, outcome) = match run(s) {
        Ok(r) => r,
        Err(e) => {
            if made {
                // The empty folder the lock made (removed only if still empty).
                let _ = std::fs::remove_dir(dir);
            }
            return Err(RunError::Run(e));
        }
    };
    folder::Staging::beside(dir)
        .map_err(|e| format!("{}: {e}", dir.display()))
        .and_then(|staging| {
            write_results(staging.path(), s, &report, &outcome, true)?;
            let identity =
                folder::Identity::of(s, &mut Default::default()).map_err(|e| e.to_string())?;
            folder::replace(staging, &identity, dir).map_err(|e| e.to_string())
        })
        .map_err(RunError::Write)?;
    if let Some(e) = &outcome.error {
        return Err(RunError::Failed {
            error: e.to_string(),
            report: Box::new(report),
            outcome: Box::new(outcome),
            dir: dir.to_path_buf(),
        });
    }
    Ok((report, outcome))
}
