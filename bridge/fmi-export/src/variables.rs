//! A model's variable table: the one source of truth for names, value references, causality,
//! variability, initial, start values, units and descriptions. modelDescription.xml, the GUID
//! and every get/set check of the FMI layer are derived from it.

/// The FMI version a model is exported as; the model itself never depends on it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Fmi {
    V2,
    V3,
}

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

/// An array of FMI 3.0: the run of table variables `name[1]`, `name[2]`, ... at value
/// references `vr + 1`, `vr + 2`, ... (FMI 2.0 has scalars only, so the table lists elements),
/// exported as one variable of value reference `vr`. The model names its arrays; the layer finds
/// their elements, so the table stays the one source of truth.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Array {
    pub name: &'static str,
    /// Of the whole array (each element has its own in the table).
    pub description: &'static str,
    /// Elements per row: 1 for a vector; more for a matrix of that many columns (row-major:
    /// the table's `x[1]`, `x[2]` are row 1's), whose rows a [`Structural`] parameter counts.
    pub columns: usize,
}

/// The Integer parameter that sizes a model's arrays, where the model can be re-sized: FMI
/// 3.0 exports it as a structural parameter (a UInt64, every array's row count), which a
/// master may set in configuration mode. FMI 2.0 has no such thing: there the table's variable
/// (a constant) states the size the FMU was made with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Structural {
    pub vr: u32,
    pub min: u64,
    pub max: u64,
    /// Of the parameter in FMI 3.0 (the table's describes FMI 2.0's constant).
    pub description: &'static str,
}

/// A variable as FMI 3.0 sees the table: a scalar, or an [`Array`] of its elements.
#[derive(Clone, Copy, Debug)]
pub enum Item<'a> {
    Scalar(&'a Variable),
    Array {
        array: Array,
        vr: u32,
        elements: &'a [Variable],
    },
}

/// The table's variables as FMI 3.0 items, in the table's order: each of `arrays` replaces the
/// run of its elements (which must be consecutive, of one kind, causality, variability, initial
/// and unit, at consecutive value references, with the array's own free); an array with no
/// element is left out, a malformed one is a bug of the model's table, reported as such.
pub fn items<'a>(vars: &'a [Variable], arrays: &[Array]) -> Result<Vec<Item<'a>>, String> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < vars.len() {
        let v = &vars[i];
        let Some(array) = arrays.iter().find(|a| v.name == format!("{}[1]", a.name)) else {
            out.push(Item::Scalar(v));
            i += 1;
            continue;
        };
        let vr = v.vr.checked_sub(1).ok_or_else(|| {
            format!(
                "array {}: its first element has value reference 0",
                array.name
            )
        })?;
        let like = |w: &Variable| {
            std::mem::discriminant(&w.value) == std::mem::discriminant(&v.value)
                && (w.causality, w.variability, w.initial, w.unit)
                    == (v.causality, v.variability, v.initial, v.unit)
        };
        let len = vars[i..]
            .iter()
            .zip(1u32..)
            .take_while(|(w, k)| {
                w.name == format!("{}[{k}]", array.name)
                    && Some(w.vr) == vr.checked_add(*k)
                    && like(w)
            })
            .count();
        if let Some(w) = vars.iter().find(|w| w.vr == vr) {
            return Err(format!(
                "array {}: value reference {vr} is {}'s",
                array.name, w.name
            ));
        }
        out.push(Item::Array {
            array: *array,
            vr,
            elements: &vars[i..i + len],
        });
        i += len;
    }
    for a in arrays {
        let stray = vars
            .iter()
            .filter(|w| w.name.starts_with(&format!("{}[", a.name)))
            .count();
        let grouped: usize = out
            .iter()
            .map(|it| match it {
                Item::Array {
                    array, elements, ..
                } if array.name == a.name => elements.len(),
                _ => 0,
            })
            .sum();
        if stray != grouped {
            return Err(format!(
                "array {}: {stray} elements in the table, {grouped} of them in one run",
                a.name
            ));
        }
    }
    Ok(out)
}
