//! The paper's qualitative claims, over several noise seeds, on the in-process closed loop.

use esaa_controller::{plan, Plan, PlanError};
use esaa_cosim::run::{run_in_process, Report};
use esaa_cosim::scenario::paper_case;
use esaa_cosim::Scenario;

/// The whole plan of a scenario, schedule and gains included.
fn plan_scenario(s: &Scenario) -> Result<Plan, PlanError> {
    let lti = esaa_model::Lti::new(&s.plant);
    plan(&lti, &s.reference, &s.controller, &s.selection, s.duration)
}

fn run(mut s: Scenario, seed: u64) -> Report {
    s.plant.seed = seed;
    let (report, outcome) = run_in_process(&s).unwrap();
    assert!(outcome.error.is_none(), "{:?}", outcome.error);
    assert_eq!(outcome.trace.len(), 30_000);
    report
}

const SEEDS: [u64; 3] = [1, 2, 3];

#[test]
fn phase1_reproduces_the_papers_kstar() {
    assert_eq!(plan_scenario(&paper_case(0)).unwrap().kstar, 3); // step, beta = 0.015
    let case4 = plan_scenario(&paper_case(3)).unwrap();
    assert_eq!(case4.kstar, 4); // sinusoid, beta = 0.004
                                // Case 5 pins case 4's K*; Phase 1 at R = 1 alone would choose another one.
    let case5 = paper_case(4);
    assert_eq!(case5.selection.kstar, Some(case4.kstar));
    let p5 = plan_scenario(&case5).unwrap();
    assert_ne!(p5.phase1.kstar, case4.kstar);
    assert_eq!(p5.kstar, case4.kstar);
}

#[test]
fn overlapping_switching_tracks_better_than_hard_switching() {
    for seed in SEEDS {
        let (c1, c2) = (run(paper_case(0), seed), run(paper_case(1), seed));
        assert!(
            c2.metrics.mse_est_cm2 < c1.metrics.mse_est_cm2,
            "seed {seed}: case 2 {} vs case 1 {}",
            c2.metrics.mse_est_cm2,
            c1.metrics.mse_est_cm2
        );
        assert!(c2.metrics.mse_true_cm2 < c1.metrics.mse_true_cm2);
    }
}

/// Peak temperature of actuator `i` (0-based) over the run.
fn peak_of(trace: &esaa_cosim::trace::Trace, i: usize) -> f64 {
    (0..trace.len())
        .map(|k| trace.temps[k * trace.n + i])
        .fold(0.0, f64::max)
}

#[test]
fn switching_runs_hotter_and_a_larger_r_cools_but_tracks_worse() {
    // The paper's figure 11 compares actuator 1 under switching and full actuation; the mean
    // temperature says the same for the whole array.
    for seed in SEEDS {
        let mut runs = [2, 3, 4].map(|c| {
            let mut s = paper_case(c);
            s.plant.seed = seed;
            run_in_process(&s).unwrap()
        });
        let [(c3, t3), (c4, t4), (c5, _)] = &mut runs;
        assert!(outcome_ok(t3) && outcome_ok(t4));
        assert!(
            peak_of(&t4.trace, 0) > 2.0 * peak_of(&t3.trace, 0),
            "seed {seed}"
        );
        assert!(
            c4.metrics.mean_temperature > c3.metrics.mean_temperature,
            "seed {seed}"
        );
        let m = |r: &Report| (r.metrics.peak_temperature, r.metrics.mse_true_cm2);
        assert!(
            m(c5).0 < m(c4).0,
            "seed {seed}: peak T case 5 {:?} vs case 4 {:?}",
            m(c5),
            m(c4)
        );
        assert!(
            m(c5).1 > m(c4).1,
            "seed {seed}: MSE case 5 {:?} vs case 4 {:?}",
            m(c5),
            m(c4)
        );
        assert!(c5.metrics.mse_est_cm2 > c4.metrics.mse_est_cm2);
    }
}

#[test]
fn switching_peaks_hotter_than_full_actuation_without_noise() {
    // With noise on, the array-wide peak is set by actuator 10 fighting process noise, which it
    // does in both cases during the first set, so the two peaks can tie (seed 2: 0.33397 vs
    // 0.33396). The deterministic run isolates the effect the paper describes.
    let quiet = |c: usize| {
        let mut s = paper_case(c);
        s.plant.noise = false;
        run_in_process(&s).unwrap().0.metrics.peak_temperature
    };
    let (p3, p4) = (quiet(2), quiet(3));
    assert!(p4 > 5.0 * p3, "peak T case 4 {p4} vs case 3 {p3}");
}

fn outcome_ok(o: &esaa_cosim::closed_loop::Outcome) -> bool {
    o.error.is_none() && o.trace.len() == 30_000
}

#[test]
fn noise_off_is_deterministic_and_seeds_reproduce() {
    let mut quiet = paper_case(3);
    quiet.plant.noise = false;
    quiet.duration = 5.0;
    let a = run_in_process(&quiet).unwrap().1.trace;
    let b = run_in_process(&quiet).unwrap().1.trace;
    assert_eq!(a.y, b.y);
    assert_eq!(a.y, a.y_true, "no measurement noise");
    let mut noisy = paper_case(3);
    noisy.duration = 5.0;
    let c = run_in_process(&noisy).unwrap().1.trace;
    let d = run_in_process(&noisy).unwrap().1.trace;
    assert_eq!(c.y, d.y);
    assert_eq!(c.u, d.u);
    noisy.plant.seed = 9;
    assert_ne!(run_in_process(&noisy).unwrap().1.trace.y, c.y);
}

#[test]
fn schedule_respects_rest_times_and_kstar() {
    let p = plan_scenario(&paper_case(3)).unwrap();
    for w in &p.schedule.windows {
        assert_eq!(w.set.len(), 4);
    }
    for i in 0..10 {
        let on: Vec<_> = p
            .schedule
            .windows
            .iter()
            .filter(|w| w.set.contains(&i))
            .collect();
        for pair in on.windows(2) {
            assert!(pair[1].t_on - pair[0].t_off >= 2.5 - 1e-9);
        }
    }
    // Every segment's gain is prepared, overlap unions included.
    assert!(p.segments.iter().any(|s| s.set.len() == 8));
    for s in &p.segments {
        assert_eq!(p.trackers[s.tracker].set, s.set);
    }
}

/// Every step of a run keeps its mode's rules, under a force limit that binds: forces within
/// it and counted when held there, no force on an inactive actuator; switching: sets of K*
/// (2 K* where two overlap), an actuator back on only after T~ of rest; full and thermal: all
/// actuators on.
#[test]
fn every_mode_keeps_its_rules_on_every_step_of_a_run() {
    let thermal = Scenario::load(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/thermal.toml"),
    )
    .unwrap();
    for (name, mut s) in [
        ("full", paper_case(2)),
        ("switching", paper_case(3)),
        ("thermal", thermal),
    ] {
        s.plant.u_max = Some(0.5);
        let (report, outcome) = run_in_process(&s).unwrap();
        assert!(outcome.error.is_none(), "{name}: {:?}", outcome.error);
        let tr = &outcome.trace;
        let n = tr.n;
        let (mut held, mut rested) = (0u64, 0);
        let mut off_since = vec![Some(0usize); n];
        for k in 0..tr.len() {
            let (u, g) = (&tr.u[k * n..(k + 1) * n], &tr.g[k * n..(k + 1) * n]);
            for i in 0..n {
                assert!(u[i].abs() <= 0.5, "{name} step {k}: u{} = {}", i + 1, u[i]);
                held += u64::from(u[i].abs() == 0.5);
                if !g[i] {
                    assert_eq!(u[i], 0.0, "{name} step {k}: force on inactive {}", i + 1);
                }
            }
            let on = g.iter().filter(|&&a| a).count();
            if name == "switching" {
                assert!(on == 4 || on == 8, "{name} step {k}: {on} active");
                for i in 0..n {
                    match (g[i], off_since[i]) {
                        (true, Some(since)) if since > 0 => {
                            assert!(
                                (k - since) as f64 * s.dt >= 2.5 - 1e-9,
                                "{name}: actuator {} back on at step {k} after {} steps",
                                i + 1,
                                k - since
                            );
                            rested += 1;
                            off_since[i] = None;
                        }
                        (true, Some(_)) => off_since[i] = None,
                        (false, None) => off_since[i] = Some(k),
                        _ => {}
                    }
                }
            } else {
                assert_eq!(on, n, "{name} step {k}");
            }
        }
        assert!(held > 0, "{name}: the limit never bound");
        assert_eq!(report.saturations, held, "{name}: saturations reported");
        if name == "switching" {
            assert!(rested > 5, "only {rested} returns from rest checked");
        }
    }
}
