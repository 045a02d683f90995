//! A safe, typed FMI 2.0 or 3.0 Co-Simulation instance over any FMU's binary (the version its
//! description names): raw statuses become results carrying the FMU's own logged reason, every
//! array is length-checked before the call, and the lifecycle ends by itself: terminate (when
//! initialised) and free on drop. Warnings go to the `log` facade with what the FMU logged.
//! The same calls drive both versions; [`Access`] reads and writes scalars that may be
//! elements of FMI 3.0 arrays.

use super::archive::Fmu;
use super::library::{Api, Api3, CallbackFunctions, Component, Status};
use super::schema::ScalarVariable;
use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::sync::{Arc, Mutex};

/// A refused or failed FMI call.
#[derive(Debug, thiserror::Error)]
pub enum FmiError {
    #[error("{function} returned {}{}", status.named(function), if log.is_empty() { String::new() } else { format!(": {log}") })]
    Call {
        function: &'static str,
        status: Returned,
        /// What the FMU logged during the call.
        log: String,
    },
    #[error(transparent)]
    Load(#[from] crate::library::LoadError),
    /// A name, GUID or resource URI that C cannot carry (it holds a NUL).
    #[error("{0:?} contains a NUL")]
    Nul(String),
    /// The FMU ended the simulation in a step (FMI 2.0: fmi2Discard with fmi2Terminated;
    /// 3.0: terminateSimulation), at `at`: its last successful time (2.0) or the step's end
    /// (3.0), as fmpy records it.
    #[error("{function}: the FMU ended the simulation at t = {at}")]
    Terminated { function: &'static str, at: f64 },
    /// A type [`Instance::get_numbers`] does not read.
    #[error("variables of type {0} are not read by this importer")]
    Type(String),
    /// A write through an [`Access`] that leaves part of an FMI 3.0 array out (an array is
    /// written whole).
    #[error(
        "an FMI 3.0 array is written whole: the scalars to set leave some of its elements out"
    )]
    Partial,
    #[error("{function}: {references} value references but {values} values")]
    Length {
        function: &'static str,
        references: usize,
        values: usize,
    },
}

fn lengths(function: &'static str, references: usize, values: usize) -> Result<(), FmiError> {
    if references == values {
        Ok(())
    } else {
        Err(FmiError::Length {
            function,
            references,
            values,
        })
    }
}

/// What an FMI function answered: an fmi2Status, or NULL from fmi2Instantiate.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Returned {
    Ok,
    Warning,
    Discard,
    Error,
    Fatal,
    Pending,
    /// fmi2Instantiate returned no instance.
    Null,
    /// A value FMI 2.0 does not define.
    Unknown(c_int),
}

impl Returned {
    fn of(s: Status) -> Self {
        match s {
            0 => Self::Ok,
            1 => Self::Warning,
            2 => Self::Discard,
            3 => Self::Error,
            4 => Self::Fatal,
            5 => Self::Pending,
            other => Self::Unknown(other),
        }
    }
}

impl Returned {
    /// As FMI names it in the version of `function` (fmi3OK for an fmi3 function).
    pub fn named(&self, function: &str) -> String {
        let name = self.to_string();
        match function.strip_prefix("fmi3") {
            Some(_) => name.replacen("fmi2", "fmi3", 1),
            None => name,
        }
    }
}

impl std::fmt::Display for Returned {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Ok => f.write_str("fmi2OK"),
            Self::Warning => f.write_str("fmi2Warning"),
            Self::Discard => f.write_str("fmi2Discard"),
            Self::Error => f.write_str("fmi2Error"),
            Self::Fatal => f.write_str("fmi2Fatal"),
            Self::Pending => f.write_str("fmi2Pending"),
            Self::Null => f.write_str("NULL"),
            Self::Unknown(s) => write!(f, "an unknown status ({s})"),
        }
    }
}

extern "C" {
    /// The C shim (logger.c): formats the variadic message and calls `LogEnv::sink`.
    fn esaa_fmi2_logger(
        env: *mut c_void,
        instance: *const c_char,
        status: Status,
        category: *const c_char,
        fmt: *const c_char,
        ...
    );
}

/// What the shim gets as componentEnvironment; the layout matches `esaa_log_env` in logger.c.
#[repr(C)]
struct LogEnv {
    sink: extern "C" fn(*mut c_void, Status, *const c_char, *const c_char),
    ctx: *const Messages,
}

/// Messages logged by the FMU since the last call started: (status, category, message).
type Messages = Mutex<Vec<(Status, String, String)>>;

extern "C" fn sink(
    ctx: *mut c_void,
    status: Status,
    category: *const c_char,
    message: *const c_char,
) {
    let _ = std::panic::catch_unwind(|| {
        // SAFETY: ctx is the Messages this instance owns; the strings are the shim's, valid for
        // the call.
        let messages = unsafe { &*(ctx as *const Messages) };
        let text = |p: *const c_char| {
            // SAFETY: the logger's strings are NUL-terminated and valid for the call (FMI 2.0
            // 2.1.5); the shim never passes NULL.
            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
        };
        if let Ok(mut m) = messages.lock() {
            m.push((status, text(category), text(message)));
        }
    });
}

/// The binary's functions, of the FMU's version (boxed: one instance holds one table).
enum Functions {
    V2(Box<Api>),
    V3(Box<Api3>),
}

/// A value of any numeric type FMI has (integers of every width fit an i128).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Number {
    F32(f32),
    F64(f64),
    Int(i128),
    Bool(bool),
}

/// Scalars to read or write in one call: plain variables, or elements of FMI 3.0 arrays (an
/// array is read whole and written whole, so a write must give every element of each array it
/// touches). Made once from the description, used every step.
#[derive(Clone, Debug)]
pub struct Access {
    /// The value references passed, each once, in the order first named.
    vrs: Vec<u32>,
    /// How many values they hold (an array all its elements).
    values: usize,
    /// Where each scalar asked for is among those values.
    slots: Vec<usize>,
    /// Every value is one of the scalars asked for, once: the access may write.
    whole: bool,
}

impl Access {
    /// The access to `scalars` (of one description), in their order.
    pub fn of(scalars: &[&ScalarVariable]) -> Self {
        let mut vrs: Vec<u32> = Vec::new();
        let mut offsets: Vec<usize> = Vec::new();
        let mut values = 0usize;
        let mut slots = Vec::with_capacity(scalars.len());
        for v in scalars {
            let (index, len) = v.element.map_or((0, 1), |e| (e.index, e.len));
            let at = match vrs.iter().position(|&r| r == v.value_reference) {
                Some(k) => offsets[k],
                None => {
                    vrs.push(v.value_reference);
                    offsets.push(values);
                    values += len;
                    values - len
                }
            };
            slots.push(at + index);
        }
        let mut seen = vec![false; values];
        let mut whole = slots.len() == values;
        for &s in &slots {
            whole &= !std::mem::replace(&mut seen[s], true);
        }
        Self {
            vrs,
            values,
            slots,
            whole,
        }
    }

    /// The scalars are the values themselves, in order (every FMI 2.0 access).
    fn direct(&self) -> bool {
        self.vrs.len() == self.values && self.slots.iter().enumerate().all(|(i, &s)| i == s)
    }

    pub fn len(&self) -> usize {
        self.slots.len()
    }

    pub fn is_empty(&self) -> bool {
        self.slots.is_empty()
    }
}

pub struct Instance {
    // Field order is drop order: the instance is freed (in Drop) before the library unloads.
    c: Component,
    /// Initialised and not yet terminated: Drop then terminates first.
    running: bool,
    api: Functions,
    /// FMI 3.0 takes the experiment's times when it enters initialisation mode.
    experiment: (f64, Option<f64>),
    /// Values of the arrays an [`Access`] reads or writes, reused.
    scratch: Vec<f64>,
    _env: Box<LogEnv>,
    _callbacks: Box<CallbackFunctions>,
    messages: Arc<Messages>,
    /// The FMU's unpacked files, removed only after the instance and its library are gone.
    _unpacked: Arc<tempfile::TempDir>,
}

// SAFETY: one thread drives an instance at a time (every call takes &mut self), as FMI
// requires of a component; the raw pointers are the FMU's and the boxes this instance owns,
// none shared with another thread.
unsafe impl Send for Instance {}

impl Instance {
    /// Loads the FMU's binary and instantiates it for Co-Simulation, as the FMI version its
    /// description names.
    pub fn new(fmu: &Fmu, name: &str) -> Result<Self, FmiError> {
        if fmu.description.is_fmi3() {
            return Self::new3(fmu, name);
        }
        let api = Api::load(fmu.binary()).map_err(FmiError::Load)?;
        let messages: Arc<Messages> = Arc::default();
        let env = Box::new(LogEnv {
            sink,
            ctx: Arc::as_ptr(&messages),
        });
        let callbacks = Box::new(CallbackFunctions {
            logger: Some(esaa_fmi2_logger),
            allocate_memory: Some(calloc),
            free_memory: Some(free),
            step_finished: std::ptr::null(),
            component_environment: &*env as *const LogEnv as *mut c_void,
        });
        let cstr = |s: &str| CString::new(s).map_err(|_| FmiError::Nul(s.into()));
        let (name_c, guid, uri) = (
            cstr(name)?,
            cstr(&fmu.description.guid)?,
            cstr(&fmu.resource_uri())?,
        );
        // SAFETY: valid C strings and callbacks that outlive the instance (owned by it).
        let c = unsafe {
            (api.fmi2Instantiate)(
                name_c.as_ptr(),
                1,
                guid.as_ptr(),
                uri.as_ptr(),
                &*callbacks,
                0,
                0,
            )
        };
        let mut instance = Self {
            c,
            running: false,
            api: Functions::V2(Box::new(api)),
            experiment: (0.0, None),
            scratch: Vec::new(),
            _env: env,
            _callbacks: callbacks,
            messages,
            _unpacked: fmu.unpacked(),
        };
        if c.is_null() {
            return Err(FmiError::Call {
                function: "fmi2Instantiate",
                status: Returned::Null,
                log: instance.take_log(),
            });
        }
        instance.take_log();
        Ok(instance)
    }

    /// [`new`](Self::new) of an FMI 3.0 FMU: no event mode, no early return, no intermediate
    /// update; the FMU's messages come through logMessage (no varargs, no C shim).
    fn new3(fmu: &Fmu, name: &str) -> Result<Self, FmiError> {
        let api = Api3::load(fmu.binary()).map_err(FmiError::Load)?;
        let messages: Arc<Messages> = Arc::default();
        // Unused in 3.0 (the environment is the messages themselves), kept for one layout.
        let env = Box::new(LogEnv {
            sink,
            ctx: Arc::as_ptr(&messages),
        });
        let callbacks = Box::new(CallbackFunctions {
            logger: None,
            allocate_memory: None,
            free_memory: None,
            step_finished: std::ptr::null(),
            component_environment: std::ptr::null_mut(),
        });
        let cstr = |s: &str| CString::new(s).map_err(|_| FmiError::Nul(s.into()));
        let (name_c, token, resources) = (
            cstr(name)?,
            cstr(&fmu.description.guid)?,
            cstr(&fmu.resource_path())?,
        );
        // SAFETY: valid C strings, a callback whose environment (the messages) outlives the
        // instance, no intermediate variables (a NULL array of 0) and no update callback.
        let c = unsafe {
            (api.fmi3InstantiateCoSimulation)(
                name_c.as_ptr(),
                token.as_ptr(),
                resources.as_ptr(),
                false,
                false,
                false,
                false,
                std::ptr::null(),
                0,
                Arc::as_ptr(&messages) as *mut c_void,
                Some(log_message),
                std::ptr::null(),
            )
        };
        let mut instance = Self {
            c,
            running: false,
            api: Functions::V3(Box::new(api)),
            experiment: (0.0, None),
            scratch: Vec::new(),
            _env: env,
            _callbacks: callbacks,
            messages,
            _unpacked: fmu.unpacked(),
        };
        if c.is_null() {
            return Err(FmiError::Call {
                function: "fmi3InstantiateCoSimulation",
                status: Returned::Null,
                log: instance.take_log(),
            });
        }
        instance.take_log();
        Ok(instance)
    }

    fn take_log(&mut self) -> String {
        let mut m = self.messages.lock().unwrap_or_else(|p| p.into_inner());
        let text = m
            .iter()
            .map(|(_, c, msg)| format!("[{c}] {msg}"))
            .collect::<Vec<_>>()
            .join("; ");
        m.clear();
        text
    }

    fn check(&mut self, function: &'static str, status: Status) -> Result<(), FmiError> {
        match Returned::of(status) {
            Returned::Ok => Ok(()),
            Returned::Warning => {
                log::warn!("{function}: fmi2Warning: {}", self.take_log());
                Ok(())
            }
            status => Err(FmiError::Call {
                function,
                status,
                log: self.take_log(),
            }),
        }
    }

    /// The experiment's start and stop: fmi2SetupExperiment, or kept for FMI 3.0's
    /// fmi3EnterInitializationMode.
    pub fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> Result<(), FmiError> {
        let Functions::V2(api) = &self.api else {
            self.experiment = (start, stop);
            return Ok(());
        };
        // SAFETY: self.c is this instance's live component (freed only in Drop), and the FMU's
        // functions are called from one thread at a time (&mut self), as FMI requires.
        let s = unsafe {
            (api.fmi2SetupExperiment)(
                self.c,
                0,
                0.0,
                start,
                stop.is_some() as c_int,
                stop.unwrap_or(0.0),
            )
        };
        self.check("fmi2SetupExperiment", s)
    }

    /// FMI 3.0's configuration mode, from the instantiated state: the structural parameters
    /// of `sizes` (value reference, value; UInt64s) set, then back to the instantiated state.
    /// An FMI 2.0 FMU has none to set.
    pub fn configure(&mut self, sizes: &[(u32, u64)]) -> Result<(), FmiError> {
        let Functions::V3(api) = &self.api else {
            return Err(FmiError::Type(
                "UInt64 (a structural parameter, which FMI 2.0 has not)".into(),
            ));
        };
        let (vrs, values): (Vec<u32>, Vec<u64>) = sizes.iter().copied().unzip();
        let (enter, set, exit) = (
            api.fmi3EnterConfigurationMode,
            api.fmi3SetUInt64,
            api.fmi3ExitConfigurationMode,
        );
        // SAFETY: as in setup_experiment.
        let s = unsafe { enter(self.c) };
        self.check("fmi3EnterConfigurationMode", s)?;
        // SAFETY: as above; `vrs` and `values` hold their lengths' elements.
        let s = unsafe {
            set(
                self.c,
                vrs.as_ptr(),
                vrs.len(),
                values.as_ptr(),
                values.len(),
            )
        };
        self.check("fmi3SetUInt64", s)?;
        // SAFETY: as above.
        let s = unsafe { exit(self.c) };
        self.check("fmi3ExitConfigurationMode", s)
    }

    pub fn enter_initialization_mode(&mut self) -> Result<(), FmiError> {
        let (start, stop) = self.experiment;
        // SAFETY: as in setup_experiment.
        let (function, s) = unsafe {
            match &self.api {
                Functions::V2(api) => (
                    "fmi2EnterInitializationMode",
                    (api.fmi2EnterInitializationMode)(self.c),
                ),
                Functions::V3(api) => (
                    "fmi3EnterInitializationMode",
                    (api.fmi3EnterInitializationMode)(
                        self.c,
                        false,
                        0.0,
                        start,
                        stop.is_some(),
                        stop.unwrap_or(0.0),
                    ),
                ),
            }
        };
        self.check(function, s)
    }

    pub fn exit_initialization_mode(&mut self) -> Result<(), FmiError> {
        // SAFETY: as in setup_experiment.
        let (function, s) = unsafe {
            match &self.api {
                Functions::V2(api) => (
                    "fmi2ExitInitializationMode",
                    (api.fmi2ExitInitializationMode)(self.c),
                ),
                Functions::V3(api) => (
                    "fmi3ExitInitializationMode",
                    (api.fmi3ExitInitializationMode)(self.c),
                ),
            }
        };
        self.check(function, s)?;
        self.running = true;
        Ok(())
    }

    /// Ends the simulation (also done on drop); the values stay readable.
    pub fn terminate(&mut self) -> Result<(), FmiError> {
        self.running = false;
        // SAFETY: as in setup_experiment.
        let (function, s) = unsafe {
            match &self.api {
                Functions::V2(api) => ("fmi2Terminate", (api.fmi2Terminate)(self.c)),
                Functions::V3(api) => ("fmi3Terminate", (api.fmi3Terminate)(self.c)),
            }
        };
        self.check(function, s)
    }

    /// One communication step. An FMU that ends the simulation is [`FmiError::Terminated`];
    /// an FMI 3.0 FMU that returns early (it was not allowed to) fails the step; its
    /// eventHandlingNeeded is ignored, as FMI 3.0 says it is without event mode.
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<(), FmiError> {
        let api = match &self.api {
            Functions::V2(api) => {
                // SAFETY: as in setup_experiment.
                let s = unsafe { (api.fmi2DoStep)(self.c, t, h, 1) };
                if Returned::of(s) != Returned::Discard {
                    return self.check("fmi2DoStep", s);
                }
                const TERMINATED: c_int = 3;
                const LAST_SUCCESSFUL_TIME: c_int = 2;
                let (mut ended, mut at) = (0 as c_int, t);
                // SAFETY: as in setup_experiment; the outputs are locals.
                let asked = unsafe {
                    (api.fmi2GetBooleanStatus)(self.c, TERMINATED, &mut ended) == 0
                        && ended != 0
                        && (api.fmi2GetRealStatus)(self.c, LAST_SUCCESSFUL_TIME, &mut at) == 0
                };
                if asked {
                    self.take_log();
                    return Err(FmiError::Terminated {
                        function: "fmi2DoStep",
                        at,
                    });
                }
                return self.check("fmi2DoStep", s);
            }
            Functions::V3(api) => api,
        };
        let (mut event, mut terminate, mut early, mut last) = (false, false, false, t);
        // SAFETY: as in setup_experiment; the four outputs are locals that outlive the call.
        let s = unsafe {
            (api.fmi3DoStep)(
                self.c,
                t,
                h,
                true,
                &mut event,
                &mut terminate,
                &mut early,
                &mut last,
            )
        };
        self.check("fmi3DoStep", s)?;
        let _ = event;
        if early {
            return Err(FmiError::Call {
                function: "fmi3DoStep",
                status: Returned::Ok,
                log: format!("the FMU returned early at {last}, which it was not allowed to"),
            });
        }
        if terminate {
            return Err(FmiError::Terminated {
                function: "fmi3DoStep",
                at: t + h,
            });
        }
        Ok(())
    }

    /// Reals of scalar variables (FMI 3.0: Float64, none of them an array).
    pub fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), FmiError> {
        lengths("fmi2GetReal", vrs.len(), out.len())?;
        // SAFETY: as in setup_experiment; the two arrays have the same length, checked just
        // above, and live across the call.
        let (function, s) = unsafe {
            match &self.api {
                Functions::V2(api) => (
                    "fmi2GetReal",
                    (api.fmi2GetReal)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()),
                ),
                Functions::V3(api) => (
                    "fmi3GetFloat64",
                    (api.fmi3GetFloat64)(
                        self.c,
                        vrs.as_ptr(),
                        vrs.len(),
                        out.as_mut_ptr(),
                        out.len(),
                    ),
                ),
            }
        };
        self.check(function, s)
    }

    /// Reals of scalar variables, as [`get_real`](Self::get_real).
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), FmiError> {
        lengths("fmi2SetReal", vrs.len(), values.len())?;
        // SAFETY: as in get_real.
        let (function, s) = unsafe {
            match &self.api {
                Functions::V2(api) => (
                    "fmi2SetReal",
                    (api.fmi2SetReal)(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()),
                ),
                Functions::V3(api) => (
                    "fmi3SetFloat64",
                    (api.fmi3SetFloat64)(
                        self.c,
                        vrs.as_ptr(),
                        vrs.len(),
                        values.as_ptr(),
                        values.len(),
                    ),
                ),
            }
        };
        self.check(function, s)
    }

    /// The reals `access` names, into `out` (one per scalar).
    pub fn get_reals(&mut self, access: &Access, out: &mut [f64]) -> Result<(), FmiError> {
        lengths("get_reals", access.len(), out.len())?;
        if access.direct() {
            return self.get_real(&access.vrs, out);
        }
        let mut scratch = std::mem::take(&mut self.scratch);
        scratch.resize(access.values, 0.0);
        let got = self.get_values(&access.vrs, &mut scratch);
        if got.is_ok() {
            for (o, &s) in out.iter_mut().zip(&access.slots) {
                *o = scratch[s];
            }
        }
        self.scratch = scratch;
        got
    }

    /// The reals `access` names, from `values` (one per scalar); it must cover each array it
    /// touches whole.
    pub fn set_reals(&mut self, access: &Access, values: &[f64]) -> Result<(), FmiError> {
        lengths("set_reals", access.len(), values.len())?;
        if access.direct() {
            return self.set_real(&access.vrs, values);
        }
        if !access.whole {
            return Err(FmiError::Partial);
        }
        let Functions::V3(api) = &self.api else {
            unreachable!("an FMI 2.0 access is direct")
        };
        let mut scratch = std::mem::take(&mut self.scratch);
        scratch.resize(access.values, 0.0);
        for (&v, &s) in values.iter().zip(&access.slots) {
            scratch[s] = v;
        }
        // SAFETY: as in get_real; `scratch` holds the values the references name.
        let s = unsafe {
            (api.fmi3SetFloat64)(
                self.c,
                access.vrs.as_ptr(),
                access.vrs.len(),
                scratch.as_ptr(),
                scratch.len(),
            )
        };
        self.scratch = scratch;
        self.check("fmi3SetFloat64", s)
    }

    /// fmi3GetFloat64 of whole arrays into `out` (its length the values they hold).
    fn get_values(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), FmiError> {
        let Functions::V3(api) = &self.api else {
            unreachable!("an FMI 2.0 access is direct")
        };
        // SAFETY: as in get_real; `out` holds the values the references name.
        let s = unsafe {
            (api.fmi3GetFloat64)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr(), out.len())
        };
        self.check("fmi3GetFloat64", s)
    }

    pub fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> Result<(), FmiError> {
        lengths("fmi2GetInteger", vrs.len(), out.len())?;
        // SAFETY: as in get_real.
        let (function, s) = unsafe {
            match &self.api {
                Functions::V2(api) => (
                    "fmi2GetInteger",
                    (api.fmi2GetInteger)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()),
                ),
                Functions::V3(api) => (
                    "fmi3GetInt32",
                    (api.fmi3GetInt32)(
                        self.c,
                        vrs.as_ptr(),
                        vrs.len(),
                        out.as_mut_ptr(),
                        out.len(),
                    ),
                ),
            }
        };
        self.check(function, s)
    }

    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), FmiError> {
        lengths("fmi2SetInteger", vrs.len(), values.len())?;
        // SAFETY: as in get_real.
        let (function, s) = unsafe {
            match &self.api {
                Functions::V2(api) => (
                    "fmi2SetInteger",
                    (api.fmi2SetInteger)(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()),
                ),
                Functions::V3(api) => (
                    "fmi3SetInt32",
                    (api.fmi3SetInt32)(
                        self.c,
                        vrs.as_ptr(),
                        vrs.len(),
                        values.as_ptr(),
                        values.len(),
                    ),
                ),
            }
        };
        self.check(function, s)
    }

    /// `values` values of type `ty` (the variables' type element, [`ScalarVariable::fmi_type`])
    /// for `vrs`: FMI 3.0's arrays by their own reference, holding all their elements.
    pub fn get_numbers(
        &mut self,
        ty: &str,
        vrs: &[u32],
        values: usize,
    ) -> Result<Vec<Number>, FmiError> {
        let unknown = || FmiError::Type(ty.to_string());
        let Functions::V3(api) = &self.api else {
            return match ty {
                "Real" => {
                    let mut v = vec![0.0; vrs.len()];
                    self.get_real(vrs, &mut v)?;
                    Ok(v.into_iter().map(Number::F64).collect())
                }
                "Integer" | "Enumeration" => {
                    let mut v = vec![0; vrs.len()];
                    self.get_integer(vrs, &mut v)?;
                    Ok(v.into_iter().map(|x| Number::Int(x.into())).collect())
                }
                "Boolean" => {
                    let mut v = vec![false; vrs.len()];
                    self.get_boolean(vrs, &mut v)?;
                    Ok(v.into_iter().map(Number::Bool).collect())
                }
                _ => Err(unknown()),
            };
        };
        /// One fmi3Get* into a buffer of `values` T, each made a Number.
        macro_rules! get {
            ($f:ident, $t:ty, $name:literal, $into:expr) => {{
                let mut out: Vec<$t> = vec![<$t>::default(); values];
                let (c, n, p) = (self.c, vrs.len(), vrs.as_ptr());
                // SAFETY: as in get_real; `out` holds the `values` values the references name.
                let s = unsafe { (api.$f)(c, p, n, out.as_mut_ptr(), values) };
                self.check($name, s)?;
                Ok(out.into_iter().map($into).collect())
            }};
        }
        match ty {
            "Float32" => get!(fmi3GetFloat32, f32, "fmi3GetFloat32", Number::F32),
            "Float64" => get!(fmi3GetFloat64, f64, "fmi3GetFloat64", Number::F64),
            "Int8" => get!(fmi3GetInt8, i8, "fmi3GetInt8", |x| Number::Int(x.into())),
            "UInt8" => get!(fmi3GetUInt8, u8, "fmi3GetUInt8", |x| Number::Int(x.into())),
            "Int16" => get!(fmi3GetInt16, i16, "fmi3GetInt16", |x| Number::Int(x.into())),
            "UInt16" => get!(fmi3GetUInt16, u16, "fmi3GetUInt16", |x| Number::Int(
                x.into()
            )),
            "Int32" => get!(fmi3GetInt32, i32, "fmi3GetInt32", |x| Number::Int(x.into())),
            "UInt32" => get!(fmi3GetUInt32, u32, "fmi3GetUInt32", |x| Number::Int(
                x.into()
            )),
            "Int64" | "Enumeration" => {
                get!(fmi3GetInt64, i64, "fmi3GetInt64", |x| Number::Int(x.into()))
            }
            "UInt64" => get!(fmi3GetUInt64, u64, "fmi3GetUInt64", |x| Number::Int(
                x.into()
            )),
            // Read as bytes: any non-zero is true.
            "Boolean" => {
                let mut out = vec![0u8; values];
                // SAFETY: as in get_real; `out` holds `values` C bools, read as bytes.
                let s = unsafe {
                    (api.fmi3GetBoolean)(
                        self.c,
                        vrs.as_ptr(),
                        vrs.len(),
                        out.as_mut_ptr() as *mut bool,
                        values,
                    )
                };
                self.check("fmi3GetBoolean", s)?;
                Ok(out.into_iter().map(|x| Number::Bool(x != 0)).collect())
            }
            _ => Err(unknown()),
        }
    }

    pub fn get_boolean(&mut self, vrs: &[u32], out: &mut [bool]) -> Result<(), FmiError> {
        lengths("fmi2GetBoolean", vrs.len(), out.len())?;
        let mut raw = vec![0 as c_int; out.len()];
        let mut bytes = vec![0u8; out.len()];
        // SAFETY: as in get_real; FMI 3.0's bools are read as bytes (any non-zero is true),
        // never as Rust bools an FMU might have written another byte into.
        let (function, s) = unsafe {
            match &self.api {
                Functions::V2(api) => (
                    "fmi2GetBoolean",
                    (api.fmi2GetBoolean)(self.c, vrs.as_ptr(), vrs.len(), raw.as_mut_ptr()),
                ),
                Functions::V3(api) => (
                    "fmi3GetBoolean",
                    (api.fmi3GetBoolean)(
                        self.c,
                        vrs.as_ptr(),
                        vrs.len(),
                        bytes.as_mut_ptr() as *mut bool,
                        bytes.len(),
                    ),
                ),
            }
        };
        self.check(function, s)?;
        for (i, o) in out.iter_mut().enumerate() {
            *o = raw[i] != 0 || bytes[i] != 0;
        }
        Ok(())
    }

    pub fn set_string(&mut self, vrs: &[u32], values: &[&str]) -> Result<(), FmiError> {
        lengths("fmi2SetString", vrs.len(), values.len())?;
        let owned = values
            .iter()
            .map(|v| CString::new(*v).map_err(|_| FmiError::Nul((*v).into())))
            .collect::<Result<Vec<_>, _>>()?;
        let ptrs: Vec<*const c_char> = owned.iter().map(|c| c.as_ptr()).collect();
        // SAFETY: as in get_real; the strings live across the call.
        let (function, s) = unsafe {
            match &self.api {
                Functions::V2(api) => (
                    "fmi2SetString",
                    (api.fmi2SetString)(self.c, vrs.as_ptr(), vrs.len(), ptrs.as_ptr()),
                ),
                Functions::V3(api) => (
                    "fmi3SetString",
                    (api.fmi3SetString)(self.c, vrs.as_ptr(), vrs.len(), ptrs.as_ptr(), ptrs.len()),
                ),
            }
        };
        self.check(function, s)
    }

    pub fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), FmiError> {
        lengths("fmi2SetBoolean", vrs.len(), values.len())?;
        let raw: Vec<c_int> = values.iter().map(|&b| b as c_int).collect();
        // SAFETY: as in get_real (FMI 3.0's booleans are C bools, as Rust's).
        let (function, s) = unsafe {
            match &self.api {
                Functions::V2(api) => (
                    "fmi2SetBoolean",
                    (api.fmi2SetBoolean)(self.c, vrs.as_ptr(), vrs.len(), raw.as_ptr()),
                ),
                Functions::V3(api) => (
                    "fmi3SetBoolean",
                    (api.fmi3SetBoolean)(
                        self.c,
                        vrs.as_ptr(),
                        vrs.len(),
                        values.as_ptr(),
                        values.len(),
                    ),
                ),
            }
        };
        self.check(function, s)
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        if self.running {
            if let Err(e) = self.terminate() {
                log::warn!("{e}");
            }
        }
        // SAFETY: our live instance, freed once.
        unsafe {
            match &self.api {
                Functions::V2(api) => (api.fmi2FreeInstance)(self.c),
                Functions::V3(api) => (api.fmi3FreeInstance)(self.c),
            }
        }
    }
}

/// FMI 3.0's logMessage: the environment is the instance's [`Messages`].
unsafe extern "C" fn log_message(
    env: *mut c_void,
    status: Status,
    category: *const c_char,
    message: *const c_char,
) {
    let _ = std::panic::catch_unwind(|| {
        // SAFETY: `env` is the Messages the instance owns (it outlives the instance); the
        // strings are the FMU's, valid for the call, NULL checked.
        let messages = unsafe { &*(env as *const Messages) };
        let text = |p: *const c_char| {
            if p.is_null() {
                String::new()
            } else {
                // SAFETY: as above.
                unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
            }
        };
        if let Ok(mut m) = messages.lock() {
            m.push((status, text(category), text(message)));
        }
    });
}

extern "C" {
    fn calloc(n: usize, size: usize) -> *mut c_void;
    fn free(p: *mut c_void);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_fmi2_status_has_its_name_and_an_undefined_one_its_value() {
        let names: Vec<String> = (0..7).map(|s| Returned::of(s).to_string()).collect();
        assert_eq!(
            names,
            [
                "fmi2OK",
                "fmi2Warning",
                "fmi2Discard",
                "fmi2Error",
                "fmi2Fatal",
                "fmi2Pending",
                "an unknown status (6)"
            ]
        );
        assert_eq!(Returned::of(-1), Returned::Unknown(-1));
        let e = FmiError::Call {
            function: "fmi2DoStep",
            status: Returned::Discard,
            log: "[logStatusDiscard] too long".into(),
        };
        assert_eq!(
            e.to_string(),
            "fmi2DoStep returned fmi2Discard: [logStatusDiscard] too long"
        );
    }
}
