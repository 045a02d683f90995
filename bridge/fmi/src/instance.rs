//! A safe, typed FMI 2.0 Co-Simulation instance over any FMU's binary: raw statuses become
//! results carrying the FMU's own logged reason, every array is length-checked before the call,
//! and the lifecycle ends by itself: fmi2Terminate (when initialised) and fmi2FreeInstance on
//! drop. fmi2Warning answers go to the `log` facade with what the FMU logged.

use super::archive::Fmu;
use super::library::{Api, CallbackFunctions, Component, Status};
use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::sync::{Arc, Mutex};

/// A refused or failed FMI call.
#[derive(Debug, thiserror::Error)]
pub enum FmiError {
    #[error("{function} returned {status}{}", if log.is_empty() { String::new() } else { format!(": {log}") })]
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

pub struct Instance {
    // Field order is drop order: the instance is freed (in Drop) before the library unloads.
    c: Component,
    /// Initialised and not yet terminated: Drop then calls fmi2Terminate first.
    running: bool,
    api: Api,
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
    /// Loads the FMU's binary and instantiates it for Co-Simulation.
    pub fn new(fmu: &Fmu, name: &str) -> Result<Self, FmiError> {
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
            api,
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

    pub fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> Result<(), FmiError> {
        // SAFETY: self.c is this instance's live component (freed only in Drop), and the FMU's
        // functions are called from one thread at a time (&mut self), as FMI requires.
        let s = unsafe {
            (self.api.fmi2SetupExperiment)(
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

    pub fn enter_initialization_mode(&mut self) -> Result<(), FmiError> {
        // SAFETY: self.c is this instance's live component (freed only in Drop), and the FMU's
        // functions are called from one thread at a time (&mut self), as FMI requires.
        let s = unsafe { (self.api.fmi2EnterInitializationMode)(self.c) };
        self.check("fmi2EnterInitializationMode", s)
    }

    pub fn exit_initialization_mode(&mut self) -> Result<(), FmiError> {
        // SAFETY: self.c is this instance's live component (freed only in Drop), and the FMU's
        // functions are called from one thread at a time (&mut self), as FMI requires.
        let s = unsafe { (self.api.fmi2ExitInitializationMode)(self.c) };
        self.check("fmi2ExitInitializationMode", s)?;
        self.running = true;
        Ok(())
    }

    /// Ends the simulation (also done on drop); the values stay readable.
    pub fn terminate(&mut self) -> Result<(), FmiError> {
        self.running = false;
        // SAFETY: self.c is this instance's live component (freed only in Drop), and the FMU's
        // functions are called from one thread at a time (&mut self), as FMI requires.
        let s = unsafe { (self.api.fmi2Terminate)(self.c) };
        self.check("fmi2Terminate", s)
    }

    pub fn do_step(&mut self, t: f64, h: f64) -> Result<(), FmiError> {
        // SAFETY: self.c is this instance's live component (freed only in Drop), and the FMU's
        // functions are called from one thread at a time (&mut self), as FMI requires.
        let s = unsafe { (self.api.fmi2DoStep)(self.c, t, h, 1) };
        self.check("fmi2DoStep", s)
    }

    pub fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), FmiError> {
        lengths("fmi2GetReal", vrs.len(), out.len())?;
        // SAFETY: as for every call on self.c (see setup_experiment); the two arrays have the
        // same length, checked just above, and live across the call.
        let s =
            unsafe { (self.api.fmi2GetReal)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        self.check("fmi2GetReal", s)
    }

    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), FmiError> {
        lengths("fmi2SetReal", vrs.len(), values.len())?;
        // SAFETY: as for every call on self.c (see setup_experiment); the two arrays have the
        // same length, checked just above, and live across the call.
        let s = unsafe { (self.api.fmi2SetReal)(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) };
        self.check("fmi2SetReal", s)
    }

    pub fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> Result<(), FmiError> {
        lengths("fmi2GetInteger", vrs.len(), out.len())?;
        // SAFETY: as for every call on self.c (see setup_experiment); the two arrays have the
        // same length, checked just above, and live across the call.
        let s =
            unsafe { (self.api.fmi2GetInteger)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        self.check("fmi2GetInteger", s)
    }

    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), FmiError> {
        lengths("fmi2SetInteger", vrs.len(), values.len())?;
        // SAFETY: as for every call on self.c (see setup_experiment); the two arrays have the
        // same length, checked just above, and live across the call.
        let s =
            unsafe { (self.api.fmi2SetInteger)(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) };
        self.check("fmi2SetInteger", s)
    }

    pub fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), FmiError> {
        lengths("fmi2SetBoolean", vrs.len(), values.len())?;
        let raw: Vec<c_int> = values.iter().map(|&b| b as c_int).collect();
        // SAFETY: as for every call on self.c (see setup_experiment); the two arrays have the
        // same length, checked just above, and live across the call.
        let s = unsafe { (self.api.fmi2SetBoolean)(self.c, vrs.as_ptr(), vrs.len(), raw.as_ptr()) };
        self.check("fmi2SetBoolean", s)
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
        unsafe { (self.api.fmi2FreeInstance)(self.c) }
    }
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
