//! Any FMI 2.0 or 3.0 Co-Simulation FMU stepped alone at a fixed communication step, its
//! outputs (and the variables named) recorded at every communication point as CSV in fmpy's
//! layout (`fmpy simulate --output-file`): quoted column names, `time` first, an FMI 3.0
//! array in one column of space-separated values. Rows are streamed, so a long simulation
//! holds one row in memory.

use crate::archive::Fmu;
use crate::instance::{Access, FmiError, Instance};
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
}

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
}

/// A recorded column: a scalar, or all the elements of an FMI 3.0 array.
struct Column {
    name: String,
    kind: Kind,
    /// The scalars, in order (one unless an array).
    scalars: Vec<ScalarVariable>,
}

/// The columns: every output, then the variables named (arrays whole in 3.0, by name).
fn columns(md: &ModelDescription, record: &[String]) -> Result<Vec<Column>, SimulateError> {
    let vars = &md.model_variables.variables;
    let array = |v: &ScalarVariable| -> Option<String> {
        v.element
            .map(|_| v.name[..v.name.find('[').unwrap_or(v.name.len())].to_string())
    };
    let mut out: Vec<Column> = Vec::new();
    let push = |name: String, v: &ScalarVariable, out: &mut Vec<Column>| match out
        .iter_mut()
        .find(|c| c.name == name)
    {
        Some(c) if c.scalars.len() > 1 || v.element.is_some() => {
            if !c.scalars.iter().any(|s| s.name == v.name) {
                c.scalars.push(v.clone())
            }
        }
        Some(_) => {}
        None => out.push(Column {
            name,
            kind: v.kind(),
            scalars: vec![v.clone()],
        }),
    };
    for v in vars.iter().filter(|v| v.causality == Causality::Output) {
        push(array(v).unwrap_or_else(|| v.name.clone()), v, &mut out);
    }
    for name in record {
        let whole: Vec<&ScalarVariable> = vars
            .iter()
            .filter(|v| array(v).as_deref() == Some(name.as_str()))
            .collect();
        if !whole.is_empty() {
            for v in whole {
                push(name.clone(), v, &mut out);
            }
        } else {
            let v = md.variable(name).ok_or_else(|| {
                SimulateError::Input(format!("--record {name}: the FMU has no such variable"))
            })?;
            push(name.clone(), v, &mut out);
        }
    }
    for c in &out {
        match c.kind {
            Kind::Real => {}
            Kind::Integer | Kind::Boolean if c.scalars.len() == 1 => {}
            _ => {
                return Err(SimulateError::Input(format!(
                    "{}: only Float64/Real variables, and Int32/Integer and Boolean scalars, are recorded",
                    c.name
                )))
            }
        }
    }
    let total: usize = out.iter().map(|c| c.scalars.len()).sum();
    if total > MAX_RECORDED {
        return Err(SimulateError::Input(format!(
            "{total} scalars to record, at most {MAX_RECORDED}"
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
    match v.kind() {
        Kind::Real => {
            let x: f64 = text
                .trim()
                .parse()
                .map_err(|_| bad("not a number".into()))?;
            instance.set_real(&vr, &[x]).map_err(fmu)
        }
        Kind::Integer => {
            let x: i32 = text
                .trim()
                .parse()
                .map_err(|_| bad("not a 32-bit integer".into()))?;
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

/// Simulates `fmu` as `options` say, writing the CSV to `out`; returns the rows written.
/// `progress` is called with the fraction done now and then.
pub fn simulate(
    fmu: &Fmu,
    options: &Options,
    out: &mut dyn Write,
    progress: &mut dyn FnMut(f64),
) -> Result<u64, SimulateError> {
    let md = &fmu.description;
    let (start, stop, step, steps) = experiment(md, options)?;
    let columns = columns(md, &options.record)?;
    let fmu_err = |at: Option<f64>| move |error| SimulateError::Fmu { at, error };
    let mut instance = Instance::new(fmu, "simulate").map_err(fmu_err(None))?;
    instance
        .setup_experiment(start, Some(stop))
        .map_err(fmu_err(None))?;
    // Parameters first, in the instantiated state, where every version allows them.
    for (name, value) in &options.set {
        set_start(&mut instance, md, name, value)?;
    }
    instance
        .enter_initialization_mode()
        .map_err(fmu_err(None))?;
    instance.exit_initialization_mode().map_err(fmu_err(None))?;
    let reals: Vec<&ScalarVariable> = columns
        .iter()
        .filter(|c| c.kind == Kind::Real)
        .flat_map(|c| &c.scalars)
        .collect();
    let access = Access::of(&reals);
    let mut values = vec![0.0; access.len()];
    let header: Vec<String> = std::iter::once("time".to_string())
        .chain(columns.iter().map(|c| c.name.clone()))
        .map(|n| format!("\"{}\"", n.replace('"', "\"\"")))
        .collect();
    writeln!(out, "{}", header.join(","))?;
    let mut row =
        |instance: &mut Instance, t: f64, out: &mut dyn Write| -> Result<(), SimulateError> {
            instance
                .get_reals(&access, &mut values)
                .map_err(fmu_err(Some(t)))?;
            let mut line = python_float(t);
            let mut next = values.iter();
            for c in &columns {
                line.push(',');
                match c.kind {
                    Kind::Real if c.scalars.len() > 1 || c.scalars[0].element.is_some() => {
                        let texts: Vec<String> = (0..c.scalars.len())
                            .map(|_| g16(*next.next().expect("one value a scalar")))
                            .collect();
                        line.push_str(&texts.join(" "));
                    }
                    Kind::Real => {
                        line.push_str(&python_float(*next.next().expect("one value a scalar")))
                    }
                    Kind::Integer => {
                        let mut v = [0];
                        instance
                            .get_integer(&[c.scalars[0].value_reference], &mut v)
                            .map_err(fmu_err(Some(t)))?;
                        line.push_str(&v[0].to_string());
                    }
                    _ => {
                        let mut v = [false];
                        instance
                            .get_boolean(&[c.scalars[0].value_reference], &mut v)
                            .map_err(fmu_err(Some(t)))?;
                        line.push_str(if v[0] { "True" } else { "False" });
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
        instance.do_step(t, h).map_err(fmu_err(Some(t)))?;
        row(&mut instance, t + h, out)?;
        if k % 4096 == 0 {
            progress(k as f64 / steps as f64);
        }
    }
    instance.terminate().map_err(fmu_err(Some(stop)))?;
    Ok(steps + 1)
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
