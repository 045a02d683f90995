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
        for set in [
            vec![n - 1],
            vec![n - 3, n - 2, n - 1],
            (0..n).collect::<Vec<_>>(),
        ] {
            let t = Instant::now();
            let tr = problem.solve(&set).expect("solve");
            println!(
                "n {n} k {} {:.3} s cost {:.6e}",
                set.len(),
                t.elapsed().as_secs_f64(),
                tr.cost
            );
        }
    }
}
