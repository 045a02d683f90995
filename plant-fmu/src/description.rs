//! The plant's modelDescription.xml and GUID, generated from its variable table.

use crate::variables::{esaa_variables, ARRAYS, STRUCTURAL};
use esaa_fmi_export::description::{self, Description};
use esaa_fmi_export::variables::Fmi;

/// modelIdentifier: the binary is `binaries/linux64/esaa_plant.so`.
pub const MODEL_IDENTIFIER: &str = "esaa_plant";

fn describe(n: usize, f: impl FnOnce(&Description) -> String) -> String {
    f(&Description {
        identifier: MODEL_IDENTIFIER,
        description: format!("Array of {n} electromagnetic soft actuators: mass-spring-damper chain with thermal dynamics and seeded noise (cm, cN, s)"),
        tool: "esaa-plant-fmu",
        version: env!("CARGO_PKG_VERSION"),
        stop: 30.0,
        step: 0.001,
        categories: &[],
        variables: &esaa_variables(n),
        arrays: ARRAYS,
        structural: Some(STRUCTURAL),
    })
}

/// The GUID of the FMU for `n` actuators (any change of the table gives a new one).
pub fn guid(n: usize) -> String {
    guid_as(n, Fmi::V2)
}

/// [`guid`] of the FMU as `fmi` (FMI 3.0: its instantiation token).
pub fn guid_as(n: usize, fmi: Fmi) -> String {
    describe(n, |d| description::guid(d, fmi))
}

/// The complete modelDescription.xml for `n` actuators.
pub fn model_description(n: usize) -> String {
    model_description_as(n, Fmi::V2)
}

/// [`model_description`] of the FMU as `fmi`.
pub fn model_description_as(n: usize, fmi: Fmi) -> String {
    describe(n, |d| description::model_description(d, fmi))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_committed_description_is_the_generated_one() {
        let committed = include_str!("../../modelDescription/modelDescription.xml");
        assert!(
            committed == model_description(10),
            "modelDescription/modelDescription.xml is stale: regenerate it with `esaa fmu --description modelDescription/modelDescription.xml`"
        );
    }

    #[test]
    fn outputs_declare_that_they_depend_on_no_input() {
        // No `dependencies` means "on every input" in FMI 2.0 (an algebraic loop to PyFMI); the
        // outputs are functions of the state only, so each declares the empty list.
        let xml = model_description(3);
        let outputs = &xml[xml.find("<Outputs>").unwrap()..xml.find("</Outputs>").unwrap()];
        let unknowns: Vec<&str> = outputs.lines().filter(|l| l.contains("<Unknown")).collect();
        assert_eq!(unknowns.len(), 2 + 3);
        for u in unknowns {
            assert!(u.contains(r#"dependencies="""#), "{u}");
        }
    }

    #[test]
    fn guid_is_in_the_description_and_depends_on_n() {
        let xml = model_description(10);
        assert!(xml.contains(&format!(r#"guid="{}""#, guid(10))));
        assert_ne!(guid(10), guid(11));
        assert_eq!(guid(10).len(), 38);
    }
}
