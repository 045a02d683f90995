//! A model's variable table: the one source of truth for names, value references, causality,
//! variability, initial, start values, units and descriptions. modelDescription.xml, the GUID
//! and every get/set check of the FMI layer are derived from it.

/// FMI 2.0 causality.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    Input,
    Output,
    Local,
}

/// FMI 2.0 variability.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variability {
    Constant,
    Fixed,
    Tunable,
    Discrete,
    Continuous,
}

/// FMI 2.0 `initial`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Initial {
    Exact,
    Calculated,
}

/// Type and start value (`None` for calculated variables).
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    Real(Option<f64>),
    Integer(Option<i32>),
    Boolean(Option<bool>),
    String(Option<String>),
}

#[derive(Clone, Debug, PartialEq)]
pub struct Variable {
    pub name: String,
    pub vr: u32,
    pub causality: Causality,
    pub variability: Variability,
    pub initial: Initial,
    pub value: Value,
    /// A unit of [`UNITS`], or none.
    pub unit: Option<&'static str>,
    pub description: String,
}

/// (name, SI exponents kg m s, factor to SI): the units esaa's tables use.
pub const UNITS: &[(&str, [i8; 3], f64)] = &[
    ("cm", [0, 1, 0], 0.01),
    ("cm/s", [0, 1, -1], 0.01),
    ("cm2", [0, 2, 0], 1e-4),
    ("cN", [1, 1, -2], 0.01),
    ("kg", [1, 0, 0], 1.0),
    ("N/m", [1, 0, -2], 1.0),
    ("N.s/m", [1, 0, -1], 1.0),
    ("s", [0, 0, 1], 1.0),
    ("1/s", [0, 0, -1], 1.0),
];

/// The 0-based index of value reference `vr` in a block of `len` variables whose first is at
/// `base` + 1, if it is one of them.
pub fn index(vr: u32, base: u32, len: usize) -> Option<usize> {
    let i = vr.checked_sub(base + 1)? as usize;
    (i < len).then_some(i)
}
