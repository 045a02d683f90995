//! The contract between a simulation model and the generic FMI 2.0 layer. A model knows its
//! variables and values; the layer does the FMI state machine, the checks of causality and
//! variability, logging and time. A model's error says which FMI status it means; the layer
//! logs its message and answers with that status.

use crate::instance::Log;
use crate::variables::{Array, Fmi, Structural, Variable};
use std::path::Path;

/// Why a model refused a call, as the standard distinguishes it.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// Nothing changed and the call may succeed otherwise: a step the master may retry
    /// shorter (fmi2Discard; the instance stays at its last successful time).
    #[error("{0}")]
    Discard(String),
    /// The call failed (fmi2Error).
    #[error("{0}")]
    Error(String),
}

impl ModelError {
    /// A value reference the model does not have (the layer passes only the table's, so this
    /// is the model's own slip).
    pub fn unknown(vr: u32) -> Self {
        Self::Error(format!("value reference {vr} is not one of this model's"))
    }
}

pub trait Model: Sized + Send + 'static {
    /// Log categories beyond the layer's (`description::LOG_CATEGORIES`), always logged.
    const CATEGORIES: &'static [(&'static str, &'static str)] = &[];
    /// Builds the model, reading its configuration from the FMU's resources folder if given.
    fn instantiate(resources: Option<&Path>) -> Result<Self, ModelError>;
    /// The runs of table elements that FMI 3.0 exports as arrays.
    const ARRAYS: &'static [Array] = &[];
    /// The parameter that counts the arrays' rows, if the model can be re-sized (FMI 3.0's
    /// configuration mode then [`resize`](Model::resize)s it).
    const STRUCTURAL: Option<Structural> = None;
    /// Rebuilds the model for `rows` (within the structural parameter's range), before
    /// initialisation: its table, arrays and start values follow; the GUID stays the one it was
    /// instantiated with.
    fn resize(&mut self, rows: usize) -> Result<(), ModelError> {
        let _ = rows;
        Err(ModelError::Error("this model's size is fixed".into()))
    }
    /// The GUID (FMI 3.0: instantiation token) of the model description this model implements
    /// exported as `fmi`.
    fn guid(&self, fmi: Fmi) -> String;
    /// The variable table; the layer only passes value references of the right type from it.
    fn variables(&self) -> &[Variable];
    fn get_real(&mut self, vr: u32) -> Result<f64, ModelError>;
    fn set_real(&mut self, vr: u32, value: f64) -> Result<(), ModelError>;
    fn get_integer(&mut self, vr: u32) -> Result<i32, ModelError>;
    fn set_integer(&mut self, vr: u32, value: i32) -> Result<(), ModelError>;
    fn get_boolean(&mut self, vr: u32) -> Result<bool, ModelError>;
    fn set_boolean(&mut self, vr: u32, value: bool) -> Result<(), ModelError>;
    /// Only models with String variables are asked.
    fn get_string(&mut self, vr: u32) -> Result<String, ModelError> {
        Err(ModelError::Error(format!("{vr} is not a String variable")))
    }
    fn set_string(&mut self, vr: u32, value: &str) -> Result<(), ModelError> {
        let _ = value;
        Err(ModelError::Error(format!("{vr} is not a String variable")))
    }
    /// Parameters are final: build whatever depends on them, reporting on long work to `log`.
    fn initialize(&mut self, log: &dyn Log) -> Result<(), ModelError>;
    /// The simulation is over (fmi2Terminate): let go of what is shared (a remote run).
    fn terminate(&mut self) {}
    /// Advances by h > 0 with the inputs held.
    fn do_step(&mut self, h: f64) -> Result<(), ModelError>;
    /// Time advanced since initialisation, s (kept drift-free by the model).
    fn elapsed(&self) -> f64;
    /// Back to the start values (the size it was instantiated with among them).
    fn reset(&mut self);
    /// Everything that evolves, as bytes (an explicit format, never a memory image).
    fn save(&self) -> Vec<u8>;
    /// The inverse of `save`; refuses bytes of another configuration and changes nothing then.
    fn load(&mut self, bytes: &[u8]) -> Result<(), ModelError>;
}
