//! The parts of modelDescription.xml a Co-Simulation master needs, by serde (quick-xml).

use serde::Deserialize;

#[derive(Clone, Debug, Deserialize)]
pub struct ModelDescription {
    #[serde(rename = "@fmiVersion")]
    pub fmi_version: String,
    #[serde(rename = "@modelName")]
    pub model_name: String,
    #[serde(rename = "@guid")]
    pub guid: String,
    #[serde(rename = "CoSimulation")]
    pub co_simulation: Option<CoSimulation>,
    #[serde(rename = "DefaultExperiment")]
    pub default_experiment: Option<DefaultExperiment>,
    #[serde(rename = "ModelVariables")]
    pub model_variables: ModelVariables,
}

#[derive(Clone, Debug, Deserialize)]
pub struct CoSimulation {
    #[serde(rename = "@modelIdentifier")]
    pub model_identifier: String,
    #[serde(rename = "@canHandleVariableCommunicationStepSize", default)]
    pub can_handle_variable_communication_step_size: bool,
}

#[derive(Clone, Debug, Deserialize)]
pub struct DefaultExperiment {
    #[serde(rename = "@stepSize")]
    pub step_size: Option<f64>,
}

#[derive(Clone, Debug, Default, Deserialize)]
pub struct ModelVariables {
    #[serde(rename = "ScalarVariable", default)]
    pub variables: Vec<ScalarVariable>,
}

#[derive(Clone, Debug, Deserialize)]
pub struct ScalarVariable {
    #[serde(rename = "@name")]
    pub name: String,
    #[serde(rename = "@valueReference")]
    pub value_reference: u32,
    #[serde(rename = "@causality", default)]
    pub causality: Causality,
    #[serde(rename = "@variability", default)]
    pub variability: Variability,
    #[serde(rename = "Real")]
    pub real: Option<Typed>,
    #[serde(rename = "Integer")]
    pub integer: Option<Typed>,
    #[serde(rename = "Boolean")]
    pub boolean: Option<Typed>,
}

/// FMI 2.0 causality (default `local`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "camelCase")]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
    #[default]
    Local,
    Independent,
}

/// FMI 2.0 variability (default `continuous`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "camelCase")]
pub enum Variability {
    Constant,
    Fixed,
    Tunable,
    Discrete,
    #[default]
    Continuous,
}

/// The type element; only its presence matters here.
#[derive(Clone, Debug, Deserialize)]
pub struct Typed {
    #[serde(rename = "@start")]
    pub start: Option<String>,
}

/// The FMI type of a variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Real,
    Integer,
    Boolean,
    Other,
}

impl ScalarVariable {
    pub fn kind(&self) -> Kind {
        if self.real.is_some() {
            Kind::Real
        } else if self.integer.is_some() {
            Kind::Integer
        } else if self.boolean.is_some() {
            Kind::Boolean
        } else {
            Kind::Other
        }
    }
}

impl ModelDescription {
    pub fn parse(xml: &str) -> Result<Self, quick_xml::DeError> {
        quick_xml::de::from_str(xml)
    }

    pub fn variable(&self, name: &str) -> Option<&ScalarVariable> {
        self.model_variables
            .variables
            .iter()
            .find(|v| v.name == name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_our_committed_description() {
        let xml = include_str!("../../../modelDescription/modelDescription.xml");
        let md = ModelDescription::parse(xml).unwrap();
        assert_eq!(md.fmi_version, "2.0");
        assert_eq!(
            md.co_simulation.as_ref().unwrap().model_identifier,
            "esaa_plant"
        );
        let u3 = md.variable("u[3]").unwrap();
        assert_eq!(
            (u3.value_reference, u3.causality, u3.kind()),
            (1003, Causality::Input, Kind::Real)
        );
        assert_eq!(md.variable("seed").unwrap().kind(), Kind::Integer);
        assert_eq!(md.variable("k1").unwrap().variability, Variability::Fixed);
        assert_eq!(md.variable("noise").unwrap().kind(), Kind::Boolean);
        assert!(ModelDescription::parse("<fmiModelDescription/>").is_err());
    }
}
