//! The symbol table of an FMI 2.0 Co-Simulation binary, resolved once with libloading: every
//! function of the standard's common and Co-Simulation API (an FMU must export them all, even
//! those it does not support). The FMU's own ABI tests load it through this same table.
#![allow(non_snake_case)]

use libloading::Library;
use std::ffi::{c_char, c_int, c_void};
use std::path::Path;

pub type Component = *mut c_void;
pub type Status = c_int;
pub type FmuState = *mut c_void;

/// fmi2CallbackLogger: (environment, instance name, status, category, format, ...).
pub type Logger =
    unsafe extern "C" fn(*mut c_void, *const c_char, Status, *const c_char, *const c_char, ...);

#[repr(C)]
pub struct CallbackFunctions {
    pub logger: Option<Logger>,
    pub allocate_memory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    pub free_memory: Option<unsafe extern "C" fn(*mut c_void)>,
    pub step_finished: *const c_void,
    pub component_environment: *mut c_void,
}

/// Why an FMU's binary could not be used.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    /// The library does not load (another platform, a missing dependency).
    #[error("{}: {reason}", .path.display())]
    Open {
        path: std::path::PathBuf,
        reason: String,
    },
    /// It loads but lacks a function every FMI 2.0 Co-Simulation FMU exports.
    #[error("{}: missing FMI function {function}: {reason}", .path.display())]
    Missing {
        path: std::path::PathBuf,
        function: &'static str,
        reason: String,
    },
}

macro_rules! api {
    ($version:literal $functions:ident $api:ident; $($name:ident: fn($($arg:ty),*) $(-> $ret:ty)?;)*) => {
        #[doc = concat!("The names of every FMI ", $version, " function a Co-Simulation binary exports (the common")]
        #[doc = concat!("ones, then co-simulation's): what [`", stringify!($api), "::load`] resolves.")]
        pub const $functions: &[&str] = &[$(stringify!($name)),*];

        #[doc = concat!("The FMI ", $version, " functions of the binary, with the library kept alive beside them.")]
        pub struct $api {
            _lib: Library,
            $(pub $name: unsafe extern "C" fn($($arg),*) $(-> $ret)?,)*
        }

        impl $api {
            /// Loads `path` and resolves every function a Co-Simulation master calls; a missing
            /// one is an error naming it.
            pub fn load(path: &Path) -> Result<Self, LoadError> {
                // SAFETY: loading runs the library's initialisers, as any FMI host must; each
                // symbol is given the signature of its version of the standard.
                unsafe {
                    let lib = Library::new(path).map_err(|e| LoadError::Open {
                        path: path.into(),
                        reason: e.to_string(),
                    })?;
                    $(
                        let $name = *lib
                            .get::<unsafe extern "C" fn($($arg),*) $(-> $ret)?>(concat!(stringify!($name), "\0").as_bytes())
                            .map_err(|e| LoadError::Missing {
                                path: path.into(),
                                function: stringify!($name),
                                reason: e.to_string(),
                            })?;
                    )*
                    Ok(Self { _lib: lib, $($name,)* })
                }
            }
        }
    };
}

api! {
    "2.0" FUNCTIONS Api;
    fmi2GetTypesPlatform: fn() -> *const c_char;
    fmi2GetVersion: fn() -> *const c_char;
    fmi2SetDebugLogging: fn(Component, c_int, usize, *const *const c_char) -> Status;
    fmi2Instantiate: fn(*const c_char, c_int, *const c_char, *const c_char, *const CallbackFunctions, c_int, c_int) -> Component;
    fmi2FreeInstance: fn(Component);
    fmi2SetupExperiment: fn(Component, c_int, f64, f64, c_int, f64) -> Status;
    fmi2EnterInitializationMode: fn(Component) -> Status;
    fmi2ExitInitializationMode: fn(Component) -> Status;
    fmi2Terminate: fn(Component) -> Status;
    fmi2Reset: fn(Component) -> Status;
    fmi2GetReal: fn(Component, *const u32, usize, *mut f64) -> Status;
    fmi2SetReal: fn(Component, *const u32, usize, *const f64) -> Status;
    fmi2GetInteger: fn(Component, *const u32, usize, *mut c_int) -> Status;
    fmi2SetInteger: fn(Component, *const u32, usize, *const c_int) -> Status;
    fmi2GetBoolean: fn(Component, *const u32, usize, *mut c_int) -> Status;
    fmi2SetBoolean: fn(Component, *const u32, usize, *const c_int) -> Status;
    fmi2GetString: fn(Component, *const u32, usize, *mut *const c_char) -> Status;
    fmi2SetString: fn(Component, *const u32, usize, *const *const c_char) -> Status;
    fmi2GetFMUstate: fn(Component, *mut FmuState) -> Status;
    fmi2SetFMUstate: fn(Component, FmuState) -> Status;
    fmi2FreeFMUstate: fn(Component, *mut FmuState) -> Status;
    fmi2SerializedFMUstateSize: fn(Component, FmuState, *mut usize) -> Status;
    fmi2SerializeFMUstate: fn(Component, FmuState, *mut c_char, usize) -> Status;
    fmi2DeSerializeFMUstate: fn(Component, *const c_char, usize, *mut FmuState) -> Status;
    fmi2GetDirectionalDerivative: fn(Component, *const u32, usize, *const u32, usize, *const f64, *mut f64) -> Status;
    fmi2SetRealInputDerivatives: fn(Component, *const u32, usize, *const c_int, *const f64) -> Status;
    fmi2GetRealOutputDerivatives: fn(Component, *const u32, usize, *const c_int, *mut f64) -> Status;
    fmi2DoStep: fn(Component, f64, f64, c_int) -> Status;
    fmi2CancelStep: fn(Component) -> Status;
    fmi2GetStatus: fn(Component, c_int, *mut Status) -> Status;
    fmi2GetRealStatus: fn(Component, c_int, *mut f64) -> Status;
    fmi2GetIntegerStatus: fn(Component, c_int, *mut c_int) -> Status;
    fmi2GetBooleanStatus: fn(Component, c_int, *mut c_int) -> Status;
    fmi2GetStringStatus: fn(Component, c_int, *mut *const c_char) -> Status;
}

/// Loads `path` with its symbols global, before an FMU whose binary needs them but does not
/// link them (a pythonfmu FMU and libpython). Unloaded when the value is dropped.
pub fn preload(path: &Path) -> Result<libloading::os::unix::Library, libloading::Error> {
    use libloading::os::unix::{Library, RTLD_GLOBAL, RTLD_NOW};
    // SAFETY: a library the user names for this FMU; loading runs its initialisers, as loading
    // any FMU's binary does.
    unsafe { Library::open(Some(path), RTLD_NOW | RTLD_GLOBAL) }
}

/// Whether an error loading an FMU's binary is a pythonfmu binary's missing libpython: such a
/// binary links none and takes the host's, which a host that is not Python must [`preload`].
pub fn wants_libpython(error: &str) -> bool {
    error.contains("undefined symbol: _Py") || error.contains("undefined symbol: Py")
}

/// fmi3LogMessageCallback: (environment, status, category, message).
pub type LogMessage = unsafe extern "C" fn(*mut c_void, Status, *const c_char, *const c_char);

// FMI 3.0's common and Co-Simulation functions, which a 3.0 Co-Simulation FMU exports (a
// packager checks a library for them without loading it). fmi3Boolean is C's bool: one byte.
api! {
    "3.0" FUNCTIONS3 Api3;
    fmi3GetVersion: fn() -> *const c_char;
    fmi3SetDebugLogging: fn(Component, bool, usize, *const *const c_char) -> Status;
    fmi3InstantiateCoSimulation: fn(*const c_char, *const c_char, *const c_char, bool, bool, bool, bool, *const u32, usize, *mut c_void, Option<LogMessage>, *const c_void) -> Component;
    fmi3FreeInstance: fn(Component);
    fmi3EnterInitializationMode: fn(Component, bool, f64, f64, bool, f64) -> Status;
    fmi3ExitInitializationMode: fn(Component) -> Status;
    fmi3EnterEventMode: fn(Component) -> Status;
    fmi3Terminate: fn(Component) -> Status;
    fmi3Reset: fn(Component) -> Status;
    fmi3GetFloat32: fn(Component, *const u32, usize, *mut f32, usize) -> Status;
    fmi3GetFloat64: fn(Component, *const u32, usize, *mut f64, usize) -> Status;
    fmi3GetInt8: fn(Component, *const u32, usize, *mut i8, usize) -> Status;
    fmi3GetUInt8: fn(Component, *const u32, usize, *mut u8, usize) -> Status;
    fmi3GetInt16: fn(Component, *const u32, usize, *mut i16, usize) -> Status;
    fmi3GetUInt16: fn(Component, *const u32, usize, *mut u16, usize) -> Status;
    fmi3GetInt32: fn(Component, *const u32, usize, *mut i32, usize) -> Status;
    fmi3GetUInt32: fn(Component, *const u32, usize, *mut u32, usize) -> Status;
    fmi3GetInt64: fn(Component, *const u32, usize, *mut i64, usize) -> Status;
    fmi3GetUInt64: fn(Component, *const u32, usize, *mut u64, usize) -> Status;
    fmi3GetBoolean: fn(Component, *const u32, usize, *mut bool, usize) -> Status;
    fmi3GetString: fn(Component, *const u32, usize, *mut *const c_char, usize) -> Status;
    fmi3GetBinary: fn(Component, *const u32, usize, *mut usize, *mut *const u8, usize) -> Status;
    fmi3GetClock: fn(Component, *const u32, usize, *mut bool) -> Status;
    fmi3SetFloat32: fn(Component, *const u32, usize, *const f32, usize) -> Status;
    fmi3SetFloat64: fn(Component, *const u32, usize, *const f64, usize) -> Status;
    fmi3SetInt8: fn(Component, *const u32, usize, *const i8, usize) -> Status;
    fmi3SetUInt8: fn(Component, *const u32, usize, *const u8, usize) -> Status;
    fmi3SetInt16: fn(Component, *const u32, usize, *const i16, usize) -> Status;
    fmi3SetUInt16: fn(Component, *const u32, usize, *const u16, usize) -> Status;
    fmi3SetInt32: fn(Component, *const u32, usize, *const i32, usize) -> Status;
    fmi3SetUInt32: fn(Component, *const u32, usize, *const u32, usize) -> Status;
    fmi3SetInt64: fn(Component, *const u32, usize, *const i64, usize) -> Status;
    fmi3SetUInt64: fn(Component, *const u32, usize, *const u64, usize) -> Status;
    fmi3SetBoolean: fn(Component, *const u32, usize, *const bool, usize) -> Status;
    fmi3SetString: fn(Component, *const u32, usize, *const *const c_char, usize) -> Status;
    fmi3SetBinary: fn(Component, *const u32, usize, *const usize, *const *const u8, usize) -> Status;
    fmi3SetClock: fn(Component, *const u32, usize, *const bool) -> Status;
    fmi3GetNumberOfVariableDependencies: fn(Component, u32, *mut usize) -> Status;
    fmi3GetVariableDependencies: fn(Component, u32, *mut usize, *mut u32, *mut usize, *mut c_int, usize) -> Status;
    fmi3GetFMUState: fn(Component, *mut FmuState) -> Status;
    fmi3SetFMUState: fn(Component, FmuState) -> Status;
    fmi3FreeFMUState: fn(Component, *mut FmuState) -> Status;
    fmi3SerializedFMUStateSize: fn(Component, FmuState, *mut usize) -> Status;
    fmi3SerializeFMUState: fn(Component, FmuState, *mut u8, usize) -> Status;
    fmi3DeserializeFMUState: fn(Component, *const u8, usize, *mut FmuState) -> Status;
    fmi3GetDirectionalDerivative: fn(Component, *const u32, usize, *const u32, usize, *const f64, usize, *mut f64, usize) -> Status;
    fmi3GetAdjointDerivative: fn(Component, *const u32, usize, *const u32, usize, *const f64, usize, *mut f64, usize) -> Status;
    fmi3EnterConfigurationMode: fn(Component) -> Status;
    fmi3ExitConfigurationMode: fn(Component) -> Status;
    fmi3GetIntervalDecimal: fn(Component, *const u32, usize, *mut f64, *mut c_int) -> Status;
    fmi3GetIntervalFraction: fn(Component, *const u32, usize, *mut u64, *mut u64, *mut c_int) -> Status;
    fmi3GetShiftDecimal: fn(Component, *const u32, usize, *mut f64) -> Status;
    fmi3GetShiftFraction: fn(Component, *const u32, usize, *mut u64, *mut u64) -> Status;
    fmi3SetIntervalDecimal: fn(Component, *const u32, usize, *const f64) -> Status;
    fmi3SetIntervalFraction: fn(Component, *const u32, usize, *const u64, *const u64) -> Status;
    fmi3SetShiftDecimal: fn(Component, *const u32, usize, *const f64) -> Status;
    fmi3SetShiftFraction: fn(Component, *const u32, usize, *const u64, *const u64) -> Status;
    fmi3EvaluateDiscreteStates: fn(Component) -> Status;
    fmi3UpdateDiscreteStates: fn(Component, *mut bool, *mut bool, *mut bool, *mut bool, *mut bool, *mut f64) -> Status;
    fmi3EnterStepMode: fn(Component) -> Status;
    fmi3GetOutputDerivatives: fn(Component, *const u32, usize, *const i32, *mut f64, usize) -> Status;
    fmi3DoStep: fn(Component, f64, f64, bool, *mut bool, *mut bool, *mut bool, *mut f64) -> Status;
}
