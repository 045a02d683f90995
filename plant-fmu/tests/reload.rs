//! A host that unloads and reloads the FMU's library while an instance is alive (ECOS does this
//! when it instantiates the same FMU twice). Alone in its test binary, so that no other test
//! holds the library open and the dlclose is real.
#![allow(non_snake_case)]

use esaa_plant::description::guid;
use esaa_plant::variables::vr;
use libloading::os::unix::{Library, RTLD_LOCAL, RTLD_NOW};
use std::ffi::{c_char, c_int, c_void, CString};
use std::path::PathBuf;

type Comp = *mut c_void;
const OK: c_int = 0;
/// glibc's RTLD_NOLOAD: dlopen only if already loaded.
const RTLD_NOLOAD: c_int = 4;

#[repr(C)]
struct Callbacks {
    logger: *const c_void,
    allocate: *const c_void,
    free: *const c_void,
    step_finished: *const c_void,
    env: *mut c_void,
}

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

struct Api {
    lib: Library,
    instantiate: unsafe extern "C" fn(
        *const c_char,
        c_int,
        *const c_char,
        *const c_char,
        *const Callbacks,
        c_int,
        c_int,
    ) -> Comp,
    free: unsafe extern "C" fn(Comp),
    setup: unsafe extern "C" fn(Comp, c_int, f64, f64, c_int, f64) -> c_int,
    enter: unsafe extern "C" fn(Comp) -> c_int,
    exit: unsafe extern "C" fn(Comp) -> c_int,
    set_real: unsafe extern "C" fn(Comp, *const u32, usize, *const f64) -> c_int,
    get_real: unsafe extern "C" fn(Comp, *const u32, usize, *mut f64) -> c_int,
    do_step: unsafe extern "C" fn(Comp, f64, f64, c_int) -> c_int,
}

impl Api {
    fn open() -> Api {
        // SAFETY: our own library; the signatures are FMI 2.0's.
        unsafe {
            let lib = Library::open(Some(library()), RTLD_NOW | RTLD_LOCAL).unwrap();
            Api {
                instantiate: *lib.get(b"fmi2Instantiate\0").unwrap(),
                free: *lib.get(b"fmi2FreeInstance\0").unwrap(),
                setup: *lib.get(b"fmi2SetupExperiment\0").unwrap(),
                enter: *lib.get(b"fmi2EnterInitializationMode\0").unwrap(),
                exit: *lib.get(b"fmi2ExitInitializationMode\0").unwrap(),
                set_real: *lib.get(b"fmi2SetReal\0").unwrap(),
                get_real: *lib.get(b"fmi2GetReal\0").unwrap(),
                do_step: *lib.get(b"fmi2DoStep\0").unwrap(),
                lib,
            }
        }
    }

    /// An initialised instance with a constant force on actuator 1.
    unsafe fn started(&self, callbacks: &Callbacks) -> Comp {
        let (name, g) = (CString::new("p").unwrap(), CString::new(guid(10)).unwrap());
        let c = (self.instantiate)(
            name.as_ptr(),
            1,
            g.as_ptr(),
            std::ptr::null(),
            callbacks,
            0,
            0,
        );
        assert!(!c.is_null());
        assert_eq!((self.setup)(c, 0, 0.0, 0.0, 0, 0.0), OK);
        assert_eq!((self.enter)(c), OK);
        assert_eq!((self.exit)(c), OK);
        assert_eq!((self.set_real)(c, &(vr::U + 1), 1, &0.5), OK);
        c
    }

    /// Ten steps of 1 ms; y_true after them.
    unsafe fn run(&self, c: Comp, k0: usize) -> f64 {
        for k in k0..k0 + 10 {
            assert_eq!((self.do_step)(c, k as f64 * 1e-3, 1e-3, 0), OK, "step {k}");
        }
        let mut y = 0.0;
        assert_eq!((self.get_real)(c, &vr::Y_TRUE, 1, &mut y), OK);
        y
    }
}

#[test]
fn an_instance_survives_a_dlclose_and_dlopen_of_its_library() {
    let callbacks = Callbacks {
        logger: std::ptr::null(),
        allocate: std::ptr::null(),
        free: std::ptr::null(),
        step_finished: std::ptr::null(),
        env: std::ptr::null_mut(),
    };
    unsafe {
        let first = Api::open();
        let a = first.started(&callbacks);
        let a10 = first.run(a, 0);
        first.lib.close().unwrap();
        // The library is linked -z nodelete: still mapped after the last dlclose.
        assert!(
            Library::open(Some(library()), RTLD_NOW | RTLD_NOLOAD).is_ok(),
            "the library was unmapped by dlclose"
        );
        let second = Api::open();
        let b = second.started(&callbacks);
        // The first instance goes on through the reloaded library, as a fresh one would.
        let a20 = second.run(a, 10);
        let b10 = second.run(b, 0);
        let b20 = second.run(b, 10);
        assert_eq!(
            (a10.to_bits(), a20.to_bits()),
            (b10.to_bits(), b20.to_bits())
        );
        (second.free)(a);
        (second.free)(b);
    }
}
