//! What the C ABI tests share: the library, its symbol table and a host logger that keeps
//! every message.
#![allow(dead_code)]

use esaa_fmi::library::{Api, CallbackFunctions};
use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::path::PathBuf;
use std::sync::{Arc, Mutex, OnceLock};

pub type Comp = *mut c_void;
pub type Status = c_int;
pub const OK: Status = 0;
pub const DISCARD: Status = 2;
pub const ERROR: Status = 3;

/// What the host receives through the logger: (status, category, message).
pub type Messages = Mutex<Vec<(Status, String, String)>>;

/// The host logger. FMI declares it variadic; the FMU always calls it with "%s" and one string,
/// which on the x86_64 and aarch64 Linux calling conventions arrives exactly like a sixth
/// ordinary argument, so this non-variadic function can stand in for it (stable Rust cannot
/// define variadic functions).
unsafe extern "C" fn logger(
    env: *mut c_void,
    _name: *const c_char,
    status: Status,
    category: *const c_char,
    fmt: *const c_char,
    message: *const c_char,
) {
    // SAFETY: `env` is the Messages this test gave as the component environment, alive for
    // the instance; the FMU passes NUL-terminated strings.
    unsafe {
        let messages = &*(env as *const Messages);
        assert_eq!(CStr::from_ptr(fmt).to_str().unwrap(), "%s");
        let category = CStr::from_ptr(category).to_string_lossy().into_owned();
        let message = CStr::from_ptr(message).to_string_lossy().into_owned();
        messages.lock().unwrap().push((status, category, message));
    }
}

/// The logger as the FMI callback type (see [`logger`] for why the cast is sound here).
pub fn host_logger() -> esaa_fmi::library::Logger {
    type Plain = unsafe extern "C" fn(
        *mut c_void,
        *const c_char,
        Status,
        *const c_char,
        *const c_char,
        *const c_char,
    );
    // SAFETY: see `logger`.
    unsafe { std::mem::transmute::<Plain, esaa_fmi::library::Logger>(logger) }
}

/// The cdylib of this package in the target folder the test runs from.
pub fn library() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let deps = exe.parent().unwrap();
    // deps/ first: `cargo test` rebuilds the cdylib there, `cargo build` copies it one level up.
    let candidates = [
        deps.join("libesaa_plant.so"),
        deps.parent().unwrap().join("libesaa_plant.so"),
    ];
    candidates
        .iter()
        .find(|p| p.exists())
        .cloned()
        .unwrap_or_else(|| panic!("libesaa_plant.so not found beside {}; `cargo build -p esaa-plant-fmu` (scripts/test.sh does) builds it", deps.display()))
}

/// The library through the FMI importer's symbol table, the one a master uses.
pub fn api() -> &'static Api {
    static API: OnceLock<Api> = OnceLock::new();
    API.get_or_init(|| Api::load(&library()).unwrap())
}

/// Callbacks that log into `log` (which must outlive the instance).
pub fn callbacks(log: &Arc<Messages>) -> Box<CallbackFunctions> {
    Box::new(CallbackFunctions {
        logger: Some(host_logger()),
        allocate_memory: None,
        free_memory: None,
        step_finished: std::ptr::null(),
        component_environment: Arc::as_ptr(log) as *mut c_void,
    })
}

/// fmi2Instantiate of a co-simulation instance named "plant" with `guid`, logging into the
/// returned log; the callbacks must outlive the instance. The instance may be null (refused).
pub fn new_instance(guid: &str) -> (Comp, Arc<Messages>, Box<CallbackFunctions>) {
    let log: Arc<Messages> = Arc::default();
    let callbacks = callbacks(&log);
    let name = CString::new("plant").unwrap();
    let g = CString::new(guid).unwrap();
    // SAFETY: valid strings and callbacks that outlive the call (and, kept, the instance).
    let c = unsafe {
        (api().fmi2Instantiate)(
            name.as_ptr(),
            1,
            g.as_ptr(),
            std::ptr::null(),
            &*callbacks,
            0,
            0,
        )
    };
    (c, log, callbacks)
}

/// The value reference of the real parameter `key` (its place in the model's table).
pub fn real_vr(key: &str) -> u32 {
    let i = esaa_model::REALS
        .iter()
        .position(|r| r.key == key)
        .expect("a real parameter");
    esaa_plant::variables::vr::REALS + i as u32
}
