//! The plan's Phase 1 solves each greedy step's candidates in parallel and stops on a proven
//! floor: its result must be exactly the sequential full greedy's (same sets, same K*, the same
//! costs to 1e-9 relative), and the floor must hold for every step it skipped.

use esaa_controller::selection::phase1;
use esaa_controller::{plan_phase1, Design, Reference, Selection, TrackingProblem};
use esaa_model::{Lti, Params};
use rand::{Rng, SeedableRng};

/// Returns how many steps the plan computed.
fn check(params: &Params, reference: &Reference, design: &Design, beta: f64) -> usize {
    let lti = Lti::new(params);
    let selection = Selection {
        beta,
        ..Selection::default()
    };
    let parallel = plan_phase1(&lti, reference, design, &selection).unwrap();
    let problem = TrackingProblem::new(&lti, reference, design);
    let sequential = phase1(lti.inputs(), beta, |s| problem.solve(s).map(|t| t.cost)).unwrap();
    assert_eq!(parallel.kstar, sequential.kstar);
    assert_eq!(sequential.steps.len(), (lti.inputs() / 2).max(1));
    let computed = parallel.steps.len();
    match parallel.floor {
        None => assert_eq!(computed, sequential.steps.len()),
        Some(floor) => {
            assert!(computed < sequential.steps.len());
            let best = parallel
                .steps
                .iter()
                .map(|s| s.total)
                .fold(f64::INFINITY, f64::min);
            for skipped in &sequential.steps[computed..] {
                assert!(floor <= skipped.performance, "k = {}", skipped.k);
                assert!(skipped.total > best, "k = {}", skipped.k);
            }
        }
    }
    for (p, s) in parallel.steps.iter().zip(&sequential.steps) {
        assert_eq!(p.set, s.set, "k = {}", p.k);
        for (a, b) in [(p.performance, s.performance), (p.total, s.total)] {
            assert!((a - b).abs() <= 1e-9 * b.abs(), "k = {}: {a} vs {b}", p.k);
        }
    }
    computed
}

#[test]
fn parallel_phase1_equals_the_sequential_greedy() {
    let sinusoid = Reference::Sinusoid {
        amplitude: 1.0,
        frequency: 0.2,
    };
    for (n, computed) in [(10, 5), (25, 5)] {
        let params = Params {
            actuators: n,
            ..Params::default()
        };
        // n = 25 stops after k = 5 of 12: the floor is what makes large arrays plannable.
        assert_eq!(
            check(&params, &sinusoid, &Design::default(), 0.004),
            computed
        );
    }
    // A random-parameter chain, a step reference and another beta.
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let params = Params {
        actuators: 8,
        k1: rng.random_range(1.0..8.0),
        k2: rng.random_range(0.1..1.0),
        c1: rng.random_range(0.1..0.5),
        c2: rng.random_range(0.01..0.1),
        m: rng.random_range(1e-3..5e-3),
        ..Params::default()
    };
    check(
        &params,
        &Reference::Step { amplitude: 1.0 },
        &Design::default(),
        0.015,
    );
    // A longer random chain where the search stops early.
    let params = Params {
        actuators: 16,
        k1: rng.random_range(1.0..8.0),
        k2: rng.random_range(0.1..1.0),
        ..Params::default()
    };
    check(&params, &sinusoid, &Design::default(), 0.01);
}
