//! Times one tracker solve per set size at each n given (paper design, sinusoid reference):
//! `cargo run --release -p esaa-controller --example solve_timing -- 100 200`
use esaa_controller::{Design, Reference, TrackingProblem};
use esaa_model::{Lti, Params};
use std::time::Instant;

fn main() {
    for arg in std::env::args().skip(1) {
        let n: usize = arg.parse().expect("n must be a whole number");
        let lti = Lti::new(&Params {
            actuators: n,
            ..Params::default()
        });
        let reference = Reference::Sinusoid {
            amplitude: 1.0,
            frequency: 0.2,
        };
        let problem = TrackingProblem::new(&lti, &reference, &Design::default());
        let mut solved = Vec::new();
        for set in [
            vec![n - 1],
            vec![n - 3, n - 2, n - 1],
            (0..n).collect::<Vec<_>>(),
            (0..n / 2).collect(),
            (0..n / 4).collect(),
            (n / 4..n / 2).collect(),
        ] {
            let t = Instant::now();
            let tr = problem.solve(&set).expect("solve");
            println!(
                "n {n} actuators {}..={} ({}) {:.3} s cost {:.6e}",
                set[0] + 1,
                set[set.len() - 1] + 1,
                set.len(),
                t.elapsed().as_secs_f64(),
                tr.cost
            );
            solved.push(tr);
        }
        let t = Instant::now();
        let floor = problem.floor(&solved[0], &solved[2]);
        println!(
            "n {n} floor {:.3} s ({floor:.6e})",
            t.elapsed().as_secs_f64()
        );
    }
}
