//! Seeded random FMI 3.0 call sequences through the real C ABI of the 3.0 plant, hostile
//! arguments included (unknown value references, arrays given the wrong number of values,
//! `time`, NaN and huge inputs, steps of every sign and size, random bytes as a serialized
//! state, calls in every order, functions this FMU refuses): nothing crashes or hangs, every
//! status is an FMI 3.0 status, and whatever is read with fmi3OK is finite.
//!
//! CI runs `ESAA_FUZZ_CASES` sequences (default 200, a second or two); the large run is
//! `ESAA_FUZZ_CASES=25000 cargo test --release -p esaa-plant-fmu3 --test fuzz` (seed
//! `ESAA_FUZZ_SEED`, default 1).
// This test drives a C ABI directly; each unsafe block says why it is sound.
#![allow(unsafe_code)]

use esaa_fmi::library::Api3;
use esaa_plant::description::guid_as;
use esaa_plant::variables::{vr, Fmi};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::ffi::{c_char, c_int, c_void, CString};
use std::path::PathBuf;
use std::sync::OnceLock;

#[path = "../../tests/hostile/mod.rs"]
mod hostile;
use hostile::{env, real, step};

type Status = c_int;
const OK: Status = 0;
const N: usize = 10;

/// This package's cdylib, in the target folder the test runs from.
fn api() -> &'static Api3 {
    static API: OnceLock<Api3> = OnceLock::new();
    API.get_or_init(|| {
        let exe = std::env::current_exe().unwrap();
        let deps = exe.parent().unwrap();
        let path: PathBuf = [
            deps.join("libesaa_plant3.so"),
            deps.parent().unwrap().join("libesaa_plant3.so"),
        ]
        .into_iter()
        .find(|p| p.exists())
        .expect("libesaa_plant3.so: `cargo build --release` builds it");
        Api3::load(&path).unwrap()
    })
}

/// Counts what the FMU logs; every message must be a C string the FMU made.
unsafe extern "C" fn log(
    env: *mut c_void,
    status: Status,
    category: *const c_char,
    message: *const c_char,
) {
    assert!((0..=4).contains(&status), "logged status {status}");
    assert!(!category.is_null() && !message.is_null());
    // SAFETY: `env` is the counter this test passed, alive for the instance.
    unsafe { *(env as *mut u64) += 1 }
}

/// A value reference: the arrays, the scalars, time, or one that is none of them.
fn reference(rng: &mut ChaCha8Rng) -> u32 {
    let known = [
        vr::Y,
        vr::Y_TRUE,
        vr::T,
        vr::U,
        vr::X,
        vr::VEL,
        vr::NOISE,
        vr::SEED,
        0,
        vr::U + 3,
    ];
    match rng.random_range(0..5) {
        0 => rng.random(),
        1 => rng.random_range(0..200),
        _ => known[rng.random_range(0..known.len())],
    }
}

/// How many values `vrs` hold (the arrays u, T of n, x, v of 2n), now and then one off.
fn values(rng: &mut ChaCha8Rng, vrs: &[u32]) -> usize {
    let n: usize = vrs
        .iter()
        .map(|&r| match r {
            vr::U | vr::T => N,
            vr::X | vr::VEL => 2 * N,
            _ => 1,
        })
        .sum();
    match rng.random_range(0..6) {
        0 => n + 1,
        1 => n.saturating_sub(1),
        _ => n,
    }
}

fn check(status: Status, what: &str) -> Status {
    assert!((0..=4).contains(&status), "{what}: status {status}");
    status
}

struct Instance {
    c: *mut c_void,
    t: f64,
    state: *mut c_void,
    logged: Box<u64>,
}

fn instantiate() -> Instance {
    let name = CString::new("plant").unwrap();
    let token = CString::new(guid_as(N, Fmi::V3)).unwrap();
    let mut logged = Box::new(0u64);
    // SAFETY: valid strings, a logger whose counter outlives the instance.
    let c = unsafe {
        (api().fmi3InstantiateCoSimulation)(
            name.as_ptr(),
            token.as_ptr(),
            std::ptr::null(),
            false,
            false,
            false,
            false,
            std::ptr::null(),
            0,
            &mut *logged as *mut u64 as *mut c_void,
            Some(log),
            std::ptr::null(),
        )
    };
    assert!(!c.is_null());
    Instance {
        c,
        t: 0.0,
        state: std::ptr::null_mut(),
        logged,
    }
}

fn call(rng: &mut ChaCha8Rng, f: &mut Instance) {
    let a = api();
    let c = f.c;
    // SAFETY: the C ABI under test, called as FMI 3.0 prescribes (symbols of its signatures,
    // buffers of the lengths passed, a live instance) unless the test breaks a rule on purpose
    // (states, counts, order), which the library must survive.
    unsafe {
        match rng.random_range(0..16) {
            0 => {
                let stop = rng.random_bool(0.5);
                check(
                    (a.fmi3EnterInitializationMode)(c, false, 0.0, 0.0, stop, real(rng)),
                    "enter",
                );
            }
            1 => {
                check((a.fmi3ExitInitializationMode)(c), "exit");
            }
            2 | 3 => {
                let vrs: Vec<u32> = (0..rng.random_range(0..4))
                    .map(|_| reference(rng))
                    .collect();
                let n = values(rng, &vrs);
                let vals: Vec<f64> = (0..n).map(|_| real(rng)).collect();
                check(
                    (a.fmi3SetFloat64)(c, vrs.as_ptr(), vrs.len(), vals.as_ptr(), n),
                    "setFloat64",
                );
            }
            4 | 5 => {
                let vrs: Vec<u32> = (0..rng.random_range(0..4))
                    .map(|_| reference(rng))
                    .collect();
                let n = values(rng, &vrs);
                let mut out = vec![0.0; n];
                if check(
                    (a.fmi3GetFloat64)(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr(), n),
                    "getFloat64",
                ) == OK
                {
                    assert!(
                        out.iter().all(|v| v.is_finite()),
                        "getFloat64 OK with {out:?}"
                    );
                }
            }
            6 | 7 => {
                let h = step(rng);
                let t = if rng.random_bool(0.9) { f.t } else { real(rng) };
                let (mut e, mut term, mut early, mut last) = (true, true, true, f64::NAN);
                if check(
                    (a.fmi3DoStep)(c, t, h, true, &mut e, &mut term, &mut early, &mut last),
                    "doStep",
                ) == OK
                {
                    assert!(
                        !e && !term && !early,
                        "doStep OK asking for {e} {term} {early}"
                    );
                    // The instance's own drift-free time, within its tolerance of t + h.
                    assert!(
                        (last - (t + h)).abs() <= 1e-9 * (t + h).abs().max(1.0),
                        "{last} after {t} + {h}"
                    );
                    f.t = last;
                    let vrs = [vr::Y, vr::Y_TRUE, vr::T];
                    let mut out = [0.0; 2 + N];
                    if (a.fmi3GetFloat64)(c, vrs.as_ptr(), 3, out.as_mut_ptr(), 2 + N) == OK {
                        assert!(out.iter().all(|v| v.is_finite()), "after doStep: {out:?}");
                    }
                }
            }
            8 => {
                if f.state.is_null() {
                    check((a.fmi3GetFMUState)(c, &mut f.state), "getState");
                } else {
                    check((a.fmi3SetFMUState)(c, f.state), "setState");
                }
            }
            9 => {
                let mut size = 0usize;
                if f.state.is_null()
                    || (a.fmi3SerializedFMUStateSize)(c, f.state, &mut size) != OK
                    || size > 1 << 24
                {
                    return;
                }
                let mut bytes = vec![0u8; size];
                if (a.fmi3SerializeFMUState)(c, f.state, bytes.as_mut_ptr(), size) != OK {
                    return;
                }
                for _ in 0..rng.random_range(0..3) {
                    let i = rng.random_range(0..size);
                    bytes[i] = rng.random();
                }
                let len = if rng.random_bool(0.2) {
                    rng.random_range(0..=size)
                } else {
                    size
                };
                let mut back: *mut c_void = std::ptr::null_mut();
                if check(
                    (a.fmi3DeserializeFMUState)(c, bytes.as_ptr(), len, &mut back),
                    "deserialize",
                ) == OK
                {
                    check((a.fmi3SetFMUState)(c, back), "setState");
                    check((a.fmi3FreeFMUState)(c, &mut back), "freeState");
                }
            }
            10 => {
                check((a.fmi3Reset)(c), "reset");
                f.t = 0.0;
            }
            11 => {
                check((a.fmi3Terminate)(c), "terminate");
            }
            12 => {
                let vrs: Vec<u32> = (0..rng.random_range(0..3))
                    .map(|_| reference(rng))
                    .collect();
                let mut b = vec![0u8; vrs.len() + 1];
                if check(
                    (a.fmi3GetBoolean)(
                        c,
                        vrs.as_ptr(),
                        vrs.len(),
                        b.as_mut_ptr() as *mut bool,
                        vrs.len(),
                    ),
                    "getBoolean",
                ) == OK
                {
                    assert!(
                        b[..vrs.len()].iter().all(|&x| x <= 1),
                        "not a C bool: {b:?}"
                    );
                }
                let mut i = vec![0i32; vrs.len()];
                check(
                    (a.fmi3GetInt32)(c, vrs.as_ptr(), vrs.len(), i.as_mut_ptr(), vrs.len()),
                    "getInt32",
                );
                let mut n = vec![0u64; vrs.len()];
                if check(
                    (a.fmi3GetUInt64)(c, vrs.as_ptr(), vrs.len(), n.as_mut_ptr(), vrs.len()),
                    "getUInt64",
                ) == OK
                {
                    assert!(n.iter().all(|&n| (1..=200).contains(&n)), "a size: {n:?}");
                }
            }
            13 => {
                // Bytes that are not 0 or 1 for C bools: read as non-zero, never trusted.
                let vrs = [vr::NOISE];
                let raw = [rng.random::<u8>()];
                check(
                    (a.fmi3SetBoolean)(c, vrs.as_ptr(), 1, raw.as_ptr() as *const bool, 1),
                    "setBoolean",
                );
            }
            14 => {
                let vrs = [reference(rng)];
                let mut x = [0i64; 4];
                check(
                    (a.fmi3GetInt64)(c, vrs.as_ptr(), 1, x.as_mut_ptr(), 1),
                    "getInt64",
                );
                check((a.fmi3EnterEventMode)(c), "enterEventMode");
                // A re-size, mostly to a valid size, now and then to any.
                if check((a.fmi3EnterConfigurationMode)(c), "enterConfigurationMode") == OK {
                    let size = [if rng.random_bool(0.8) {
                        rng.random_range(1..=12u64)
                    } else {
                        rng.random()
                    }];
                    let vrs = [if rng.random_bool(0.9) {
                        vr::ACTUATORS
                    } else {
                        reference(rng)
                    }];
                    check(
                        (a.fmi3SetUInt64)(c, vrs.as_ptr(), 1, size.as_ptr(), 1),
                        "setUInt64",
                    );
                    if rng.random_bool(0.9) {
                        check((a.fmi3ExitConfigurationMode)(c), "exitConfigurationMode");
                    }
                }
            }
            _ => {
                check((a.fmi3EnterStepMode)(c), "enterStepMode");
                let mut d = [0.0f64; 2];
                let vrs = [vr::Y];
                let orders = [1i32];
                check(
                    (a.fmi3GetOutputDerivatives)(
                        c,
                        vrs.as_ptr(),
                        1,
                        orders.as_ptr(),
                        d.as_mut_ptr(),
                        1,
                    ),
                    "outputDerivatives",
                );
            }
        }
    }
}

#[test]
fn random_fmi3_call_sequences_crash_nothing_and_read_nothing_non_finite() {
    let cases = env("ESAA_FUZZ_CASES", 200);
    let seed = env("ESAA_FUZZ_SEED", 1);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut logged = 0;
    for _ in 0..cases {
        let mut f = instantiate();
        for _ in 0..rng.random_range(1..40) {
            call(&mut rng, &mut f);
        }
        // SAFETY: the instance is live; the state, if any, is its own.
        unsafe {
            if !f.state.is_null() {
                (api().fmi3FreeFMUState)(f.c, &mut f.state);
            }
            (api().fmi3FreeInstance)(f.c);
        }
        logged += *f.logged;
    }
    // The refusals were said, not silent.
    assert!(cases == 0 || logged > 0);
}
