//! The controller FMU's modelDescription.xml and GUID, generated from its variable table.

use crate::model::Config;
use crate::variables::{controller_variables, ARRAYS};
use esaa_fmi_export::description::{self, Description};
use esaa_fmi_export::variables::Fmi;

/// modelIdentifier: the binary is `binaries/linux64/esaa_control.so`.
pub const MODEL_IDENTIFIER: &str = "esaa_control";

/// The categories it logs beyond the layer's: always on.
pub const CATEGORIES: &[(&str, &str)] = &[(
    "logEvents",
    "The plan (its time, K*, windows), the remote run's controller, the run's end",
)];

fn describe(c: &Config, f: impl FnOnce(&Description) -> String) -> String {
    let packaged = c.scenario_sha256.as_ref().map_or(String::new(), |h| {
        format!("; packaged scenario SHA-256 {h}")
    });
    f(&Description {
        identifier: c.identifier.as_deref().unwrap_or(MODEL_IDENTIFIER),
        description: format!(
            "The esaa controller of an array of {} electromagnetic soft actuators: Kalman filter, discounted LQG tracker and actuator switching, computed in the FMU or by a controller service over Zenoh (cm, cN, s){packaged}",
            c.actuators
        ),
        tool: "esaa-controller-fmu",
        version: env!("CARGO_PKG_VERSION"),
        stop: c.stop,
        step: c.step,
        categories: CATEGORIES,
        variables: &controller_variables(c.actuators, &c.parameters),
        arrays: ARRAYS,
        structural: None,
    })
}

/// The GUID of the controller FMU packaged with `c`.
pub fn guid(c: &Config, fmi: Fmi) -> String {
    describe(c, |d| description::guid(d, fmi))
}

/// The complete modelDescription.xml of the controller FMU packaged with `c`.
pub fn model_description(c: &Config, fmi: Fmi) -> String {
    describe(c, |d| description::model_description(d, fmi))
}
