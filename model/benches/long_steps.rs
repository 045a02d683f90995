//! Long communication steps of varying length against a constant one (issue 32): a fresh plant
//! stepped through 30 s of simulated time by
//! - `constant 1 s`: h = 1 s;
//! - `random 0.5-1.5 s`: h drawn uniformly from [0.5, 1.5] s (seeded, the same every run),
//!
//! with the noise on (pieces of the 1 ms noise grid) and off (one piece a step). Each row: the
//! median of 3 runs of the whole 30 s, and its ratio to the constant step at the same n and
//! noise. A run stops after `ESAA_BENCH_CAP_S` seconds (default 60) and says so.
//!
//! `cargo bench -p esaa-model --bench long_steps` (ESAA_BENCH_N=10,50 to choose sizes).
use esaa_model::{Params, Plant};

mod shared;
use rand::{Rng, SeedableRng};
use std::time::{Duration, Instant};

const SIMULATED: f64 = 30.0;

/// Wall time of one run, and whether it reached the end within `cap`.
fn run(n: usize, noise: bool, random: bool, cap: Duration) -> (f64, bool) {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let start = Instant::now();
    let mut plant = Plant::new(Params {
        actuators: n,
        noise,
        ..Params::default()
    })
    .unwrap();
    let u = vec![0.05; n];
    let mut t = 0.0;
    while t < SIMULATED && start.elapsed() < cap {
        let h = if random {
            rng.random_range(0.5..1.5)
        } else {
            1.0
        };
        plant.step(&u, h).unwrap();
        t += h;
    }
    (start.elapsed().as_secs_f64(), t >= SIMULATED)
}

fn main() {
    let sizes = shared::sizes("10,50");
    let cap = shared::cap(60.0);
    println!(
        "{:>4} {:<6} {:<18} {:>10} {:>8}",
        "n", "noise", "steps", "30 s in", "ratio"
    );
    for &n in &sizes {
        for noise in [true, false] {
            let mut constant = f64::NAN;
            for random in [false, true] {
                let mut times: Vec<(f64, bool)> =
                    (0..3).map(|_| run(n, noise, random, cap)).collect();
                times.sort_by(|a, b| a.0.total_cmp(&b.0));
                let (median, ended) = times[1];
                if !random {
                    constant = median;
                }
                let name = if random {
                    "random 0.5-1.5 s"
                } else {
                    "constant 1 s"
                };
                let capped = if ended { "" } else { " (capped)" };
                println!(
                    "{n:>4} {:<6} {name:<18} {:>8.3} s {:>7.2}x{capped}",
                    if noise { "on" } else { "off" },
                    median,
                    median / constant
                );
            }
        }
    }
}
