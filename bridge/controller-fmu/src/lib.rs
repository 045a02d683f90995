//! The esaa controller as an FMI 2.0 Co-Simulation model ([`ControllerFmu`]), for any FMI
//! master to step beside a plant: each doStep answers the measurement `y` set before it with
//! the command `u[i]` over the step, computed here (the [`Controller::tick`] the controller
//! service runs) or, when the `endpoint` parameter names one, by a controller service reached
//! over Zenoh, as a master of docs/protocol.md does.
//!
//! This crate holds the model, its [`variables`] table and [`description`]; the cdylib of
//! `library/` exports it (no other crate may link those C symbols), `esaa fmu --controller`
//! packages it.
//!
//! [`Controller::tick`]: esaa_controller::Controller::tick

pub mod description;
mod model;
pub mod variables;

pub use model::{sha256, Config, ControllerFmu, CONFIG_FILE, SCENARIO_FILE};
