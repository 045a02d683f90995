//! The thermal mode's tick latency while its re-solves run beside it, against a full-mode tick
//! of the same array: for each `n:period:seconds` given, both controllers are ticked at real
//! time (one tick every h = 1 ms, the paper's sinusoid as measurement) and each tick is timed
//! on its own. Prints one JSON line per mode: the percentiles of the tick's wall time, the
//! re-solves put in, and the longest one (solve and certificate):
//! `cargo run --release -p esaa-controller --example thermal_timing -- 100:0.5:5 200:2.5:10`
use esaa_controller::{plan, Controller, Design, Mode, Reference, Selection};
use esaa_model::{Lti, Params};
use std::time::{Duration, Instant};

const H: f64 = 1e-3;

fn main() {
    for arg in std::env::args().skip(1) {
        let f: Vec<f64> = arg
            .split(':')
            .map(|v| v.parse().expect("n:period:seconds"))
            .collect();
        let [n, period, seconds] = f[..] else {
            panic!("n:period:seconds, got {arg}")
        };
        let params = Params {
            actuators: n as usize,
            ..Params::default()
        };
        let lti = Lti::new(&params);
        let reference = Reference::Sinusoid {
            amplitude: 1.0,
            frequency: 0.2,
        };
        let design = Design::default();
        let steps = (seconds / H).round() as u64;
        for mode in [Mode::Full, Mode::Thermal] {
            let selection = Selection {
                mode,
                reweight_period: period,
                ..Selection::default()
            };
            let p = plan(&lti, &reference, &design, &selection, seconds).expect("plan");
            let mut c = Controller::new(&p, &lti, &reference, &design, H, steps, &params)
                .expect("controller");
            let mut times = Vec::with_capacity(steps as usize);
            let (mut changes, mut weights) = (0, c.thermal().1.to_vec());
            let start = Instant::now();
            for k in 0..steps {
                let due = start + Duration::from_secs_f64(k as f64 * H);
                while Instant::now() < due {
                    std::hint::spin_loop();
                }
                let y = (2.0 * std::f64::consts::PI * 0.2 * k as f64 * H).sin();
                let t = Instant::now();
                if let Err(e) = c.tick(k, y) {
                    println!("{{\"n\": {n}, \"mode\": \"{mode:?}\", \"failed\": \"{e}\"}}");
                    break;
                }
                times.push(t.elapsed().as_secs_f64() * 1e6);
                if c.thermal().1 != &weights[..] {
                    changes += 1;
                    weights = c.thermal().1.to_vec();
                }
            }
            times.sort_by(f64::total_cmp);
            let q = |p: f64| times[((times.len() - 1) as f64 * p).round() as usize];
            println!(
                "{{\"n\": {n}, \"mode\": \"{mode:?}\", \"period_s\": {period}, \"ticks\": {}, \
                 \"p50_us\": {:.1}, \"p99_us\": {:.1}, \"p999_us\": {:.1}, \"max_us\": {:.1}, \
                 \"gains_put_in\": {changes}}}",
                times.len(),
                q(0.5),
                q(0.99),
                q(0.999),
                q(1.0)
            );
        }
    }
}
