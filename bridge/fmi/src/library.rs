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
    ($($name:ident: fn($($arg:ty),*) $(-> $ret:ty)?;)*) => {
        /// The names of every FMI 2.0 function a Co-Simulation binary exports (the common
        /// ones, then co-simulation's): what [`Api::load`] resolves.
        pub const FUNCTIONS: &[&str] = &[$(stringify!($name)),*];

        /// The functions of the binary, with the library kept alive beside them.
        pub struct Api {
            _lib: Library,
            $(pub $name: unsafe extern "C" fn($($arg),*) $(-> $ret)?,)*
        }

        impl Api {
            /// Loads `path` and resolves every function a Co-Simulation master calls; a missing
            /// one is an error naming it.
            pub fn load(path: &Path) -> Result<Self, LoadError> {
                // SAFETY: loading runs the library's initialisers, as any FMI host must; each
                // symbol is given the signature of the FMI 2.0 standard.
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

/// The functions of FMI 3.0's common and Co-Simulation API, which a 3.0 Co-Simulation FMU
/// exports (a packager checks a library for them without loading it).
pub const FUNCTIONS3: &[&str] = &[
    "fmi3GetVersion",
    "fmi3SetDebugLogging",
    "fmi3InstantiateCoSimulation",
    "fmi3FreeInstance",
    "fmi3EnterInitializationMode",
    "fmi3ExitInitializationMode",
    "fmi3EnterEventMode",
    "fmi3Terminate",
    "fmi3Reset",
    "fmi3GetFloat32",
    "fmi3GetFloat64",
    "fmi3GetInt8",
    "fmi3GetUInt8",
    "fmi3GetInt16",
    "fmi3GetUInt16",
    "fmi3GetInt32",
    "fmi3GetUInt32",
    "fmi3GetInt64",
    "fmi3GetUInt64",
    "fmi3GetBoolean",
    "fmi3GetString",
    "fmi3GetBinary",
    "fmi3GetClock",
    "fmi3SetFloat32",
    "fmi3SetFloat64",
    "fmi3SetInt8",
    "fmi3SetUInt8",
    "fmi3SetInt16",
    "fmi3SetUInt16",
    "fmi3SetInt32",
    "fmi3SetUInt32",
    "fmi3SetInt64",
    "fmi3SetUInt64",
    "fmi3SetBoolean",
    "fmi3SetString",
    "fmi3SetBinary",
    "fmi3SetClock",
    "fmi3GetNumberOfVariableDependencies",
    "fmi3GetVariableDependencies",
    "fmi3GetFMUState",
    "fmi3SetFMUState",
    "fmi3FreeFMUState",
    "fmi3SerializedFMUStateSize",
    "fmi3SerializeFMUState",
    "fmi3DeserializeFMUState",
    "fmi3GetDirectionalDerivative",
    "fmi3GetAdjointDerivative",
    "fmi3EnterConfigurationMode",
    "fmi3ExitConfigurationMode",
    "fmi3GetIntervalDecimal",
    "fmi3GetIntervalFraction",
    "fmi3GetShiftDecimal",
    "fmi3GetShiftFraction",
    "fmi3SetIntervalDecimal",
    "fmi3SetIntervalFraction",
    "fmi3SetShiftDecimal",
    "fmi3SetShiftFraction",
    "fmi3EvaluateDiscreteStates",
    "fmi3UpdateDiscreteStates",
    "fmi3EnterStepMode",
    "fmi3GetOutputDerivatives",
    "fmi3DoStep",
];
