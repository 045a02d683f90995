//! CARE on the augmented tracking problem, Phase 1, and one control tick.
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use esaa_controller::selection::phase1;
use esaa_controller::{
    plan, plan_phase1, Controller, Design, Reference, Selection, TrackingProblem,
};
use esaa_model::{Lti, Params};
use std::hint::black_box;
use std::time::Duration;

fn sinusoid() -> Reference {
    Reference::Sinusoid {
        amplitude: 1.0,
        frequency: 0.2,
    }
}

fn lti(n: usize) -> Lti {
    Lti::new(&Params {
        actuators: n,
        ..Params::default()
    })
}

fn care(c: &mut Criterion) {
    let mut g = c.benchmark_group("care_augmented");
    g.sample_size(10).measurement_time(Duration::from_secs(5));
    for n in [10, 25, 50, 100] {
        let problem = TrackingProblem::new(&lti(n), &sinusoid(), &Design::default());
        let set: Vec<usize> = (0..n).collect();
        let residual = problem.solve(&set).unwrap().residual;
        eprintln!("care_augmented n={n}: relative residual {residual:.2e}");
        g.bench_with_input(BenchmarkId::from_parameter(n), &set, |b, set| {
            b.iter(|| black_box(problem.solve(set).unwrap()))
        });
        // The thermal mode's re-solve: the same problem with a weight of its own per force.
        let weights: Vec<f64> = (0..n).map(|i| 0.01 * (1.0 + i as f64)).collect();
        g.bench_with_input(BenchmarkId::new("weighted", n), &set, |b, set| {
            b.iter(|| black_box(problem.solve_weighted(set, &weights).unwrap()))
        });
    }
    g.finish();
}

fn phase1_bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("phase1");
    g.sample_size(10).measurement_time(Duration::from_secs(5));
    for n in [10, 25] {
        let problem = TrackingProblem::new(&lti(n), &sinusoid(), &Design::default());
        g.bench_function(BenchmarkId::from_parameter(n), |b| {
            b.iter(|| phase1(n, 0.004, |s| problem.solve(s).map(|t| t.cost)).unwrap())
        });
    }
    g.finish();
    // The plan's Phase 1: each greedy step's candidates in parallel, on every core and on one.
    let mut g = c.benchmark_group("plan_phase1");
    g.sample_size(10).measurement_time(Duration::from_secs(5));
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    for n in [10, 25] {
        let (lti, selection) = (lti(n), Selection::default());
        let run = || plan_phase1(&lti, &sinusoid(), &Design::default(), &selection).unwrap();
        g.bench_function(BenchmarkId::new("all cores", n), |b| b.iter(run));
        g.bench_function(BenchmarkId::new("one thread", n), |b| {
            b.iter(|| one.install(run))
        });
    }
    g.finish();
}

/// One control tick of a 30 s run of `selection` at n = 10, amortised over the run (a new run
/// every 30 000 ticks), named `name`.
fn tick_of(c: &mut Criterion, name: &str, selection: Selection) {
    let lti = lti(10);
    let design = Design::default();
    let steps = 30_000;
    let p = plan(&lti, &sinusoid(), &design, &selection, 30.0).unwrap();
    let fresh = Controller::new(
        &p,
        &lti,
        &sinusoid(),
        &design,
        1e-3,
        steps,
        &Params::default(),
    )
    .unwrap();
    let mut ctl = fresh.clone();
    let mut k = 0u64;
    c.bench_function(name, |b| {
        b.iter(|| {
            if k == steps {
                // The clone is amortised over 30 000 ticks.
                (ctl, k) = (fresh.clone(), 0);
            }
            let y = (k as f64 * 1e-3 * 0.4 * std::f64::consts::PI).sin();
            let cmd = ctl.tick(k, black_box(y)).unwrap();
            k += 1;
            black_box(cmd.u[0])
        })
    });
}

fn tick(c: &mut Criterion) {
    tick_of(c, "tick/n=10", Selection::default());
    // The thermal mode: one re-solve of the gains every 100 ticks (Δw = 0.1 s).
    let thermal = Selection {
        mode: esaa_controller::Mode::Thermal,
        ..Selection::default()
    };
    tick_of(c, "tick/thermal n=10", thermal);
}

criterion_group!(benches, care, phase1_bench, tick);
criterion_main!(benches);
