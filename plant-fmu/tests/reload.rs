//! A host that unloads and reloads the FMU's library while an instance is alive (ECOS does this
//! when it instantiates the same FMU twice). Alone in its test binary, so that no other test
//! holds the library open and the dlclose is real.
// This test drives a C ABI (or the OS) directly; each unsafe block says why it is sound.
#![allow(unsafe_code)]
#![allow(non_snake_case)]

use esaa_fmi::library::{Api, CallbackFunctions};
use esaa_plant::description::guid;
use esaa_plant::variables::vr;
use libloading::os::unix::{Library, RTLD_NOW};
use std::ffi::{c_int, c_void, CString};
use std::path::PathBuf;

type Comp = *mut c_void;
const OK: c_int = 0;
/// glibc's RTLD_NOLOAD: dlopen only if already loaded.
const RTLD_NOLOAD: c_int = 4;

fn library() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let deps = exe.parent().unwrap();
    [
        deps.join("libesaa_plant.so"),
        deps.parent().unwrap().join("libesaa_plant.so"),
    ]
    .into_iter()
    .find(|p| p.exists())
    .expect("libesaa_plant.so beside the test binary")
}

/// An initialised instance with a constant force on actuator 1.
unsafe fn started(api: &Api, callbacks: &CallbackFunctions) -> Comp {
    // SAFETY: the C ABI under test, called as FMI 2.0 prescribes: valid pointers, a live
    // instance of the library `api` was loaded from.
    unsafe {
        let (name, g) = (CString::new("p").unwrap(), CString::new(guid(10)).unwrap());
        let c = (api.fmi2Instantiate)(
            name.as_ptr(),
            1,
            g.as_ptr(),
            std::ptr::null(),
            callbacks,
            0,
            0,
        );
        assert!(!c.is_null());
        assert_eq!((api.fmi2SetupExperiment)(c, 0, 0.0, 0.0, 0, 0.0), OK);
        assert_eq!((api.fmi2EnterInitializationMode)(c), OK);
        assert_eq!((api.fmi2ExitInitializationMode)(c), OK);
        assert_eq!((api.fmi2SetReal)(c, &(vr::U + 1), 1, &0.5), OK);
        c
    }
}

/// Ten steps of 1 ms; y_true after them.
unsafe fn run(api: &Api, c: Comp, k0: usize) -> f64 {
    // SAFETY: the C ABI under test, called as FMI 2.0 prescribes: valid pointers, a live
    // instance of the library `api` was loaded from.
    unsafe {
        for k in k0..k0 + 10 {
            assert_eq!(
                (api.fmi2DoStep)(c, k as f64 * 1e-3, 1e-3, 0),
                OK,
                "step {k}"
            );
        }
        let mut y = 0.0;
        assert_eq!((api.fmi2GetReal)(c, &vr::Y_TRUE, 1, &mut y), OK);
        y
    }
}

#[test]
fn an_instance_survives_a_dlclose_and_dlopen_of_its_library() {
    let callbacks = CallbackFunctions {
        logger: None,
        allocate_memory: None,
        free_memory: None,
        step_finished: std::ptr::null(),
        component_environment: std::ptr::null_mut(),
    };
    // SAFETY: the C ABI under test, called as FMI 2.0 prescribes (symbols of its signatures, valid pointers, a live instance) unless the test breaks one on purpose, which the library must survive.
    unsafe {
        let first = Api::load(&library()).unwrap();
        let a = started(&first, &callbacks);
        let a10 = run(&first, a, 0);
        // dlclose: no other handle holds the library in this test binary. The library is linked
        // -z nodelete, so it is still mapped after the last dlclose.
        drop(first);
        assert!(
            Library::open(Some(library()), RTLD_NOW | RTLD_NOLOAD).is_ok(),
            "the library was unmapped by dlclose"
        );
        let second = Api::load(&library()).unwrap();
        let b = started(&second, &callbacks);
        // The first instance goes on through the reloaded library, as a fresh one would.
        let a20 = run(&second, a, 10);
        let b10 = run(&second, b, 0);
        let b20 = run(&second, b, 10);
        assert_eq!(
            (a10.to_bits(), a20.to_bits()),
            (b10.to_bits(), b20.to_bits())
        );
        (second.fmi2FreeInstance)(a);
        (second.fmi2FreeInstance)(b);
    }
}
