//! modelDescription.xml and the GUID of a model, both generated from its variable table.

use crate::variables::{Causality, Initial, Value, Variability, Variable, UNITS};
use std::fmt::Write;

/// Log categories every esaa FMU declares, each with what it carries.
pub const LOG_CATEGORIES: &[(&str, &str)] = &[
    (
        "logStatusError",
        "Calls refused with fmi2Error or fmi2Fatal, with the reason",
    ),
    ("logStatusWarning", "Calls answered with fmi2Warning"),
    ("logCalls", "Every fmi2SetupExperiment and fmi2DoStep call (verbose; enable it with fmi2SetDebugLogging)"),
];
const GUID_PLACEHOLDER: &str = "{00000000-0000-0000-0000-000000000000}";

/// What modelDescription.xml says besides the variables.
pub struct Description<'a> {
    /// modelName and modelIdentifier: the binary is `binaries/linux64/<identifier>.so`.
    pub identifier: &'a str,
    pub description: String,
    /// generationTool, with the version appended.
    pub tool: &'a str,
    pub version: &'a str,
    /// DefaultExperiment's stopTime and stepSize, s.
    pub stop: f64,
    pub step: f64,
    /// Categories beyond [`LOG_CATEGORIES`].
    pub categories: &'a [(&'a str, &'a str)],
    pub variables: &'a [Variable],
}

/// The GUID: a 128-bit FNV-1a hash of the model description (with the GUID itself blanked),
/// so any change of the table gives a new GUID.
pub fn guid(d: &Description) -> String {
    guid_of(&render(d, GUID_PLACEHOLDER))
}

/// The complete modelDescription.xml.
pub fn model_description(d: &Description) -> String {
    let body = render(d, GUID_PLACEHOLDER);
    body.replacen(GUID_PLACEHOLDER, &guid_of(&body), 1)
}

fn guid_of(text: &str) -> String {
    const OFFSET: u128 = 0x6c62272e07bb014262b821756295c58d;
    const PRIME: u128 = 0x0000000001000000000000000000013b;
    let h = text
        .bytes()
        .fold(OFFSET, |h, b| (h ^ b as u128).wrapping_mul(PRIME));
    let x = format!("{h:032x}");
    format!(
        "{{{}-{}-{}-{}-{}}}",
        &x[..8],
        &x[8..12],
        &x[12..16],
        &x[16..20],
        &x[20..]
    )
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Shortest text that parses back to the same f64.
fn real(v: f64) -> String {
    format!("{v:?}")
}

fn render(d: &Description, guid: &str) -> String {
    let vars = d.variables;
    let mut x = String::new();
    let w = &mut x;
    // Writing to a String cannot fail.
    let _ = writeln!(w, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        w,
        r#"<fmiModelDescription fmiVersion="2.0" modelName="{id}" guid="{guid}" description="{}" author="esaa" version="{v}" generationTool="{} {v}" variableNamingConvention="structured" numberOfEventIndicators="0">"#,
        escape(&d.description),
        escape(d.tool),
        id = d.identifier,
        v = d.version,
    );
    let _ = writeln!(
        w,
        r#"  <CoSimulation modelIdentifier="{}" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>"#,
        d.identifier
    );
    let _ = writeln!(w, "  <UnitDefinitions>");
    for (name, [kg, m, s], factor) in UNITS {
        let mut base = String::new();
        for (sym, e) in [("kg", kg), ("m", m), ("s", s)] {
            if *e != 0 {
                let _ = write!(base, r#" {sym}="{e}""#);
            }
        }
        let factor = if *factor == 1.0 {
            String::new()
        } else {
            format!(r#" factor="{}""#, real(*factor))
        };
        let _ = writeln!(
            w,
            r#"    <Unit name="{}"><BaseUnit{base}{factor}/></Unit>"#,
            escape(name)
        );
    }
    let _ = writeln!(w, "  </UnitDefinitions>");
    let _ = writeln!(w, "  <LogCategories>");
    for (name, desc) in LOG_CATEGORIES.iter().chain(d.categories) {
        let _ = writeln!(w, r#"    <Category name="{name}" description="{desc}"/>"#);
    }
    let _ = writeln!(w, "  </LogCategories>");
    let _ = writeln!(
        w,
        r#"  <DefaultExperiment startTime="0.0" stopTime="{}" stepSize="{}"/>"#,
        real(d.stop),
        real(d.step)
    );
    let _ = writeln!(w, "  <ModelVariables>");
    for (i, v) in vars.iter().enumerate() {
        let _ = writeln!(w, "    <!-- index {} -->", i + 1);
        let _ = writeln!(w, "{}", scalar_variable(v));
    }
    let _ = writeln!(w, "  </ModelVariables>");
    let _ = writeln!(w, "  <ModelStructure>");
    let outputs: Vec<usize> = (0..vars.len())
        .filter(|&i| vars[i].causality == Causality::Output)
        .collect();
    // Every output is a function of the state alone (no direct feedthrough of u): an empty
    // dependency list, where no list would mean "depends on every input".
    let _ = writeln!(w, "    <Outputs>");
    for i in &outputs {
        let _ = writeln!(w, r#"      <Unknown index="{}" dependencies=""/>"#, i + 1);
    }
    let _ = writeln!(w, "    </Outputs>");
    let _ = writeln!(w, "    <InitialUnknowns>");
    for i in &outputs {
        let _ = writeln!(w, r#"      <Unknown index="{}"/>"#, i + 1);
    }
    let _ = writeln!(w, "    </InitialUnknowns>");
    let _ = writeln!(w, "  </ModelStructure>");
    let _ = writeln!(w, "</fmiModelDescription>");
    x
}

fn scalar_variable(v: &Variable) -> String {
    let causality = match v.causality {
        Causality::Parameter => "parameter",
        Causality::Input => "input",
        Causality::Output => "output",
        Causality::Local => "local",
    };
    let variability = match v.variability {
        Variability::Constant => "constant",
        Variability::Fixed => "fixed",
        Variability::Tunable => "tunable",
        Variability::Discrete => "discrete",
        Variability::Continuous => "continuous",
    };
    // Inputs take no `initial` attribute in FMI 2.0; the others state theirs.
    let initial = match (v.causality, v.initial) {
        (Causality::Input, _) => String::new(),
        (_, Initial::Exact) => r#" initial="exact""#.into(),
        (_, Initial::Calculated) => r#" initial="calculated""#.into(),
    };
    let unit = v
        .unit
        .map(|u| format!(r#" unit="{}""#, escape(u)))
        .unwrap_or_default();
    let element = match &v.value {
        Value::Real(start) => format!(
            "<Real{}{unit}/>",
            start
                .map(|s| format!(r#" start="{}""#, real(s)))
                .unwrap_or_default()
        ),
        Value::Integer(start) => format!(
            "<Integer{}/>",
            start
                .map(|s| format!(r#" start="{s}""#))
                .unwrap_or_default()
        ),
        Value::Boolean(start) => format!(
            "<Boolean{}/>",
            start
                .map(|s| format!(r#" start="{s}""#))
                .unwrap_or_default()
        ),
        Value::String(start) => format!(
            "<String{}/>",
            start
                .as_ref()
                .map(|s| format!(r#" start="{}""#, escape(s)))
                .unwrap_or_default()
        ),
    };
    format!(
        r#"    <ScalarVariable name="{}" valueReference="{}" description="{}" causality="{causality}" variability="{variability}"{initial}>{element}</ScalarVariable>"#,
        escape(&v.name),
        v.vr,
        escape(&v.description)
    )
}
