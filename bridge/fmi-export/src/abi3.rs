//! The C ABI of FMI 3.0 Co-Simulation: the generic bodies of the fmi3 functions, which
//! [`export_fmi3!`](crate::export_fmi3) exports for one model, over the same [`Instance`] and
//! handle checks as FMI 2.0 ([`crate::abi`]): a NULL or freed handle is refused, pointers and
//! lengths are checked, a panic is caught, logged and answered with fmi3Fatal. What 3.0 adds
//! is arrays (a value reference may stand for many values, counted by `nValues`) and `time`;
//! what this FMU does not offer (Model Exchange, Scheduled Execution, event mode, clocks,
//! configuration mode, intermediate update, derivatives) is answered with fmi3Error and a
//! message that says so.
#![allow(
    non_camel_case_types,
    non_snake_case,
    clippy::missing_safety_doc,
    clippy::too_many_arguments
)]

use crate::abi::{
    debug_logging, deserialize, free_instance, free_state, get_state, serialize, set_state, slice,
    slice_mut, state_size, string, with, Component, Live, LIVE,
};
use crate::instance::{Instance, Log, Status};
use crate::model::Model;
use crate::variables::Fmi;
use std::collections::HashSet;
use std::ffi::{c_char, c_int, c_void, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;

pub type fmi3Instance = *mut c_void;
pub type fmi3InstanceEnvironment = *mut c_void;
pub type fmi3FMUState = *mut c_void;
pub type fmi3ValueReference = u32;
pub type fmi3Float32 = f32;
pub type fmi3Float64 = f64;
pub type fmi3Int8 = i8;
pub type fmi3UInt8 = u8;
pub type fmi3Int16 = i16;
pub type fmi3UInt16 = u16;
pub type fmi3Int32 = i32;
pub type fmi3UInt32 = u32;
pub type fmi3Int64 = i64;
pub type fmi3UInt64 = u64;
/// C's `bool`. A host's array of them is read as bytes (any non-zero is true), never as Rust
/// `bool`, for which another byte would be undefined behaviour.
pub type fmi3Boolean = bool;
pub type fmi3Char = c_char;
pub type fmi3String = *const fmi3Char;
pub type fmi3Byte = u8;
pub type fmi3Binary = *const fmi3Byte;
pub type fmi3Clock = bool;
/// The C enum fmi3Status (int-sized): OK, Warning, Discard, Error, Fatal, as [`Status`].
pub type fmi3Status = c_int;
pub type fmi3DependencyKind = c_int;
pub type fmi3IntervalQualifier = c_int;

pub type fmi3LogMessageCallback =
    Option<unsafe extern "C" fn(fmi3InstanceEnvironment, fmi3Status, fmi3String, fmi3String)>;
pub type fmi3IntermediateUpdateCallback = Option<
    unsafe extern "C" fn(
        fmi3InstanceEnvironment,
        fmi3Float64,
        fmi3Boolean,
        fmi3Boolean,
        fmi3Boolean,
        fmi3Boolean,
        *mut fmi3Boolean,
        *mut fmi3Float64,
    ),
>;
pub type fmi3ClockUpdateCallback = Option<unsafe extern "C" fn(fmi3InstanceEnvironment)>;
pub type fmi3LockPreemptionCallback = Option<unsafe extern "C" fn()>;
pub type fmi3UnlockPreemptionCallback = Option<unsafe extern "C" fn()>;

/// The host's logMessage callback with its environment.
struct HostLog {
    logger: fmi3LogMessageCallback,
    env: usize,
}

impl Log for HostLog {
    fn log(&self, status: Status, category: &str, message: &str) {
        let Some(logger) = self.logger else { return };
        let clean = |s: &str| CString::new(s.replace('\0', " ")).expect("NULs replaced");
        let (category, message) = (clean(category), clean(message));
        // SAFETY: the host gave this callback and environment for this instance.
        unsafe {
            logger(
                self.env as fmi3InstanceEnvironment,
                status as fmi3Status,
                category.as_ptr(),
                message.as_ptr(),
            )
        }
    }
}

pub fn fmi3GetVersion() -> *const c_char {
    c"3.0".as_ptr()
}

/// Copies every string it is given; returns NULL (after logging why) on a wrong instantiation
/// token, missing arguments, a bad configuration, or a request for what this FMU has not:
/// event mode or intermediate variables.
pub unsafe fn fmi3InstantiateCoSimulation<M: Model>(
    instanceName: fmi3String,
    instantiationToken: fmi3String,
    resourcePath: fmi3String,
    visible: fmi3Boolean,
    loggingOn: fmi3Boolean,
    eventModeUsed: fmi3Boolean,
    earlyReturnAllowed: fmi3Boolean,
    requiredIntermediateVariables: *const fmi3ValueReference,
    nRequiredIntermediateVariables: usize,
    instanceEnvironment: fmi3InstanceEnvironment,
    logMessage: fmi3LogMessageCallback,
    intermediateUpdate: fmi3IntermediateUpdateCallback,
) -> fmi3Instance {
    // SAFETY: the host keeps FMI 3.0's contract for the strings: each is NULL or
    // NUL-terminated, read (and copied) before this returns.
    unsafe {
        // Never returns early (it never needs to), so the permission changes nothing.
        let _ = (
            visible,
            loggingOn,
            earlyReturnAllowed,
            requiredIntermediateVariables,
            intermediateUpdate,
        );
        let made = catch_unwind(AssertUnwindSafe(|| {
            let log = Box::new(HostLog {
                logger: logMessage,
                env: instanceEnvironment as usize,
            });
            let fail = |log: Box<dyn Log>, message: &str| {
                log.log(
                    Status::Error,
                    "logStatusError",
                    &format!("fmi3InstantiateCoSimulation: {message}"),
                );
                std::ptr::null_mut()
            };
            let name = string(instanceName).unwrap_or_default();
            if name.is_empty() {
                return fail(log, "instanceName must be a non-empty string");
            }
            if eventModeUsed {
                return fail(
                    log,
                    "eventModeUsed is true, but this FMU has no event mode (hasEventMode = false)",
                );
            }
            if nRequiredIntermediateVariables != 0 {
                return fail(log, "intermediate variables were required, but this FMU provides no intermediate update (providesIntermediateUpdate = false)");
            }
            let Some(token) = string(instantiationToken) else {
                return fail(log, "instantiationToken must not be NULL");
            };
            let resources = string(resourcePath).map(PathBuf::from);
            match Instance::<M>::new(&token, resources.as_deref(), log, Fmi::V3) {
                Ok(instance) => Box::into_raw(Box::new(Component {
                    tag: LIVE,
                    live: Some(Live {
                        instance,
                        states: HashSet::new(),
                        strings: Vec::new(),
                    }),
                    freed: None,
                })) as fmi3Instance,
                Err((log, message)) => {
                    log.log(Status::Error, "logStatusError", &message);
                    std::ptr::null_mut()
                }
            }
        }));
        made.unwrap_or(std::ptr::null_mut())
    }
}

/// Refused: this FMU is for Co-Simulation only.
pub unsafe fn fmi3InstantiateModelExchange<M: Model>(
    instanceName: fmi3String,
    instantiationToken: fmi3String,
    resourcePath: fmi3String,
    visible: fmi3Boolean,
    loggingOn: fmi3Boolean,
    instanceEnvironment: fmi3InstanceEnvironment,
    logMessage: fmi3LogMessageCallback,
) -> fmi3Instance {
    let _ = (
        instanceName,
        instantiationToken,
        resourcePath,
        visible,
        loggingOn,
    );
    refuse_instance(
        instanceEnvironment,
        logMessage,
        "fmi3InstantiateModelExchange: this FMU is for Co-Simulation only",
    )
}

/// Refused: this FMU is for Co-Simulation only.
pub unsafe fn fmi3InstantiateScheduledExecution<M: Model>(
    instanceName: fmi3String,
    instantiationToken: fmi3String,
    resourcePath: fmi3String,
    visible: fmi3Boolean,
    loggingOn: fmi3Boolean,
    instanceEnvironment: fmi3InstanceEnvironment,
    logMessage: fmi3LogMessageCallback,
    clockUpdate: fmi3ClockUpdateCallback,
    lockPreemption: fmi3LockPreemptionCallback,
    unlockPreemption: fmi3UnlockPreemptionCallback,
) -> fmi3Instance {
    let _ = (
        instanceName,
        instantiationToken,
        resourcePath,
        visible,
        loggingOn,
        clockUpdate,
        lockPreemption,
        unlockPreemption,
    );
    refuse_instance(
        instanceEnvironment,
        logMessage,
        "fmi3InstantiateScheduledExecution: this FMU is for Co-Simulation only",
    )
}

fn refuse_instance(
    env: fmi3InstanceEnvironment,
    logger: fmi3LogMessageCallback,
    message: &str,
) -> fmi3Instance {
    let _ = catch_unwind(AssertUnwindSafe(|| {
        HostLog {
            logger,
            env: env as usize,
        }
        .log(Status::Error, "logStatusError", message)
    }));
    std::ptr::null_mut()
}

/// Frees the instance and every FMU state it handed out; the handle's shell stays, tagged as
/// freed, so a second call (or any call) on it is logged and ignored.
pub unsafe fn fmi3FreeInstance<M: Model>(instance: fmi3Instance) {
    // SAFETY: the host keeps FMI 3.0's contract for `instance` (as free_instance's).
    unsafe { free_instance::<M>(instance, "fmi3FreeInstance") }
}

pub unsafe fn fmi3SetDebugLogging<M: Model>(
    instance: fmi3Instance,
    loggingOn: fmi3Boolean,
    nCategories: usize,
    categories: *const fmi3String,
) -> fmi3Status {
    // SAFETY: the host keeps FMI 3.0's contract (as debug_logging's).
    unsafe {
        debug_logging::<M>(
            instance,
            "fmi3SetDebugLogging",
            loggingOn,
            nCategories,
            categories,
        )
    }
}

/// Takes the experiment's start and stop times (FMI 2.0's fmi2SetupExperiment) and enters
/// initialisation mode.
pub unsafe fn fmi3EnterInitializationMode<M: Model>(
    instance: fmi3Instance,
    toleranceDefined: fmi3Boolean,
    tolerance: fmi3Float64,
    startTime: fmi3Float64,
    stopTimeDefined: fmi3Boolean,
    stopTime: fmi3Float64,
) -> fmi3Status {
    let _ = (toleranceDefined, tolerance);
    with::<M>(instance, "fmi3EnterInitializationMode", |comp| {
        match comp
            .instance
            .setup_experiment(startTime, stopTimeDefined.then_some(stopTime))
        {
            Status::Ok => comp.instance.enter_initialization_mode(),
            s => s,
        }
    })
}

/// Ends initialisation in step mode (there is no event mode).
pub unsafe fn fmi3ExitInitializationMode<M: Model>(instance: fmi3Instance) -> fmi3Status {
    with::<M>(instance, "fmi3ExitInitializationMode", |comp| {
        comp.instance.exit_initialization_mode()
    })
}

pub unsafe fn fmi3Terminate<M: Model>(instance: fmi3Instance) -> fmi3Status {
    with::<M>(instance, "fmi3Terminate", |comp| comp.instance.terminate())
}

pub unsafe fn fmi3Reset<M: Model>(instance: fmi3Instance) -> fmi3Status {
    with::<M>(instance, "fmi3Reset", |comp| comp.instance.reset())
}

/// A get of `nValues` values of type T for `nValueReferences` value references (an array's
/// counts all its elements): both arrays checked, then `get`.
unsafe fn get_values<M: Model, T>(
    instance: fmi3Instance,
    function: &'static str,
    (vr, nvr): (*const fmi3ValueReference, usize),
    (value, nvalues): (*mut T, usize),
    get: impl FnOnce(&mut Live<M>, &[u32], &mut [T]) -> Status,
) -> fmi3Status {
    // SAFETY: the host passes `vr` valid for `nvr` and `value` for `nvalues` elements (FMI
    // 3.0's contract); NULL is checked.
    unsafe {
        with::<M>(instance, function, |comp| {
            match (slice(vr, nvr), slice_mut(value, nvalues)) {
                (Some(vrs), Some(out)) => get(comp, vrs, out),
                _ => comp
                    .instance
                    .error(&format!("{function}: valueReferences or values is NULL")),
            }
        })
    }
}

/// A set, as [`get_values`].
unsafe fn set_values<M: Model, T>(
    instance: fmi3Instance,
    function: &'static str,
    (vr, nvr): (*const fmi3ValueReference, usize),
    (value, nvalues): (*const T, usize),
    set: impl FnOnce(&mut Live<M>, &[u32], &[T]) -> Status,
) -> fmi3Status {
    // SAFETY: as get_values's.
    unsafe {
        with::<M>(instance, function, |comp| {
            match (slice(vr, nvr), slice(value, nvalues)) {
                (Some(vrs), Some(values)) => set(comp, vrs, values),
                _ => comp
                    .instance
                    .error(&format!("{function}: valueReferences or values is NULL")),
            }
        })
    }
}

pub unsafe fn fmi3GetFloat64<M: Model>(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *mut fmi3Float64,
    nValues: usize,
) -> fmi3Status {
    // SAFETY: FMI 3.0's contract, as get_values's.
    unsafe {
        get_values::<M, _>(
            instance,
            "fmi3GetFloat64",
            (valueReferences, nValueReferences),
            (values, nValues),
            |c, v, o| c.instance.get_float64(v, o),
        )
    }
}

pub unsafe fn fmi3SetFloat64<M: Model>(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *const fmi3Float64,
    nValues: usize,
) -> fmi3Status {
    // SAFETY: FMI 3.0's contract, as set_values's.
    unsafe {
        set_values::<M, _>(
            instance,
            "fmi3SetFloat64",
            (valueReferences, nValueReferences),
            (values, nValues),
            |c, v, x| c.instance.set_float64(v, x),
        )
    }
}

pub unsafe fn fmi3GetInt32<M: Model>(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *mut fmi3Int32,
    nValues: usize,
) -> fmi3Status {
    // SAFETY: FMI 3.0's contract, as get_values's.
    unsafe {
        get_values::<M, _>(
            instance,
            "fmi3GetInt32",
            (valueReferences, nValueReferences),
            (values, nValues),
            |c, v, o| c.instance.get_int32(v, o),
        )
    }
}

pub unsafe fn fmi3SetInt32<M: Model>(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *const fmi3Int32,
    nValues: usize,
) -> fmi3Status {
    // SAFETY: FMI 3.0's contract, as set_values's.
    unsafe {
        set_values::<M, _>(
            instance,
            "fmi3SetInt32",
            (valueReferences, nValueReferences),
            (values, nValues),
            |c, v, x| c.instance.set_int32(v, x),
        )
    }
}

/// The structural parameter, if the model has one (else refused as a type it has not).
pub unsafe fn fmi3GetUInt64<M: Model>(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *mut fmi3UInt64,
    nValues: usize,
) -> fmi3Status {
    // SAFETY: FMI 3.0's contract, as get_values's.
    unsafe {
        get_values::<M, _>(
            instance,
            "fmi3GetUInt64",
            (valueReferences, nValueReferences),
            (values, nValues),
            |c, v, o| c.instance.get_uint64(v, o),
        )
    }
}

/// The structural parameter, in configuration mode.
pub unsafe fn fmi3SetUInt64<M: Model>(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *const fmi3UInt64,
    nValues: usize,
) -> fmi3Status {
    // SAFETY: FMI 3.0's contract, as set_values's.
    unsafe {
        set_values::<M, _>(
            instance,
            "fmi3SetUInt64",
            (valueReferences, nValueReferences),
            (values, nValues),
            |c, v, x| c.instance.set_uint64(v, x),
        )
    }
}

pub unsafe fn fmi3EnterConfigurationMode<M: Model>(instance: fmi3Instance) -> fmi3Status {
    with::<M>(instance, "fmi3EnterConfigurationMode", |comp| {
        comp.instance.enter_configuration_mode()
    })
}

pub unsafe fn fmi3ExitConfigurationMode<M: Model>(instance: fmi3Instance) -> fmi3Status {
    with::<M>(instance, "fmi3ExitConfigurationMode", |comp| {
        comp.instance.exit_configuration_mode()
    })
}

/// Booleans travel as bytes, written 0 or 1 and read as non-zero.
pub unsafe fn fmi3GetBoolean<M: Model>(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *mut fmi3Boolean,
    nValues: usize,
) -> fmi3Status {
    // SAFETY: FMI 3.0's contract, as get_values's; bytes written are 0 or 1, valid C bools.
    unsafe {
        get_values::<M, u8>(
            instance,
            "fmi3GetBoolean",
            (valueReferences, nValueReferences),
            (values as *mut u8, nValues),
            |c, v, o| {
                let mut got = vec![false; o.len()];
                let s = c.instance.get_boolean3(v, &mut got);
                if s == Status::Ok {
                    for (o, g) in o.iter_mut().zip(got) {
                        *o = u8::from(g);
                    }
                }
                s
            },
        )
    }
}

pub unsafe fn fmi3SetBoolean<M: Model>(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *const fmi3Boolean,
    nValues: usize,
) -> fmi3Status {
    // SAFETY: FMI 3.0's contract, as set_values's; read as bytes.
    unsafe {
        set_values::<M, u8>(
            instance,
            "fmi3SetBoolean",
            (valueReferences, nValueReferences),
            (values as *const u8, nValues),
            |c, v, x| {
                let x: Vec<bool> = x.iter().map(|&b| b != 0).collect();
                c.instance.set_boolean3(v, &x)
            },
        )
    }
}

/// The strings stay valid until the next call on the instance, as FMI 3.0 allows.
pub unsafe fn fmi3GetString<M: Model>(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *mut fmi3String,
    nValues: usize,
) -> fmi3Status {
    // SAFETY: FMI 3.0's contract, as get_values's.
    unsafe {
        get_values::<M, _>(
            instance,
            "fmi3GetString",
            (valueReferences, nValueReferences),
            (values, nValues),
            |c, v, o| {
                let mut got = vec![String::new(); o.len()];
                let s = c.instance.get_string3(v, &mut got);
                if s == Status::Ok {
                    c.strings = (got.into_iter())
                        .map(|v| CString::new(v.replace('\0', " ")).expect("NULs replaced"))
                        .collect();
                    for (o, v) in o.iter_mut().zip(&c.strings) {
                        *o = v.as_ptr();
                    }
                }
                s
            },
        )
    }
}

pub unsafe fn fmi3SetString<M: Model>(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *const fmi3String,
    nValues: usize,
) -> fmi3Status {
    // SAFETY: FMI 3.0's contract, as set_values's; each string NULL (checked) or
    // NUL-terminated.
    unsafe {
        set_values::<M, _>(
            instance,
            "fmi3SetString",
            (valueReferences, nValueReferences),
            (values, nValues),
            |c, v, x| {
                let mut owned = Vec::with_capacity(x.len());
                for &p in x {
                    match string(p) {
                        Some(s) => owned.push(s),
                        None => return c.instance.error("fmi3SetString: a value is NULL"),
                    }
                }
                c.instance.set_string3(v, &owned)
            },
        )
    }
}

/// A get or set of a type none of this FMU's variables has: refused, naming what each value
/// reference is.
unsafe fn no_such_type<M: Model>(
    instance: fmi3Instance,
    function: &'static str,
    vr: *const fmi3ValueReference,
    nvr: usize,
) -> fmi3Status {
    // SAFETY: the host passes `vr` valid for `nvr` elements; NULL is checked.
    unsafe {
        with::<M>(instance, function, |comp| {
            let vrs = slice(vr, nvr).unwrap_or(&[]);
            comp.instance.no_such_type(function, vrs)
        })
    }
}

/// The gets and sets of the types this FMU's variables never have: each refused by
/// [`no_such_type`].
macro_rules! no_such_types {
    ($($get:ident $set:ident $t:ty;)*) => {
        $(
            pub unsafe fn $get<M: Model>(
                instance: fmi3Instance,
                valueReferences: *const fmi3ValueReference,
                nValueReferences: usize,
                values: *mut $t,
                nValues: usize,
            ) -> fmi3Status {
                let _ = (values, nValues);
                // SAFETY: FMI 3.0's contract for `valueReferences`.
                unsafe { no_such_type::<M>(instance, stringify!($get), valueReferences, nValueReferences) }
            }

            pub unsafe fn $set<M: Model>(
                instance: fmi3Instance,
                valueReferences: *const fmi3ValueReference,
                nValueReferences: usize,
                values: *const $t,
                nValues: usize,
            ) -> fmi3Status {
                let _ = (values, nValues);
                // SAFETY: FMI 3.0's contract for `valueReferences`.
                unsafe { no_such_type::<M>(instance, stringify!($set), valueReferences, nValueReferences) }
            }
        )*
    };
}

no_such_types! {
    fmi3GetFloat32 fmi3SetFloat32 fmi3Float32;
    fmi3GetInt8 fmi3SetInt8 fmi3Int8;
    fmi3GetUInt8 fmi3SetUInt8 fmi3UInt8;
    fmi3GetInt16 fmi3SetInt16 fmi3Int16;
    fmi3GetUInt16 fmi3SetUInt16 fmi3UInt16;
    fmi3GetUInt32 fmi3SetUInt32 fmi3UInt32;
    fmi3GetInt64 fmi3SetInt64 fmi3Int64;
}

pub unsafe fn fmi3GetBinary<M: Model>(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    valueSizes: *mut usize,
    values: *mut fmi3Binary,
    nValues: usize,
) -> fmi3Status {
    let _ = (valueSizes, values, nValues);
    // SAFETY: FMI 3.0's contract for `valueReferences`.
    unsafe { no_such_type::<M>(instance, "fmi3GetBinary", valueReferences, nValueReferences) }
}

pub unsafe fn fmi3SetBinary<M: Model>(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    valueSizes: *const usize,
    values: *const fmi3Binary,
    nValues: usize,
) -> fmi3Status {
    let _ = (valueSizes, values, nValues);
    // SAFETY: FMI 3.0's contract for `valueReferences`.
    unsafe { no_such_type::<M>(instance, "fmi3SetBinary", valueReferences, nValueReferences) }
}

pub unsafe fn fmi3GetClock<M: Model>(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *mut fmi3Clock,
) -> fmi3Status {
    let _ = values;
    // SAFETY: FMI 3.0's contract for `valueReferences`.
    unsafe { no_such_type::<M>(instance, "fmi3GetClock", valueReferences, nValueReferences) }
}

pub unsafe fn fmi3SetClock<M: Model>(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *const fmi3Clock,
) -> fmi3Status {
    let _ = values;
    // SAFETY: FMI 3.0's contract for `valueReferences`.
    unsafe { no_such_type::<M>(instance, "fmi3SetClock", valueReferences, nValueReferences) }
}

/// Saves into `*FMUState`: a new state when it is NULL, else the given one (of this instance)
/// is overwritten.
pub unsafe fn fmi3GetFMUState<M: Model>(
    instance: fmi3Instance,
    FMUState: *mut fmi3FMUState,
) -> fmi3Status {
    // SAFETY: FMI 3.0's contract (as get_state's).
    unsafe { get_state::<M>(instance, "fmi3GetFMUState", FMUState) }
}

pub unsafe fn fmi3SetFMUState<M: Model>(
    instance: fmi3Instance,
    FMUState: fmi3FMUState,
) -> fmi3Status {
    // SAFETY: FMI 3.0's contract (as set_state's).
    unsafe { set_state::<M>(instance, "fmi3SetFMUState", FMUState) }
}

pub unsafe fn fmi3FreeFMUState<M: Model>(
    instance: fmi3Instance,
    FMUState: *mut fmi3FMUState,
) -> fmi3Status {
    // SAFETY: FMI 3.0's contract (as free_state's).
    unsafe { free_state::<M>(instance, "fmi3FreeFMUState", FMUState) }
}

pub unsafe fn fmi3SerializedFMUStateSize<M: Model>(
    instance: fmi3Instance,
    FMUState: fmi3FMUState,
    size: *mut usize,
) -> fmi3Status {
    // SAFETY: FMI 3.0's contract (as state_size's).
    unsafe { state_size::<M>(instance, "fmi3SerializedFMUStateSize", FMUState, size) }
}

pub unsafe fn fmi3SerializeFMUState<M: Model>(
    instance: fmi3Instance,
    FMUState: fmi3FMUState,
    serializedState: *mut fmi3Byte,
    size: usize,
) -> fmi3Status {
    // SAFETY: FMI 3.0's contract (as serialize's).
    unsafe {
        serialize::<M>(
            instance,
            "fmi3SerializeFMUState",
            FMUState,
            serializedState,
            size,
        )
    }
}

pub unsafe fn fmi3DeserializeFMUState<M: Model>(
    instance: fmi3Instance,
    serializedState: *const fmi3Byte,
    size: usize,
    FMUState: *mut fmi3FMUState,
) -> fmi3Status {
    // SAFETY: FMI 3.0's contract (as deserialize's).
    unsafe {
        deserialize::<M>(
            instance,
            "fmi3DeserializeFMUState",
            serializedState,
            size,
            FMUState,
        )
    }
}

/// Advances by `communicationStepSize` from `currentCommunicationPoint` with the inputs held;
/// never asks for event handling, never terminates early, never returns early. The four
/// outputs must be non-NULL; `*lastSuccessfulTime` is the instance's time after the call
/// (the step's start when it was discarded).
pub unsafe fn fmi3DoStep<M: Model>(
    instance: fmi3Instance,
    currentCommunicationPoint: fmi3Float64,
    communicationStepSize: fmi3Float64,
    noSetFMUStatePriorToCurrentPoint: fmi3Boolean,
    eventHandlingNeeded: *mut fmi3Boolean,
    terminateSimulation: *mut fmi3Boolean,
    earlyReturn: *mut fmi3Boolean,
    lastSuccessfulTime: *mut fmi3Float64,
) -> fmi3Status {
    let _ = noSetFMUStatePriorToCurrentPoint;
    // SAFETY: the host passes the four outputs valid for one write each (FMI 3.0's contract);
    // NULL is checked. Booleans are written as the bytes 0, valid C bools.
    unsafe {
        with::<M>(instance, "fmi3DoStep", |comp| {
            if eventHandlingNeeded.is_null()
                || terminateSimulation.is_null()
                || earlyReturn.is_null()
                || lastSuccessfulTime.is_null()
            {
                return comp.instance.error("fmi3DoStep: eventHandlingNeeded, terminateSimulation, earlyReturn and lastSuccessfulTime must not be NULL");
            }
            let s = comp
                .instance
                .do_step(currentCommunicationPoint, communicationStepSize);
            (eventHandlingNeeded as *mut u8).write(0);
            (terminateSimulation as *mut u8).write(0);
            (earlyReturn as *mut u8).write(0);
            lastSuccessfulTime.write(comp.instance.time());
            s
        })
    }
}

/// Refuses `function` on the live instance with `why`, logged.
unsafe fn refuse<M: Model>(
    instance: fmi3Instance,
    function: &'static str,
    why: &str,
) -> fmi3Status {
    with::<M>(instance, function, |comp| {
        comp.instance.error(&format!("{function}: {why}"))
    })
}

/// The functions this FMU exports and refuses with fmi3Error and a logged reason, the
/// arguments unread.
macro_rules! refused_functions {
    ($($name:ident($($arg:ident: $t:ty),*) $why:literal;)*) => {
        $(
            pub unsafe fn $name<M: Model>(instance: fmi3Instance, $($arg: $t),*) -> fmi3Status {
                let _ = ($($arg,)*);
                // SAFETY: only the handle is used, as `with` checks it.
                unsafe { refuse::<M>(instance, stringify!($name), $why) }
            }
        )*
    };
}

refused_functions! {
    fmi3EnterEventMode() "this FMU has no event mode (hasEventMode = false)";
    fmi3GetNumberOfVariableDependencies(valueReference: fmi3ValueReference, nDependencies: *mut usize) "not provided; modelDescription.xml lists the dependencies (providesPerElementDependencies = false)";
    fmi3GetVariableDependencies(dependent: fmi3ValueReference, elementIndicesOfDependent: *mut usize, independents: *mut fmi3ValueReference, elementIndicesOfIndependents: *mut usize, dependencyKinds: *mut fmi3DependencyKind, nDependencies: usize) "not provided; modelDescription.xml lists the dependencies (providesPerElementDependencies = false)";
    fmi3GetDirectionalDerivative(unknowns: *const fmi3ValueReference, nUnknowns: usize, knowns: *const fmi3ValueReference, nKnowns: usize, seed: *const fmi3Float64, nSeed: usize, sensitivity: *mut fmi3Float64, nSensitivity: usize) "not provided (providesDirectionalDerivatives = false)";
    fmi3GetAdjointDerivative(unknowns: *const fmi3ValueReference, nUnknowns: usize, knowns: *const fmi3ValueReference, nKnowns: usize, seed: *const fmi3Float64, nSeed: usize, sensitivity: *mut fmi3Float64, nSensitivity: usize) "not provided (providesAdjointDerivatives = false)";
    fmi3GetIntervalDecimal(valueReferences: *const fmi3ValueReference, nValueReferences: usize, intervals: *mut fmi3Float64, qualifiers: *mut fmi3IntervalQualifier) "this FMU has no clocks";
    fmi3GetIntervalFraction(valueReferences: *const fmi3ValueReference, nValueReferences: usize, counters: *mut fmi3UInt64, resolutions: *mut fmi3UInt64, qualifiers: *mut fmi3IntervalQualifier) "this FMU has no clocks";
    fmi3GetShiftDecimal(valueReferences: *const fmi3ValueReference, nValueReferences: usize, shifts: *mut fmi3Float64) "this FMU has no clocks";
    fmi3GetShiftFraction(valueReferences: *const fmi3ValueReference, nValueReferences: usize, counters: *mut fmi3UInt64, resolutions: *mut fmi3UInt64) "this FMU has no clocks";
    fmi3SetIntervalDecimal(valueReferences: *const fmi3ValueReference, nValueReferences: usize, intervals: *const fmi3Float64) "this FMU has no clocks";
    fmi3SetIntervalFraction(valueReferences: *const fmi3ValueReference, nValueReferences: usize, counters: *const fmi3UInt64, resolutions: *const fmi3UInt64) "this FMU has no clocks";
    fmi3SetShiftDecimal(valueReferences: *const fmi3ValueReference, nValueReferences: usize, shifts: *const fmi3Float64) "this FMU has no clocks";
    fmi3SetShiftFraction(valueReferences: *const fmi3ValueReference, nValueReferences: usize, counters: *const fmi3UInt64, resolutions: *const fmi3UInt64) "this FMU has no clocks";
    fmi3EvaluateDiscreteStates() "this FMU has no event mode (hasEventMode = false)";
    fmi3UpdateDiscreteStates(discreteStatesNeedUpdate: *mut fmi3Boolean, terminateSimulation: *mut fmi3Boolean, nominalsOfContinuousStatesChanged: *mut fmi3Boolean, valuesOfContinuousStatesChanged: *mut fmi3Boolean, nextEventTimeDefined: *mut fmi3Boolean, nextEventTime: *mut fmi3Float64) "this FMU has no event mode (hasEventMode = false)";
    fmi3EnterContinuousTimeMode() "this FMU is for Co-Simulation only";
    fmi3CompletedIntegratorStep(noSetFMUStatePriorToCurrentPoint: fmi3Boolean, enterEventMode: *mut fmi3Boolean, terminateSimulation: *mut fmi3Boolean) "this FMU is for Co-Simulation only";
    fmi3SetTime(time: fmi3Float64) "this FMU is for Co-Simulation only";
    fmi3SetContinuousStates(continuousStates: *const fmi3Float64, nContinuousStates: usize) "this FMU is for Co-Simulation only";
    fmi3GetContinuousStateDerivatives(derivatives: *mut fmi3Float64, nContinuousStates: usize) "this FMU is for Co-Simulation only";
    fmi3GetEventIndicators(eventIndicators: *mut fmi3Float64, nEventIndicators: usize) "this FMU is for Co-Simulation only";
    fmi3GetContinuousStates(continuousStates: *mut fmi3Float64, nContinuousStates: usize) "this FMU is for Co-Simulation only";
    fmi3GetNominalsOfContinuousStates(nominals: *mut fmi3Float64, nContinuousStates: usize) "this FMU is for Co-Simulation only";
    fmi3GetNumberOfEventIndicators(nEventIndicators: *mut usize) "this FMU is for Co-Simulation only";
    fmi3GetNumberOfContinuousStates(nContinuousStates: *mut usize) "this FMU is for Co-Simulation only";
    fmi3EnterStepMode() "this FMU has no event mode (hasEventMode = false): it is in step mode from fmi3ExitInitializationMode on";
    fmi3GetOutputDerivatives(valueReferences: *const fmi3ValueReference, nValueReferences: usize, orders: *const fmi3Int32, values: *mut fmi3Float64, nValues: usize) "not provided (maxOutputDerivativeOrder = 0)";
    fmi3ActivateModelPartition(clockReference: fmi3ValueReference, activationTime: fmi3Float64) "this FMU is for Co-Simulation only";
}

/// Exports the FMI 3.0 functions of the model `$model` from the crate that invokes it, a
/// cdylib: `#[no_mangle]` wrappers over this module's generic functions, in a module `fmi3`.
/// Invoke it once, in a crate no other links (and never beside [`export_fmi2!`](crate::export_fmi2):
/// an FMU's binary is of one version). The table below is also what the header test hands
/// cbindgen (`include/esaa_fmu3.h`).
#[macro_export]
macro_rules! export_fmi3 {
    ($model:ty) => {
        /// The model these functions serve.
        type Fmi3Model = $model;

        /// The FMI 3.0 functions (`esaa_fmi_export::export_fmi3!`).
        #[allow(unsafe_code, non_snake_case, clippy::missing_safety_doc, clippy::too_many_arguments)]
        pub mod fmi3 {
            use $crate::abi3::*;
            type M = super::Fmi3Model;

            #[no_mangle]
            pub extern "C" fn fmi3GetVersion() -> *const ::std::ffi::c_char {
                $crate::abi3::fmi3GetVersion()
            }

            $crate::export_fmi3! { @functions
            fmi3SetDebugLogging(instance: fmi3Instance, loggingOn: fmi3Boolean, nCategories: usize, categories: *const fmi3String) -> fmi3Status;
            fmi3InstantiateModelExchange(instanceName: fmi3String, instantiationToken: fmi3String, resourcePath: fmi3String, visible: fmi3Boolean, loggingOn: fmi3Boolean, instanceEnvironment: fmi3InstanceEnvironment, logMessage: fmi3LogMessageCallback) -> fmi3Instance;
            fmi3InstantiateCoSimulation(instanceName: fmi3String, instantiationToken: fmi3String, resourcePath: fmi3String, visible: fmi3Boolean, loggingOn: fmi3Boolean, eventModeUsed: fmi3Boolean, earlyReturnAllowed: fmi3Boolean, requiredIntermediateVariables: *const fmi3ValueReference, nRequiredIntermediateVariables: usize, instanceEnvironment: fmi3InstanceEnvironment, logMessage: fmi3LogMessageCallback, intermediateUpdate: fmi3IntermediateUpdateCallback) -> fmi3Instance;
            fmi3InstantiateScheduledExecution(instanceName: fmi3String, instantiationToken: fmi3String, resourcePath: fmi3String, visible: fmi3Boolean, loggingOn: fmi3Boolean, instanceEnvironment: fmi3InstanceEnvironment, logMessage: fmi3LogMessageCallback, clockUpdate: fmi3ClockUpdateCallback, lockPreemption: fmi3LockPreemptionCallback, unlockPreemption: fmi3UnlockPreemptionCallback) -> fmi3Instance;
            fmi3FreeInstance(instance: fmi3Instance) -> ();
            fmi3EnterInitializationMode(instance: fmi3Instance, toleranceDefined: fmi3Boolean, tolerance: fmi3Float64, startTime: fmi3Float64, stopTimeDefined: fmi3Boolean, stopTime: fmi3Float64) -> fmi3Status;
            fmi3ExitInitializationMode(instance: fmi3Instance) -> fmi3Status;
            fmi3EnterEventMode(instance: fmi3Instance) -> fmi3Status;
            fmi3Terminate(instance: fmi3Instance) -> fmi3Status;
            fmi3Reset(instance: fmi3Instance) -> fmi3Status;
            fmi3GetFloat32(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize, values: *mut fmi3Float32, nValues: usize) -> fmi3Status;
            fmi3GetFloat64(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize, values: *mut fmi3Float64, nValues: usize) -> fmi3Status;
            fmi3GetInt8(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize, values: *mut fmi3Int8, nValues: usize) -> fmi3Status;
            fmi3GetUInt8(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize, values: *mut fmi3UInt8, nValues: usize) -> fmi3Status;
            fmi3GetInt16(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize, values: *mut fmi3Int16, nValues: usize) -> fmi3Status;
            fmi3GetUInt16(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize, values: *mut fmi3UInt16, nValues: usize) -> fmi3Status;
            fmi3GetInt32(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize, values: *mut fmi3Int32, nValues: usize) -> fmi3Status;
            fmi3GetUInt32(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize, values: *mut fmi3UInt32, nValues: usize) -> fmi3Status;
            fmi3GetInt64(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize, values: *mut fmi3Int64, nValues: usize) -> fmi3Status;
            fmi3GetUInt64(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize, values: *mut fmi3UInt64, nValues: usize) -> fmi3Status;
            fmi3GetBoolean(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize, values: *mut fmi3Boolean, nValues: usize) -> fmi3Status;
            fmi3GetString(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize, values: *mut fmi3String, nValues: usize) -> fmi3Status;
            fmi3GetBinary(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize, valueSizes: *mut usize, values: *mut fmi3Binary, nValues: usize) -> fmi3Status;
            fmi3GetClock(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize, values: *mut fmi3Clock) -> fmi3Status;
            fmi3SetFloat32(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize, values: *const fmi3Float32, nValues: usize) -> fmi3Status;
            fmi3SetFloat64(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize, values: *const fmi3Float64, nValues: usize) -> fmi3Status;
            fmi3SetInt8(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize, values: *const fmi3Int8, nValues: usize) -> fmi3Status;
            fmi3SetUInt8(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize, values: *const fmi3UInt8, nValues: usize) -> fmi3Status;
            fmi3SetInt16(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize, values: *const fmi3Int16, nValues: usize) -> fmi3Status;
            fmi3SetUInt16(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize, values: *const fmi3UInt16, nValues: usize) -> fmi3Status;
            fmi3SetInt32(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize, values: *const fmi3Int32, nValues: usize) -> fmi3Status;
            fmi3SetUInt32(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize, values: *const fmi3UInt32, nValues: usize) -> fmi3Status;
            fmi3SetInt64(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize, values: *const fmi3Int64, nValues: usize) -> fmi3Status;
            fmi3SetUInt64(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize, values: *const fmi3UInt64, nValues: usize) -> fmi3Status;
            fmi3SetBoolean(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize, values: *const fmi3Boolean, nValues: usize) -> fmi3Status;
            fmi3SetString(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize, values: *const fmi3String, nValues: usize) -> fmi3Status;
            fmi3SetBinary(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize, valueSizes: *const usize, values: *const fmi3Binary, nValues: usize) -> fmi3Status;
            fmi3SetClock(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize, values: *const fmi3Clock) -> fmi3Status;
            fmi3GetNumberOfVariableDependencies(instance: fmi3Instance, valueReference: fmi3ValueReference, nDependencies: *mut usize) -> fmi3Status;
            fmi3GetVariableDependencies(instance: fmi3Instance, dependent: fmi3ValueReference, elementIndicesOfDependent: *mut usize, independents: *mut fmi3ValueReference, elementIndicesOfIndependents: *mut usize, dependencyKinds: *mut fmi3DependencyKind, nDependencies: usize) -> fmi3Status;
            fmi3GetFMUState(instance: fmi3Instance, FMUState: *mut fmi3FMUState) -> fmi3Status;
            fmi3SetFMUState(instance: fmi3Instance, FMUState: fmi3FMUState) -> fmi3Status;
            fmi3FreeFMUState(instance: fmi3Instance, FMUState: *mut fmi3FMUState) -> fmi3Status;
            fmi3SerializedFMUStateSize(instance: fmi3Instance, FMUState: fmi3FMUState, size: *mut usize) -> fmi3Status;
            fmi3SerializeFMUState(instance: fmi3Instance, FMUState: fmi3FMUState, serializedState: *mut fmi3Byte, size: usize) -> fmi3Status;
            fmi3DeserializeFMUState(instance: fmi3Instance, serializedState: *const fmi3Byte, size: usize, FMUState: *mut fmi3FMUState) -> fmi3Status;
            fmi3GetDirectionalDerivative(instance: fmi3Instance, unknowns: *const fmi3ValueReference, nUnknowns: usize, knowns: *const fmi3ValueReference, nKnowns: usize, seed: *const fmi3Float64, nSeed: usize, sensitivity: *mut fmi3Float64, nSensitivity: usize) -> fmi3Status;
            fmi3GetAdjointDerivative(instance: fmi3Instance, unknowns: *const fmi3ValueReference, nUnknowns: usize, knowns: *const fmi3ValueReference, nKnowns: usize, seed: *const fmi3Float64, nSeed: usize, sensitivity: *mut fmi3Float64, nSensitivity: usize) -> fmi3Status;
            fmi3EnterConfigurationMode(instance: fmi3Instance) -> fmi3Status;
            fmi3ExitConfigurationMode(instance: fmi3Instance) -> fmi3Status;
            fmi3GetIntervalDecimal(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize, intervals: *mut fmi3Float64, qualifiers: *mut fmi3IntervalQualifier) -> fmi3Status;
            fmi3GetIntervalFraction(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize, counters: *mut fmi3UInt64, resolutions: *mut fmi3UInt64, qualifiers: *mut fmi3IntervalQualifier) -> fmi3Status;
            fmi3GetShiftDecimal(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize, shifts: *mut fmi3Float64) -> fmi3Status;
            fmi3GetShiftFraction(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize, counters: *mut fmi3UInt64, resolutions: *mut fmi3UInt64) -> fmi3Status;
            fmi3SetIntervalDecimal(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize, intervals: *const fmi3Float64) -> fmi3Status;
            fmi3SetIntervalFraction(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize, counters: *const fmi3UInt64, resolutions: *const fmi3UInt64) -> fmi3Status;
            fmi3SetShiftDecimal(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize, shifts: *const fmi3Float64) -> fmi3Status;
            fmi3SetShiftFraction(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize, counters: *const fmi3UInt64, resolutions: *const fmi3UInt64) -> fmi3Status;
            fmi3EvaluateDiscreteStates(instance: fmi3Instance) -> fmi3Status;
            fmi3UpdateDiscreteStates(instance: fmi3Instance, discreteStatesNeedUpdate: *mut fmi3Boolean, terminateSimulation: *mut fmi3Boolean, nominalsOfContinuousStatesChanged: *mut fmi3Boolean, valuesOfContinuousStatesChanged: *mut fmi3Boolean, nextEventTimeDefined: *mut fmi3Boolean, nextEventTime: *mut fmi3Float64) -> fmi3Status;
            fmi3EnterContinuousTimeMode(instance: fmi3Instance) -> fmi3Status;
            fmi3CompletedIntegratorStep(instance: fmi3Instance, noSetFMUStatePriorToCurrentPoint: fmi3Boolean, enterEventMode: *mut fmi3Boolean, terminateSimulation: *mut fmi3Boolean) -> fmi3Status;
            fmi3SetTime(instance: fmi3Instance, time: fmi3Float64) -> fmi3Status;
            fmi3SetContinuousStates(instance: fmi3Instance, continuousStates: *const fmi3Float64, nContinuousStates: usize) -> fmi3Status;
            fmi3GetContinuousStateDerivatives(instance: fmi3Instance, derivatives: *mut fmi3Float64, nContinuousStates: usize) -> fmi3Status;
            fmi3GetEventIndicators(instance: fmi3Instance, eventIndicators: *mut fmi3Float64, nEventIndicators: usize) -> fmi3Status;
            fmi3GetContinuousStates(instance: fmi3Instance, continuousStates: *mut fmi3Float64, nContinuousStates: usize) -> fmi3Status;
            fmi3GetNominalsOfContinuousStates(instance: fmi3Instance, nominals: *mut fmi3Float64, nContinuousStates: usize) -> fmi3Status;
            fmi3GetNumberOfEventIndicators(instance: fmi3Instance, nEventIndicators: *mut usize) -> fmi3Status;
            fmi3GetNumberOfContinuousStates(instance: fmi3Instance, nContinuousStates: *mut usize) -> fmi3Status;
            fmi3EnterStepMode(instance: fmi3Instance) -> fmi3Status;
            fmi3GetOutputDerivatives(instance: fmi3Instance, valueReferences: *const fmi3ValueReference, nValueReferences: usize, orders: *const fmi3Int32, values: *mut fmi3Float64, nValues: usize) -> fmi3Status;
            fmi3DoStep(instance: fmi3Instance, currentCommunicationPoint: fmi3Float64, communicationStepSize: fmi3Float64, noSetFMUStatePriorToCurrentPoint: fmi3Boolean, eventHandlingNeeded: *mut fmi3Boolean, terminateSimulation: *mut fmi3Boolean, earlyReturn: *mut fmi3Boolean, lastSuccessfulTime: *mut fmi3Float64) -> fmi3Status;
            fmi3ActivateModelPartition(instance: fmi3Instance, clockReference: fmi3ValueReference, activationTime: fmi3Float64) -> fmi3Status;
            }
        }
    };
    (@functions $($name:ident($($arg:ident: $t:ty),*) -> $r:ty;)*) => {
        $(
            #[no_mangle]
            pub unsafe extern "C" fn $name($($arg: $t),*) -> $r {
                // SAFETY: the host's FMI 3.0 contract, which the generic function relies on.
                unsafe { $crate::abi3::$name::<M>($($arg),*) }
            }
        )*
    };
}
