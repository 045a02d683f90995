//! The floor that stops Phase 1 early: J*(G) >= floor(part) for every G that contains part,
//! checked against every such G of small random chains, with the Loewner order it rests on.

use esaa_controller::{Design, Reference, TrackingProblem};
use esaa_model::{Lti, Params};
use rand::{Rng, SeedableRng};

fn supersets(n: usize, part: &[usize]) -> Vec<Vec<usize>> {
    (1u32..1 << n)
        .map(|m| (0..n).filter(|i| m >> i & 1 == 1).collect::<Vec<_>>())
        .filter(|g| part.iter().all(|i| g.contains(i)))
        .collect()
}

#[test]
fn floor_bounds_every_superset() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(17);
    let n = 6;
    for round in 0..3 {
        let params = Params {
            actuators: n,
            k1: rng.random_range(1.0..8.0),
            k2: rng.random_range(0.1..1.0),
            c1: rng.random_range(0.1..0.5),
            c2: rng.random_range(0.01..0.1),
            ..Params::default()
        };
        let reference = if round % 2 == 0 {
            Reference::Step { amplitude: 1.0 }
        } else {
            Reference::Sinusoid {
                amplitude: 1.0,
                frequency: rng.random_range(0.05..1.0),
            }
        };
        let design = Design {
            r: rng.random_range(0.005..0.1),
            ..Design::default()
        };
        let problem = TrackingProblem::new(&Lti::new(&params), &reference, &design);
        let full = problem.solve(&(0..n).collect::<Vec<_>>()).unwrap();
        for part in [vec![0], vec![n - 1], vec![1, 4], vec![0, 2, 5]] {
            let t = problem.solve(&part).unwrap();
            let floor = problem.floor(&t, &full);
            assert!(floor.is_finite() && floor <= t.cost);
            for g in supersets(n, &part) {
                let tg = problem.solve(&g).unwrap();
                assert!(tg.cost >= floor, "{part:?} ⊆ {g:?}: {} < {floor}", tg.cost);
                // P_full <= P_G <= P_part, the order the bound rests on.
                let scale = t.p().amax();
                for (low, high) in [(&full, &tg), (&tg, &t)] {
                    let gap = high.p() - low.p();
                    let least = gap.symmetric_eigenvalues().min();
                    assert!(least >= -1e-9 * scale, "{part:?} ⊆ {g:?}: {least:e}");
                }
            }
        }
    }
}
