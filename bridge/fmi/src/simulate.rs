//! Any FMI 2.0 or 3.0 Co-Simulation FMU stepped alone at a fixed communication step, its
//! outputs (and the variables named) recorded at every communication point as CSV in fmpy's
//! layout (`fmpy simulate --output-file`): quoted column names, `time` first, an FMI 3.0
//! array in one column of space-separated values. Rows are streamed, so a long simulation
//! holds one row in memory.

use crate::archive::Fmu;
use crate::instance::{FmiError, Instance, Number};
use crate::schema::{Causality, Kind, ModelDescription, ScalarVariable};
use std::io::Write;

/// Most communication steps one simulation takes: 10^8 rows of CSV are far beyond any use.
pub const MAX_STEPS: u64 = 100_000_000;

/// Most scalars recorded per row.
pub const MAX_RECORDED: usize = 100_000;

/// What to simulate; `None` takes the FMU's DefaultExperiment (else fmpy's defaults).
#[derive(Clone, Debug, Default)]
pub struct Options {
    pub stop: Option<f64>,
    pub step: Option<f64>,
    /// (name, value) start values, set before initialisation.
    pub set: Vec<(String, String)>,
    /// Variables recorded besides the outputs.
    pub record: Vec<String>,
    /// Wall time the simulation may take, checked between steps ([`DEFAULT_TIMEOUT`] if
    /// `None`): a model may be arbitrarily slow (the Reference-FMUs' Roberts, stopTime 1e8 s at
    /// an internal step of 1 ms, would run for days).
    pub timeout: Option<std::time::Duration>,
}

/// The wall time a simulation may take by default.
pub const DEFAULT_TIMEOUT: std::time::Duration = std::time::Duration::from_secs(600);

/// Why a simulation could not run or stopped.
#[derive(Debug, thiserror::Error)]
pub enum SimulateError {
    /// A mistake in what the user asked for (exit 2): the option is named.
    #[error("{0}")]
    Input(String),
    /// The FMU refused or failed a call (at time `at`, once stepping).
    #[error("{}{error}", at.map(|t| format!("at t = {t}: ")).unwrap_or_default())]
    Fmu { at: Option<f64>, error: FmiError },
    #[error("writing the results: {0}")]
    Io(#[from] std::io::Error),
    /// Past its wall-time budget, at simulation time `at`.
    #[error(
        "stopped at t = {at} of {stop}: past its wall-time budget of {budget:?} (raise --timeout)"
    )]
    Timeout {
        at: f64,
        stop: f64,
        budget: std::time::Duration,
    },
}

/// A recorded column: a scalar variable, or an FMI 3.0 array whole.
struct Column {
    name: String,
    vr: u32,
    /// Values it holds (an array's elements).
    len: usize,
    array: bool,
}

/// The columns of one type, read in one call a row.
struct Group {
    ty: &'static str,
    columns: Vec<Column>,
    values: usize,
}

/// The types fmpy records, in the order of its columns.
const TYPES2: &[&str] = &["Real", "Integer", "Boolean"];
const TYPES3: &[&str] = &[
    "Float32", "Float64", "Int8", "UInt8", "Int16", "UInt16", "Int32", "UInt32", "Int64", "UInt64",
    "Boolean",
];

/// fmpy's columns: the outputs and the variables named, grouped by type in fmpy's order of
/// types, each group in the description's order; an FMI 3.0 array is one column. A variable
/// of a type fmpy does not record (String, Binary, Clock) is left out and said on `skipped`.
fn groups(
    md: &ModelDescription,
    record: &[String],
    skipped: &mut Vec<String>,
) -> Result<Vec<Group>, SimulateError> {
    let vars = &md.model_variables.variables;
    let base = |v: &ScalarVariable| -> String {
        match v.element {
            Some(_) => v.name[..v.name.find('[').unwrap_or(v.name.len())].to_string(),
            None => v.name.clone(),
        }
    };
    for name in record {
        if !vars.iter().any(|v| base(v) == *name || v.name == *name) {
            return Err(SimulateError::Input(format!(
                "--record {name}: the FMU has no such variable"
            )));
        }
    }
    let wanted = |v: &ScalarVariable| {
        v.causality == Causality::Output || record.iter().any(|r| *r == base(v) || *r == v.name)
    };
    let mut columns: Vec<(&'static str, Column)> = Vec::new();
    for v in vars.iter().filter(|v| wanted(v) && v.name != "time") {
        let name = base(v);
        if let Some((_, c)) = columns.iter_mut().find(|(_, c)| c.name == name) {
            c.len = v.element.map_or(1, |e| e.len);
            continue;
        }
        let ty = v.fmi_type();
        columns.push((
            ty,
            Column {
                name,
                vr: v.value_reference,
                len: v.element.map_or(1, |e| e.len),
                array: v.element.is_some(),
            },
        ));
    }
    let order = if md.is_fmi3() { TYPES3 } else { TYPES2 };
    let read_as = |ty: &'static str| match ty {
        "Enumeration" if md.is_fmi3() => "Int64",
        "Enumeration" => "Integer",
        t => t,
    };
    let mut out: Vec<Group> = Vec::new();
    for &ty in order {
        let of: Vec<Column> = columns
            .iter()
            .filter(|(t, _)| read_as(t) == ty)
            .map(|(_, c)| Column {
                name: c.name.clone(),
                ..*c
            })
            .collect();
        if !of.is_empty() {
            let values = of.iter().map(|c| c.len).sum();
            out.push(Group {
                ty,
                columns: of,
                values,
            });
        }
    }
    for (ty, c) in &columns {
        if !order.contains(&read_as(ty)) {
            skipped.push(format!("{} ({ty})", c.name));
        }
    }
    let total: usize = out.iter().map(|g| g.values).sum();
    if total > MAX_RECORDED {
        return Err(SimulateError::Input(format!(
            "{total} values to record a row, at most {MAX_RECORDED}"
        )));
    }
    Ok(out)
}

/// fmpy's text of a value: Python's `str` of a float (the shortest that reads back, with its
/// exponent form), `%.16g` inside an array, True/False.
fn python_float(v: f64) -> String {
    if v.is_nan() {
        return "nan".into();
    }
    if v.is_infinite() {
        return if v > 0.0 { "inf" } else { "-inf" }.into();
    }
    let a = v.abs();
    if a != 0.0 && !(1e-4..1e16).contains(&a) {
        // Rust writes 1e-5 as "1e-5", Python as "1e-05".
        let text = format!("{v:e}");
        let (mantissa, exponent) = text.split_once('e').expect("an exponent");
        let (sign, digits) = match exponent.strip_prefix('-') {
            Some(d) => ("-", d),
            None => ("+", exponent),
        };
        return format!("{mantissa}e{sign}{digits:0>2}");
    }
    format!("{v:?}")
}

/// The experiment: (start, stop, step) from `options`, else the FMU's DefaultExperiment,
/// else fmpy's (stop 1 s; the step a 500th of the run).
fn experiment(
    md: &ModelDescription,
    options: &Options,
) -> Result<(f64, f64, f64, u64), SimulateError> {
    let d = md.default_experiment.as_ref();
    let start = d.and_then(|d| d.start_time).unwrap_or(0.0);
    let stop = options
        .stop
        .or_else(|| d.and_then(|d| d.stop_time))
        .unwrap_or(start + 1.0);
    let step = options
        .step
        .or_else(|| d.and_then(|d| d.step_size))
        .unwrap_or((stop - start) / 500.0);
    if !(start.is_finite() && stop.is_finite() && stop > start) {
        return Err(SimulateError::Input(format!(
            "--stop {stop}: must be finite and after the start time {start}"
        )));
    }
    if !(step.is_finite() && step > 0.0) {
        return Err(SimulateError::Input(format!(
            "--step {step}: must be finite and > 0"
        )));
    }
    let steps = ((stop - start) / step - 1e-9).ceil();
    if steps > MAX_STEPS as f64 {
        return Err(SimulateError::Input(format!(
            "(stop - start) / step = {steps:.3e} steps, at most {MAX_STEPS:e}"
        )));
    }
    Ok((start, stop, step, steps as u64))
}

/// The structural parameters among `set` (FMI 3.0's, set in configuration mode): (value
/// reference, value).
fn structural(
    md: &ModelDescription,
    set: &[(String, String)],
) -> Result<Vec<(u32, u64)>, SimulateError> {
    let mut sizes: Vec<(u32, u64)> = Vec::new();
    for (name, text) in set {
        let Some(v) = md
            .variable(name)
            .filter(|v| v.causality == Causality::StructuralParameter)
        else {
            continue;
        };
        let n: u64 = text.trim().parse().map_err(|_| {
            SimulateError::Input(format!(
                "--set {name}={text}: a structural parameter: not a whole number >= 0"
            ))
        })?;
        sizes.retain(|(vr, _)| *vr != v.value_reference);
        sizes.push((v.value_reference, n));
    }
    Ok(sizes)
}

/// Sets the start value `text` of `name`, parsed by the variable's type.
fn set_start(
    instance: &mut Instance,
    md: &ModelDescription,
    name: &str,
    text: &str,
) -> Result<(), SimulateError> {
    let bad = |why: String| SimulateError::Input(format!("--set {name}={text}: {why}"));
    let v = md
        .variable(name)
        .ok_or_else(|| bad("the FMU has no such variable".into()))?;
    let vr = [v.value_reference];
    let fmu = |error| SimulateError::Fmu { at: None, error };
    if v.element.is_some() {
        return Err(bad(
            "an element of an FMI 3.0 array; arrays are not set one element at a time".into(),
        ));
    }
    // The declared range is checked here: many FMUs (the Reference-FMUs among them) take any
    // value and would run on it.
    let in_range = |x: f64| -> Result<(), SimulateError> {
        match v.range() {
            (Some(lo), _) if x < lo => Err(bad(format!("below its minimum {lo}"))),
            (_, Some(hi)) if x > hi => Err(bad(format!("above its maximum {hi}"))),
            _ => Ok(()),
        }
    };
    match v.kind() {
        Kind::Real => {
            let x: f64 = text
                .trim()
                .parse()
                .ok()
                .filter(|x: &f64| x.is_finite())
                .ok_or_else(|| bad("not a finite number".into()))?;
            in_range(x)?;
            instance.set_real(&vr, &[x]).map_err(fmu)
        }
        Kind::Integer => {
            let x: i32 = text
                .trim()
                .parse()
                .map_err(|_| bad("not a 32-bit integer".into()))?;
            in_range(f64::from(x))?;
            instance.set_integer(&vr, &[x]).map_err(fmu)
        }
        Kind::Boolean => {
            let x = match text.trim() {
                "true" | "1" | "True" => true,
                "false" | "0" | "False" => false,
                _ => return Err(bad("not a boolean (true, false, 1 or 0)".into())),
            };
            instance.set_boolean(&vr, &[x]).map_err(fmu)
        }
        Kind::String => instance.set_string(&vr, &[text]).map_err(fmu),
        Kind::Other => Err(bad("of a type this importer does not set".into())),
    }
}

/// Simulates `fmu` as `options` say, writing the CSV to `out`. Returns the rows written and
/// the time the FMU ended the simulation at, if it did before the stop time (then the last row
/// is that time's, as fmpy writes it). `progress` is called with the fraction done now and
/// then; `skipped` learns the outputs of types fmpy does not record either.
pub fn simulate(
    fmu: &Fmu,
    options: &Options,
    out: &mut dyn Write,
    progress: &mut dyn FnMut(f64),
    skipped: &mut Vec<String>,
) -> Result<(u64, Option<f64>), SimulateError> {
    // Structural parameters first: they size the arrays the rest is read by.
    let sizes = structural(&fmu.description, &options.set)?;
    let fmu = fmu
        .sized(&sizes)
        .map_err(|e| SimulateError::Input(format!("--set: {e}")))?;
    let md = &fmu.description;
    let (start, stop, step, steps) = experiment(md, options)?;
    let groups = groups(md, &options.record, skipped)?;
    let budget = options.timeout.unwrap_or(DEFAULT_TIMEOUT);
    let deadline = std::time::Instant::now() + budget;
    let fmu_err = |at: Option<f64>| move |error| SimulateError::Fmu { at, error };
    let mut instance = Instance::new(&fmu, "simulate").map_err(fmu_err(None))?;
    instance
        .setup_experiment(start, Some(stop))
        .map_err(fmu_err(None))?;
    if !sizes.is_empty() {
        instance.configure(&sizes).map_err(fmu_err(None))?;
    }
    // Start values in the instantiated state, where every version allows them.
    for (name, value) in &options.set {
        if !md
            .variable(name)
            .is_some_and(|v| v.causality == Causality::StructuralParameter)
        {
            set_start(&mut instance, md, name, value)?;
        }
    }
    instance
        .enter_initialization_mode()
        .map_err(fmu_err(None))?;
    instance.exit_initialization_mode().map_err(fmu_err(None))?;
    let header: Vec<String> = std::iter::once("time")
        .chain(
            groups
                .iter()
                .flat_map(|g| g.columns.iter().map(|c| c.name.as_str())),
        )
        .map(|n| format!("\"{n}\""))
        .collect();
    writeln!(out, "{}", header.join(","))?;
    let vrs: Vec<Vec<u32>> = groups
        .iter()
        .map(|g| g.columns.iter().map(|c| c.vr).collect())
        .collect();
    let row = |instance: &mut Instance, t: f64, out: &mut dyn Write| -> Result<(), SimulateError> {
        let mut line = python_float(t);
        for (g, vrs) in groups.iter().zip(&vrs) {
            let values = instance
                .get_numbers(g.ty, vrs, g.values)
                .map_err(fmu_err(Some(t)))?;
            let mut next = values.iter();
            for c in &g.columns {
                line.push(',');
                if c.array {
                    let texts: Vec<String> = (0..c.len)
                        .filter_map(|_| next.next())
                        .map(|v| in_array(*v))
                        .collect();
                    line.push_str(&texts.join(" "));
                } else if let Some(v) = next.next() {
                    line.push_str(&scalar(*v));
                }
            }
        }
        writeln!(out, "{line}")?;
        Ok(())
    };
    row(&mut instance, start, out)?;
    for k in 0..steps {
        // Drift-free points; the last step ends at stop exactly.
        let t = start + k as f64 * step;
        let h = (start + (k + 1) as f64 * step).min(stop) - t;
        match instance.do_step(t, h) {
            Ok(()) => row(&mut instance, t + h, out)?,
            Err(FmiError::Terminated { at, .. }) => {
                row(&mut instance, at, out)?;
                return Ok((k + 2, Some(at)));
            }
            Err(e) => return Err(fmu_err(Some(t))(e)),
        }
        if std::time::Instant::now() > deadline {
            return Err(SimulateError::Timeout {
                at: t + h,
                stop,
                budget,
            });
        }
        if k % 4096 == 0 {
            progress(k as f64 / steps as f64);
        }
    }
    instance.terminate().map_err(fmu_err(Some(stop)))?;
    Ok((steps + 1, None))
}

/// A scalar's text as fmpy writes it (`str` of the NumPy scalar).
fn scalar(v: Number) -> String {
    match v {
        Number::F64(x) => python_float(x),
        Number::F32(x) => python_float32(x),
        Number::Int(i) => i.to_string(),
        Number::Bool(b) => if b { "True" } else { "False" }.into(),
    }
}

/// An array element's text as fmpy writes it (`%.16g`).
fn in_array(v: Number) -> String {
    match v {
        Number::F64(x) => g16(x),
        Number::F32(x) => g16(f64::from(x)),
        Number::Int(i) => i.to_string(),
        Number::Bool(b) => if b { "1" } else { "0" }.into(),
    }
}

/// NumPy's `str` of a float32: its shortest digits, in Python's exponent form.
fn python_float32(v: f32) -> String {
    if !v.is_finite() || v == 0.0 {
        return python_float(f64::from(v));
    }
    let a = v.abs();
    if !(1e-4..1e16).contains(&a) {
        let text = format!("{v:e}");
        let (mantissa, exponent) = text.split_once('e').expect("an exponent");
        let (sign, digits) = match exponent.strip_prefix('-') {
            Some(d) => ("-", d),
            None => ("+", exponent),
        };
        return format!("{mantissa}e{sign}{digits:0>2}");
    }
    format!("{v:?}")
}

/// C's `%.16g`, as fmpy writes the values of an array.
fn g16(v: f64) -> String {
    if !v.is_finite() {
        return python_float(v);
    }
    if v == 0.0 {
        return if v.is_sign_negative() { "-0" } else { "0" }.into();
    }
    let exponent = v.abs().log10().floor() as i32;
    if !(-4..16).contains(&exponent) {
        let text = format!("{:.15e}", v);
        let (m, e) = text.split_once('e').expect("an exponent");
        let m = m.trim_end_matches('0').trim_end_matches('.');
        let (sign, digits) = match e.strip_prefix('-') {
            Some(d) => ("-", d),
            None => ("+", e),
        };
        return format!("{m}e{sign}{digits:0>2}");
    }
    let decimals = (15 - exponent).max(0) as usize;
    let text = format!("{v:.decimals$}");
    if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        text
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_are_written_as_fmpy_writes_them() {
        assert_eq!(python_float(0.1), "0.1");
        assert_eq!(python_float(1e-5), "1e-05");
        assert_eq!(python_float(-2.5e20), "-2.5e+20");
        assert_eq!(python_float(3.0), "3.0");
        assert_eq!(python_float(1e16), "1e+16");
        assert_eq!(g16(0.1), "0.1");
        assert_eq!(g16(1.0 / 3.0), "0.3333333333333333");
        assert_eq!(g16(2.0), "2");
        assert_eq!(g16(1e-5), "1e-05");
        assert_eq!(g16(123456.0), "123456");
        assert_eq!(g16(-1.5e17), "-1.5e+17");
    }
}
