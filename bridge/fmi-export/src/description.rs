//! modelDescription.xml and the GUID of a model, both generated from its variable table.

use crate::variables::{
    self, Array, Causality, Fmi, Initial, Item, Structural, Value, Variability, Variable, UNITS,
};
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
    /// The table's runs of elements that FMI 3.0 declares as arrays.
    pub arrays: &'a [Array],
    /// The parameter that counts the arrays' rows, where the model can be re-sized.
    pub structural: Option<Structural>,
}

/// The GUID (FMI 3.0: the instantiation token): a 128-bit FNV-1a hash of the model description
/// (with the GUID itself blanked), so any change of the table gives a new GUID, and the two
/// versions' descriptions give two.
pub fn guid(d: &Description, fmi: Fmi) -> String {
    guid_of(&render_as(d, fmi, GUID_PLACEHOLDER))
}

/// The complete modelDescription.xml.
pub fn model_description(d: &Description, fmi: Fmi) -> String {
    let body = render_as(d, fmi, GUID_PLACEHOLDER);
    body.replacen(GUID_PLACEHOLDER, &guid_of(&body), 1)
}

fn render_as(d: &Description, fmi: Fmi, guid: &str) -> String {
    match fmi {
        Fmi::V2 => render(d, guid),
        Fmi::V3 => render3(d, guid),
    }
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
    units(w);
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
    let (causality, variability) = attributes(v);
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

/// The value reference of FMI 3.0's independent variable, `time` (every table leaves 0 free).
pub const TIME_VR: u32 = 0;

/// modelDescription.xml of FMI 3.0: the same table, with its [`Array`]s as arrays of a fixed
/// dimension, `time` as the independent variable, and the 3.0 Co-Simulation capabilities
/// (no event mode, no early return, no intermediate update).
fn render3(d: &Description, token: &str) -> String {
    let items = variables::items(d.variables, d.arrays).expect("a well-formed variable table");
    let mut x = String::new();
    let w = &mut x;
    // Writing to a String cannot fail.
    let _ = writeln!(w, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        w,
        r#"<fmiModelDescription fmiVersion="3.0" modelName="{id}" instantiationToken="{token}" description="{}" author="esaa" version="{v}" generationTool="{} {v}" variableNamingConvention="structured">"#,
        escape(&d.description),
        escape(d.tool),
        id = d.identifier,
        v = d.version,
    );
    let _ = writeln!(
        w,
        r#"  <CoSimulation modelIdentifier="{}" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" providesPerElementDependencies="false" canHandleVariableCommunicationStepSize="true" maxOutputDerivativeOrder="0" providesIntermediateUpdate="false" mightReturnEarlyFromDoStep="false" canReturnEarlyAfterIntermediateUpdate="false" hasEventMode="false" providesEvaluateDiscreteStates="false"/>"#,
        d.identifier
    );
    units(w);
    let _ = writeln!(w, "  <LogCategories>");
    for (name, desc) in LOG_CATEGORIES.iter().chain(d.categories) {
        let _ = writeln!(
            w,
            r#"    <Category name="{name}" description="{}"/>"#,
            escape(&in_fmi3(desc))
        );
    }
    let _ = writeln!(w, "  </LogCategories>");
    let _ = writeln!(
        w,
        r#"  <DefaultExperiment startTime="0.0" stopTime="{}" stepSize="{}"/>"#,
        real(d.stop),
        real(d.step)
    );
    let _ = writeln!(w, "  <ModelVariables>");
    let _ = writeln!(
        w,
        r#"    <Float64 name="time" valueReference="{TIME_VR}" causality="independent" variability="continuous" description="Simulation time" unit="s"/>"#
    );
    let mut outputs = Vec::new();
    for item in &items {
        let (v, vr, description, array) = match *item {
            Item::Scalar(v) => (v, v.vr, v.description.as_str(), None),
            Item::Array {
                array,
                vr,
                elements,
            } => (&elements[0], vr, array.description, Some((array, elements))),
        };
        if v.causality == Causality::Output {
            outputs.push(vr);
        }
        let line = match d.structural.filter(|s| s.vr == vr) {
            Some(s) => structural3(v, &s),
            None => variable3(v, vr, description, array, d.structural),
        };
        let _ = writeln!(w, "{line}");
    }
    let _ = writeln!(w, "  </ModelVariables>");
    // Every output is a function of the state alone (no direct feedthrough of an input): an
    // empty dependency list, where no list would mean "depends on every known".
    let _ = writeln!(w, "  <ModelStructure>");
    for vr in &outputs {
        let _ = writeln!(w, r#"    <Output valueReference="{vr}" dependencies=""/>"#);
    }
    for vr in &outputs {
        let _ = writeln!(
            w,
            r#"    <InitialUnknown valueReference="{vr}" dependencies=""/>"#
        );
    }
    let _ = writeln!(w, "  </ModelStructure>");
    let _ = writeln!(w, "</fmiModelDescription>");
    x
}

fn units(w: &mut String) {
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
}

/// The structural parameter `s`, the table's `v`: a UInt64 of its range, set in configuration
/// mode only (`fixed`), its start the table's.
fn structural3(v: &Variable, s: &Structural) -> String {
    let start = match v.value {
        Value::Integer(Some(n)) => n.to_string(),
        _ => unreachable!("a structural parameter is an Integer with a start"),
    };
    format!(
        r#"    <UInt64 name="{}" valueReference="{}" description="{}" causality="structuralParameter" variability="fixed" start="{start}" min="{}" max="{}"/>"#,
        escape(&v.name),
        s.vr,
        escape(s.description),
        s.min,
        s.max
    )
}

/// One variable of FMI 3.0: the scalar `v`, or the array (with its `elements`, of `v`'s kind,
/// whose start values are listed in order), its rows counted by `structural` if given.
fn variable3(
    v: &Variable,
    vr: u32,
    description: &str,
    array: Option<(Array, &[Variable])>,
    structural: Option<Structural>,
) -> String {
    let elements = array.map(|(_, e)| e);
    let (causality, variability) = attributes(v);
    // Inputs take no `initial` attribute (their start is exact by definition).
    let initial = match (v.causality, v.initial) {
        (Causality::Input, _) => "",
        (_, Initial::Exact) => r#" initial="exact""#,
        (_, Initial::Calculated) => r#" initial="calculated""#,
    };
    let unit = v
        .unit
        .map(|u| format!(r#" unit="{}""#, escape(u)))
        .unwrap_or_default();
    let all = elements.unwrap_or(std::slice::from_ref(v));
    let starts: Option<Vec<String>> = all
        .iter()
        .map(|e| match &e.value {
            Value::Real(s) => s.map(real),
            Value::Integer(s) => s.map(|s| s.to_string()),
            Value::Boolean(s) => s.map(|s| s.to_string()),
            Value::String(s) => s.clone(),
        })
        .collect();
    let (element, unit) = match &v.value {
        Value::Real(_) => ("Float64", unit),
        Value::Integer(_) => ("Int32", String::new()),
        Value::Boolean(_) => ("Boolean", String::new()),
        Value::String(_) => ("String", String::new()),
    };
    let head = format!(
        r#"    <{element} name="{}" valueReference="{vr}" description="{}" causality="{causality}" variability="{variability}"{initial}{unit}"#,
        escape(if elements.is_some() {
            array_name(&v.name)
        } else {
            &v.name
        }),
        escape(&in_fmi3(description)),
    );
    let dimension = array.map(|(a, elements)| {
        let rows = match structural {
            Some(s) => format!(r#"<Dimension valueReference="{}"/>"#, s.vr),
            None => format!(r#"<Dimension start="{}"/>"#, elements.len() / a.columns),
        };
        match a.columns {
            1 => rows,
            c => format!(r#"{rows}<Dimension start="{c}"/>"#),
        }
    });
    match (&v.value, starts, dimension) {
        // FMI 3.0 gives a String its start values as elements.
        (Value::String(_), Some(starts), dimension) => {
            let mut body = String::new();
            for s in starts {
                let _ = write!(body, r#"<Start value="{}"/>"#, escape(&s));
            }
            format!("{head}>{}{body}</{element}>", dimension.unwrap_or_default())
        }
        (_, starts, dimension) => {
            let start = starts
                .map(|s| format!(r#" start="{}""#, s.join(" ")))
                .unwrap_or_default();
            match dimension {
                Some(d) => format!("{head}{start}>{d}</{element}>"),
                None => format!("{head}{start}/>"),
            }
        }
    }
}

/// A description written for FMI 2.0 in FMI 3.0's names.
fn in_fmi3(text: &str) -> String {
    text.replace("fmi2SetupExperiment", "fmi3EnterInitializationMode")
        .replace("fmi2", "fmi3")
}

/// The causality and variability attributes of `v`, as both versions spell them.
fn attributes(v: &Variable) -> (&'static str, &'static str) {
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
    (causality, variability)
}

/// `u` of `u[1]`.
fn array_name(element: &str) -> &str {
    element.split('[').next().unwrap_or(element)
}
