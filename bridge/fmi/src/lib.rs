//! An FMI 2.0 and 3.0 Co-Simulation importer for any FMU, in layers: [`archive`] unpacks it and maps
//! this platform to its binary folder, [`schema`] reads modelDescription.xml (causality and
//! variability as enums), [`library`] is the one table of the binary's symbols, and
//! [`instance`] is the safe, typed instance: statuses become `Result`s carrying the FMU's own
//! logged reason, the lifecycle ends in fmi2Terminate and fmi2FreeInstance on drop, and
//! warnings go to the `log` facade.

// The importer calls the FMU's C functions: unsafe is its job (each block says why it is sound).
#![allow(unsafe_code)]

pub mod archive;
pub mod instance;
pub mod library;
pub mod schema;
pub mod simulate;

pub use archive::{platform, platform3, Fmu, OpenError};
pub use instance::{Access, FmiError, Instance, Number, Returned};
pub use schema::{Causality, Element, Kind, ModelDescription, ScalarVariable, Variability};
