//! The C ABI: the generic bodies of the FMI 2.0 functions, which [`export_fmi2!`](crate::export_fmi2)
//! exports for one model, and every `unsafe` of the crate. Each body
//! runs inside `with`: the handle's tag is checked before the instance is used, pointers and
//! lengths are checked, and a panic is caught, logged through the host's logger and answered
//! with fmi2Fatal. Pointer ownership: the host owns every pointer it passes (strings are copied
//! before fmi2Instantiate returns); the FMU owns the instance and FMU-state handles it returns,
//! until fmi2FreeInstance / fmi2FreeFMUstate.
//!
//! No process-wide state: the instance pointer is the handle, so a host that unloads and
//! reloads the library between instantiations (ECOS does) keeps every instance working. The
//! library must be linked with `-z nodelete` (each FMU's build.rs), so the code and the static data that live
//! instances point into (the logger's vtable, unit names) stay mapped across a dlclose.
#![allow(non_camel_case_types, non_snake_case, clippy::missing_safety_doc)]

use crate::instance::{Instance, Log, State, Status};
use crate::model::Model;
use crate::variables::Fmi;
use std::collections::HashSet;
use std::ffi::{c_char, c_int, c_uint, c_void, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;

pub type fmi2Component = *mut c_void;
pub type fmi2ComponentEnvironment = *mut c_void;
pub type fmi2FMUstate = *mut c_void;
pub type fmi2ValueReference = c_uint;
pub type fmi2Real = f64;
pub type fmi2Integer = c_int;
pub type fmi2Boolean = c_int;
pub type fmi2Char = c_char;
pub type fmi2String = *const fmi2Char;
pub type fmi2Byte = c_char;
/// The C enum fmi2Status (int-sized); values as [`Status`].
pub type fmi2Status = c_int;
pub type fmi2Type = c_int;
pub type fmi2StatusKind = c_int;

pub type fmi2CallbackLogger = unsafe extern "C" fn(
    fmi2ComponentEnvironment,
    fmi2String,
    fmi2Status,
    fmi2String,
    fmi2String,
    ...
);
pub type fmi2CallbackAllocateMemory = unsafe extern "C" fn(usize, usize) -> *mut c_void;
pub type fmi2CallbackFreeMemory = unsafe extern "C" fn(*mut c_void);
pub type fmi2StepFinished = unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2Status);

#[repr(C)]
pub struct fmi2CallbackFunctions {
    pub logger: Option<fmi2CallbackLogger>,
    pub allocateMemory: Option<fmi2CallbackAllocateMemory>,
    pub freeMemory: Option<fmi2CallbackFreeMemory>,
    pub stepFinished: Option<fmi2StepFinished>,
    pub componentEnvironment: fmi2ComponentEnvironment,
}

const FMI2_CO_SIMULATION: fmi2Type = 1;
const FMI2_LAST_SUCCESSFUL_TIME: fmi2StatusKind = 2;
const FMI2_TERMINATED: fmi2StatusKind = 3;

/// The host's logger with the copied instance name and environment.
struct HostLog {
    logger: Option<fmi2CallbackLogger>,
    env: usize,
    name: CString,
}

impl Log for HostLog {
    fn log(&self, status: Status, category: &str, message: &str) {
        let Some(logger) = self.logger else { return };
        let clean = |s: &str| CString::new(s.replace('\0', " ")).expect("NULs replaced");
        let (category, message) = (clean(category), clean(message));
        // SAFETY: the host gave this callback for this instance; "%s" with one C string.
        unsafe {
            logger(
                self.env as fmi2ComponentEnvironment,
                self.name.as_ptr(),
                status as fmi2Status,
                category.as_ptr(),
                c"%s".as_ptr(),
                message.as_ptr(),
            )
        }
    }
}

/// Tag of a live instance ("ESAALIVE"), the first word of every [`Component`].
pub(crate) const LIVE: u64 = u64::from_be_bytes(*b"ESAALIVE");
/// Tag of a freed one ("ESAAFREE"): its shell stays allocated so later calls are logged.
pub(crate) const FREED: u64 = u64::from_be_bytes(*b"ESAAFREE");

/// An instance as the host sees it: the FMI instance and the FMU states it handed out. After
/// fmi2FreeInstance only the tag and the host's logger remain (a few dozen bytes, never
/// reused), so a call on a freed handle is reported instead of touching freed memory.
#[repr(C)]
pub(crate) struct Component<M: Model> {
    pub(crate) tag: u64,
    pub(crate) live: Option<Live<M>>,
    /// The logger of a freed instance.
    pub(crate) freed: Option<Box<dyn Log>>,
}

pub(crate) struct Live<M: Model> {
    pub(crate) instance: Instance<M>,
    pub(crate) states: HashSet<usize>,
    /// What the last fmi2GetString returned: valid until the next call, as FMI 2.0 allows.
    pub(crate) strings: Vec<CString>,
}

pub(crate) fn status(s: Status) -> fmi2Status {
    s as fmi2Status
}

fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into())
}

/// Runs `f` on the live component `c`: NULL or a freed handle is refused (a freed one with a
/// logged reason); a panic is logged and becomes fmi2Fatal (the instance is then in error).
/// A pointer this FMU never returned is the host's undefined behaviour, as everywhere in FMI.
pub(crate) fn with<M: Model>(
    c: fmi2Component,
    function: &str,
    f: impl FnOnce(&mut Live<M>) -> Status,
) -> fmi2Status {
    if c.is_null() {
        return status(Status::Error);
    }
    // SAFETY: a non-NULL handle is one fmi2Instantiate returned (FMI's contract); it stays
    // allocated after fmi2FreeInstance, so the tag can always be read. FMI forbids concurrent
    // calls on one instance.
    let component = unsafe { &mut *(c as *mut Component<M>) };
    let live = match (component.tag, component.live.as_mut()) {
        (LIVE, Some(live)) => live,
        (FREED, _) => {
            if let Some(log) = &component.freed {
                log.log(
                    Status::Error,
                    "logStatusError",
                    &format!("{function}: the instance has been freed"),
                );
            }
            return status(Status::Error);
        }
        _ => return status(Status::Error),
    };
    match catch_unwind(AssertUnwindSafe(|| f(live))) {
        Ok(s) => status(s),
        Err(payload) => {
            let message = format!(
                "{function}: internal error (panic): {}",
                panic_message(&*payload)
            );
            let _ = catch_unwind(AssertUnwindSafe(|| {
                live.instance.error(&message);
                live.instance.force_error();
            }));
            status(Status::Fatal)
        }
    }
}

/// A slice from a C array, or `None` when the pointer is null with a non-zero length.
pub(crate) unsafe fn slice<'a, T>(ptr: *const T, len: usize) -> Option<&'a [T]> {
    if len == 0 {
        Some(&[])
    } else if ptr.is_null() {
        None
    } else {
        // SAFETY: the caller passes `ptr` valid for `len` elements (FMI's contract); not NULL.
        Some(unsafe { std::slice::from_raw_parts(ptr, len) })
    }
}

pub(crate) unsafe fn slice_mut<'a, T>(ptr: *mut T, len: usize) -> Option<&'a mut [T]> {
    if len == 0 {
        Some(&mut [])
    } else if ptr.is_null() {
        None
    } else {
        // SAFETY: the caller passes `ptr` valid and unaliased for `len` elements; not NULL.
        Some(unsafe { std::slice::from_raw_parts_mut(ptr, len) })
    }
}

pub(crate) unsafe fn string(ptr: fmi2String) -> Option<String> {
    (!ptr.is_null()).then(|| {
        // SAFETY: the caller passes a NUL-terminated C string (FMI's contract); not NULL.
        unsafe { CStr::from_ptr(ptr) }
            .to_string_lossy()
            .into_owned()
    })
}

/// The folder of a `file:` resource URI (`file:///p`, `file:/p`, `file://localhost/p`), with
/// %-escapes decoded; `None` for other schemes.
fn resource_path(uri: &str) -> Option<PathBuf> {
    let rest = uri.strip_prefix("file:")?;
    let rest = rest
        .strip_prefix("//localhost")
        .or_else(|| rest.strip_prefix("//"))
        .unwrap_or(rest);
    let bytes = rest.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        let hex = (bytes[i] == b'%' && i + 2 < bytes.len())
            .then(|| std::str::from_utf8(&bytes[i + 1..i + 3]).ok())
            .flatten()
            .and_then(|h| u8::from_str_radix(h, 16).ok());
        match hex {
            Some(b) => {
                out.push(b);
                i += 3;
            }
            None => {
                out.push(bytes[i]);
                i += 1;
            }
        }
    }
    Some(PathBuf::from(String::from_utf8(out).ok()?))
}

pub fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

pub fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

/// Copies every string it is given; returns NULL (after logging why) on a wrong type or GUID,
/// missing arguments or a bad configuration.
pub unsafe fn fmi2Instantiate<M: Model>(
    instanceName: fmi2String,
    fmuType: fmi2Type,
    fmuGUID: fmi2String,
    fmuResourceLocation: fmi2String,
    functions: *const fmi2CallbackFunctions,
    visible: fmi2Boolean,
    loggingOn: fmi2Boolean,
) -> fmi2Component {
    // SAFETY: the host keeps FMI 2.0's contract for `instanceName`, `fmuGUID`, `fmuResourceLocation`, `functions`: every non-NULL pointer is valid
    // for what the call reads or writes (NULL is checked before use), and a component is one
    // this library returned (`with` checks that it is live).
    unsafe {
        let _ = visible;
        let made = catch_unwind(AssertUnwindSafe(|| {
            let (logger, env) = if functions.is_null() {
                (None, 0)
            } else {
                let f = &*functions;
                (f.logger, f.componentEnvironment as usize)
            };
            let name = string(instanceName).unwrap_or_default();
            let log = Box::new(HostLog {
                logger,
                env,
                name: CString::new(name.replace('\0', " ")).expect("NULs replaced"),
            });
            let fail = |log: Box<dyn Log>, message: &str| {
                log.log(Status::Error, "logStatusError", message);
                std::ptr::null_mut()
            };
            if instanceName.is_null() || name.is_empty() {
                return fail(
                    log,
                    "fmi2Instantiate: instanceName must be a non-empty string",
                );
            }
            if functions.is_null() {
                return fail(log, "fmi2Instantiate: functions must not be NULL");
            }
            if fmuType != FMI2_CO_SIMULATION {
                return fail(log, &format!("fmi2Instantiate: fmuType {fmuType} requested; this FMU supports Co-Simulation (1) only"));
            }
            let Some(guid) = string(fmuGUID) else {
                return fail(log, "fmi2Instantiate: fmuGUID must not be NULL");
            };
            let resources = string(fmuResourceLocation).and_then(|uri| resource_path(&uri));
            match Instance::<M>::new(&guid, resources.as_deref(), log, Fmi::V2) {
                Ok(instance) => {
                    // Errors and warnings are always logged; the verbose logCalls category waits
                    // for fmi2SetDebugLogging, so a host's loggingOn does not flood its log.
                    let _ = loggingOn;
                    let component = Box::new(Component {
                        tag: LIVE,
                        live: Some(Live {
                            instance,
                            states: HashSet::new(),
                            strings: Vec::new(),
                        }),
                        freed: None,
                    });
                    Box::into_raw(component) as fmi2Component
                }
                Err((log, message)) => fail(log, &message),
            }
        }));
        made.unwrap_or(std::ptr::null_mut())
    }
}

/// Frees the instance and every FMU state it handed out; the handle's shell stays, tagged as
/// freed, so a second call (or any call) on it is logged and ignored.
pub unsafe fn fmi2FreeInstance<M: Model>(c: fmi2Component) {
    // SAFETY: the host keeps FMI 2.0's contract (as free_instance's).
    unsafe { free_instance::<M>(c, "fmi2FreeInstance") }
}

/// fmi2FreeInstance, fmi3FreeInstance.
pub(crate) unsafe fn free_instance<M: Model>(c: *mut c_void, function: &'static str) {
    // SAFETY: the host keeps the FMI contract for `c`: NULL or a handle this library returned
    // (it stays allocated after a free, so its tag can be read).
    unsafe {
        let _ = catch_unwind(AssertUnwindSafe(|| {
            if c.is_null() {
                return;
            }
            // SAFETY: as in `with`.
            let component = &mut *(c as *mut Component<M>);
            match (component.tag, component.live.take()) {
                (LIVE, Some(live)) => {
                    for s in &live.states {
                        // SAFETY: every entry is a Box<Vec<u8>> this instance made and still owns.
                        drop(Box::from_raw(*s as *mut Vec<u8>));
                    }
                    component.tag = FREED;
                    component.freed = Some(live.instance.into_log());
                }
                (FREED, _) => {
                    if let Some(log) = &component.freed {
                        log.log(
                            Status::Error,
                            "logStatusError",
                            &format!("{function}: the instance has already been freed"),
                        );
                    }
                }
                _ => {}
            }
        }));
    }
}

pub unsafe fn fmi2SetDebugLogging<M: Model>(
    c: fmi2Component,
    loggingOn: fmi2Boolean,
    nCategories: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    // SAFETY: the host keeps FMI 2.0's contract (as debug_logging's).
    unsafe {
        debug_logging::<M>(
            c,
            "fmi2SetDebugLogging",
            loggingOn != 0,
            nCategories,
            categories,
        )
    }
}

/// fmi2SetDebugLogging, fmi3SetDebugLogging: the categories copied, then set.
pub(crate) unsafe fn debug_logging<M: Model>(
    c: *mut c_void,
    function: &'static str,
    on: bool,
    nCategories: usize,
    categories: *const *const c_char,
) -> c_int {
    // SAFETY: the host keeps the FMI contract for `c`, `categories`: NULL (checked) or
    // `nCategories` strings, each NULL (checked) or NUL-terminated; a component is one this
    // library returned (`with` checks that it is live).
    unsafe {
        with::<M>(c, function, |comp| {
            let Some(cats) = slice(categories, nCategories) else {
                return comp
                    .instance
                    .error(&format!("{function}: categories is NULL"));
            };
            let mut names = Vec::with_capacity(cats.len());
            for &p in cats {
                match string(p) {
                    Some(s) => names.push(s),
                    None => {
                        return comp
                            .instance
                            .error(&format!("{function}: a category is NULL"))
                    }
                }
            }
            comp.instance.set_debug_logging(on, &names)
        })
    }
}

pub unsafe fn fmi2SetupExperiment<M: Model>(
    c: fmi2Component,
    toleranceDefined: fmi2Boolean,
    tolerance: fmi2Real,
    startTime: fmi2Real,
    stopTimeDefined: fmi2Boolean,
    stopTime: fmi2Real,
) -> fmi2Status {
    let _ = (toleranceDefined, tolerance);
    with::<M>(c, "fmi2SetupExperiment", |comp| {
        comp.instance
            .setup_experiment(startTime, (stopTimeDefined != 0).then_some(stopTime))
    })
}

pub unsafe fn fmi2EnterInitializationMode<M: Model>(c: fmi2Component) -> fmi2Status {
    with::<M>(c, "fmi2EnterInitializationMode", |comp| {
        comp.instance.enter_initialization_mode()
    })
}

pub unsafe fn fmi2ExitInitializationMode<M: Model>(c: fmi2Component) -> fmi2Status {
    with::<M>(c, "fmi2ExitInitializationMode", |comp| {
        comp.instance.exit_initialization_mode()
    })
}

pub unsafe fn fmi2Terminate<M: Model>(c: fmi2Component) -> fmi2Status {
    with::<M>(c, "fmi2Terminate", |comp| comp.instance.terminate())
}

pub unsafe fn fmi2Reset<M: Model>(c: fmi2Component) -> fmi2Status {
    with::<M>(c, "fmi2Reset", |comp| comp.instance.reset())
}

/// fmi2GetReal/fmi2GetInteger: the C and Rust types are the same (f64, i32), so the host's
/// arrays are passed straight through, nothing is copied or allocated.
unsafe fn get_direct<M: Model, T>(
    c: fmi2Component,
    function: &'static str,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut T,
    get: impl FnOnce(&mut Instance<M>, &[u32], &mut [T]) -> Status,
) -> fmi2Status {
    // SAFETY: the host keeps FMI 2.0's contract for `c`, `vr`, `value`: every non-NULL pointer is valid
    // for what the call reads or writes (NULL is checked before use), and a component is one
    // this library returned (`with` checks that it is live).
    unsafe {
        with::<M>(c, function, |comp| {
            match (slice(vr, nvr), slice_mut(value, nvr)) {
                (Some(vrs), Some(out)) => get(&mut comp.instance, vrs, out),
                _ => comp
                    .instance
                    .error(&format!("{function}: vr or value is NULL")),
            }
        })
    }
}

/// fmi2SetReal/fmi2SetInteger, as [`get_direct`].
unsafe fn set_direct<M: Model, T>(
    c: fmi2Component,
    function: &'static str,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const T,
    set: impl FnOnce(&mut Instance<M>, &[u32], &[T]) -> Status,
) -> fmi2Status {
    // SAFETY: the host keeps FMI 2.0's contract for `c`, `vr`, `value`: every non-NULL pointer is valid
    // for what the call reads or writes (NULL is checked before use), and a component is one
    // this library returned (`with` checks that it is live).
    unsafe {
        with::<M>(c, function, |comp| {
            match (slice(vr, nvr), slice(value, nvr)) {
                (Some(vrs), Some(values)) => set(&mut comp.instance, vrs, values),
                _ => comp
                    .instance
                    .error(&format!("{function}: vr or value is NULL")),
            }
        })
    }
}

pub unsafe fn fmi2GetReal<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Real,
) -> fmi2Status {
    // SAFETY: the host keeps FMI 2.0's contract for `c`, `vr`, `value`: every non-NULL pointer is valid
    // for what the call reads or writes (NULL is checked before use), and a component is one
    // this library returned (`with` checks that it is live).
    unsafe { get_direct::<M, _>(c, "fmi2GetReal", vr, nvr, value, |i, v, o| i.get_real(v, o)) }
}

pub unsafe fn fmi2SetReal<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Real,
) -> fmi2Status {
    // SAFETY: the host keeps FMI 2.0's contract for `c`, `vr`, `value`: every non-NULL pointer is valid
    // for what the call reads or writes (NULL is checked before use), and a component is one
    // this library returned (`with` checks that it is live).
    unsafe { set_direct::<M, _>(c, "fmi2SetReal", vr, nvr, value, |i, v, x| i.set_real(v, x)) }
}

pub unsafe fn fmi2GetInteger<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Integer,
) -> fmi2Status {
    // SAFETY: the host keeps FMI 2.0's contract for `c`, `vr`, `value`: every non-NULL pointer is valid
    // for what the call reads or writes (NULL is checked before use), and a component is one
    // this library returned (`with` checks that it is live).
    unsafe {
        get_direct::<M, _>(c, "fmi2GetInteger", vr, nvr, value, |i, v, o| {
            i.get_integer(v, o)
        })
    }
}

pub unsafe fn fmi2SetInteger<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Integer,
) -> fmi2Status {
    // SAFETY: the host keeps FMI 2.0's contract for `c`, `vr`, `value`: every non-NULL pointer is valid
    // for what the call reads or writes (NULL is checked before use), and a component is one
    // this library returned (`with` checks that it is live).
    unsafe {
        set_direct::<M, _>(c, "fmi2SetInteger", vr, nvr, value, |i, v, x| {
            i.set_integer(v, x)
        })
    }
}

/// fmi2Boolean is an int: values are converted to and from bool.
pub unsafe fn fmi2GetBoolean<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    // SAFETY: the host keeps FMI 2.0's contract for `c`, `vr`, `value`: every non-NULL pointer is valid
    // for what the call reads or writes (NULL is checked before use), and a component is one
    // this library returned (`with` checks that it is live).
    unsafe {
        with::<M>(c, "fmi2GetBoolean", |comp| {
            let (Some(vrs), Some(out)) = (slice(vr, nvr), slice_mut(value, nvr)) else {
                return comp.instance.error("fmi2GetBoolean: vr or value is NULL");
            };
            let mut tmp = vec![false; nvr];
            let s = comp.instance.get_boolean(vrs, &mut tmp);
            if s == Status::Ok {
                for (o, v) in out.iter_mut().zip(tmp) {
                    *o = fmi2Boolean::from(v);
                }
            }
            s
        })
    }
}

pub unsafe fn fmi2SetBoolean<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Boolean,
) -> fmi2Status {
    // SAFETY: the host keeps FMI 2.0's contract for `c`, `vr`, `value`: every non-NULL pointer is valid
    // for what the call reads or writes (NULL is checked before use), and a component is one
    // this library returned (`with` checks that it is live).
    unsafe {
        with::<M>(c, "fmi2SetBoolean", |comp| {
            let (Some(vrs), Some(values)) = (slice(vr, nvr), slice(value, nvr)) else {
                return comp.instance.error("fmi2SetBoolean: vr or value is NULL");
            };
            let values: Vec<bool> = values.iter().map(|&v| v != 0).collect();
            comp.instance.set_boolean(vrs, &values)
        })
    }
}

pub unsafe fn fmi2GetString<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    // SAFETY: the host keeps FMI 2.0's contract for `c`, `vr`, `value`: every non-NULL pointer is valid
    // for what the call reads or writes (NULL is checked before use), and a component is one
    // this library returned (`with` checks that it is live).
    unsafe {
        with::<M>(c, "fmi2GetString", |comp| {
            let (Some(vrs), Some(out)) = (slice(vr, nvr), slice_mut(value, nvr)) else {
                return comp.instance.error("fmi2GetString: vr or value is NULL");
            };
            let mut got = vec![String::new(); nvr];
            let s = comp.instance.get_string(vrs, &mut got);
            if s == Status::Ok {
                comp.strings = (got.into_iter())
                    .map(|v| CString::new(v.replace('\0', " ")).expect("NULs replaced"))
                    .collect();
                for (o, v) in out.iter_mut().zip(&comp.strings) {
                    *o = v.as_ptr();
                }
            }
            s
        })
    }
}

pub unsafe fn fmi2SetString<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> fmi2Status {
    // SAFETY: the host keeps FMI 2.0's contract for `c`, `vr`, `value`: every non-NULL pointer is valid
    // for what the call reads or writes (NULL is checked before use), and a component is one
    // this library returned (`with` checks that it is live).
    unsafe {
        with::<M>(c, "fmi2SetString", |comp| {
            let (Some(vrs), Some(values)) = (slice(vr, nvr), slice(value, nvr)) else {
                return comp.instance.error("fmi2SetString: vr or value is NULL");
            };
            let mut owned = Vec::with_capacity(nvr);
            for &p in values {
                match string(p) {
                    Some(v) => owned.push(v),
                    None => return comp.instance.error("fmi2SetString: a value is NULL"),
                }
            }
            comp.instance.set_string(vrs, &owned)
        })
    }
}

/// Saves into `*FMUstate`: a new state when it is NULL, else the given one (of this instance)
/// is overwritten.
pub unsafe fn fmi2GetFMUstate<M: Model>(
    c: fmi2Component,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    // SAFETY: the host keeps FMI 2.0's contract (as get_state's).
    unsafe { get_state::<M>(c, "fmi2GetFMUstate", FMUstate) }
}

pub unsafe fn fmi2SetFMUstate<M: Model>(c: fmi2Component, FMUstate: fmi2FMUstate) -> fmi2Status {
    // SAFETY: the host keeps FMI 2.0's contract (as set_state's).
    unsafe { set_state::<M>(c, "fmi2SetFMUstate", FMUstate) }
}

pub unsafe fn fmi2FreeFMUstate<M: Model>(
    c: fmi2Component,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    // SAFETY: the host keeps FMI 2.0's contract (as free_state's).
    unsafe { free_state::<M>(c, "fmi2FreeFMUstate", FMUstate) }
}

pub unsafe fn fmi2SerializedFMUstateSize<M: Model>(
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    // SAFETY: the host keeps FMI 2.0's contract (as state_size's).
    unsafe { state_size::<M>(c, "fmi2SerializedFMUstateSize", FMUstate, size) }
}

pub unsafe fn fmi2SerializeFMUstate<M: Model>(
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
    serializedState: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    // SAFETY: the host keeps FMI 2.0's contract (as serialize's).
    unsafe {
        serialize::<M>(
            c,
            "fmi2SerializeFMUstate",
            FMUstate,
            serializedState as *mut u8,
            size,
        )
    }
}

pub unsafe fn fmi2DeSerializeFMUstate<M: Model>(
    c: fmi2Component,
    serializedState: *const fmi2Byte,
    size: usize,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    // SAFETY: the host keeps FMI 2.0's contract (as deserialize's).
    unsafe {
        deserialize::<M>(
            c,
            "fmi2DeSerializeFMUstate",
            serializedState as *const u8,
            size,
            FMUstate,
        )
    }
}

// The FMU-state functions of both versions (their signatures are the same but for names).

/// fmi2GetFMUstate, fmi3GetFMUState.
pub(crate) unsafe fn get_state<M: Model>(
    c: *mut c_void,
    function: &'static str,
    FMUstate: *mut *mut c_void,
) -> c_int {
    // SAFETY: the host keeps the FMI contract for `c`, `FMUstate`: every non-NULL pointer is
    // valid for what the call reads or writes (NULL is checked before use), and a component is
    // one this library returned (`with` checks that it is live).
    unsafe {
        with::<M>(c, function, |comp| {
            if FMUstate.is_null() {
                return comp
                    .instance
                    .error(&format!("{function}: FMUstate is NULL"));
            }
            let bytes = comp.instance.save();
            let existing = *FMUstate as usize;
            if existing != 0 {
                if !comp.states.contains(&existing) {
                    return comp.instance.error(&format!(
                        "{function}: *FMUstate is not NULL and not a state of this instance"
                    ));
                }
                *(existing as *mut Vec<u8>) = bytes;
            } else {
                let ptr = Box::into_raw(Box::new(bytes)) as usize;
                comp.states.insert(ptr);
                *FMUstate = ptr as *mut c_void;
            }
            Status::Ok
        })
    }
}

/// fmi2SetFMUstate, fmi3SetFMUState.
pub(crate) unsafe fn set_state<M: Model>(
    c: *mut c_void,
    function: &'static str,
    FMUstate: *mut c_void,
) -> c_int {
    // SAFETY: as get_state's; a state is dereferenced only once found among this instance's.
    unsafe {
        with::<M>(c, function, |comp| {
            if !comp.states.contains(&(FMUstate as usize)) {
                return comp
                    .instance
                    .error(&format!("{function}: not a state of this instance"));
            }
            let bytes = &*(FMUstate as *const Vec<u8>);
            comp.instance.load(function, bytes)
        })
    }
}

/// fmi2FreeFMUstate, fmi3FreeFMUState.
pub(crate) unsafe fn free_state<M: Model>(
    c: *mut c_void,
    function: &'static str,
    FMUstate: *mut *mut c_void,
) -> c_int {
    // SAFETY: as get_state's.
    unsafe {
        with::<M>(c, function, |comp| {
            if FMUstate.is_null() || (*FMUstate).is_null() {
                return Status::Ok;
            }
            if !comp.states.remove(&(*FMUstate as usize)) {
                return comp.instance.error(&format!(
                    "{function}: not a state of this instance (freed already?)"
                ));
            }
            drop(Box::from_raw(*FMUstate as *mut Vec<u8>));
            *FMUstate = std::ptr::null_mut();
            Status::Ok
        })
    }
}

/// fmi2SerializedFMUstateSize, fmi3SerializedFMUStateSize.
pub(crate) unsafe fn state_size<M: Model>(
    c: *mut c_void,
    function: &'static str,
    FMUstate: *mut c_void,
    size: *mut usize,
) -> c_int {
    // SAFETY: as set_state's.
    unsafe {
        with::<M>(c, function, |comp| {
            if size.is_null() || !comp.states.contains(&(FMUstate as usize)) {
                return comp.instance.error(&format!(
                    "{function}: size is NULL or FMUstate is not a state of this instance"
                ));
            }
            *size = (*(FMUstate as *const Vec<u8>)).len();
            Status::Ok
        })
    }
}

/// fmi2SerializeFMUstate, fmi3SerializeFMUState.
pub(crate) unsafe fn serialize<M: Model>(
    c: *mut c_void,
    function: &'static str,
    FMUstate: *mut c_void,
    serializedState: *mut u8,
    size: usize,
) -> c_int {
    // SAFETY: as set_state's; `serializedState` holds `size` bytes (FMI's contract).
    unsafe {
        with::<M>(c, function, |comp| {
            if !comp.states.contains(&(FMUstate as usize)) {
                return comp
                    .instance
                    .error(&format!("{function}: not a state of this instance"));
            }
            let bytes = &*(FMUstate as *const Vec<u8>);
            let Some(out) = slice_mut(serializedState, size) else {
                return comp
                    .instance
                    .error(&format!("{function}: serializedState is NULL"));
            };
            if out.len() < bytes.len() {
                return comp.instance.error(&format!(
                    "{function}: buffer of {size} bytes, the state needs {}",
                    bytes.len()
                ));
            }
            out[..bytes.len()].copy_from_slice(bytes);
            Status::Ok
        })
    }
}

/// fmi2DeSerializeFMUstate, fmi3DeserializeFMUState.
pub(crate) unsafe fn deserialize<M: Model>(
    c: *mut c_void,
    function: &'static str,
    serializedState: *const u8,
    size: usize,
    FMUstate: *mut *mut c_void,
) -> c_int {
    // SAFETY: as get_state's; `serializedState` holds `size` bytes (FMI's contract).
    unsafe {
        with::<M>(c, function, |comp| {
            let Some(bytes) = slice(serializedState, size) else {
                return comp
                    .instance
                    .error(&format!("{function}: serializedState is NULL"));
            };
            if FMUstate.is_null() {
                return comp
                    .instance
                    .error(&format!("{function}: FMUstate is NULL"));
            }
            // Check the bytes now, so a bad buffer is refused here: load them, then go back.
            let current = comp.instance.save();
            let s = comp.instance.load(function, bytes);
            if s != Status::Ok {
                return s; // a refused load changes nothing
            }
            let _ = comp.instance.load(function, &current);
            let trial = bytes.to_vec();
            let existing = *FMUstate as usize;
            if existing != 0 && comp.states.contains(&existing) {
                *(existing as *mut Vec<u8>) = trial;
            } else {
                let ptr = Box::into_raw(Box::new(trial)) as usize;
                comp.states.insert(ptr);
                *FMUstate = ptr as *mut c_void;
            }
            Status::Ok
        })
    }
}

pub unsafe fn fmi2GetDirectionalDerivative<M: Model>(
    c: fmi2Component,
    vUnknown_ref: *const fmi2ValueReference,
    nUnknown: usize,
    vKnown_ref: *const fmi2ValueReference,
    nKnown: usize,
    dvKnown: *const fmi2Real,
    dvUnknown: *mut fmi2Real,
) -> fmi2Status {
    let _ = (
        vUnknown_ref,
        nUnknown,
        vKnown_ref,
        nKnown,
        dvKnown,
        dvUnknown,
    );
    with::<M>(c, "fmi2GetDirectionalDerivative", |comp| {
        comp.instance.error(
            "fmi2GetDirectionalDerivative: not provided (providesDirectionalDerivative = false)",
        )
    })
}

pub unsafe fn fmi2SetRealInputDerivatives<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    order: *const fmi2Integer,
    value: *const fmi2Real,
) -> fmi2Status {
    let _ = (vr, nvr, order, value);
    with::<M>(c, "fmi2SetRealInputDerivatives", |comp| {
        comp.instance.error("fmi2SetRealInputDerivatives: inputs are held constant over a step (canInterpolateInputs = false)")
    })
}

pub unsafe fn fmi2GetRealOutputDerivatives<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    order: *const fmi2Integer,
    value: *mut fmi2Real,
) -> fmi2Status {
    let _ = (vr, nvr, order, value);
    with::<M>(c, "fmi2GetRealOutputDerivatives", |comp| {
        comp.instance
            .error("fmi2GetRealOutputDerivatives: not provided (maxOutputDerivativeOrder = 0)")
    })
}

pub unsafe fn fmi2DoStep<M: Model>(
    c: fmi2Component,
    currentCommunicationPoint: fmi2Real,
    communicationStepSize: fmi2Real,
    noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
) -> fmi2Status {
    let _ = noSetFMUStatePriorToCurrentPoint;
    with::<M>(c, "fmi2DoStep", |comp| {
        comp.instance
            .do_step(currentCommunicationPoint, communicationStepSize)
    })
}

pub unsafe fn fmi2CancelStep<M: Model>(c: fmi2Component) -> fmi2Status {
    with::<M>(c, "fmi2CancelStep", |comp| {
        comp.instance
            .error("fmi2CancelStep: steps are synchronous, there is none to cancel")
    })
}

pub unsafe fn fmi2GetStatus<M: Model>(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Status,
) -> fmi2Status {
    let _ = (s, value);
    with::<M>(c, "fmi2GetStatus", |comp| {
        comp.instance
            .error("fmi2GetStatus: steps are synchronous, no status is pending")
    })
}

pub unsafe fn fmi2GetRealStatus<M: Model>(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Real,
) -> fmi2Status {
    // SAFETY: the host keeps FMI 2.0's contract for `c`, `value`: every non-NULL pointer is valid
    // for what the call reads or writes (NULL is checked before use), and a component is one
    // this library returned (`with` checks that it is live).
    unsafe {
        with::<M>(c, "fmi2GetRealStatus", |comp| {
            if s != FMI2_LAST_SUCCESSFUL_TIME || value.is_null() {
                return comp.instance.error(
                    "fmi2GetRealStatus: only fmi2LastSuccessfulTime, into a non-NULL value",
                );
            }
            // Steps are synchronous: the last successful time is the instance's time.
            *value = comp.instance.time();
            Status::Ok
        })
    }
}

pub unsafe fn fmi2GetIntegerStatus<M: Model>(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Integer,
) -> fmi2Status {
    let _ = (s, value);
    with::<M>(c, "fmi2GetIntegerStatus", |comp| {
        comp.instance
            .error("fmi2GetIntegerStatus: no Integer status is defined for Co-Simulation")
    })
}

pub unsafe fn fmi2GetBooleanStatus<M: Model>(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    // SAFETY: the host keeps FMI 2.0's contract for `c`, `value`: every non-NULL pointer is valid
    // for what the call reads or writes (NULL is checked before use), and a component is one
    // this library returned (`with` checks that it is live).
    unsafe {
        with::<M>(c, "fmi2GetBooleanStatus", |comp| {
            if s != FMI2_TERMINATED || value.is_null() {
                return comp
                    .instance
                    .error("fmi2GetBooleanStatus: only fmi2Terminated, into a non-NULL value");
            }
            *value = (comp.instance.state() == State::Terminated) as fmi2Boolean;
            Status::Ok
        })
    }
}

pub unsafe fn fmi2GetStringStatus<M: Model>(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2String,
) -> fmi2Status {
    let _ = (s, value);
    with::<M>(c, "fmi2GetStringStatus", |comp| {
        comp.instance
            .error("fmi2GetStringStatus: steps are synchronous, no status is pending")
    })
}

/// Exports the FMI 2.0 Co-Simulation functions of the model `$model` from the crate that invokes
/// it, a cdylib: `#[no_mangle]` wrappers over this module's generic functions, in a module
/// `fmi2`. Invoke it once, in a crate no other links: two FMUs' C symbols cannot link together.
/// The table below is also what the header test hands cbindgen (`include/esaa_fmu.h`).
#[macro_export]
macro_rules! export_fmi2 {
    ($model:ty) => {
        /// The model these functions serve.
        type Fmi2Model = $model;

        /// The FMI 2.0 functions (`esaa_fmi_export::export_fmi2!`).
        #[allow(unsafe_code, non_snake_case, clippy::missing_safety_doc)]
        pub mod fmi2 {
            use $crate::abi::*;
            type M = super::Fmi2Model;

            #[no_mangle]
            pub extern "C" fn fmi2GetTypesPlatform() -> *const ::std::ffi::c_char {
                $crate::abi::fmi2GetTypesPlatform()
            }

            #[no_mangle]
            pub extern "C" fn fmi2GetVersion() -> *const ::std::ffi::c_char {
                $crate::abi::fmi2GetVersion()
            }

            $crate::export_fmi2! { @functions
            fmi2Instantiate(instanceName: fmi2String, fmuType: fmi2Type, fmuGUID: fmi2String, fmuResourceLocation: fmi2String, functions: *const fmi2CallbackFunctions, visible: fmi2Boolean, loggingOn: fmi2Boolean) -> fmi2Component;
            fmi2FreeInstance(c: fmi2Component) -> ();
            fmi2SetDebugLogging(c: fmi2Component, loggingOn: fmi2Boolean, nCategories: usize, categories: *const fmi2String) -> fmi2Status;
            fmi2SetupExperiment(c: fmi2Component, toleranceDefined: fmi2Boolean, tolerance: fmi2Real, startTime: fmi2Real, stopTimeDefined: fmi2Boolean, stopTime: fmi2Real) -> fmi2Status;
            fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status;
            fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status;
            fmi2Terminate(c: fmi2Component) -> fmi2Status;
            fmi2Reset(c: fmi2Component) -> fmi2Status;
            fmi2GetReal(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *mut fmi2Real) -> fmi2Status;
            fmi2SetReal(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *const fmi2Real) -> fmi2Status;
            fmi2GetInteger(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *mut fmi2Integer) -> fmi2Status;
            fmi2SetInteger(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *const fmi2Integer) -> fmi2Status;
            fmi2GetBoolean(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *mut fmi2Boolean) -> fmi2Status;
            fmi2SetBoolean(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *const fmi2Boolean) -> fmi2Status;
            fmi2GetString(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *mut fmi2String) -> fmi2Status;
            fmi2SetString(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *const fmi2String) -> fmi2Status;
            fmi2GetFMUstate(c: fmi2Component, FMUstate: *mut fmi2FMUstate) -> fmi2Status;
            fmi2SetFMUstate(c: fmi2Component, FMUstate: fmi2FMUstate) -> fmi2Status;
            fmi2FreeFMUstate(c: fmi2Component, FMUstate: *mut fmi2FMUstate) -> fmi2Status;
            fmi2SerializedFMUstateSize(c: fmi2Component, FMUstate: fmi2FMUstate, size: *mut usize) -> fmi2Status;
            fmi2SerializeFMUstate(c: fmi2Component, FMUstate: fmi2FMUstate, serializedState: *mut fmi2Byte, size: usize) -> fmi2Status;
            fmi2DeSerializeFMUstate(c: fmi2Component, serializedState: *const fmi2Byte, size: usize, FMUstate: *mut fmi2FMUstate) -> fmi2Status;
            fmi2GetDirectionalDerivative(c: fmi2Component, vUnknown_ref: *const fmi2ValueReference, nUnknown: usize, vKnown_ref: *const fmi2ValueReference, nKnown: usize, dvKnown: *const fmi2Real, dvUnknown: *mut fmi2Real) -> fmi2Status;
            fmi2SetRealInputDerivatives(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, order: *const fmi2Integer, value: *const fmi2Real) -> fmi2Status;
            fmi2GetRealOutputDerivatives(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, order: *const fmi2Integer, value: *mut fmi2Real) -> fmi2Status;
            fmi2DoStep(c: fmi2Component, currentCommunicationPoint: fmi2Real, communicationStepSize: fmi2Real, noSetFMUStatePriorToCurrentPoint: fmi2Boolean) -> fmi2Status;
            fmi2CancelStep(c: fmi2Component) -> fmi2Status;
            fmi2GetStatus(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Status) -> fmi2Status;
            fmi2GetRealStatus(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Real) -> fmi2Status;
            fmi2GetIntegerStatus(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Integer) -> fmi2Status;
            fmi2GetBooleanStatus(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Boolean) -> fmi2Status;
            fmi2GetStringStatus(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2String) -> fmi2Status;
            }
        }
    };
    (@functions $($name:ident($($arg:ident: $t:ty),*) -> $r:ty;)*) => {
        $(
            #[no_mangle]
            pub unsafe extern "C" fn $name($($arg: $t),*) -> $r {
                // SAFETY: the host's FMI 2.0 contract, which the generic function relies on.
                unsafe { $crate::abi::$name::<M>($($arg),*) }
            }
        )*
    };
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::ModelError;
    use crate::variables::Variable;
    use std::sync::Mutex;

    /// The least model: no variables, nothing evolves; its initialisation fails when its
    /// resources folder is named `refuse`.
    struct Probe {
        refuse: bool,
    }

    impl Model for Probe {
        fn instantiate(r: Option<&std::path::Path>) -> Result<Self, ModelError> {
            Ok(Probe {
                refuse: r.is_some_and(|p| p.ends_with("refuse")),
            })
        }
        fn guid(&self, _: Fmi) -> String {
            "probe".into()
        }
        fn variables(&self) -> &[Variable] {
            &[]
        }
        fn get_real(&mut self, _: u32) -> Result<f64, ModelError> {
            Ok(0.0)
        }
        fn set_real(&mut self, _: u32, _: f64) -> Result<(), ModelError> {
            Ok(())
        }
        fn get_integer(&mut self, _: u32) -> Result<i32, ModelError> {
            Ok(0)
        }
        fn set_integer(&mut self, _: u32, _: i32) -> Result<(), ModelError> {
            Ok(())
        }
        fn get_boolean(&mut self, _: u32) -> Result<bool, ModelError> {
            Ok(false)
        }
        fn set_boolean(&mut self, _: u32, _: bool) -> Result<(), ModelError> {
            Ok(())
        }
        fn initialize(&mut self, _: &dyn Log) -> Result<(), ModelError> {
            if self.refuse {
                return Err(ModelError::Error("refused".into()));
            }
            Ok(())
        }
        fn do_step(&mut self, _: f64) -> Result<(), ModelError> {
            Ok(())
        }
        fn elapsed(&self) -> f64 {
            0.0
        }
        fn reset(&mut self) {}
        fn save(&self) -> Vec<u8> {
            Vec::new()
        }
        fn load(&mut self, _: &[u8]) -> Result<(), ModelError> {
            Ok(())
        }
    }

    /// Stands in for the host's variadic logger: the FMU passes "%s" and one string, which the
    /// x86_64/aarch64 Linux conventions deliver like a sixth ordinary argument.
    unsafe extern "C" fn capture(
        env: *mut c_void,
        _name: *const c_char,
        _status: fmi2Status,
        _category: *const c_char,
        _fmt: *const c_char,
        message: *const c_char,
    ) {
        // SAFETY: `env` is the log this test gave as the component environment, alive for the
        // instance; the FMU passes a NUL-terminated message.
        unsafe {
            let log = &*(env as *const Mutex<Vec<String>>);
            log.lock()
                .unwrap()
                .push(CStr::from_ptr(message).to_string_lossy().into_owned());
        }
    }

    type Capture = unsafe extern "C" fn(
        *mut c_void,
        *const c_char,
        fmi2Status,
        *const c_char,
        *const c_char,
        *const c_char,
    );

    /// Callbacks whose logger appends each message to `log`, which must outlive the instance.
    fn capturing(log: &Mutex<Vec<String>>) -> fmi2CallbackFunctions {
        fmi2CallbackFunctions {
            // SAFETY: see `capture`.
            logger: Some(unsafe { std::mem::transmute::<Capture, fmi2CallbackLogger>(capture) }),
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: log as *const _ as *mut c_void,
        }
    }

    #[test]
    fn a_panic_inside_a_call_becomes_fatal_and_is_logged() {
        let log: Mutex<Vec<String>> = Mutex::new(Vec::new());
        let callbacks = capturing(&log);
        let (name, g) = (c"p", c"probe");
        // SAFETY: NUL-terminated strings and callbacks owned by this test, alive for the call.
        let c = unsafe {
            fmi2Instantiate::<Probe>(
                name.as_ptr(),
                1,
                g.as_ptr(),
                std::ptr::null(),
                &callbacks,
                0,
                0,
            )
        };
        assert!(!c.is_null());
        let s = with::<Probe>(c, "fmi2Probe", |_| panic!("boom"));
        assert_eq!(s, Status::Fatal as fmi2Status);
        assert!(log
            .lock()
            .unwrap()
            .iter()
            .any(|m| m == "fmi2Probe: internal error (panic): boom"));
        // SAFETY: the instance made above, live until fmi2FreeInstance.
        unsafe {
            assert_eq!(
                fmi2EnterInitializationMode::<Probe>(c),
                Status::Error as fmi2Status
            );
            assert!(log
                .lock()
                .unwrap()
                .last()
                .unwrap()
                .contains("in the error state"));
            assert_eq!(fmi2Reset::<Probe>(c), Status::Ok as fmi2Status);
            assert_eq!(
                fmi2EnterInitializationMode::<Probe>(c),
                Status::Ok as fmi2Status
            );
            fmi2FreeInstance::<Probe>(c);
        }
    }

    #[test]
    fn a_failed_initialisation_leaves_the_error_state_and_says_so() {
        // A second fmi2ExitInitializationMode after a failed one succeeded: a master that
        // retried (or ignored the status) ran an uninitialised controller.
        let log: Mutex<Vec<String>> = Mutex::new(Vec::new());
        let callbacks = capturing(&log);
        let (name, g, r) = (c"p", c"probe", c"file:///refuse");
        // SAFETY: NUL-terminated strings and callbacks owned by this test, alive for the calls;
        // the instance is live until fmi2FreeInstance.
        unsafe {
            let c = fmi2Instantiate::<Probe>(
                name.as_ptr(),
                1,
                g.as_ptr(),
                r.as_ptr(),
                &callbacks,
                0,
                0,
            );
            assert!(!c.is_null());
            let error = Status::Error as fmi2Status;
            assert_eq!(
                fmi2EnterInitializationMode::<Probe>(c),
                Status::Ok as fmi2Status
            );
            assert_eq!(fmi2ExitInitializationMode::<Probe>(c), error);
            assert!(log.lock().unwrap().last().unwrap().contains("refused"));
            assert_eq!(fmi2ExitInitializationMode::<Probe>(c), error);
            assert_eq!(fmi2DoStep::<Probe>(c, 0.0, 1e-3, 0), error);
            assert!(log
                .lock()
                .unwrap()
                .last()
                .unwrap()
                .contains("in the error state"));
            fmi2FreeInstance::<Probe>(c);
        }
    }

    #[test]
    fn resource_uris_become_paths() {
        assert_eq!(
            resource_path("file:///tmp/a%20b/resources"),
            Some(PathBuf::from("/tmp/a b/resources"))
        );
        assert_eq!(resource_path("file:/tmp/r"), Some(PathBuf::from("/tmp/r")));
        assert_eq!(
            resource_path("file://localhost/tmp/r"),
            Some(PathBuf::from("/tmp/r"))
        );
        assert_eq!(resource_path("http://x/r"), None);
    }
}
