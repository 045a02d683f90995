//! One plant step (exact ZOH, process and measurement noise, thermal update) at n = 10, h = 1 ms.
use criterion::{criterion_group, criterion_main, Criterion};
use esaa_model::{Params, Plant};
use std::hint::black_box;

fn step(c: &mut Criterion) {
    let mut plant = Plant::new(Params::default()).unwrap();
    let u = [0.05; 10];
    plant.step(&u, 1e-3).unwrap(); // discretisation cached before timing
    c.bench_function("plant_step/n=10", |b| {
        b.iter(|| {
            plant.step(black_box(&u), 1e-3).unwrap();
            black_box(plant.y())
        })
    });
}

criterion_group!(benches, step);
criterion_main!(benches);
