//! The parts of modelDescription.xml a Co-Simulation master needs, by serde (quick-xml), of
//! FMI 2.0 and 3.0 alike: a 3.0 description's typed variables become the same
//! [`ScalarVariable`]s, and each of its arrays one per element (`u[1]`, `u[2]`, ...; `a[1,2]`
//! row-major), each naming the array and its place in it.

use serde::Deserialize;

#[derive(Clone, Debug, Deserialize)]
pub struct ModelDescription {
    #[serde(rename = "@fmiVersion")]
    pub fmi_version: String,
    #[serde(rename = "@modelName")]
    pub model_name: String,
    /// FMI 2.0's guid; FMI 3.0's instantiationToken.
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
    #[serde(rename = "@startTime", default, deserialize_with = "attr::start_time")]
    pub start_time: Option<f64>,
    #[serde(rename = "@stopTime", default, deserialize_with = "attr::stop_time")]
    pub stop_time: Option<f64>,
    #[serde(rename = "@stepSize", default, deserialize_with = "attr::step_size")]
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
    #[serde(rename = "@valueReference", deserialize_with = "attr::value_reference")]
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
    #[serde(rename = "String")]
    pub string: Option<Typed>,
    #[serde(rename = "Enumeration")]
    pub enumeration: Option<Typed>,
    /// FMI 3.0's type element (Float32, Int64, ...); FMI 2.0's follows from the fields above.
    #[serde(skip)]
    pub ty: Option<&'static str>,
    /// This scalar's place in an FMI 3.0 array (whose value reference it has).
    #[serde(skip)]
    pub element: Option<Element>,
}

/// An element of an FMI 3.0 array: its 0-based index in the array's values (row-major), and
/// how many values the array holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Element {
    pub index: usize,
    pub len: usize,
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
    /// FMI 3.0.
    StructuralParameter,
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
    /// The declared range, where there is one (numbers only).
    #[serde(rename = "@min", default, deserialize_with = "attr::min")]
    pub min: Option<f64>,
    #[serde(rename = "@max", default, deserialize_with = "attr::max")]
    pub max: Option<f64>,
}

/// The FMI type of a variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Real,
    Integer,
    Boolean,
    String,
    Other,
}

impl ScalarVariable {
    /// The name of its type element: Real, Integer, Boolean, String or Enumeration in FMI 2.0,
    /// Float64, Int32, ... in 3.0.
    pub fn fmi_type(&self) -> &'static str {
        if let Some(t) = self.ty {
            return t;
        }
        match self.kind() {
            Kind::Real => "Real",
            Kind::Integer => "Integer",
            Kind::Boolean => "Boolean",
            Kind::String => "String",
            Kind::Other if self.enumeration.is_some() => "Enumeration",
            Kind::Other => "Other",
        }
    }

    /// The declared (min, max) of a number, where it declares them.
    pub fn range(&self) -> (Option<f64>, Option<f64>) {
        let t = self.real.as_ref().or(self.integer.as_ref());
        (t.and_then(|t| t.min), t.and_then(|t| t.max))
    }

    pub fn kind(&self) -> Kind {
        if self.real.is_some() {
            Kind::Real
        } else if self.integer.is_some() {
            Kind::Integer
        } else if self.boolean.is_some() {
            Kind::Boolean
        } else if self.string.is_some() {
            Kind::String
        } else {
            Kind::Other
        }
    }
}

/// Most scalars one description may declare, arrays counted element by element: a hostile
/// Dimension (say, start = 10^12) is refused instead of expanded.
pub const MAX_SCALARS: usize = 1 << 20;

impl ModelDescription {
    /// Parses a description of FMI 2.0 or 3.0 (by its `fmiVersion`); another version parses
    /// as 2.0 would, for the caller to refuse by its version.
    pub fn parse(xml: &str) -> Result<Self, String> {
        Self::parse_sized(xml, &[])
    }

    /// As [`parse`](Self::parse), FMI 3.0's arrays sized with the structural parameters of
    /// `sizes` (value reference, value) at those values instead of their start values: the
    /// description as it stands after a master set them in configuration mode.
    pub(crate) fn parse_sized(xml: &str, sizes: &[(u32, u64)]) -> Result<Self, String> {
        #[derive(Deserialize)]
        struct Version {
            #[serde(rename = "@fmiVersion")]
            fmi_version: String,
        }
        let version: Version = quick_xml::de::from_str(xml).map_err(|e| e.to_string())?;
        if version.fmi_version.starts_with("3.") {
            return quick_xml::de::from_str::<v3::Description>(xml)
                .map_err(|e| e.to_string())?
                .flatten(sizes);
        }
        quick_xml::de::from_str(xml).map_err(|e| e.to_string())
    }

    /// Whether this is an FMI 3.0 description.
    pub fn is_fmi3(&self) -> bool {
        self.fmi_version.starts_with("3.")
    }

    pub fn variable(&self, name: &str) -> Option<&ScalarVariable> {
        self.model_variables
            .variables
            .iter()
            .find(|v| v.name == name)
    }
}

/// Numeric attributes read from their text, so that an error names the attribute and its value
/// (serde's own message says only "expected u32").
mod attr {
    use serde::{de::Error, Deserialize, Deserializer};

    fn parse<'de, D: Deserializer<'de>, T: std::str::FromStr>(
        d: D,
        name: &str,
        what: &str,
    ) -> Result<T, D::Error> {
        let text = String::deserialize(d)?;
        text.trim()
            .parse()
            .map_err(|_| D::Error::custom(format!("{name}=\"{text}\": not {what}")))
    }

    const REFERENCE: &str = "a value reference (a whole number below 2^32)";

    pub(super) fn value_reference<'de, D: Deserializer<'de>>(d: D) -> Result<u32, D::Error> {
        parse(d, "valueReference", REFERENCE)
    }

    /// Optional attributes (absent is `None` by the field's `default`).
    macro_rules! optional {
        ($($f:ident: $ty:ty = $name:literal, $what:expr;)*) => {$(
            pub(super) fn $f<'de, D: Deserializer<'de>>(d: D) -> Result<Option<$ty>, D::Error> {
                parse::<D, $ty>(d, $name, $what).map(Some)
            }
        )*};
    }

    optional! {
        dimension_reference: u32 = "Dimension valueReference", REFERENCE;
        dimension: u64 = "Dimension start", "a whole number of elements";
        min: f64 = "min", "a number";
        max: f64 = "max", "a number";
        start_time: f64 = "startTime", "a number";
        stop_time: f64 = "stopTime", "a number";
        step_size: f64 = "stepSize", "a number";
    }
}

/// FMI 3.0's modelDescription.xml, as it is written, then [flattened](v3::Description::flatten).
mod v3 {
    use super::{
        Causality, CoSimulation, DefaultExperiment, Element, ModelDescription, ModelVariables,
        ScalarVariable, Typed, Variability, MAX_SCALARS,
    };
    use serde::Deserialize;

    #[derive(Deserialize)]
    pub(super) struct Description {
        #[serde(rename = "@fmiVersion")]
        fmi_version: String,
        #[serde(rename = "@modelName")]
        model_name: String,
        #[serde(rename = "@instantiationToken")]
        token: String,
        #[serde(rename = "CoSimulation")]
        co_simulation: Option<CoSimulation>,
        #[serde(rename = "DefaultExperiment")]
        default_experiment: Option<DefaultExperiment>,
        #[serde(rename = "ModelVariables", default)]
        model_variables: Variables,
    }

    #[derive(Default, Deserialize)]
    struct Variables {
        #[serde(rename = "$value", default)]
        variables: Vec<Variable>,
    }

    /// A variable by its type element.
    #[derive(Deserialize)]
    enum Variable {
        Float32(Attributes),
        Float64(Attributes),
        Int8(Attributes),
        UInt8(Attributes),
        Int16(Attributes),
        UInt16(Attributes),
        Int32(Attributes),
        UInt32(Attributes),
        Int64(Attributes),
        UInt64(Attributes),
        Boolean(Attributes),
        String(Attributes),
        Binary(Attributes),
        Enumeration(Attributes),
        Clock(Attributes),
        #[serde(other)]
        Other,
    }

    #[derive(Deserialize)]
    struct Attributes {
        #[serde(rename = "@name")]
        name: String,
        #[serde(
            rename = "@valueReference",
            deserialize_with = "super::attr::value_reference"
        )]
        value_reference: u32,
        #[serde(rename = "@causality", default)]
        causality: Causality,
        #[serde(rename = "@variability", default)]
        variability: Variability,
        #[serde(rename = "@start")]
        start: Option<String>,
        #[serde(rename = "@min")]
        min: Option<String>,
        #[serde(rename = "@max")]
        max: Option<String>,
        #[serde(rename = "Dimension", default)]
        dimensions: Vec<Dimension>,
        /// Other names of the same variable (FMI 3.0 declares them inside it).
        #[serde(rename = "Alias", default)]
        aliases: Vec<Alias>,
    }

    #[derive(Deserialize)]
    struct Alias {
        #[serde(rename = "@name")]
        name: String,
    }

    #[derive(Deserialize)]
    struct Dimension {
        #[serde(
            rename = "@start",
            default,
            deserialize_with = "super::attr::dimension"
        )]
        start: Option<u64>,
        #[serde(
            rename = "@valueReference",
            default,
            deserialize_with = "super::attr::dimension_reference"
        )]
        value_reference: Option<u32>,
    }

    /// esaa's kinds: Float64 is Real, Int32 Integer, Boolean Boolean; every other type is a
    /// variable a master may name but not drive.
    enum Kind {
        Real,
        Integer,
        Boolean,
        String,
        Other,
    }

    impl Variable {
        /// Its type element's name (None for one this importer does not know).
        fn name(&self) -> Option<&'static str> {
            Some(match self {
                Variable::Float32(_) => "Float32",
                Variable::Float64(_) => "Float64",
                Variable::Int8(_) => "Int8",
                Variable::UInt8(_) => "UInt8",
                Variable::Int16(_) => "Int16",
                Variable::UInt16(_) => "UInt16",
                Variable::Int32(_) => "Int32",
                Variable::UInt32(_) => "UInt32",
                Variable::Int64(_) => "Int64",
                Variable::UInt64(_) => "UInt64",
                Variable::Boolean(_) => "Boolean",
                Variable::String(_) => "String",
                Variable::Binary(_) => "Binary",
                Variable::Enumeration(_) => "Enumeration",
                Variable::Clock(_) => "Clock",
                Variable::Other => return None,
            })
        }
    }

    impl Description {
        /// The description with every array as its elements; a dimension that names no
        /// structural parameter with a start, or more than [`MAX_SCALARS`] scalars in all, is
        /// refused.
        pub(super) fn flatten(self, sizes: &[(u32, u64)]) -> Result<ModelDescription, String> {
            let vars = self.model_variables.variables;
            let parts: Vec<(Kind, &Attributes, &'static str)> = vars
                .iter()
                .filter_map(|v| {
                    let ty = v.name()?;
                    let (kind, a) = match v {
                        Variable::Float64(a) => (Kind::Real, a),
                        Variable::Int32(a) => (Kind::Integer, a),
                        Variable::Boolean(a) => (Kind::Boolean, a),
                        Variable::String(a) => (Kind::String, a),
                        Variable::Float32(a)
                        | Variable::Int8(a)
                        | Variable::UInt8(a)
                        | Variable::Int16(a)
                        | Variable::UInt16(a)
                        | Variable::UInt32(a)
                        | Variable::Int64(a)
                        | Variable::UInt64(a)
                        | Variable::Binary(a)
                        | Variable::Enumeration(a)
                        | Variable::Clock(a) => (Kind::Other, a),
                        Variable::Other => return None,
                    };
                    Some((kind, a, ty))
                })
                .collect();
            // A structural parameter's size is the one set, else its start value.
            let size_of = |vr: u32| -> Option<u64> {
                if let Some(&(_, n)) = sizes.iter().find(|(r, _)| *r == vr) {
                    return Some(n);
                }
                parts
                    .iter()
                    .find(|(_, a, _)| a.value_reference == vr)
                    .and_then(|(_, a, _)| a.start.as_deref()?.trim().parse().ok())
            };
            let mut out = Vec::new();
            let mut aliases = Vec::new();
            for (kind, a, ty) in &parts {
                let mut sizes = Vec::with_capacity(a.dimensions.len());
                for d in &a.dimensions {
                    let size = match (d.start, d.value_reference) {
                        (Some(s), _) => s,
                        (None, Some(vr)) => size_of(vr).ok_or_else(|| {
                            format!("{}: its Dimension names value reference {vr}, which has no start value", a.name)
                        })?,
                        (None, None) => {
                            return Err(format!("{}: a Dimension with neither start nor valueReference", a.name))
                        }
                    };
                    sizes.push(size);
                }
                let len = sizes
                    .iter()
                    .try_fold(1u64, |n, &s| n.checked_mul(s))
                    .filter(|&n| n <= (MAX_SCALARS - out.len().min(MAX_SCALARS)) as u64)
                    .ok_or_else(|| {
                        format!(
                            "{}: more than the {MAX_SCALARS} scalars this importer reads",
                            a.name
                        )
                    })? as usize;
                let number = |t: &Option<String>| t.as_deref().and_then(|x| x.trim().parse().ok());
                let (min, max) = (number(&a.min), number(&a.max));
                let scalar = |name: String, element: Option<Element>| {
                    let typed = || {
                        Some(Typed {
                            start: None,
                            min,
                            max,
                        })
                    };
                    ScalarVariable {
                        name,
                        value_reference: a.value_reference,
                        causality: a.causality,
                        variability: a.variability,
                        real: matches!(kind, Kind::Real).then(typed).flatten(),
                        integer: matches!(kind, Kind::Integer).then(typed).flatten(),
                        boolean: matches!(kind, Kind::Boolean).then(typed).flatten(),
                        string: matches!(kind, Kind::String).then(typed).flatten(),
                        enumeration: None,
                        ty: Some(ty),
                        element,
                    }
                };
                // The variable under its own name here, under each alias (the same value
                // references) after every variable, as fmpy lists them.
                let names = std::iter::once((&a.name, false))
                    .chain(a.aliases.iter().map(|x| (&x.name, true)));
                for (name, alias) in names {
                    let used = out.len() + aliases.len();
                    let out = if alias { &mut aliases } else { &mut out };
                    if sizes.is_empty() {
                        let mut v = scalar(name.clone(), None);
                        let start = || {
                            Some(Typed {
                                start: a.start.clone(),
                                min,
                                max,
                            })
                        };
                        v.real = v.real.and_then(|_| start());
                        v.integer = v.integer.and_then(|_| start());
                        v.boolean = v.boolean.and_then(|_| start());
                        v.string = v.string.and_then(|_| start());
                        out.push(v);
                        continue;
                    }
                    if used + len > MAX_SCALARS {
                        return Err(format!(
                            "{name}: more than the {MAX_SCALARS} scalars this importer reads"
                        ));
                    }
                    for index in 0..len {
                        // Row-major: the last dimension's index varies fastest.
                        let mut rest = index;
                        let mut at = vec![0u64; sizes.len()];
                        for (k, &s) in sizes.iter().enumerate().rev() {
                            at[k] = (rest as u64 % s) + 1;
                            rest /= s as usize;
                        }
                        let at: Vec<String> = at.iter().map(u64::to_string).collect();
                        out.push(scalar(
                            format!("{name}[{}]", at.join(",")),
                            Some(Element { index, len }),
                        ));
                    }
                }
                if out.len() + aliases.len() > MAX_SCALARS {
                    return Err(format!(
                        "{}: more than the {MAX_SCALARS} scalars this importer reads",
                        a.name
                    ));
                }
            }
            out.append(&mut aliases);
            Ok(ModelDescription {
                fmi_version: self.fmi_version,
                model_name: self.model_name,
                guid: self.token,
                co_simulation: self.co_simulation,
                default_experiment: self.default_experiment,
                model_variables: ModelVariables { variables: out },
            })
        }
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

    #[test]
    fn a_bad_number_is_named_with_its_attribute_and_text() {
        let fmi2 = |variable: &str| {
            ModelDescription::parse(&format!(
                r#"<fmiModelDescription fmiVersion="2.0" modelName="m" guid="{{g}}"><ModelVariables>{variable}</ModelVariables></fmiModelDescription>"#
            ))
            .unwrap_err()
        };
        for (variable, expected) in [
            (
                r#"<ScalarVariable name="a" valueReference="x"><Real/></ScalarVariable>"#,
                r#"valueReference="x": not a value reference"#,
            ),
            (
                r#"<ScalarVariable name="a" valueReference="4294967296"><Real/></ScalarVariable>"#,
                r#"valueReference="4294967296": not a value reference"#,
            ),
            (
                r#"<ScalarVariable name="a" valueReference="1"><Real min="low"/></ScalarVariable>"#,
                r#"min="low": not a number"#,
            ),
        ] {
            let e = fmi2(variable);
            assert!(e.contains(expected), "{e}");
        }
        let e = fmi3(r#"<Float64 name="a" valueReference="1"><Dimension start="-1"/></Float64>"#)
            .unwrap_err();
        assert!(
            e.contains(r#"Dimension start="-1": not a whole number"#),
            "{e}"
        );
    }

    fn fmi3(variables: &str) -> Result<ModelDescription, String> {
        ModelDescription::parse(&format!(
            r#"<fmiModelDescription fmiVersion="3.0" modelName="m" instantiationToken="{{t}}"><CoSimulation modelIdentifier="m"/><ModelVariables>{variables}</ModelVariables></fmiModelDescription>"#
        ))
    }

    #[test]
    fn an_fmi3_description_reads_as_scalars_its_arrays_as_elements() {
        let md = fmi3(
            r#"<Float64 name="time" valueReference="0" causality="independent"/>
            <UInt64 name="n" valueReference="1" causality="structuralParameter" variability="tunable" start="3"/>
            <Float64 name="u" valueReference="10" causality="input" start="0 0 0"><Dimension valueReference="1"/></Float64>
            <Float64 name="A" valueReference="11" causality="parameter" variability="tunable"><Dimension start="2"/><Dimension start="3"/></Float64>
            <Int32 name="seed" valueReference="12" causality="parameter" variability="fixed" start="7"/>
            <Boolean name="on" valueReference="13" causality="parameter" variability="fixed" start="true"/>"#,
        )
        .unwrap();
        assert!(md.is_fmi3());
        assert_eq!(md.guid, "{t}");
        let u2 = md.variable("u[2]").unwrap();
        assert_eq!(
            (u2.value_reference, u2.causality, u2.kind(), u2.element),
            (
                10,
                Causality::Input,
                Kind::Real,
                Some(Element { index: 1, len: 3 })
            )
        );
        assert!(md.variable("u").is_none() && md.variable("u[4]").is_none());
        // Row-major, the last index fastest.
        let a = md.variable("A[2,1]").unwrap();
        assert_eq!(a.element, Some(Element { index: 3, len: 6 }));
        assert_eq!(md.variable("seed").unwrap().kind(), Kind::Integer);
        assert_eq!(md.variable("on").unwrap().kind(), Kind::Boolean);
        assert_eq!(md.variable("n").unwrap().kind(), Kind::Other);
        assert_eq!(
            md.variable("time").unwrap().causality,
            Causality::Independent
        );
    }

    #[test]
    fn an_fmi3_dimension_too_large_or_unknown_is_refused_naming_the_variable() {
        let e = fmi3(r#"<Float64 name="big" valueReference="1"><Dimension start="1000000"/><Dimension start="1000000"/></Float64>"#)
            .unwrap_err();
        assert!(e.contains("big") && e.contains("scalars"), "{e}");
        let e = fmi3(
            r#"<Float64 name="x" valueReference="1"><Dimension valueReference="9"/></Float64>"#,
        )
        .unwrap_err();
        assert!(e.contains("x") && e.contains("value reference 9"), "{e}");
        let e = fmi3(r#"<Float64 name="y" valueReference="1"><Dimension/></Float64>"#).unwrap_err();
        assert!(e.contains("y"), "{e}");
    }
}
