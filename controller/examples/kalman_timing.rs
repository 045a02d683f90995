//! Times the Kalman gains of a run (paper case 4's plant and noise on n actuators, h = 1 ms) for
//! each `n:steps` given, and prints one JSON line each: the median, the runs, the gains computed
//! and whether they converged, and a checksum of every gain's bits (equal checksums: the same
//! gains to the bit, for side-by-side runs of two builds):
//! `cargo run --release -p esaa-controller --example kalman_timing -- 50:30000 100:5000`
use esaa_controller::estimator::kalman_gains;
use esaa_controller::Design;
use esaa_model::{discretize, Lti, Params};
use std::time::Instant;

fn main() {
    for arg in std::env::args().skip(1) {
        let (n, steps) = arg.split_once(':').expect("n:steps");
        let (n, steps): (usize, usize) = (n.parse().unwrap(), steps.parse().unwrap());
        let params = Params {
            actuators: n,
            ..Params::default()
        };
        let design = Design::default();
        let lti = Lti::new(&params);
        let disc = discretize(&lti, design.v, 1e-3);
        let output = lti.states() / 2 - 1;
        let mut times = Vec::new();
        let mut gains = None;
        let budget = Instant::now();
        while times.len() < 3 || (budget.elapsed().as_secs_f64() < 20.0 && times.len() < 20) {
            let t = Instant::now();
            gains = Some(kalman_gains(&disc, output, design.w, design.p0, steps, None).unwrap());
            times.push(t.elapsed().as_secs_f64());
        }
        times.sort_by(f64::total_cmp);
        let gains = gains.unwrap();
        // FNV-1a over every gain's bits.
        let mut sum: u64 = 0xcbf29ce484222325;
        for x in gains.gains.iter().flat_map(|g| g.iter()) {
            for b in x.to_bits().to_le_bytes() {
                sum = (sum ^ u64::from(b)).wrapping_mul(0x100000001b3);
            }
        }
        println!(
            "{{\"n\": {n}, \"steps\": {steps}, \"median_s\": {:.4}, \"runs\": {}, \"gains\": {}, \"converged\": {}, \"bits\": \"{sum:016x}\"}}",
            times[times.len() / 2],
            times.len(),
            gains.gains.len(),
            gains.converged
        );
    }
}
