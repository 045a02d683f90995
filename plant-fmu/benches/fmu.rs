//! The plant's step through the real C ABI of both FMI versions, side by side in one run
//! (libesaa_plant.so and libesaa_plant3.so by the importer's symbol tables), n = 10, h = 1 ms:
//! doStep alone, and one whole master exchange: the 10 forces set, doStep, y got.
// This bench drives a C ABI directly; each unsafe block says why it is sound.
#![allow(unsafe_code)]
use criterion::{criterion_group, criterion_main, Criterion};
use esaa_fmi::library::{Api, Api3, CallbackFunctions};
use esaa_plant::description::{guid, guid_as};
use esaa_plant::variables::{vr, Fmi};
use std::ffi::CString;
use std::hint::black_box;
use std::path::PathBuf;

/// `name` beside the bench binary or in target/release, where `cargo build --release` puts it.
fn library(name: &str) -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let deps = exe.parent().unwrap().to_path_buf();
    [deps.join(name), deps.parent().unwrap().join(name)]
        .into_iter()
        .find(|p| p.exists())
        .unwrap_or_else(|| panic!("{name}: run `cargo build --release` first"))
}

fn bench(c: &mut Criterion) {
    let api = Api::load(&library("libesaa_plant.so")).unwrap();
    let api3 = Api3::load(&library("libesaa_plant3.so")).unwrap();
    let name = CString::new("bench").unwrap();
    let (g2, g3) = (
        CString::new(guid(10)).unwrap(),
        CString::new(guid_as(10, Fmi::V3)).unwrap(),
    );
    let h = 1e-3;
    let inputs: Vec<u32> = (1..=10).map(|i| vr::U + i).collect();
    let u = [0.3; 10];
    let mut group = c.benchmark_group("plant");
    // SAFETY: each library called as its FMI version prescribes: symbols of its signatures
    // (the importer's tables), valid pointers and lengths, a live instance, one thread.
    unsafe {
        let callbacks = CallbackFunctions {
            logger: None,
            allocate_memory: None,
            free_memory: None,
            step_finished: std::ptr::null(),
            component_environment: std::ptr::null_mut(),
        };
        let c2 = (api.fmi2Instantiate)(
            name.as_ptr(),
            1,
            g2.as_ptr(),
            std::ptr::null(),
            &callbacks,
            0,
            0,
        );
        assert!(!c2.is_null());
        assert_eq!((api.fmi2EnterInitializationMode)(c2), 0);
        assert_eq!((api.fmi2ExitInitializationMode)(c2), 0);
        let c3 = (api3.fmi3InstantiateCoSimulation)(
            name.as_ptr(),
            g3.as_ptr(),
            std::ptr::null(),
            false,
            false,
            false,
            false,
            std::ptr::null(),
            0,
            std::ptr::null_mut(),
            None,
            std::ptr::null(),
        );
        assert!(!c3.is_null());
        assert_eq!(
            (api3.fmi3EnterInitializationMode)(c3, false, 0.0, 0.0, false, 0.0),
            0
        );
        assert_eq!((api3.fmi3ExitInitializationMode)(c3), 0);
        let (mut k2, mut k3) = (0u64, 0u64);
        let step3 = |k: &mut u64| {
            let (mut e, mut t, mut r, mut last) = (false, false, false, 0.0);
            let s = (api3.fmi3DoStep)(
                c3,
                *k as f64 * h,
                h,
                true,
                &mut e,
                &mut t,
                &mut r,
                &mut last,
            );
            *k += 1;
            s
        };
        group.bench_function("fmi2DoStep/n=10", |b| {
            b.iter(|| {
                assert_eq!((api.fmi2DoStep)(c2, k2 as f64 * h, h, 0), 0);
                k2 += 1;
            })
        });
        group.bench_function("fmi3DoStep/n=10", |b| {
            b.iter(|| assert_eq!(step3(&mut k3), 0))
        });
        let mut y = 0.0;
        group.bench_function("fmi2 exchange (set 10 u, doStep, get y)/n=10", |b| {
            b.iter(|| {
                assert_eq!((api.fmi2SetReal)(c2, inputs.as_ptr(), 10, u.as_ptr()), 0);
                assert_eq!((api.fmi2DoStep)(c2, k2 as f64 * h, h, 0), 0);
                assert_eq!((api.fmi2GetReal)(c2, &vr::Y, 1, &mut y), 0);
                k2 += 1;
                black_box(y)
            })
        });
        group.bench_function("fmi3 exchange (set u[10], doStep, get y)/n=10", |b| {
            b.iter(|| {
                assert_eq!((api3.fmi3SetFloat64)(c3, &vr::U, 1, u.as_ptr(), 10), 0);
                assert_eq!(step3(&mut k3), 0);
                assert_eq!((api3.fmi3GetFloat64)(c3, &vr::Y, 1, &mut y, 1), 0);
                black_box(y)
            })
        });
        group.finish();
        (api.fmi2FreeInstance)(c2);
        (api3.fmi3FreeInstance)(c3);
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
