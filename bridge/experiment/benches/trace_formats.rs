//! trace.csv against trace.parquet for one run's trace: bytes and write time, side by side in
//! one run (medians of 9, alternating). `cargo bench -p esaa-experiment --bench trace_formats
//! [-- CASE ACTUATORS]` (default paper-case4 at its n = 10, 30 s = 30 000 rows).

use esaa_cosim::scenario::paper_case;
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| a != "--bench")
        .collect();
    let mut s = paper_case(3);
    if let Some(n) = args.first().and_then(|a| a.parse().ok()) {
        s.plant.actuators = n;
        s.duration = 5.0;
    }
    let (_, outcome) = esaa_cosim::run::run_in_process(&s).expect("the case plans");
    let dir = tempfile::tempdir().expect("a temporary folder");
    let (csv, parquet) = (
        dir.path().join("trace.csv"),
        dir.path().join("trace.parquet"),
    );
    let (mut t_csv, mut t_parquet) = (Vec::new(), Vec::new());
    for _ in 0..9 {
        let t = Instant::now();
        outcome.trace.write_csv(&csv).expect("csv");
        t_csv.push(t.elapsed().as_secs_f64());
        let t = Instant::now();
        esaa_experiment::columnar::write(&outcome.trace, &parquet).expect("parquet");
        t_parquet.push(t.elapsed().as_secs_f64());
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let (m_csv, m_parquet) = (median(&mut t_csv), median(&mut t_parquet));
    let size = |p: &std::path::Path| std::fs::metadata(p).expect("written").len();
    let (b_csv, b_parquet) = (size(&csv), size(&parquet));
    println!(
        "n = {}, {} rows: trace.csv {:.2} MB in {:.1} ms; trace.parquet {:.2} MB in {:.1} ms; \
         size {:.2}x smaller, write {:.2}x faster",
        s.plant.actuators,
        outcome.trace.steps(),
        b_csv as f64 / 1e6,
        m_csv * 1e3,
        b_parquet as f64 / 1e6,
        m_parquet * 1e3,
        b_csv as f64 / b_parquet as f64,
        m_csv / m_parquet
    );
}
