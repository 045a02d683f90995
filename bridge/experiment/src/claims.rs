//! The paper's claims over seeds (`esaa paper --seeds N`): each case's metrics as mean ± 95% CI,
//! and each claim as the count of seeds where it holds and a paired one-sided t-test.

use crate::stats::{paired_greater, Paired, Stats};
use crate::sweep::{Metrics, Sweep};
use esaa_cosim::run::Metric;
use serde::Serialize;
use std::path::Path;

/// (claim, case a, metric, case b): the claim is "metric of a > metric of b", seed by seed.
const CLAIMS: [(&str, &str, Metric, &str); 4] = [
    (
        "overlap lowers MSE (step: non-overlapping case 1 > overlapping case 2)",
        "paper-case1",
        Metric::MseTrue,
        "paper-case2",
    ),
    (
        "switching runs hotter than full actuation (peak T: case 4 > case 3)",
        "paper-case4",
        Metric::PeakTemperature,
        "paper-case3",
    ),
    (
        "a larger R runs cooler (peak T: case 4, R = 0.01 > case 5, R = 1)",
        "paper-case4",
        Metric::PeakTemperature,
        "paper-case5",
    ),
    (
        "a larger R tracks worse (MSE: case 5, R = 1 > case 4, R = 0.01)",
        "paper-case5",
        Metric::MseTrue,
        "paper-case4",
    ),
];

#[derive(Serialize)]
struct Claim {
    claim: &'static str,
    #[serde(flatten)]
    test: Paired,
}

/// The metric of `case` for every seed, in seed order (NaN for a run not finished), from the
/// runs' metrics in job order.
fn series(plan: &Sweep, runs: &[Option<Metrics>], case: &str, metric: Metric) -> Vec<f64> {
    plan.jobs
        .iter()
        .zip(runs)
        .filter(|(j, _)| j.point[0].1.as_str() == Some(case))
        .map(|(_, m)| m.as_ref().map_or(f64::NAN, |m| m[metric.key()]))
        .collect()
}

/// The per-case table and the claims as text (for the caller to show), and the writing of
/// claims.json into `out`, from the runs' metrics as [`crate::sweep::report`] read them. The
/// write's Err names the file: the claims are the command's result.
pub fn report(plan: &Sweep, out: &Path, runs: &[Option<Metrics>]) -> (String, std::io::Result<()>) {
    use std::fmt::Write;
    let cases: Vec<&str> = esaa_cosim::scenario::PAPER_CASES
        .iter()
        .map(|c| c.0)
        .collect();
    let seeds = plan.jobs.len() / cases.len();
    let mut shown = String::new();
    let _ = writeln!(
        shown,
        "{seeds} seeds per case; mean ± 95% confidence half-width"
    );
    let _ = writeln!(
        shown,
        "{:<12} {:>22} {:>22} {:>18} {:>18}",
        "case", "MSE est cm2", "MSE true cm2", "peak T", "u rms"
    );
    for case in &cases {
        let show = |m: Metric, d: usize| Stats::of(&series(plan, runs, case, m)).show(d);
        let _ = writeln!(
            shown,
            "{:<12} {:>22} {:>22} {:>18} {:>18}",
            case,
            show(Metric::MseEst, 6),
            show(Metric::MseTrue, 6),
            show(Metric::PeakTemperature, 4),
            show(Metric::URms, 4)
        );
    }
    let _ = writeln!(shown);
    let _ = writeln!(
        shown,
        "{:<72} {:>9} {:>11}",
        "claim", "holds in", "p (paired)"
    );
    let mut claims = Vec::new();
    for (claim, a, metric, b) in CLAIMS {
        let test = paired_greater(
            &series(plan, runs, a, metric),
            &series(plan, runs, b, metric),
        );
        let p = test.p_value.map_or("n/a".into(), |p| format!("{p:.2e}"));
        let _ = writeln!(
            shown,
            "{:<72} {:>5}/{:<3} {:>11}",
            claim, test.holds, test.pairs, p
        );
        claims.push(Claim { claim, test });
    }
    let text = serde_json::to_string_pretty(&claims).expect("json") + "\n";
    let written = crate::folder::write_atomic(&out.join("claims.json"), text.as_bytes());
    (shown, written)
}
