//! Times the augmented tracking solve (sinusoid reference, all actuators on) for each n given,
//! and optionally writes the same problem as JSON for other solvers (bench/care_compare.py):
//! `cargo run --release -p esaa-controller --example care_timing -- [--dump DIR] 10 25 50 100`
//! Prints one JSON line per n: {"n", "median_s", "runs", "residual"}. With `--generic`, times
//! the general `solvers::care` on the augmented matrices instead (what `esaa.care` calls).
use esaa_controller::{Design, Reference, TrackingProblem};
use esaa_model::{Lti, Params};
use nalgebra::DMatrix;
use std::time::Instant;

fn rows(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    m.row_iter().map(|r| r.iter().copied().collect()).collect()
}

fn main() {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let dump = args.iter().position(|a| a == "--dump").map(|i| {
        let d = args.remove(i + 1);
        args.remove(i);
        d
    });
    let generic = args.iter().any(|a| a == "--generic");
    args.retain(|a| a != "--generic");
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
        let problem = TrackingProblem::new(&lti, &reference, &design);
        let set: Vec<usize> = (0..n).collect();
        if let Some(dir) = &dump {
            let (a, b, q) = problem.augmented(&set);
            let r = DMatrix::<f64>::identity(n, n) * design.r;
            let json =
                serde_json::json!({"a": rows(&a), "b": rows(&b), "q": rows(&q), "r": rows(&r)});
            std::fs::write(format!("{dir}/care_n{n}.json"), json.to_string()).expect("write");
        }
        let mut times = Vec::new();
        let budget = Instant::now();
        let mut residual = 0.0;
        while times.len() < 5 || (budget.elapsed().as_secs_f64() < 2.0 && times.len() < 200) {
            let t = Instant::now();
            residual = if generic {
                let (a, b, q) = problem.augmented(&set);
                let r = DMatrix::<f64>::identity(n, n) * design.r;
                esaa_controller::solvers::care(&a, &b, &q, &r)
                    .expect("solve")
                    .residual
            } else {
                problem.solve(&set).expect("solve").residual
            };
            times.push(t.elapsed().as_secs_f64());
        }
        times.sort_by(f64::total_cmp);
        println!(
            "{}",
            serde_json::json!({"n": n, "median_s": times[times.len() / 2], "runs": times.len(), "residual": residual})
        );
    }
}
