//! An FMI 2.0 Co-Simulation importer for any FMU: [`archive`] unpacks it, [`schema`] reads its
//! modelDescription.xml, [`library`] resolves the binary's symbols, [`instance`] is the safe,
//! typed instance that frees itself on drop and turns raw statuses into results.

pub mod archive;
pub mod instance;
pub mod library;
pub mod schema;

pub use archive::Fmu;
pub use instance::{FmiError, Instance};
pub use schema::{ModelDescription, ScalarVariable};
