//! What the plant's bench binaries read from the environment.
use std::time::Duration;

/// The array sizes of `ESAA_BENCH_N` (comma-separated), else `default`.
pub fn sizes(default: &str) -> Vec<usize> {
    std::env::var("ESAA_BENCH_N")
        .unwrap_or_else(|_| default.into())
        .split(',')
        .filter_map(|s| s.trim().parse().ok())
        .collect()
}

/// The longest one measured run may take: `ESAA_BENCH_CAP_S` seconds, else `default_s`.
pub fn cap(default_s: f64) -> Duration {
    Duration::from_secs_f64(
        std::env::var("ESAA_BENCH_CAP_S")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(default_s),
    )
}
