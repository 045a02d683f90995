//! The ESAA plant as an FMI 2.0 Co-Simulation FMU.
//!
//! Layers, from the host inwards: [`ffi`] (the C ABI: all `unsafe`, handle checks, panics caught),
//! [`instance`] (the generic FMI 2.0 CS state machine and variable rules over any [`Model`]),
//! [`esaa`] (esaa-model's plant as a [`Model`]). [`variables`] is the one table that names every
//! variable; [`description`] renders modelDescription.xml and the GUID from it.

// The C ABI is unsafe by nature (`ffi` only; each block says why it is sound).
#![allow(unsafe_code)]

pub mod description;
pub mod esaa;
pub mod ffi;
pub mod instance;
pub mod model;
pub mod variables;

pub use model::Model;
