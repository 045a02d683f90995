//! FMI 2.0 Co-Simulation export, for any [`Model`]: esaa's plant and controller FMUs are both
//! this layer over a model of their own.
//!
//! Layers, from the host inwards: [`abi`] (the C ABI: all `unsafe`, handle checks, panics
//! caught; [`export_fmi2!`] names its functions for one model), [`instance`] (the FMI 2.0 CS
//! state machine and the rules of causality and variability), the model. A model's
//! [`variables`] table is the one source of truth for its variables; [`description`] renders
//! modelDescription.xml and the GUID from it.

// The C ABI is unsafe by nature (`abi` only; each block says why it is sound).
#![allow(unsafe_code)]

pub mod abi;
pub mod abi3;
pub mod description;
pub mod instance;
pub mod model;
pub mod variables;

pub use instance::{Log, Status};
pub use model::{Model, ModelError};
