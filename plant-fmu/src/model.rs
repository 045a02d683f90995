//! The contract between a simulation model and the generic FMI 2.0 layer. A model knows its
//! variables and values; the layer does the FMI state machine, the checks of causality and
//! variability, logging and time. Errors are plain messages, logged by the layer.

use crate::variables::Variable;
use std::path::Path;

pub trait Model: Sized + Send + 'static {
    /// Builds the model, reading its configuration from the FMU's resources folder if given.
    fn instantiate(resources: Option<&Path>) -> Result<Self, String>;
    /// The GUID of the model description this model implements.
    fn guid(&self) -> String;
    /// The variable table; the layer only passes value references of the right type from it.
    fn variables(&self) -> &[Variable];
    fn get_real(&mut self, vr: u32) -> Result<f64, String>;
    fn set_real(&mut self, vr: u32, value: f64) -> Result<(), String>;
    fn get_integer(&mut self, vr: u32) -> Result<i32, String>;
    fn set_integer(&mut self, vr: u32, value: i32) -> Result<(), String>;
    fn get_boolean(&mut self, vr: u32) -> Result<bool, String>;
    fn set_boolean(&mut self, vr: u32, value: bool) -> Result<(), String>;
    /// Parameters are final: build whatever depends on them.
    fn initialize(&mut self) -> Result<(), String>;
    /// Advances by h > 0 with the inputs held.
    fn do_step(&mut self, h: f64) -> Result<(), String>;
    /// Time advanced since initialisation, s (kept drift-free by the model).
    fn elapsed(&self) -> f64;
    /// Back to the start values.
    fn reset(&mut self);
    /// Everything that evolves, as bytes (an explicit format, never a memory image).
    fn save(&self) -> Vec<u8>;
    /// The inverse of `save`; refuses bytes of another configuration and changes nothing then.
    fn load(&mut self, bytes: &[u8]) -> Result<(), String>;
}
