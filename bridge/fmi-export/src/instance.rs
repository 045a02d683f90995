//! The generic FMI 2.0 Co-Simulation layer over a [`Model`]: the state machine, the rules of
//! causality and variability for get/set, drift-free time, FMU states and logging. Safe Rust;
//! the C ABI in `ffi` only converts pointers and calls these methods.

use crate::model::{Model, ModelError};
use crate::variables::{self, Causality, Fmi, Item, Structural, Value, Variability, Variable};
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
    /// FMI 3.0's configuration mode: the structural parameter may be set.
    Configuration,
}

impl State {
    fn name(self) -> &'static str {
        match self {
            State::Instantiated => "the instantiated state",
            State::InitializationMode => "initialisation mode",
            State::StepComplete => "step-complete mode",
            State::Terminated => "the terminated state",
            State::Error => "the error state",
            State::Configuration => "configuration mode",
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
            State::Configuration,
        ]
        .into_iter()
        .find(|s| s.code() == c)
    }
}

/// Where an instance's messages go (the host's logger callback, in the C ABI).
pub trait Log: Send {
    fn log(&self, status: Status, category: &str, message: &str);
}

use crate::description::TIME_VR;

/// FMI 3.0 value references as the table's, by [`Instance::expand`].
enum Expanded {
    /// As given: scalars only.
    Given,
    /// One array's elements.
    Array(std::sync::Arc<[u32]>),
    Many(Vec<u32>),
}

impl Expanded {
    fn of<'a>(&'a self, given: &'a [u32]) -> &'a [u32] {
        match self {
            Expanded::Given => given,
            Expanded::Array(a) => a,
            Expanded::Many(v) => v,
        }
    }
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
    fmi: Fmi,
    /// FMI 3.0's arrays (a few): (kind, its value reference, its elements'), scanned on
    /// every get and set, where a hash lookup cost a tenth of a step.
    arrays: Vec<(u8, u32, std::sync::Arc<[u32]>)>,
    /// FMI 3.0's structural parameter (a UInt64, set in configuration mode), if the model
    /// has one; FMI 2.0 has none.
    structural: Option<Structural>,
}

/// The lookups an instance derives from its model's table: (kind, value reference) -> index,
/// and FMI 3.0's arrays. Rebuilt whenever the table changes (a re-size, a reset).
type Tables = (
    HashMap<(u8, u32), usize>,
    Vec<(u8, u32, std::sync::Arc<[u32]>)>,
);

fn tables<M: Model>(model: &M) -> Result<Tables, String> {
    let arrays = variables::items(model.variables(), M::ARRAYS)?
        .into_iter()
        .filter_map(|it| match it {
            Item::Array { vr, elements, .. } => Some((
                kind(&elements[0]) as u8,
                vr,
                elements.iter().map(|e| e.vr).collect::<Vec<_>>().into(),
            )),
            Item::Scalar(_) => None,
        })
        .collect();
    let by_vr = model
        .variables()
        .iter()
        .enumerate()
        .map(|(i, v)| ((kind(v) as u8, v.vr), i))
        .collect();
    Ok((by_vr, arrays))
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Kind {
    Real,
    Integer,
    Boolean,
    String,
}

impl Kind {
    fn name(self, fmi: Fmi) -> &'static str {
        match (self, fmi) {
            (Kind::Real, Fmi::V2) => "Real",
            (Kind::Real, Fmi::V3) => "Float64",
            (Kind::Integer, Fmi::V2) => "Integer",
            (Kind::Integer, Fmi::V3) => "Int32",
            (Kind::Boolean, _) => "Boolean",
            (Kind::String, _) => "String",
        }
    }
}

/// The name, in `fmi`, of the function that FMI 2.0 calls `f2`: messages name what the host
/// called.
fn named(fmi: Fmi, f2: &str) -> &str {
    if fmi == Fmi::V2 {
        return f2;
    }
    match f2 {
        "fmi2Instantiate" => "fmi3InstantiateCoSimulation",
        "fmi2SetupExperiment" | "fmi2EnterInitializationMode" => "fmi3EnterInitializationMode",
        "fmi2ExitInitializationMode" => "fmi3ExitInitializationMode",
        "fmi2SetDebugLogging" => "fmi3SetDebugLogging",
        "fmi2Terminate" => "fmi3Terminate",
        "fmi2DoStep" => "fmi3DoStep",
        "fmi2GetReal" => "fmi3GetFloat64",
        "fmi2SetReal" => "fmi3SetFloat64",
        "fmi2GetInteger" => "fmi3GetInt32",
        "fmi2SetInteger" => "fmi3SetInt32",
        "fmi2GetBoolean" => "fmi3GetBoolean",
        "fmi2SetBoolean" => "fmi3SetBoolean",
        "fmi2GetString" => "fmi3GetString",
        "fmi2SetString" => "fmi3SetString",
        other => other,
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
    /// fmi2Instantiate (or fmi3InstantiateCoSimulation) after the ABI checks: builds the model
    /// and checks the GUID (the instantiation token) of `fmi`'s description.
    pub fn new(
        guid: &str,
        resources: Option<&std::path::Path>,
        log: Box<dyn Log>,
        fmi: Fmi,
    ) -> Result<Self, (Box<dyn Log>, String)> {
        let function = named(fmi, "fmi2Instantiate");
        let model = match M::instantiate(resources) {
            Ok(m) => m,
            Err(e) => return Err((log, format!("{function}: {e}"))),
        };
        if model.guid(fmi) != guid {
            let expected = model.guid(fmi);
            return Err((
                log,
                format!("{function}: GUID {guid} does not match this binary's {expected} (modelDescription.xml and binary of different builds?)"),
            ));
        }
        let (by_vr, arrays) = match tables(&model) {
            Ok(t) => t,
            Err(e) => return Err((log, format!("{function}: the model's variable table: {e}"))),
        };
        Ok(Self {
            model,
            state: State::Instantiated,
            start: 0.0,
            stop: None,
            log,
            log_calls: false,
            by_vr,
            fmi,
            arrays,
            structural: M::STRUCTURAL.filter(|_| fmi == Fmi::V3),
        })
    }

    /// After the model's table changed.
    fn rebuild(&mut self) -> Result<(), String> {
        (self.by_vr, self.arrays) = tables(&self.model)?;
        Ok(())
    }

    /// `f2`'s name in this instance's FMI version.
    fn name<'a>(&self, f2: &'a str) -> &'a str {
        named(self.fmi, f2)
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

    /// `Ok` when `function` (named as FMI 2.0 names it, renamed only for the message: this is
    /// on every step's path) may be called in the current state, else the logged error.
    fn allowed(&self, function: &str, states: &[State]) -> Result<(), Status> {
        if states.contains(&self.state) {
            Ok(())
        } else {
            Err(self.error(&format!(
                "{} must not be called in {}",
                self.name(function),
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
                "{}: unknown log category {bad:?} (known: {})",
                self.name("fmi2SetDebugLogging"),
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
                "{}: start time {start} and stop time {stop:?} must be finite with stop >= start",
                self.name("fmi2SetupExperiment")
            ));
        }
        self.trace(|| {
            format!(
                "{}(start {start}, stop {stop:?})",
                self.name("fmi2SetupExperiment")
            )
        });
        self.start = start;
        self.stop = stop;
        Status::Ok
    }

    pub fn enter_initialization_mode(&mut self) -> Status {
        if let Err(s) = self.allowed(
            self.name("fmi2EnterInitializationMode"),
            &[State::Instantiated],
        ) {
            return s;
        }
        self.state = State::InitializationMode;
        Status::Ok
    }

    pub fn exit_initialization_mode(&mut self) -> Status {
        if let Err(s) = self.allowed(
            self.name("fmi2ExitInitializationMode"),
            &[State::InitializationMode],
        ) {
            return s;
        }
        if let Err(e) = self.model.initialize(&*self.log) {
            // FMI 2.0 (2.1.3): an fmi2Error leaves only reset, free or a saved state; a second
            // attempt must not succeed as if the first had not failed.
            self.state = State::Error;
            return self.error(&format!("{}: {e}", self.name("fmi2ExitInitializationMode")));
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
        if self.structural.is_some() {
            if let Err(e) = self.rebuild() {
                self.state = State::Error;
                return self.error(&format!("fmi3Reset: the model's variable table: {e}"));
            }
        }
        Status::Ok
    }

    /// fmi3EnterConfigurationMode: from the instantiated state, where the model has a
    /// structural parameter.
    pub fn enter_configuration_mode(&mut self) -> Status {
        let f = "fmi3EnterConfigurationMode";
        if self.structural.is_none() {
            return self.error(&format!(
                "{f}: this FMU has no structural parameters to configure: its array size is fixed when it is generated"
            ));
        }
        if let Err(s) = self.allowed(f, &[State::Instantiated]) {
            return s;
        }
        self.state = State::Configuration;
        Status::Ok
    }

    pub fn exit_configuration_mode(&mut self) -> Status {
        if let Err(s) = self.allowed("fmi3ExitConfigurationMode", &[State::Configuration]) {
            return s;
        }
        self.state = State::Instantiated;
        Status::Ok
    }

    /// The structural parameter a UInt64 get or set `f` of `values` values names in `vrs`
    /// (only it, a scalar), or the logged refusal.
    fn structural_call(&self, f: &str, vrs: &[u32], values: usize) -> Result<Structural, Status> {
        let Some(s) = self.structural else {
            return Err(self.no_such_type(f, vrs));
        };
        if vrs.len() != values {
            return Err(self.error(&format!(
                "{f}: {} value references of scalars, but nValues is {values}",
                vrs.len()
            )));
        }
        match vrs.iter().find(|&&vr| vr != s.vr) {
            Some(vr) => Err(self.no_such_type(f, std::slice::from_ref(vr))),
            None => Ok(s),
        }
    }

    /// fmi3GetUInt64: the structural parameter, the only UInt64.
    pub fn get_uint64(&mut self, vrs: &[u32], out: &mut [u64]) -> Status {
        let f = "fmi3GetUInt64";
        let s = match self.structural_call(f, vrs, out.len()) {
            Ok(s) => s,
            Err(status) => return status,
        };
        if self.state == State::Instantiated {
            return self.error(&format!("{f} must not be called in {}", self.state.name()));
        }
        for slot in out.iter_mut() {
            match self.model.get_integer(s.vr) {
                Ok(n) => *slot = u64::try_from(n).unwrap_or(0),
                Err(e) => return self.error(&format!("{f}: {e}")),
            }
        }
        Status::Ok
    }

    /// fmi3SetUInt64: the structural parameter, in configuration mode, within its range. The
    /// model is re-sized at once, so every later call sees the new arrays.
    pub fn set_uint64(&mut self, vrs: &[u32], values: &[u64]) -> Status {
        let f = "fmi3SetUInt64";
        let s = match self.structural_call(f, vrs, values.len()) {
            Ok(s) => s,
            Err(status) => return status,
        };
        let name = (self.by_vr.get(&(Kind::Integer as u8, s.vr)))
            .map_or("the structural parameter", |&i| {
                &self.model.variables()[i].name
            })
            .to_string();
        if self.state != State::Configuration {
            return self.error(&format!(
                "{f}: {name} is a structural parameter, set only in configuration mode (fmi3EnterConfigurationMode), not in {}",
                self.state.name()
            ));
        }
        let Some(&n) = values.last() else {
            return Status::Ok;
        };
        if let Some(bad) = values.iter().find(|v| !(s.min..=s.max).contains(v)) {
            return self.error(&format!(
                "{f}: {name} = {bad}, must be {}..={}",
                s.min, s.max
            ));
        }
        self.trace(|| format!("{f}({name} = {n})"));
        let (before, old) = (self.model.save(), self.size());
        let rows = usize::try_from(n).expect("at most max, a usize");
        let resized = self.model.resize(rows).map_err(|e| e.to_string());
        if let Err(e) = resized.and_then(|()| self.rebuild()) {
            // As it was: the old size's table and values.
            let restored = self.model.resize(old).is_ok()
                && self.model.load(&before).is_ok()
                && self.rebuild().is_ok();
            if !restored {
                self.state = State::Error;
            }
            return self.error(&format!("{f}: {name} = {n}: {e}"));
        }
        Status::Ok
    }

    /// The structural parameter's value now (the model's row count).
    fn size(&mut self) -> usize {
        self.structural
            .and_then(|s| self.model.get_integer(s.vr).ok())
            .and_then(|n| usize::try_from(n).ok())
            .unwrap_or(0)
    }

    fn variable(&self, function: &str, k: Kind, vr: u32) -> Result<&Variable, Status> {
        if k == Kind::Integer && self.structural.is_some_and(|s| s.vr == vr) {
            return Err(self.error(&format!(
                "{function}: value reference {vr} is the structural parameter, a variable of type UInt64, not Int32"
            )));
        }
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
                        kind(v).name(self.fmi),
                        k.name(self.fmi)
                    ),
                    None => format!(
                        "{function}: {vr} is not the value reference of a {} variable",
                        k.name(self.fmi)
                    ),
                }))
            }
        }
    }

    /// The FMI 2.0 rule for setting a variable in the current state.
    fn check_set(&self, function: &str, v: &Variable) -> Result<(), Status> {
        let settable = match (v.causality, v.variability) {
            (_, Variability::Constant) => false,
            (Causality::Input, _) => !matches!(
                self.state,
                State::Terminated | State::Error | State::Configuration
            ),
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
        self.get(self.name("fmi2GetReal"), Kind::Real, vrs, out, |m, vr| {
            m.get_real(vr)
        })
    }

    pub fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> Status {
        self.get(
            self.name("fmi2GetInteger"),
            Kind::Integer,
            vrs,
            out,
            |m, vr| m.get_integer(vr),
        )
    }

    pub fn get_boolean(&mut self, vrs: &[u32], out: &mut [bool]) -> Status {
        self.get(
            self.name("fmi2GetBoolean"),
            Kind::Boolean,
            vrs,
            out,
            |m, vr| m.get_boolean(vr),
        )
    }

    pub fn get_string(&mut self, vrs: &[u32], out: &mut [String]) -> Status {
        self.get(
            self.name("fmi2GetString"),
            Kind::String,
            vrs,
            out,
            |m, vr| m.get_string(vr),
        )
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
        self.set(
            self.name("fmi2SetReal"),
            Kind::Real,
            vrs,
            values,
            |m, vr, v| m.set_real(vr, v),
        )
    }

    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Status {
        self.set(
            self.name("fmi2SetInteger"),
            Kind::Integer,
            vrs,
            values,
            |m, vr, v| m.set_integer(vr, v),
        )
    }

    pub fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Status {
        self.set(
            self.name("fmi2SetBoolean"),
            Kind::Boolean,
            vrs,
            values,
            |m, vr, v| m.set_boolean(vr, v),
        )
    }

    pub fn set_string(&mut self, vrs: &[u32], values: &[String]) -> Status {
        self.set(
            self.name("fmi2SetString"),
            Kind::String,
            vrs,
            values,
            |m, vr, v| m.set_string(vr, &v),
        )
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

    /// FMI 3.0's value references as the table's: an array's become its elements, in order;
    /// the count must be the host's `nValues`.
    /// Without an allocation in the per-step cases: scalars only, or one array.
    fn expand(
        &self,
        function: &str,
        k: Kind,
        vrs: &[u32],
        values: usize,
    ) -> Result<Expanded, Status> {
        let array = |vr: &u32| {
            (self.arrays.iter())
                .find(|(kind, a, _)| *kind == k as u8 && a == vr)
                .map(|(.., elements)| elements)
        };
        let out = match vrs {
            [one] => match array(one) {
                Some(elements) => Expanded::Array(elements.clone()),
                None => Expanded::Given,
            },
            _ if !vrs.iter().any(|vr| array(vr).is_some()) => Expanded::Given,
            _ => {
                let mut out = Vec::with_capacity(values);
                for vr in vrs {
                    match array(vr) {
                        Some(elements) => out.extend_from_slice(elements),
                        None => out.push(*vr),
                    }
                }
                Expanded::Many(out)
            }
        };
        let len = out.of(vrs).len();
        if len != values {
            return Err(self.error(&format!(
                "{function}: the {} value references hold {len} values, but nValues is {values}",
                vrs.len(),
            )));
        }
        Ok(out)
    }

    /// fmi3GetFloat64: scalars, arrays and `time`.
    pub fn get_float64(&mut self, vrs: &[u32], out: &mut [f64]) -> Status {
        let f = "fmi3GetFloat64";
        let expanded = match self.expand(f, Kind::Real, vrs, out.len()) {
            Ok(v) => v,
            Err(s) => return s,
        };
        let vrs = expanded.of(vrs);
        if !vrs.contains(&TIME_VR) {
            return self.get(f, Kind::Real, vrs, out, |m, vr| m.get_real(vr));
        }
        for (&vr, slot) in vrs.iter().zip(out.iter_mut()) {
            let s = if vr == TIME_VR {
                self.check_get(f)
                    .map(|()| *slot = self.time())
                    .err()
                    .unwrap_or(Status::Ok)
            } else {
                self.get(f, Kind::Real, &[vr], std::slice::from_mut(slot), |m, vr| {
                    m.get_real(vr)
                })
            };
            if s != Status::Ok {
                return s;
            }
        }
        Status::Ok
    }

    pub fn set_float64(&mut self, vrs: &[u32], values: &[f64]) -> Status {
        let f = "fmi3SetFloat64";
        if vrs.contains(&TIME_VR) {
            return self.error(&format!("{f}: time is the independent variable; it advances by fmi3DoStep and cannot be set"));
        }
        match self.expand(f, Kind::Real, vrs, values.len()) {
            Ok(e) => self.set(f, Kind::Real, e.of(vrs), values, |m, vr, v| {
                m.set_real(vr, v)
            }),
            Err(s) => s,
        }
    }

    pub fn get_int32(&mut self, vrs: &[u32], out: &mut [i32]) -> Status {
        let f = "fmi3GetInt32";
        match self.expand(f, Kind::Integer, vrs, out.len()) {
            Ok(e) => self.get(f, Kind::Integer, e.of(vrs), out, |m, vr| m.get_integer(vr)),
            Err(s) => s,
        }
    }

    pub fn set_int32(&mut self, vrs: &[u32], values: &[i32]) -> Status {
        let f = "fmi3SetInt32";
        match self.expand(f, Kind::Integer, vrs, values.len()) {
            Ok(e) => self.set(f, Kind::Integer, e.of(vrs), values, |m, vr, v| {
                m.set_integer(vr, v)
            }),
            Err(s) => s,
        }
    }

    pub fn get_boolean3(&mut self, vrs: &[u32], out: &mut [bool]) -> Status {
        let f = "fmi3GetBoolean";
        match self.expand(f, Kind::Boolean, vrs, out.len()) {
            Ok(e) => self.get(f, Kind::Boolean, e.of(vrs), out, |m, vr| m.get_boolean(vr)),
            Err(s) => s,
        }
    }

    pub fn set_boolean3(&mut self, vrs: &[u32], values: &[bool]) -> Status {
        let f = "fmi3SetBoolean";
        match self.expand(f, Kind::Boolean, vrs, values.len()) {
            Ok(e) => self.set(f, Kind::Boolean, e.of(vrs), values, |m, vr, v| {
                m.set_boolean(vr, v)
            }),
            Err(s) => s,
        }
    }

    pub fn get_string3(&mut self, vrs: &[u32], out: &mut [String]) -> Status {
        let f = "fmi3GetString";
        match self.expand(f, Kind::String, vrs, out.len()) {
            Ok(e) => self.get(f, Kind::String, e.of(vrs), out, |m, vr| m.get_string(vr)),
            Err(s) => s,
        }
    }

    pub fn set_string3(&mut self, vrs: &[u32], values: &[String]) -> Status {
        let f = "fmi3SetString";
        match self.expand(f, Kind::String, vrs, values.len()) {
            Ok(e) => self.set(f, Kind::String, e.of(vrs), values, |m, vr, v| {
                m.set_string(vr, &v)
            }),
            Err(s) => s,
        }
    }

    /// A get or set of a type no variable of this FMU has (fmi3GetFloat32, fmi3SetUInt64, ...):
    /// refused, naming what each value reference is.
    pub fn no_such_type(&self, function: &str, vrs: &[u32]) -> Status {
        let what: Vec<String> = vrs
            .iter()
            .take(3)
            .map(
                |&vr| match self.model.variables().iter().find(|v| v.vr == vr) {
                    Some(v) => format!("{vr} is {}, of type {}", v.name, kind(v).name(self.fmi)),
                    None if vr == TIME_VR => format!("{vr} is time, of type Float64"),
                    None => match self.arrays.iter().find(|(_, a, _)| *a == vr) {
                        Some(&(k, ..)) => format!(
                            "{vr} is an array of type {}",
                            [Kind::Real, Kind::Integer, Kind::Boolean, Kind::String]
                                .into_iter()
                                .find(|x| *x as u8 == k)
                                .map_or("?", |x| x.name(self.fmi))
                        ),
                        None => format!("{vr} is no variable's"),
                    },
                },
            )
            .collect();
        self.error(&format!(
            "{function}: this FMU has no variable of that type{}{}",
            if what.is_empty() { "" } else { "; " },
            what.join("; ")
        ))
    }

    pub fn do_step(&mut self, point: f64, h: f64) -> Status {
        if let Err(s) = self.allowed("fmi2DoStep", &[State::StepComplete]) {
            return s;
        }
        if !(h.is_finite() && h > 0.0) {
            return self.error(&format!(
                "{}: communicationStepSize must be finite and > 0, got {h}",
                self.name("fmi2DoStep")
            ));
        }
        let now = self.time();
        if !point.is_finite() || (point - now).abs() > TIME_TOLERANCE * now.abs().max(1.0) {
            return self.error(&format!(
                "{}: currentCommunicationPoint {point} is not the instance's time {now}",
                self.name("fmi2DoStep")
            ));
        }
        if let Some(stop) = self.stop {
            if now + h > stop + TIME_TOLERANCE * stop.abs().max(1.0) {
                return self.error(&format!(
                    "{}: a step of {h} from {now} ends after the stop time {stop}",
                    self.name("fmi2DoStep")
                ));
            }
        }
        self.trace(|| format!("{}({point}, {h})", self.name("fmi2DoStep")));
        match self.model.do_step(h) {
            Ok(()) => {}
            // The instance stays where it was (fmi2LastSuccessfulTime is its time).
            Err(ModelError::Discard(e)) => {
                self.log.log(
                    Status::Discard,
                    "logStatusDiscard",
                    &format!("{}: {e}", self.name("fmi2DoStep")),
                );
                return Status::Discard;
            }
            Err(ModelError::Error(e)) => {
                self.state = State::Error;
                return self.error(&format!("{}: {e}", self.name("fmi2DoStep")));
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
