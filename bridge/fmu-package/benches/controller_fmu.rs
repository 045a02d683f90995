//! The controller FMU's local-mode step through the real C ABI (esaa_control.so loaded by the
//! esaa-fmi importer: fmi2SetReal of y, fmi2DoStep, fmi2GetReal of the n forces) beside
//! `Controller::tick` of the same plan, in one run. Target: the FMU's step within 2x of the tick.
use criterion::{criterion_group, criterion_main, Criterion};
use esaa_cosim::run::plan_run;
use esaa_cosim::scenario::paper_case;
use esaa_fmi::archive::Fmu;
use esaa_fmi::instance::Instance;
use std::hint::black_box;

fn library() -> std::path::PathBuf {
    let exe = std::env::current_exe().unwrap();
    let deps = exe.parent().unwrap().to_path_buf();
    [
        deps.join("libesaa_control.so"),
        deps.parent().unwrap().join("libesaa_control.so"),
    ]
    .into_iter()
    .find(|p| p.exists())
    .expect("libesaa_control.so: run `cargo build --release` first")
}

fn bench(c: &mut Criterion) {
    // Paper case 4 made long (5 000 s: 5e6 steps, near the most a trace may hold) and the
    // measurement short, so that no function under test reaches the run's end.
    let mut s = paper_case(3);
    s.duration = 5e3;
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("esaa_controller.fmu");
    let package = esaa_fmu_package::controller(&s, Default::default(), None).unwrap();
    package.write(&library(), &path).unwrap();
    let fmu = Fmu::open(&path).unwrap();
    let vr = |name: &str| fmu.description.variable(name).unwrap().value_reference;
    let (y, n) = (vr("y"), s.plant.actuators);
    let u: Vec<u32> = (1..=n).map(|i| vr(&format!("u[{i}]"))).collect();
    let initialised = || {
        let mut instance = Instance::new(&fmu, "bench").unwrap();
        instance.setup_experiment(0.0, None).unwrap();
        instance.enter_initialization_mode().unwrap();
        instance.exit_initialization_mode().unwrap();
        instance
    };
    let mut instance = initialised();
    let mut controller = plan_run(&s, s.steps()).unwrap().controller;
    let start = controller.tick_state();

    let mut group = c.benchmark_group("controller_fmu/n=10");
    group
        .warm_up_time(std::time::Duration::from_millis(500))
        .measurement_time(std::time::Duration::from_secs(2));
    let mut k = 0u64;
    group.bench_function("Controller::tick", |b| {
        b.iter(|| {
            if k == s.steps() {
                // A faster machine than expected: the run starts again (once in millions).
                controller.restore(&start).unwrap();
                k = 0;
            }
            let a = controller.tick(k, black_box(0.5)).unwrap();
            black_box(a.u[0]);
            k += 1;
        })
    });
    let (mut step, mut forces) = (0u64, vec![0.0; n]);
    group.bench_function("set y, fmi2DoStep, get u", |b| {
        b.iter(|| {
            if step == s.steps() {
                instance = initialised();
                step = 0;
            }
            instance.set_real(&[y], &[black_box(0.5)]).unwrap();
            instance.do_step(step as f64 * s.dt, s.dt).unwrap();
            instance.get_real(&u, &mut forces).unwrap();
            black_box(forces[0]);
            step += 1;
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
