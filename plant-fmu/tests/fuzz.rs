//! Seeded random FMI call sequences through the real C ABI, hostile arguments included (unknown
//! value references, NaN and huge inputs, steps of every sign and size, random bytes as a
//! serialized state, calls in every order): nothing crashes or hangs, every status is an FMI
//! status, and whatever is read with fmi2OK is finite.
//!
//! CI runs `ESAA_FUZZ_CASES` sequences (default 200, a second or two); the large run is
//! `ESAA_FUZZ_CASES=25000 cargo test --release -p esaa-plant-fmu --test fuzz` (seed
//! `ESAA_FUZZ_SEED`, default 1).
// This test drives a C ABI (or the OS) directly; each unsafe block says why it is sound.
#![allow(unsafe_code)]
#![allow(non_snake_case)]

use esaa_fmi::library::CallbackFunctions;
use esaa_plant::description::guid;
use esaa_plant::variables::vr;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::ffi::{c_char, c_int, c_void};
use std::sync::Arc;

mod common;
mod hostile;
use common::*;
use hostile::{env, real, step};

/// A value reference: a real one of the n = 10 FMU, or one that is not.
fn reference(rng: &mut ChaCha8Rng) -> u32 {
    let known = [
        vr::Y,
        vr::Y_TRUE,
        vr::T + 1,
        vr::T + 10,
        vr::U + 1,
        vr::U + 10,
        vr::NOISE,
    ];
    match rng.random_range(0..5) {
        0 => rng.random(),
        1 => rng.random_range(0..200),
        _ => known[rng.random_range(0..known.len())],
    }
}

struct Instance {
    c: Comp,
    t: f64,
    state: *mut c_void,
    _log: Arc<Messages>,
    _callbacks: Box<CallbackFunctions>,
}

fn instantiate() -> Instance {
    let (c, log, callbacks) = new_instance(&guid(10));
    assert!(!c.is_null());
    Instance {
        c,
        t: 0.0,
        state: std::ptr::null_mut(),
        _log: log,
        _callbacks: callbacks,
    }
}

fn check(status: Status, what: &str) -> Status {
    assert!((0..=5).contains(&status), "{what}: status {status}");
    status
}

/// One random call on `f`.
fn call(rng: &mut ChaCha8Rng, f: &mut Instance) {
    let a = api();
    let c = f.c;
    // SAFETY (every call): a live instance, buffers of the lengths passed.
    // SAFETY: the C ABI under test, called as FMI 2.0 prescribes (symbols of its signatures, valid pointers, a live instance) unless the test breaks one on purpose, which the library must survive.
    unsafe {
        match rng.random_range(0..14) {
            0 => {
                let stop = rng.random_bool(0.5) as c_int;
                check(
                    (a.fmi2SetupExperiment)(c, 0, 0.0, 0.0, stop, real(rng)),
                    "setup",
                );
            }
            1 => {
                check((a.fmi2EnterInitializationMode)(c), "enter");
            }
            2 => {
                check((a.fmi2ExitInitializationMode)(c), "exit");
            }
            3 | 4 => {
                let n = rng.random_range(0..12);
                let vrs: Vec<u32> = (0..n).map(|_| reference(rng)).collect();
                let vals: Vec<f64> = (0..n).map(|_| real(rng)).collect();
                check(
                    (a.fmi2SetReal)(c, vrs.as_ptr(), n, vals.as_ptr()),
                    "setReal",
                );
            }
            5 | 6 => {
                let n = rng.random_range(0..12);
                let vrs: Vec<u32> = (0..n).map(|_| reference(rng)).collect();
                let mut out = vec![0.0; n];
                let s = check(
                    (a.fmi2GetReal)(c, vrs.as_ptr(), n, out.as_mut_ptr()),
                    "getReal",
                );
                if s == OK {
                    assert!(out.iter().all(|v| v.is_finite()), "getReal OK with {out:?}");
                }
            }
            7 | 8 => {
                let h = step(rng);
                let t = if rng.random_bool(0.9) { f.t } else { real(rng) };
                if check((a.fmi2DoStep)(c, t, h, 1), "doStep") == OK {
                    f.t = t + h;
                    let vrs = [vr::Y, vr::Y_TRUE, vr::T + 1, vr::T + 10];
                    let mut out = [0.0; 4];
                    if (a.fmi2GetReal)(c, vrs.as_ptr(), 4, out.as_mut_ptr()) == OK {
                        assert!(out.iter().all(|v| v.is_finite()), "after doStep: {out:?}");
                    }
                }
            }
            9 => {
                if f.state.is_null() {
                    check((a.fmi2GetFMUstate)(c, &mut f.state), "getState");
                } else {
                    check((a.fmi2SetFMUstate)(c, f.state), "setState");
                }
            }
            10 => {
                // Serialize the kept state, damage the bytes now and then, read them back.
                let mut size = 0usize;
                if f.state.is_null()
                    || (a.fmi2SerializedFMUstateSize)(c, f.state, &mut size) != OK
                    || size > 1 << 24
                {
                    return;
                }
                let mut bytes = vec![0 as c_char; size];
                if (a.fmi2SerializeFMUstate)(c, f.state, bytes.as_mut_ptr(), size) != OK {
                    return;
                }
                for _ in 0..rng.random_range(0..3) {
                    let i = rng.random_range(0..size);
                    bytes[i] = rng.random::<u8>() as c_char;
                }
                let len = if rng.random_bool(0.2) {
                    rng.random_range(0..=size)
                } else {
                    size
                };
                let mut back: *mut c_void = std::ptr::null_mut();
                if check(
                    (a.fmi2DeSerializeFMUstate)(c, bytes.as_ptr(), len, &mut back),
                    "deserialize",
                ) == OK
                {
                    check((a.fmi2SetFMUstate)(c, back), "setState");
                    check((a.fmi2FreeFMUstate)(c, &mut back), "freeState");
                }
            }
            11 => {
                check((a.fmi2Reset)(c), "reset");
                f.t = 0.0;
            }
            12 => {
                check((a.fmi2Terminate)(c), "terminate");
            }
            _ => {
                let mut out: Status = 0;
                check(
                    (a.fmi2GetStatus)(c, rng.random_range(-1..4), &mut out),
                    "getStatus",
                );
                let n = rng.random_range(0..3);
                let vrs: Vec<u32> = (0..n).map(|_| reference(rng)).collect();
                let mut b = vec![0 as c_int; n];
                check(
                    (a.fmi2GetBoolean)(c, vrs.as_ptr(), n, b.as_mut_ptr()),
                    "getBoolean",
                );
            }
        }
    }
}

#[test]
fn random_call_sequences_crash_nothing_and_read_nothing_non_finite() {
    let cases = env("ESAA_FUZZ_CASES", 200);
    let seed = env("ESAA_FUZZ_SEED", 1);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    for _ in 0..cases {
        let mut f = instantiate();
        for _ in 0..rng.random_range(1..40) {
            call(&mut rng, &mut f);
        }
        // SAFETY: the instance is live; the state, if any, is its own.
        unsafe {
            if !f.state.is_null() {
                (api().fmi2FreeFMUstate)(f.c, &mut f.state);
            }
            (api().fmi2FreeInstance)(f.c);
        }
    }
}
