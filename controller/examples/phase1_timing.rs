//! Times the plan's Phase 1 (paper case 4's design, sinusoid reference, beta = 0.004) on every
//! core and on one thread for each n given, and optionally writes the problem as JSON for other
//! solvers (bench/phase1_compare.py):
//! `cargo run --release -p esaa-controller --example phase1_timing -- [--dump DIR [--dump-only]] 10 25 50 100`
//! (`--dump-only`: write the problems, time nothing; `--once`: one run on every core, for large n;
//! `--exhaustive`: with `--once`, also the greedy that costs every candidate, and whether the two
//! agree)
//! Prints one JSON line per n: medians, runs, K*, the steps computed and their sets.
use esaa_controller::{plan_phase1, Design, Reference, Selection, TrackingProblem};
use esaa_model::{Lti, Params};
use nalgebra::DMatrix;
use std::time::Instant;

fn rows(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    m.row_iter().map(|r| r.iter().copied().collect()).collect()
}

/// Median wall time of `f`: at least 3 runs, more within 10 s (at most 50).
fn median(mut f: impl FnMut()) -> (f64, usize) {
    let mut times = Vec::new();
    let budget = Instant::now();
    while times.len() < 3 || (budget.elapsed().as_secs_f64() < 10.0 && times.len() < 50) {
        let t = Instant::now();
        f();
        times.push(t.elapsed().as_secs_f64());
    }
    times.sort_by(f64::total_cmp);
    (times[times.len() / 2], times.len())
}

/// Phase 1 by the greedy that costs every candidate of every step (in parallel), stopped on the
/// same floor as the plan's.
fn costing_every_candidate(
    lti: &Lti,
    reference: &Reference,
    design: &Design,
    beta: f64,
) -> esaa_controller::selection::Phase1 {
    use rayon::prelude::*;
    let problem = TrackingProblem::new(lti, reference, design);
    let n = lti.inputs();
    let full = problem
        .solve(&(0..n).collect::<Vec<_>>())
        .expect("full set");
    esaa_controller::selection::phase1_batched(
        n,
        beta,
        |trials| {
            trials
                .par_iter()
                .map(|t| problem.solve(t).map(|t| t.cost))
                .collect()
        },
        |set, _| {
            problem
                .solve(set)
                .map(|part| Some(problem.floor(&part, &full)))
        },
    )
    .expect("phase 1")
}

/// Removes `name` from `args`; whether it was there.
fn flag(args: &mut Vec<String>, name: &str) -> bool {
    args.iter()
        .position(|a| a == name)
        .map(|i| args.remove(i))
        .is_some()
}

fn main() {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let dump = args.iter().position(|a| a == "--dump").map(|i| {
        let d = args.remove(i + 1);
        args.remove(i);
        d
    });
    let dump_only = flag(&mut args, "--dump-only");
    let once = flag(&mut args, "--once");
    let exhaustive = flag(&mut args, "--exhaustive");
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("a thread");
    for arg in args {
        let n: usize = arg.parse().expect("n must be a whole number");
        let lti = Lti::new(&Params {
            actuators: n,
            ..Params::default()
        });
        let design = Design::default();
        let reference = Reference::Sinusoid {
            amplitude: 1.0,
            frequency: 0.2,
        };
        let selection = Selection {
            beta: 0.004,
            ..Selection::default()
        };
        if let Some(dir) = &dump {
            let problem = TrackingProblem::new(&lti, &reference, &design);
            let (a, b, q) = problem.augmented(&(0..n).collect::<Vec<_>>());
            let json = serde_json::json!({"a": rows(&a), "b": rows(&b), "q": rows(&q),
                "r": design.r, "beta": selection.beta});
            std::fs::write(format!("{dir}/phase1_n{n}.json"), json.to_string()).expect("write");
            if dump_only {
                continue;
            }
        }
        let run = || plan_phase1(&lti, &reference, &design, &selection).expect("phase 1");
        if once {
            let t = Instant::now();
            let result = run();
            let once_s = t.elapsed().as_secs_f64();
            let sets: Vec<&Vec<usize>> = result.steps.iter().map(|s| &s.set).collect();
            let mut line = serde_json::json!({"n": n, "once_s": once_s,
                "kstar": result.kstar, "steps": result.steps.len(), "sets": sets});
            if exhaustive {
                let t = Instant::now();
                let costed = costing_every_candidate(&lti, &reference, &design, selection.beta);
                line["exhaustive_s"] = t.elapsed().as_secs_f64().into();
                line["same"] = (costed == result).into();
            }
            println!("{line}");
            continue;
        }
        let result = run();
        let (all, runs_all) = median(|| {
            run();
        });
        let (single, runs_one) = median(|| {
            one.install(run);
        });
        let sets: Vec<&Vec<usize>> = result.steps.iter().map(|s| &s.set).collect();
        let totals: Vec<f64> = result.steps.iter().map(|s| s.total).collect();
        println!(
            "{}",
            serde_json::json!({"n": n, "all_cores_s": all, "runs_all": runs_all,
                "one_thread_s": single, "runs_one": runs_one, "kstar": result.kstar,
                "steps": result.steps.len(), "floor": result.floor, "sets": sets, "totals": totals})
        );
    }
}
