//! The hostile values both call-sequence fuzz tests draw (the FMI 2.0 one here, the 3.0 one in
//! plant-fmu/fmi3, which includes this file by path), and their size from the environment.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// `name` from the environment as a number, else `default`.
pub fn env(name: &str, default: u64) -> u64 {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// A value a hostile or careless master might pass.
pub fn real(rng: &mut ChaCha8Rng) -> f64 {
    const ODD: [f64; 9] = [
        0.0,
        -0.0,
        f64::NAN,
        f64::INFINITY,
        -f64::INFINITY,
        1e308,
        -1e308,
        5e-324,
        f64::MAX,
    ];
    match rng.random_range(0..4) {
        0 => ODD[rng.random_range(0..ODD.len())],
        1 => rng.random_range(-1e3..1e3),
        _ => rng.random_range(-1.0..1.0),
    }
}

/// A step length: mostly plausible (1 ms, an ulp off, 0.7 ms, 50 ms), sometimes not.
pub fn step(rng: &mut ChaCha8Rng) -> f64 {
    const H: [f64; 10] = [
        1e-3,
        1.0000000000000002e-3,
        9.999999999999998e-4,
        7e-4,
        5e-2,
        0.0,
        -1e-3,
        f64::NAN,
        1e300,
        3.0,
    ];
    H[rng.random_range(0..H.len())]
}
