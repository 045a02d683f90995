//! fmi2DoStep through the real C ABI (libesaa_plant.so by libloading), n = 10, h = 1 ms; and one
//! whole master exchange: fmi2SetReal of the 10 forces, fmi2DoStep, fmi2GetReal of y.
// This test drives a C ABI (or the OS) directly; each unsafe block says why it is sound.
#![allow(unsafe_code)]
#![allow(non_snake_case)]
use criterion::{criterion_group, criterion_main, Criterion};
use esaa_plant::description::guid;
use esaa_plant::variables::vr;
use libloading::Library;
use std::ffi::{c_char, c_int, c_void, CString};
use std::hint::black_box;

type Comp = *mut c_void;

#[repr(C)]
struct Callbacks([*const c_void; 5]);

fn library() -> Library {
    let exe = std::env::current_exe().unwrap();
    let deps = exe.parent().unwrap().to_path_buf();
    let path = [
        deps.join("libesaa_plant.so"),
        deps.parent().unwrap().join("libesaa_plant.so"),
    ]
    .into_iter()
    .find(|p| p.exists())
    .expect("libesaa_plant.so: run `cargo build --release -p esaa-plant-fmu` first");
    // SAFETY: the plant library under benchmark, called as FMI 2.0 prescribes: symbols of its signatures, valid pointers, a live instance.
    unsafe { Library::new(path).unwrap() }
}

fn bench(c: &mut Criterion) {
    let lib = library();
    // SAFETY: the plant library under benchmark, called as FMI 2.0 prescribes: symbols of its signatures, valid pointers, a live instance.
    unsafe {
        let instantiate = *lib
            .get::<unsafe extern "C" fn(
                *const c_char,
                c_int,
                *const c_char,
                *const c_char,
                *const Callbacks,
                c_int,
                c_int,
            ) -> Comp>(b"fmi2Instantiate\0")
            .unwrap();
        let enter = *lib
            .get::<unsafe extern "C" fn(Comp) -> c_int>(b"fmi2EnterInitializationMode\0")
            .unwrap();
        let exit = *lib
            .get::<unsafe extern "C" fn(Comp) -> c_int>(b"fmi2ExitInitializationMode\0")
            .unwrap();
        let do_step = *lib
            .get::<unsafe extern "C" fn(Comp, f64, f64, c_int) -> c_int>(b"fmi2DoStep\0")
            .unwrap();
        let set_real = *lib
            .get::<unsafe extern "C" fn(Comp, *const u32, usize, *const f64) -> c_int>(
                b"fmi2SetReal\0",
            )
            .unwrap();
        let get_real = *lib
            .get::<unsafe extern "C" fn(Comp, *const u32, usize, *mut f64) -> c_int>(
                b"fmi2GetReal\0",
            )
            .unwrap();
        let free = *lib
            .get::<unsafe extern "C" fn(Comp)>(b"fmi2FreeInstance\0")
            .unwrap();
        let callbacks = Callbacks([std::ptr::null(); 5]);
        let (name, g) = (
            CString::new("bench").unwrap(),
            CString::new(guid(10)).unwrap(),
        );
        let c_ = instantiate(
            name.as_ptr(),
            1,
            g.as_ptr(),
            std::ptr::null(),
            &callbacks,
            0,
            0,
        );
        assert!(!c_.is_null());
        assert_eq!(enter(c_), 0);
        assert_eq!(exit(c_), 0);
        let h = 1e-3;
        let mut k = 0u64;
        c.bench_function("fmi2DoStep/n=10", |b| {
            b.iter(|| {
                assert_eq!(do_step(c_, k as f64 * h, h, 0), 0);
                k += 1;
            })
        });
        let vrs: Vec<u32> = (1..=10).map(|i| vr::U + i).collect();
        let u = [0.3; 10];
        let mut y = 0.0;
        c.bench_function("exchange(set 10 u, doStep, get y)/n=10", |b| {
            b.iter(|| {
                assert_eq!(set_real(c_, vrs.as_ptr(), 10, u.as_ptr()), 0);
                assert_eq!(do_step(c_, k as f64 * h, h, 0), 0);
                assert_eq!(get_real(c_, &vr::Y, 1, &mut y), 0);
                k += 1;
                black_box(y)
            })
        });
        free(c_);
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
