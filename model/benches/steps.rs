//! What a master's step sequence costs the plant, side by side with a constant step: a fresh
//! plant stepped through 1 s of 1 ms steps (its first discretisation included), as fmpy's
//! `simulate_fmu` and libcosim do, by three sequences:
//! - `constant`: h = 1 ms exactly;
//! - `jittered`: h = t(k+1) - t(k) with t(k) = k * 1e-3 (a dozen values an ulp apart);
//! - `0.7ms`: h = 0.7 ms on the 1 ms noise grid (a new piece length nearly every step).
//!
//! Each row: the median of 3 runs, per step over the first second (setup included) and per
//! step over the next 2 000 steps (warm), each with its ratio to `constant` at the same n. A
//! first second stops after `ESAA_BENCH_CAP_S` seconds (default 120) and reports the steps it
//! made (the code before the action route takes minutes to hours at n = 200).
//!
//! `cargo bench -p esaa-model --bench steps` (ESAA_BENCH_N=10,100,200 to choose sizes).
use esaa_model::{Params, Plant};

mod shared;
use std::time::{Duration, Instant};

/// (name, noise on, h(k)).
type Sequence<'a> = (&'a str, bool, &'a dyn Fn(usize) -> f64);

/// (per step over the first simulated second of a fresh plant, steps made, per step over the
/// next 2 000 steps once warm: `None` when the first second did not end within `cap`).
fn run(
    n: usize,
    noise: bool,
    h: &dyn Fn(usize) -> f64,
    cap: Duration,
) -> (f64, usize, Option<f64>) {
    let start = Instant::now();
    let mut plant = Plant::new(Params {
        actuators: n,
        noise,
        ..Params::default()
    })
    .unwrap();
    let u = vec![0.05; n];
    let mut steps = 0;
    let mut t = 0.0;
    while t < 1.0 - 1e-9 && start.elapsed() < cap {
        let hk = h(steps);
        plant.step(&u, hk).unwrap();
        t += hk;
        steps += 1;
    }
    let first = start.elapsed().as_secs_f64() / steps as f64;
    if t < 1.0 - 1e-9 {
        return (first, steps, None);
    }
    let warm = Instant::now();
    for k in steps..steps + 2000 {
        plant.step(&u, h(k)).unwrap();
    }
    (first, steps, Some(warm.elapsed().as_secs_f64() / 2000.0))
}

fn main() {
    let sizes = shared::sizes("10,100,200");
    let cap = shared::cap(120.0);
    let at = |k: usize| k as f64 * 1e-3;
    let jitter = move |k: usize| at(k + 1) - at(k);
    let sequences: [Sequence; 5] = [
        ("constant, noise off", false, &|_| 1e-3),
        ("jittered, noise off", false, &jitter),
        ("constant, noise on", true, &|_| 1e-3),
        ("jittered, noise on", true, &jitter),
        ("0.7ms, noise on", true, &|_| 7e-4),
    ];
    println!(
        "{:>4} {:<22} {:>14} {:>7} {:>8} {:>12} {:>8}",
        "n", "sequence", "first 1 s", "steps", "ratio", "warm", "ratio"
    );
    for &n in &sizes {
        let mut base = [(f64::NAN, f64::NAN); 2];
        for (name, noise, h) in sequences {
            let mut runs: Vec<(f64, usize, Option<f64>)> =
                (0..3).map(|_| run(n, noise, h, cap)).collect();
            runs.sort_by(|a, b| a.0.total_cmp(&b.0));
            let (per, steps, _) = runs[1];
            let mut warm: Vec<f64> = runs.iter().filter_map(|r| r.2).collect();
            warm.sort_by(f64::total_cmp);
            let warm = warm.get(warm.len() / 2).copied().unwrap_or(f64::NAN);
            let b = &mut base[usize::from(noise)];
            if name.starts_with("constant") {
                *b = (per, warm);
            }
            let shown = if warm.is_nan() {
                "-".to_string()
            } else {
                format!("{:.1} us", warm * 1e6)
            };
            println!(
                "{n:>4} {name:<22} {:>11.1} us {steps:>7} {:>7.2}x {shown:>12} {:>7.2}x",
                per * 1e6,
                per / b.0,
                warm / b.1
            );
        }
    }
}
