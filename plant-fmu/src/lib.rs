//! The ESAA plant as an FMI 2.0 Co-Simulation FMU: esaa-model's plant ([`esaa`]) as a [`Model`]
//! of the generic FMI layer (esaa-fmi-export), whose C ABI [`fmi2`] exports for it.
//! [`variables`] is the one table that names every variable; [`description`] renders
//! modelDescription.xml and the GUID from it.

pub mod description;
pub mod esaa;
pub mod variables;

pub use esaa_fmi_export::{Model, ModelError};

esaa_fmi_export::export_fmi2!(esaa::EsaaPlant);
