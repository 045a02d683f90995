//! The FMU through its real C ABI: libesaa_plant.so loaded with libloading, called as an FMI
//! host would, misuse included. Each refusal must come with the right status and a logged reason.
// This test drives a C ABI (or the OS) directly; each unsafe block says why it is sound.
#![allow(unsafe_code)]
#![allow(non_snake_case)]

use esaa_fmi::library::CallbackFunctions;
use esaa_plant::description::guid;
use esaa_plant::variables::vr;
use std::ffi::{c_char, c_int, CString};
use std::sync::Arc;

mod common;
use common::*;

/// One instance with its captured log.
struct Fmu {
    c: Comp,
    log: Arc<Messages>,
    _callbacks: Box<CallbackFunctions>,
}

// SAFETY: the test drives each instance from one thread at a time, as FMI requires.
unsafe impl Send for Fmu {}

impl Fmu {
    fn try_new(guid_text: &str) -> (Comp, Arc<Messages>, Box<CallbackFunctions>) {
        new_instance(guid_text)
    }

    /// Instantiated, with noise on or off, initialised at t = 0.
    fn started(noise: bool) -> Fmu {
        let (c, log, callbacks) = Self::try_new(&guid(10));
        assert!(!c.is_null(), "{:?}", log.lock().unwrap());
        let f = Fmu {
            c,
            log,
            _callbacks: callbacks,
        };
        // SAFETY: the C ABI under test, called as FMI 2.0 prescribes (symbols of its signatures, valid pointers, a live instance) unless the test breaks one on purpose, which the library must survive.
        unsafe {
            assert_eq!((api().fmi2SetupExperiment)(c, 0, 0.0, 0.0, 0, 0.0), OK);
            assert_eq!((api().fmi2EnterInitializationMode)(c), OK);
            assert_eq!(
                (api().fmi2SetBoolean)(c, &vr::NOISE, 1, &(noise as c_int)),
                OK
            );
            assert_eq!((api().fmi2ExitInitializationMode)(c), OK);
        }
        f
    }

    fn set_u(&self, u: &[f64]) -> Status {
        let vrs: Vec<u32> = (1..=u.len() as u32).map(|i| vr::U + i).collect();
        // SAFETY: the C ABI under test, called as FMI 2.0 prescribes (symbols of its signatures, valid pointers, a live instance) unless the test breaks one on purpose, which the library must survive.
        unsafe { (api().fmi2SetReal)(self.c, vrs.as_ptr(), vrs.len(), u.as_ptr()) }
    }

    fn get(&self, vrs: &[u32]) -> Vec<f64> {
        let mut out = vec![0.0; vrs.len()];
        assert_eq!(
            // SAFETY: the C ABI under test, called as FMI 2.0 prescribes (symbols of its signatures, valid pointers, a live instance) unless the test breaks one on purpose, which the library must survive.
            unsafe { (api().fmi2GetReal)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) },
            OK
        );
        out
    }

    fn step(&self, t: f64, h: f64) -> Status {
        // SAFETY: the C ABI under test, called as FMI 2.0 prescribes (symbols of its signatures, valid pointers, a live instance) unless the test breaks one on purpose, which the library must survive.
        unsafe { (api().fmi2DoStep)(self.c, t, h, 0) }
    }

    /// Steps k0..k0+steps at 1 ms with a force pattern; the outputs y, y_true, T[1] after each.
    fn run(&self, k0: usize, steps: usize) -> Vec<[f64; 3]> {
        (k0..k0 + steps)
            .map(|k| {
                let u: Vec<f64> = (0..10).map(|i| 0.1 * ((k + i) % 7) as f64).collect();
                assert_eq!(self.set_u(&u), OK);
                assert_eq!(self.step(k as f64 * 1e-3, 1e-3), OK);
                let v = self.get(&[vr::Y, vr::Y_TRUE, vr::T + 1]);
                [v[0], v[1], v[2]]
            })
            .collect()
    }

    fn last_error(&self) -> String {
        let log = self.log.lock().unwrap();
        let (status, category, message) = log.last().expect("a logged reason").clone();
        assert_eq!(
            (status, category.as_str()),
            (ERROR, "logStatusError"),
            "{message}"
        );
        message
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        // SAFETY: the C ABI under test, called as FMI 2.0 prescribes (symbols of its signatures, valid pointers, a live instance) unless the test breaks one on purpose, which the library must survive.
        unsafe { (api().fmi2FreeInstance)(self.c) }
    }
}

#[test]
fn wrong_guid_and_missing_arguments_are_refused_with_a_reason() {
    let (c, log, _cb) = Fmu::try_new("{not-our-guid}");
    assert!(c.is_null());
    assert!(log.lock().unwrap()[0]
        .2
        .contains("GUID {not-our-guid} does not match"));
    let g = CString::new(guid(10)).unwrap();
    // SAFETY: the C ABI under test, called as FMI 2.0 prescribes (symbols of its signatures, valid pointers, a live instance) unless the test breaks one on purpose, which the library must survive.
    let null = unsafe {
        (api().fmi2Instantiate)(
            std::ptr::null(),
            1,
            g.as_ptr(),
            std::ptr::null(),
            std::ptr::null(),
            0,
            0,
        )
    };
    assert!(null.is_null());
    // Model Exchange is not offered.
    let (_, _, cb) = Fmu::try_new(&guid(10));
    let name = CString::new("me").unwrap();
    // SAFETY: the C ABI under test, called as FMI 2.0 prescribes (symbols of its signatures, valid pointers, a live instance) unless the test breaks one on purpose, which the library must survive.
    let me = unsafe {
        (api().fmi2Instantiate)(name.as_ptr(), 0, g.as_ptr(), std::ptr::null(), &*cb, 0, 0)
    };
    assert!(me.is_null());
}

#[test]
fn the_state_machine_and_the_step_are_enforced() {
    let (c, log, cb) = Fmu::try_new(&guid(10));
    let f = Fmu {
        c,
        log,
        _callbacks: cb,
    };
    assert_eq!(f.step(0.0, 1e-3), ERROR);
    assert!(f
        .last_error()
        .contains("fmi2DoStep must not be called in the instantiated state"));
    let f = Fmu::started(false);
    assert_eq!(f.step(0.0, 0.0), ERROR);
    assert!(f
        .last_error()
        .contains("communicationStepSize must be finite and > 0"));
    assert_eq!(f.step(0.0, -1e-3), ERROR);
    assert_eq!(f.step(0.0, f64::NAN), ERROR);
    assert_eq!(f.step(0.5, 1e-3), ERROR);
    assert!(f.last_error().contains("is not the instance's time 0"));
    assert_eq!(f.step(0.0, 1e-3), OK);
    assert_eq!(f.step(1e-3, 1e-3), OK);
    // SAFETY: the C ABI under test, called as FMI 2.0 prescribes (symbols of its signatures, valid pointers, a live instance) unless the test breaks one on purpose, which the library must survive.
    assert_eq!(unsafe { (api().fmi2Terminate)(f.c) }, OK);
    assert_eq!(f.step(2e-3, 1e-3), ERROR);
    assert!(f.last_error().contains("in the terminated state"));
}

#[test]
fn bad_values_and_references_are_refused_and_change_nothing() {
    let f = Fmu::started(false);
    assert_eq!(f.set_u(&[0.5; 10]), OK);
    let mut u = vec![0.1; 10];
    u[3] = f64::NAN;
    assert_eq!(f.set_u(&u), ERROR);
    assert!(f.last_error().contains("u[4] = NaN is not finite"));
    assert_eq!(
        f.get(&[vr::U + 1, vr::U + 4]),
        vec![0.5, 0.5],
        "a refused call sets nothing"
    );
    let mut out = 0.0;
    assert_eq!(
        // SAFETY: the C ABI under test, called as FMI 2.0 prescribes (symbols of its signatures, valid pointers, a live instance) unless the test breaks one on purpose, which the library must survive.
        unsafe { (api().fmi2GetReal)(f.c, &777_777, 1, &mut out) },
        ERROR
    );
    assert!(f
        .last_error()
        .contains("777777 is not the value reference of a Real variable"));
    assert_eq!(
        // SAFETY: the C ABI under test, called as FMI 2.0 prescribes (symbols of its signatures, valid pointers, a live instance) unless the test breaks one on purpose, which the library must survive.
        unsafe { (api().fmi2GetReal)(f.c, std::ptr::null(), 1, &mut out) },
        ERROR
    );
    assert!(f.last_error().contains("vr or value is NULL"));
    // A fixed parameter after initialisation; an output at any time.
    assert_eq!(
        // SAFETY: the C ABI under test, called as FMI 2.0 prescribes (symbols of its signatures, valid pointers, a live instance) unless the test breaks one on purpose, which the library must survive.
        unsafe { (api().fmi2SetReal)(f.c, &vr::REALS, 1, &5.0) },
        ERROR
    );
    assert!(f
        .last_error()
        .contains("k1 cannot be set: not settable in step-complete mode"));
    // SAFETY: the C ABI under test, called as FMI 2.0 prescribes (symbols of its signatures, valid pointers, a live instance) unless the test breaks one on purpose, which the library must survive.
    assert_eq!(unsafe { (api().fmi2SetReal)(f.c, &vr::Y, 1, &5.0) }, ERROR);
    assert!(f
        .last_error()
        .contains("y cannot be set: it is calculated by the FMU"));
    assert_eq!(
        // SAFETY: the C ABI under test, called as FMI 2.0 prescribes (symbols of its signatures, valid pointers, a live instance) unless the test breaks one on purpose, which the library must survive.
        unsafe { (api().fmi2SetInteger)(f.c, &vr::SEED, 1, &3) },
        ERROR
    );
    assert_eq!(
        // SAFETY: the C ABI under test, called as FMI 2.0 prescribes (symbols of its signatures, valid pointers, a live instance) unless the test breaks one on purpose, which the library must survive.
        unsafe { (api().fmi2GetFMUstate)(f.c, std::ptr::null_mut()) },
        ERROR
    );
    assert!(f.last_error().contains("FMUstate is NULL"));
}

#[test]
fn a_parameter_out_of_range_is_refused_where_it_is_set() {
    let (c, log, cb) = Fmu::try_new(&guid(10));
    let f = Fmu {
        c,
        log,
        _callbacks: cb,
    };
    // SAFETY: the C ABI under test, called as FMI 2.0 prescribes (symbols of its signatures, valid pointers, a live instance) unless the test breaks one on purpose, which the library must survive.
    unsafe {
        assert_eq!((api().fmi2EnterInitializationMode)(c), OK);
        for (r, value, text) in [
            (
                real_vr("m"),
                -1.0,
                "parameter m: must be in [1e-9, 1e3] kg, got -1.0",
            ),
            (real_vr("m"), 1e-300, "parameter m: must be in"),
            (real_vr("k1"), 1e300, "parameter k1: must be in"),
            (
                real_vr("noise_step"),
                5e-324,
                "parameter noise_step: must be in",
            ),
        ] {
            assert_eq!((api().fmi2SetReal)(c, &r, 1, &value), ERROR);
            assert!(f.last_error().contains(text), "{}", f.last_error());
        }
        assert_eq!((api().fmi2ExitInitializationMode)(c), OK);
    }
    // Nothing was set: the paper's mass is still there.
    assert_eq!(f.get(&[real_vr("m")]), [2.94e-3]);
}

#[test]
fn a_boolean_set_as_a_real_is_named_with_its_type() {
    let (c, log, cb) = Fmu::try_new(&guid(10));
    let f = Fmu {
        c,
        log,
        _callbacks: cb,
    };
    assert_eq!(
        // SAFETY: the C ABI under test, called as FMI 2.0 prescribes (symbols of its signatures, valid pointers, a live instance) unless the test breaks one on purpose, which the library must survive.
        unsafe { (api().fmi2SetReal)(c, &vr::NOISE, 1, &1.0) },
        ERROR
    );
    assert_eq!(
        f.last_error(),
        "fmi2SetReal: value reference 30 is noise, a variable of type Boolean, not Real"
    );
}

#[test]
fn a_step_that_would_never_end_is_discarded_and_a_shorter_one_then_taken() {
    for noise in [true, false] {
        let f = Fmu::started(noise);
        // fmi2Discard, not fmi2Error: the master may retry shorter (FMI 2.0, 4.2.2).
        assert_eq!(f.step(0.0, 1e308), DISCARD);
        let (status, category, message) = f.log.lock().unwrap().last().unwrap().clone();
        assert_eq!((status, category.as_str()), (DISCARD, "logStatusDiscard"));
        assert!(message.contains("noise intervals"), "{message}");
        // Still at its last successful time, still stepping.
        let mut last = f64::NAN;
        // SAFETY: the C ABI under test, called as FMI 2.0 prescribes (symbols of its signatures, valid pointers, a live instance) unless the test breaks one on purpose, which the library must survive.
        assert_eq!(unsafe { (api().fmi2GetRealStatus)(f.c, 2, &mut last) }, OK);
        assert_eq!(last, 0.0);
        assert_eq!(f.step(0.0, 1e-3), OK);
    }
}

#[test]
fn a_step_that_turns_the_outputs_non_finite_is_an_error_not_ok() {
    let f = Fmu::started(false);
    let mut u = vec![0.0; 10];
    u[0] = 1e308;
    assert_eq!(f.set_u(&u), OK);
    assert_eq!(f.step(0.0, 1e-3), ERROR);
    assert!(f.last_error().contains("T[1]"), "{}", f.last_error());
    // The outputs are those before the step, all finite.
    assert!(f.get(&all_reals()).iter().all(|v| v.is_finite()));
}

/// Every Real variable of the n = 10 plant that evolves: x, v, y, y_true, T (52 values).
fn all_reals() -> Vec<u32> {
    let mut vrs: Vec<u32> = (1..=20).map(|j| vr::X + j).collect();
    vrs.extend((1..=20).map(|j| vr::VEL + j));
    vrs.extend([vr::Y, vr::Y_TRUE]);
    vrs.extend((1..=10).map(|i| vr::T + i));
    vrs
}

fn bits(values: &[f64]) -> Vec<u64> {
    values.iter().map(|v| v.to_bits()).collect()
}

#[test]
fn a_restored_state_continues_bit_for_bit() {
    for noise in [false, true] {
        for h in [1e-3, 0.5] {
            let (a, b) = (Fmu::started(noise), Fmu::started(noise));
            let u: Vec<f64> = (0..10).map(|i| 0.05 * i as f64).collect();
            assert_eq!(a.set_u(&u), OK);
            let mut t = 0.0;
            for k in 0..7 {
                assert_eq!(a.step(t, h), OK);
                t = (k + 1) as f64 * h;
            }
            let here = bits(&a.get(&all_reals()));
            let mut state = std::ptr::null_mut();
            let mut size = 0;
            // SAFETY: the C ABI under test, called as FMI 2.0 prescribes (symbols of its signatures, valid pointers, a live instance) unless the test breaks one on purpose, which the library must survive.
            unsafe {
                assert_eq!((api().fmi2GetFMUstate)(a.c, &mut state), OK);
                assert_eq!((api().fmi2SetFMUstate)(a.c, state), OK);
            }
            assert_eq!(bits(&a.get(&all_reals())), here, "noise {noise}, h {h}");
            assert_eq!(a.step(t, h), OK);
            let uninterrupted = bits(&a.get(&all_reals()));
            // Back, and the same step again; then the serialized state in another instance.
            // SAFETY: the C ABI under test, called as FMI 2.0 prescribes (symbols of its signatures, valid pointers, a live instance) unless the test breaks one on purpose, which the library must survive.
            unsafe {
                assert_eq!((api().fmi2SetFMUstate)(a.c, state), OK);
                assert_eq!(
                    (api().fmi2SerializedFMUstateSize)(a.c, state, &mut size),
                    OK
                );
                let mut bytes = vec![0 as c_char; size];
                assert_eq!(
                    (api().fmi2SerializeFMUstate)(a.c, state, bytes.as_mut_ptr(), size),
                    OK
                );
                let mut copy = std::ptr::null_mut();
                assert_eq!(
                    (api().fmi2DeSerializeFMUstate)(b.c, bytes.as_ptr(), size, &mut copy),
                    OK
                );
                assert_eq!((api().fmi2SetFMUstate)(b.c, copy), OK);
                assert_eq!((api().fmi2FreeFMUstate)(b.c, &mut copy), OK);
                assert_eq!((api().fmi2FreeFMUstate)(a.c, &mut state), OK);
            }
            assert_eq!(a.step(t, h), OK);
            assert_eq!(
                bits(&a.get(&all_reals())),
                uninterrupted,
                "noise {noise}, h {h}"
            );
            assert_eq!(b.step(t, h), OK);
            assert_eq!(
                bits(&b.get(&all_reals())),
                uninterrupted,
                "noise {noise}, h {h}"
            );
        }
    }
}

#[test]
fn double_free_and_calls_after_free_are_logged_not_fatal() {
    let (c, log, _cb) = Fmu::try_new(&guid(10));
    // SAFETY: the C ABI under test, called as FMI 2.0 prescribes (symbols of its signatures, valid pointers, a live instance) unless the test breaks one on purpose, which the library must survive.
    unsafe {
        (api().fmi2FreeInstance)(c);
        (api().fmi2FreeInstance)(c);
        assert_eq!((api().fmi2Terminate)(c), ERROR);
    }
    let log = log.lock().unwrap();
    assert!(log.iter().any(|m| m
        .2
        .contains("fmi2FreeInstance: the instance has already been freed")));
    assert!(log
        .iter()
        .any(|m| m.2.contains("fmi2Terminate: the instance has been freed")));
    // SAFETY: the C ABI under test, called as FMI 2.0 prescribes (symbols of its signatures, valid pointers, a live instance) unless the test breaks one on purpose, which the library must survive.
    assert_eq!(unsafe { (api().fmi2Reset)(std::ptr::null_mut()) }, ERROR);
}

#[test]
fn get_step_set_step_is_bit_identical() {
    let f = Fmu::started(true);
    f.run(0, 100);
    let mut state = std::ptr::null_mut();
    // SAFETY: the C ABI under test, called as FMI 2.0 prescribes (symbols of its signatures, valid pointers, a live instance) unless the test breaks one on purpose, which the library must survive.
    assert_eq!(unsafe { (api().fmi2GetFMUstate)(f.c, &mut state) }, OK);
    let first = f.run(100, 200);
    // SAFETY: the C ABI under test, called as FMI 2.0 prescribes (symbols of its signatures, valid pointers, a live instance) unless the test breaks one on purpose, which the library must survive.
    assert_eq!(unsafe { (api().fmi2SetFMUstate)(f.c, state) }, OK);
    assert_eq!(f.run(100, 200), first);
    // SAFETY: the C ABI under test, called as FMI 2.0 prescribes (symbols of its signatures, valid pointers, a live instance) unless the test breaks one on purpose, which the library must survive.
    assert_eq!(unsafe { (api().fmi2FreeFMUstate)(f.c, &mut state) }, OK);
    assert!(state.is_null());
}

#[test]
fn serialized_state_continues_in_another_instance() {
    let (a, b) = (Fmu::started(true), Fmu::started(true));
    a.run(0, 150);
    let mut state = std::ptr::null_mut();
    let mut size = 0;
    // SAFETY: the C ABI under test, called as FMI 2.0 prescribes (symbols of its signatures, valid pointers, a live instance) unless the test breaks one on purpose, which the library must survive.
    let bytes = unsafe {
        assert_eq!((api().fmi2GetFMUstate)(a.c, &mut state), OK);
        assert_eq!(
            (api().fmi2SerializedFMUstateSize)(a.c, state, &mut size),
            OK
        );
        let mut bytes = vec![0 as c_char; size];
        assert_eq!(
            (api().fmi2SerializeFMUstate)(a.c, state, bytes.as_mut_ptr(), size),
            OK
        );
        assert_eq!(
            (api().fmi2SerializeFMUstate)(a.c, state, bytes.as_mut_ptr(), size - 1),
            ERROR
        );
        bytes
    };
    let mut copy = std::ptr::null_mut();
    // SAFETY: the C ABI under test, called as FMI 2.0 prescribes (symbols of its signatures, valid pointers, a live instance) unless the test breaks one on purpose, which the library must survive.
    unsafe {
        assert_eq!(
            (api().fmi2DeSerializeFMUstate)(b.c, bytes.as_ptr(), size, &mut copy),
            OK
        );
        assert_eq!((api().fmi2SetFMUstate)(b.c, copy), OK);
        // A state of another instance is not this one's.
        assert_eq!((api().fmi2SetFMUstate)(b.c, state), ERROR);
        let garbage = [7 as c_char; 40];
        let mut bad = std::ptr::null_mut();
        assert_eq!(
            (api().fmi2DeSerializeFMUstate)(b.c, garbage.as_ptr(), 40, &mut bad),
            ERROR
        );
        assert!(bad.is_null());
    }
    assert!(b.last_error().contains("not a state saved by this FMU"));
    assert_eq!(a.run(150, 100), b.run(150, 100));
}

#[test]
fn reset_returns_to_the_start_values() {
    let f = Fmu::started(true);
    let first = f.run(0, 50);
    // SAFETY: the C ABI under test, called as FMI 2.0 prescribes (symbols of its signatures, valid pointers, a live instance) unless the test breaks one on purpose, which the library must survive.
    unsafe {
        assert_eq!((api().fmi2Reset)(f.c), OK);
        assert_eq!((api().fmi2EnterInitializationMode)(f.c), OK);
        assert_eq!(
            f.get(&[real_vr("k1"), vr::U + 1, vr::Y_TRUE]),
            vec![4.0, 0.0, 0.0]
        );
        assert_eq!((api().fmi2ExitInitializationMode)(f.c), OK);
    }
    assert_eq!(f.run(0, 50), first);
}

#[test]
fn instances_are_independent_alternately_and_in_threads() {
    let alone = Fmu::started(true).run(0, 300);
    let (a, b) = (Fmu::started(true), Fmu::started(true));
    let mut ra = Vec::new();
    let mut rb = Vec::new();
    for k in 0..300 {
        ra.extend(a.run(k, 1));
        rb.extend(b.run(k, 1));
    }
    assert_eq!(ra, alone);
    assert_eq!(rb, alone);
    let threads: Vec<_> = (0..2)
        .map(|_| {
            let f = Fmu::started(true);
            std::thread::spawn(move || f.run(0, 300))
        })
        .collect();
    for t in threads {
        assert_eq!(t.join().unwrap(), alone);
    }
}

/// Resident memory of this process, bytes.
fn rss() -> usize {
    let statm = std::fs::read_to_string("/proc/self/statm").unwrap();
    let pages: usize = statm.split_whitespace().nth(1).unwrap().parse().unwrap();
    pages * 4096
}

#[test]
fn a_hundred_live_instances_work_and_each_holds_under_a_mebibyte() {
    let before = rss();
    let fmus: Vec<Fmu> = (0..100).map(|_| Fmu::started(false)).collect();
    for f in &fmus {
        f.run(0, 3);
    }
    let per_instance = rss().saturating_sub(before) / 100;
    eprintln!("resident memory per live instance: {per_instance} bytes");
    assert!(per_instance <= 1 << 20, "{per_instance} bytes per instance");
    let reference = fmus[0].get(&[vr::Y_TRUE]);
    assert!(fmus.iter().all(|f| f.get(&[vr::Y_TRUE]) == reference));
}
