//! The generic FMI 2.0 Co-Simulation layer over a [`Model`]: the state machine, the rules of
//! causality and variability for get/set, drift-free time, FMU states and logging. Safe Rust;
//! the C ABI in `ffi` only converts pointers and calls these methods.

use crate::model::{Model, ModelError};
use crate::variables::{Causality, Value, Variability, Variable};
use std::collections::HashMap;

/// fmi2Status, with the standard's values.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(C)]
pub enum Status {
    Ok = 0,
    Warning = 1,
    Discard = 2,
    Error = 3,
    Fatal = 4,
    Pending = 5,
}

/// The FMI 2.0 Co-Simulation states an instance can be in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum State {
    Instantiated,
    InitializationMode,
    StepComplete,
    Terminated,
    /// After a failed step (or a fatal error): only reset, free or a saved state help.
    Error,
}

impl State {
    fn name(self) -> &'static str {
        match self {
            State::Instantiated => "the instantiated state",
            State::InitializationMode => "initialisation mode",
            State::StepComplete => "step-complete mode",
            State::Terminated => "the terminated state",
            State::Error => "the error state",
        }
    }

    fn code(self) -> u8 {
        self as u8
    }

    fn from_code(c: u8) -> Option<Self> {
        [
            State::Instantiated,
            State::InitializationMode,
            State::StepComplete,
            State::Terminated,
            State::Error,
        ]
        .into_iter()
        .find(|s| s.code() == c)
    }
}

/// Where an instance's messages go (the host's logger callback, in the C ABI).
pub trait Log: Send {
    fn log(&self, status: Status, category: &str, message: &str);
}

/// Relative tolerance for a communication point to match the instance's time.
const TIME_TOLERANCE: f64 = 1e-9;

pub struct Instance<M: Model> {
    model: M,
    state: State,
    start: f64,
    stop: Option<f64>,
    log: Box<dyn Log>,
    log_calls: bool,
    by_vr: HashMap<(u8, u32), usize>,
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Kind {
    Real,
    Integer,
    Boolean,
    String,
}

impl Kind {
    fn name(self) -> &'static str {
        match self {
            Kind::Real => "Real",
            Kind::Integer => "Integer",
            Kind::Boolean => "Boolean",
            Kind::String => "String",
        }
    }
}

fn kind(v: &Variable) -> Kind {
    match v.value {
        Value::Real(_) => Kind::Real,
        Value::Integer(_) => Kind::Integer,
        Value::Boolean(_) => Kind::Boolean,
        Value::String(_) => Kind::String,
    }
}

impl<M: Model> Instance<M> {
    /// fmi2Instantiate after the ABI checks: builds the model and checks the GUID.
    pub fn new(
        guid: &str,
        resources: Option<&std::path::Path>,
        log: Box<dyn Log>,
    ) -> Result<Self, (Box<dyn Log>, String)> {
        let model = match M::instantiate(resources) {
            Ok(m) => m,
            Err(e) => return Err((log, format!("fmi2Instantiate: {e}"))),
        };
        if model.guid() != guid {
            let expected = model.guid();
            return Err((
                log,
                format!("fmi2Instantiate: GUID {guid} does not match this binary's {expected} (modelDescription.xml and binary of different builds?)"),
            ));
        }
        let by_vr = model
            .variables()
            .iter()
            .enumerate()
            .map(|(i, v)| ((kind(v) as u8, v.vr), i))
            .collect();
        Ok(Self {
            model,
            state: State::Instantiated,
            start: 0.0,
            stop: None,
            log,
            log_calls: false,
            by_vr,
        })
    }

    /// After a caught panic: nothing but reset, free or a saved state may follow.
    pub fn force_error(&mut self) {
        self.state = State::Error;
    }

    /// The logger, kept to report calls on the freed instance.
    pub fn into_log(self) -> Box<dyn Log> {
        self.log
    }

    pub fn state(&self) -> State {
        self.state
    }

    /// The instance's current time: start + the model's drift-free elapsed time.
    pub fn time(&self) -> f64 {
        self.start + self.model.elapsed()
    }

    pub fn error(&self, message: &str) -> Status {
        self.log.log(Status::Error, "logStatusError", message);
        Status::Error
    }

    fn trace(&self, message: impl FnOnce() -> String) {
        if self.log_calls {
            self.log.log(Status::Ok, "logCalls", &message());
        }
    }

    /// `Ok` when `function` may be called in the current state, else the logged error.
    fn allowed(&self, function: &str, states: &[State]) -> Result<(), Status> {
        if states.contains(&self.state) {
            Ok(())
        } else {
            Err(self.error(&format!(
                "{function} must not be called in {}",
                self.state.name()
            )))
        }
    }

    pub fn set_debug_logging(&mut self, on: bool, categories: &[String]) -> Status {
        let known: Vec<&str> = (crate::description::LOG_CATEGORIES.iter())
            .chain(M::CATEGORIES)
            .map(|(name, _)| *name)
            .collect();
        if let Some(bad) = categories.iter().find(|c| !known.contains(&c.as_str())) {
            return self.error(&format!(
                "fmi2SetDebugLogging: unknown log category {bad:?} (known: {})",
                known.join(", ")
            ));
        }
        self.log_calls =
            on && (categories.is_empty() || categories.iter().any(|c| c == "logCalls"));
        Status::Ok
    }

    pub fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> Status {
        if let Err(s) = self.allowed("fmi2SetupExperiment", &[State::Instantiated]) {
            return s;
        }
        if !start.is_finite() || stop.is_some_and(|t| !(t.is_finite() && t >= start)) {
            return self.error(&format!(
                "fmi2SetupExperiment: start time {start} and stop time {stop:?} must be finite with stop >= start"
            ));
        }
        self.trace(|| format!("fmi2SetupExperiment(start {start}, stop {stop:?})"));
        self.start = start;
        self.stop = stop;
        Status::Ok
    }

    pub fn enter_initialization_mode(&mut self) -> Status {
        if let Err(s) = self.allowed("fmi2EnterInitializationMode", &[State::Instantiated]) {
            return s;
        }
        self.state = State::InitializationMode;
        Status::Ok
    }

    pub fn exit_initialization_mode(&mut self) -> Status {
        if let Err(s) = self.allowed("fmi2ExitInitializationMode", &[State::InitializationMode]) {
            return s;
        }
        if let Err(e) = self.model.initialize(&*self.log) {
            // FMI 2.0 (2.1.3): an fmi2Error leaves only reset, free or a saved state; a second
            // attempt must not succeed as if the first had not failed.
            self.state = State::Error;
            return self.error(&format!("fmi2ExitInitializationMode: {e}"));
        }
        self.state = State::StepComplete;
        Status::Ok
    }

    pub fn terminate(&mut self) -> Status {
        if let Err(s) = self.allowed("fmi2Terminate", &[State::StepComplete]) {
            return s;
        }
        self.model.terminate();
        self.state = State::Terminated;
        Status::Ok
    }

    pub fn reset(&mut self) -> Status {
        self.model.reset();
        self.state = State::Instantiated;
        self.start = 0.0;
        self.stop = None;
        Status::Ok
    }

    fn variable(&self, function: &str, k: Kind, vr: u32) -> Result<&Variable, Status> {
        match self.by_vr.get(&(k as u8, vr)) {
            Some(&i) => Ok(&self.model.variables()[i]),
            None => {
                // Name what the reference is, so a host that sets a Boolean with fmi2SetReal
                // (cofmpy does) learns which variable and type it hit.
                let other = self
                    .model
                    .variables()
                    .iter()
                    .find(|v| v.vr == vr && kind(v) != k);
                Err(self.error(&match other {
                    Some(v) => format!(
                        "{function}: value reference {vr} is {}, a variable of type {}, not {}",
                        v.name,
                        kind(v).name(),
                        k.name()
                    ),
                    None => format!(
                        "{function}: {vr} is not the value reference of a {} variable",
                        k.name()
                    ),
                }))
            }
        }
    }

    /// The FMI 2.0 rule for setting a variable in the current state.
    fn check_set(&self, function: &str, v: &Variable) -> Result<(), Status> {
        let settable = match (v.causality, v.variability) {
            (_, Variability::Constant) => false,
            (Causality::Input, _) => self.state != State::Terminated && self.state != State::Error,
            (Causality::Parameter, Variability::Tunable) => {
                matches!(
                    self.state,
                    State::Instantiated | State::InitializationMode | State::StepComplete
                )
            }
            (Causality::Parameter, _) => {
                matches!(self.state, State::Instantiated | State::InitializationMode)
            }
            _ => false,
        };
        if settable {
            return Ok(());
        }
        let why = match (v.causality, v.variability) {
            (_, Variability::Constant) => "it is a constant".to_string(),
            (Causality::Parameter | Causality::Input, _) => {
                format!("not settable in {}", self.state.name())
            }
            _ => "it is calculated by the FMU".to_string(),
        };
        Err(self.error(&format!("{function}: {} cannot be set: {why}", v.name)))
    }

    fn check_get(&self, function: &str) -> Result<(), Status> {
        self.allowed(
            function,
            &[
                State::InitializationMode,
                State::StepComplete,
                State::Terminated,
                State::Error,
            ],
        )
    }

    pub fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Status {
        self.get("fmi2GetReal", Kind::Real, vrs, out, |m, vr| m.get_real(vr))
    }

    pub fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> Status {
        self.get("fmi2GetInteger", Kind::Integer, vrs, out, |m, vr| {
            m.get_integer(vr)
        })
    }

    pub fn get_boolean(&mut self, vrs: &[u32], out: &mut [bool]) -> Status {
        self.get("fmi2GetBoolean", Kind::Boolean, vrs, out, |m, vr| {
            m.get_boolean(vr)
        })
    }

    pub fn get_string(&mut self, vrs: &[u32], out: &mut [String]) -> Status {
        self.get("fmi2GetString", Kind::String, vrs, out, |m, vr| {
            m.get_string(vr)
        })
    }

    fn get<T>(
        &mut self,
        function: &str,
        k: Kind,
        vrs: &[u32],
        out: &mut [T],
        get: impl Fn(&mut M, u32) -> Result<T, ModelError>,
    ) -> Status {
        if let Err(s) = self.check_get(function) {
            return s;
        }
        for (&vr, slot) in vrs.iter().zip(out.iter_mut()) {
            if let Err(s) = self.variable(function, k, vr) {
                return s;
            }
            match get(&mut self.model, vr) {
                Ok(v) => *slot = v,
                Err(e) => return self.error(&format!("{function}: {e}")),
            }
        }
        Status::Ok
    }

    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Status {
        self.set("fmi2SetReal", Kind::Real, vrs, values, |m, vr, v| {
            m.set_real(vr, v)
        })
    }

    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Status {
        self.set("fmi2SetInteger", Kind::Integer, vrs, values, |m, vr, v| {
            m.set_integer(vr, v)
        })
    }

    pub fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Status {
        self.set("fmi2SetBoolean", Kind::Boolean, vrs, values, |m, vr, v| {
            m.set_boolean(vr, v)
        })
    }

    pub fn set_string(&mut self, vrs: &[u32], values: &[String]) -> Status {
        self.set("fmi2SetString", Kind::String, vrs, values, |m, vr, v| {
            m.set_string(vr, &v)
        })
    }

    /// All checks come before any change, so a refused call sets nothing.
    fn set<T: Clone + std::fmt::Debug + Finite>(
        &mut self,
        function: &str,
        k: Kind,
        vrs: &[u32],
        values: &[T],
        set: impl Fn(&mut M, u32, T) -> Result<(), ModelError>,
    ) -> Status {
        let mut only_inputs = true;
        for (&vr, value) in vrs.iter().zip(values) {
            let v = match self.variable(function, k, vr) {
                Ok(v) => v,
                Err(s) => return s,
            };
            if let Err(s) = self.check_set(function, v) {
                return s;
            }
            if !value.finite() {
                return self.error(&format!("{function}: {} = {value:?} is not finite", v.name));
            }
            only_inputs &= v.causality == Causality::Input;
        }
        // Inputs (the per-step path) can only fail the finiteness check above; a parameter
        // the model refuses restores the values this call had already set.
        let before = (!only_inputs).then(|| self.model.save());
        for (&vr, value) in vrs.iter().zip(values) {
            if let Err(e) = set(&mut self.model, vr, value.clone()) {
                if let Some(before) = &before {
                    let _ = self.model.load(before);
                }
                return self.error(&format!("{function}: {e}"));
            }
        }
        Status::Ok
    }

    pub fn do_step(&mut self, point: f64, h: f64) -> Status {
        if let Err(s) = self.allowed("fmi2DoStep", &[State::StepComplete]) {
            return s;
        }
        if !(h.is_finite() && h > 0.0) {
            return self.error(&format!(
                "fmi2DoStep: communicationStepSize must be finite and > 0, got {h}"
            ));
        }
        let now = self.time();
        if !point.is_finite() || (point - now).abs() > TIME_TOLERANCE * now.abs().max(1.0) {
            return self.error(&format!(
                "fmi2DoStep: currentCommunicationPoint {point} is not the instance's time {now}"
            ));
        }
        if let Some(stop) = self.stop {
            if now + h > stop + TIME_TOLERANCE * stop.abs().max(1.0) {
                return self.error(&format!(
                    "fmi2DoStep: a step of {h} from {now} ends after the stop time {stop}"
                ));
            }
        }
        self.trace(|| format!("fmi2DoStep({point}, {h})"));
        match self.model.do_step(h) {
            Ok(()) => {}
            // The instance stays where it was (fmi2LastSuccessfulTime is its time).
            Err(ModelError::Discard(e)) => {
                self.log.log(
                    Status::Discard,
                    "logStatusDiscard",
                    &format!("fmi2DoStep: {e}"),
                );
                return Status::Discard;
            }
            Err(ModelError::Error(e)) => {
                self.state = State::Error;
                return self.error(&format!("fmi2DoStep: {e}"));
            }
        }
        Status::Ok
    }

    /// Everything of the instance as bytes: a header with the layer's state and time, then the
    /// model's own bytes.
    pub fn save(&self) -> Vec<u8> {
        let mut out = Vec::from(*STATE_MAGIC);
        out.push(self.state.code());
        out.extend_from_slice(&self.start.to_le_bytes());
        out.extend_from_slice(&self.stop.unwrap_or(f64::NAN).to_le_bytes());
        out.extend_from_slice(&self.model.save());
        out
    }

    /// Restores bytes made by [`save`](Self::save); changes nothing when it refuses.
    pub fn load(&mut self, function: &str, bytes: &[u8]) -> Status {
        let header = STATE_MAGIC.len() + 17;
        let parsed = (bytes.len() >= header && bytes.starts_with(STATE_MAGIC))
            .then(|| {
                let state = State::from_code(bytes[STATE_MAGIC.len()])?;
                let f =
                    |at: usize| f64::from_le_bytes(bytes[at..at + 8].try_into().expect("8 bytes"));
                let (start, stop) = (f(STATE_MAGIC.len() + 1), f(STATE_MAGIC.len() + 9));
                Some((state, start, (!stop.is_nan()).then_some(stop)))
            })
            .flatten();
        let Some((state, start, stop)) = parsed else {
            return self.error(&format!("{function}: not a state saved by this FMU"));
        };
        if let Err(e) = self.model.load(&bytes[header..]) {
            return self.error(&format!("{function}: {e}"));
        }
        self.state = state;
        self.start = start;
        self.stop = stop;
        Status::Ok
    }
}

const STATE_MAGIC: &[u8; 8] = b"ESAAFMU1";

/// Values a host may pass: every Integer and Boolean, only finite Reals.
pub trait Finite {
    fn finite(&self) -> bool;
}

impl Finite for f64 {
    fn finite(&self) -> bool {
        self.is_finite()
    }
}

impl Finite for i32 {
    fn finite(&self) -> bool {
        true
    }
}

impl Finite for String {
    fn finite(&self) -> bool {
        true
    }
}

impl Finite for bool {
    fn finite(&self) -> bool {
        true
    }
}
