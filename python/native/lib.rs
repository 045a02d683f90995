//! `esaa._native`: the Rust crates as the Python package calls them. Everything here is a thin
//! adapter (Python values in, numpy arrays and JSON text out); the numbers are the crates'. The
//! Python side (python/esaa) shapes and checks arrays, names fields in its own messages and
//! draws progress; a panic becomes PyO3's PanicException, never an abort.

// The tuples returned are the shapes the Python side unpacks.
#![allow(clippy::type_complexity)]

use esaa_cosim::closed_loop::Outcome;
use esaa_cosim::contract::Failure;
use esaa_cosim::run::{self as runs, Report};
use esaa_experiment::{claims, folder, results, sweep};
use esaa_link::remote::Timeouts;
use esaa_link::transport::{Network, Security};
use esaa_master::{Children, Runs};
use nalgebra::DMatrix;
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyBytes, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

create_exception!(
    esaa,
    BadInput,
    PyValueError,
    "Input esaa refuses (a scenario field, a setting, an array, a path): the message names it."
);
create_exception!(
    esaa,
    RunFailed,
    PyRuntimeError,
    "A run that failed: it could not be planned, its controller refused or went away, its \
     results could not be written."
);

fn bad(e: impl std::fmt::Display) -> PyErr {
    BadInput::new_err(e.to_string())
}

fn failed(e: impl std::fmt::Display) -> PyErr {
    RunFailed::new_err(e.to_string())
}

/// A failure of the co-simulation as the Python exception of its kind.
fn failure(e: &Failure) -> PyErr {
    if e.is_bad_input() {
        bad(e)
    } else {
        failed(e)
    }
}

/// A Python value as TOML, `at` naming it in a refusal.
fn toml_value(v: &Bound<'_, PyAny>, at: &str) -> PyResult<toml::Value> {
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        let i: i64 = v
            .extract()
            .map_err(|_| bad(format!("{at}: {v} does not fit a 64-bit integer")))?;
        return Ok(toml::Value::Integer(i));
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(v.extract()?));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(v.extract()?));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        return Ok(toml::Value::Table(toml_table(d, at)?));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let items: Vec<Bound<'_, PyAny>> = v.try_iter()?.collect::<PyResult<_>>()?;
        let values = (items.iter().enumerate())
            .map(|(i, x)| toml_value(x, &format!("{at}[{i}]")))
            .collect::<PyResult<_>>()?;
        return Ok(toml::Value::Array(values));
    }
    // numpy scalars and the like: a float if they are one.
    if let Ok(x) = v.call_method0("__float__").and_then(|f| f.extract::<f64>()) {
        return Ok(toml::Value::Float(x));
    }
    let kind = v.get_type().name()?;
    Err(bad(format!(
        "{at}: a {kind} is not a scenario value (a bool, int, float, str, list or dict)"
    )))
}

fn toml_table(d: &Bound<'_, PyDict>, at: &str) -> PyResult<toml::Table> {
    let mut table = toml::Table::new();
    for (k, v) in d.iter() {
        let key: String = k
            .extract()
            .map_err(|_| bad(format!("{at}: the key {k} is not a string")))?;
        let path = if at.is_empty() {
            key.clone()
        } else {
            format!("{at}.{key}")
        };
        table.insert(key, toml_value(&v, &path)?);
    }
    Ok(table)
}

/// A scenario: the plant, reference, controller and selection of one run.
#[pyclass(module = "esaa._native", frozen)]
#[derive(Clone)]
struct Scenario {
    inner: esaa_cosim::Scenario,
}

#[pymethods]
impl Scenario {
    /// Reads a scenario file, validated as `esaa run` validates it.
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        let inner = esaa_cosim::Scenario::load(&path).map_err(bad)?;
        Ok(Self { inner })
    }

    /// A scenario from TOML text; `origin` names it in messages.
    #[staticmethod]
    #[pyo3(signature = (text, origin = "<text>"))]
    fn parse(text: &str, origin: &str) -> PyResult<Self> {
        let inner = esaa_cosim::Scenario::parse(text, Path::new(origin)).map_err(bad)?;
        Ok(Self { inner })
    }

    /// A scenario from a dict of its sections (what its TOML file holds).
    #[staticmethod]
    #[pyo3(signature = (values, origin = "<dict>"))]
    fn from_dict(values: &Bound<'_, PyDict>, origin: &str) -> PyResult<Self> {
        let text = toml::to_string(&toml_table(values, "")?).map_err(bad)?;
        Self::parse(&text, origin)
    }

    /// An embedded paper case by name (`paper-case1` .. `paper-case5`).
    #[staticmethod]
    fn paper(name: &str) -> PyResult<Self> {
        let inner = sweep::embedded(name).ok_or_else(|| {
            let names: Vec<&str> = esaa_cosim::scenario::PAPER_CASES
                .iter()
                .map(|(n, _)| *n)
                .collect();
            bad(format!("{name}: not a paper case ({})", names.join(", ")))
        })?;
        Ok(Self { inner })
    }

    /// The names of the embedded paper cases.
    #[staticmethod]
    fn paper_cases() -> Vec<&'static str> {
        esaa_cosim::scenario::PAPER_CASES
            .iter()
            .map(|(n, _)| *n)
            .collect()
    }

    /// The same scenario with fields changed by their dotted paths
    /// (`{"controller.R": 0.1}`), validated again; the name stays.
    fn replace(&self, values: &Bound<'_, PyDict>) -> PyResult<Self> {
        let mut value = toml::Value::try_from(&self.inner).map_err(bad)?;
        for (k, v) in values.iter() {
            let path: String = k
                .extract()
                .map_err(|_| bad(format!("the key {k} is not a string")))?;
            sweep::set_at(&mut value, &path, toml_value(&v, &path)?).map_err(bad)?;
        }
        let text = toml::to_string(&value).map_err(bad)?;
        Self::parse(&text, &format!("{} (replaced)", self.inner.name))
    }

    /// The scenario as TOML (what `esaa run` reads).
    fn to_toml(&self) -> String {
        toml::to_string(&self.inner).expect("a scenario serialises")
    }

    #[getter]
    fn name(&self) -> String {
        self.inner.name.clone()
    }

    #[getter]
    fn actuators(&self) -> usize {
        self.inner.plant.actuators
    }

    #[getter]
    fn steps(&self) -> u64 {
        self.inner.steps()
    }

    fn __eq__(&self, other: &Self) -> bool {
        self.inner == other.inner
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario(name={:?}, actuators={}, duration={}, dt={})",
            self.inner.name, self.inner.plant.actuators, self.inner.duration, self.inner.dt
        )
    }
}

/// How plant and controller are coupled: in this process, or the plant's FMU against a
/// controller service (the package's own child, or one on the network given).
#[pyclass(module = "esaa._native", frozen)]
#[derive(Clone)]
struct Coupling {
    inner: esaa_master::Coupling,
    /// The `esaa` binary whose `controller` subcommand serves as a local controller.
    program: PathBuf,
}

#[pymethods]
impl Coupling {
    #[new]
    #[pyo3(signature = (program, in_process = false, input_delay = 0, connect = Vec::new(),
        listen = Vec::new(), zenoh_config = None, namespace = None, multicast = false,
        tls_ca = None, tls_cert = None, tls_key = None, user = None, password_file = None,
        controller = None, controller_timeout = None, command_timeout = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        program: PathBuf,
        in_process: bool,
        input_delay: usize,
        connect: Vec<String>,
        listen: Vec<String>,
        zenoh_config: Option<PathBuf>,
        namespace: Option<String>,
        multicast: bool,
        tls_ca: Option<PathBuf>,
        tls_cert: Option<PathBuf>,
        tls_key: Option<PathBuf>,
        user: Option<String>,
        password_file: Option<PathBuf>,
        controller: Option<String>,
        controller_timeout: Option<f64>,
        command_timeout: Option<f64>,
    ) -> PyResult<Self> {
        if in_process {
            if input_delay > 1000 {
                return Err(bad(format!("input_delay: {input_delay}, at most 1000")));
            }
            return Ok(Self {
                inner: esaa_master::Coupling::InProcess { input_delay },
                program,
            });
        }
        let mut timeouts = Timeouts::DEFAULT;
        for (name, value, slot) in [
            (
                "controller_timeout",
                controller_timeout,
                &mut timeouts.controller,
            ),
            ("command_timeout", command_timeout, &mut timeouts.command),
        ] {
            if let Some(v) = value {
                if !(v.is_finite() && v > 0.0 && v <= 86_400.0) {
                    return Err(bad(format!("{name}: {v:?} s, must be in (0, 86400]")));
                }
                *slot = v;
            }
        }
        let d = Network::default();
        let network = Network {
            namespace: namespace.unwrap_or(d.namespace),
            config: zenoh_config,
            listen,
            connect,
            multicast,
            security: Security {
                tls_ca,
                tls_cert,
                tls_key,
                user,
                password_file,
                users: None,
            },
            listen_nowhere: false,
        };
        Ok(Self {
            inner: esaa_master::Coupling::Cosim {
                network: Box::new(network),
                timeouts,
                controller,
            },
            program,
        })
    }

    #[getter]
    fn in_process(&self) -> bool {
        matches!(self.inner, esaa_master::Coupling::InProcess { .. })
    }
}

impl Coupling {
    fn children(&self, count: usize, capacity: usize) -> Children {
        Children {
            program: self.program.clone(),
            args: vec!["controller".into()],
            count,
            capacity,
        }
    }

    /// What runs one at a time hold open, kept for the life of this process per coupling: a
    /// notebook's runs, or a Dask worker's, reuse one session and one controller child.
    fn with_runs<T>(&self, f: impl FnOnce(&Runs) -> T) -> Result<T, Failure> {
        static OPEN: Mutex<Vec<(String, Runs)>> = Mutex::new(Vec::new());
        let key = format!("{:?} {}", self.inner, self.program.display());
        let mut open = OPEN.lock().unwrap_or_else(|p| p.into_inner());
        if !open.iter().any(|(k, _)| *k == key) {
            let runs = Runs::open(&self.inner, &self.children(1, 1))?;
            open.push((key.clone(), runs));
        }
        let (_, runs) = open.iter().find(|(k, _)| *k == key).expect("just opened");
        Ok(f(runs))
    }
}

/// A trace's columns as numpy arrays: t, y, y_ref, y_true, y_hat (one value a step) and u, g, T
/// (steps x n).
fn trace_arrays<'py>(py: Python<'py>, outcome: &Outcome) -> PyResult<Bound<'py, PyDict>> {
    let trace = &outcome.trace;
    let n = trace.n;
    let mut head: [Vec<f64>; 5] = Default::default();
    let (mut u, mut g, mut temps) = (Vec::new(), Vec::new(), Vec::new());
    trace
        .for_each_row(|row| {
            for (column, x) in head.iter_mut().zip(row.head) {
                column.push(x);
            }
            u.extend_from_slice(row.u);
            g.extend_from_slice(row.g);
            temps.extend_from_slice(row.temps);
            Ok(())
        })
        .map_err(failed)?;
    let steps = head[0].len();
    let d = PyDict::new(py);
    for (name, column) in ["t", "y", "y_ref", "y_true", "y_hat"].into_iter().zip(head) {
        d.set_item(name, PyArray1::from_vec(py, column))?;
    }
    d.set_item("u", PyArray1::from_vec(py, u).reshape([steps, n])?)?;
    d.set_item("g", PyArray1::from_vec(py, g).reshape([steps, n])?)?;
    d.set_item("T", PyArray1::from_vec(py, temps).reshape([steps, n])?)?;
    Ok(d)
}

fn report_json(report: &Report) -> String {
    serde_json::to_string(report).expect("a report serialises")
}

/// Runs `scenario` as `coupling` says (with `out`, into that results folder as `esaa run`
/// writes it). Returns (metrics.json's text, the trace's columns, the error of a run that
/// failed partway, whose trace ends there).
#[pyfunction]
#[pyo3(signature = (scenario, coupling, out = None))]
fn run<'py>(
    py: Python<'py>,
    scenario: &Scenario,
    coupling: &Coupling,
    out: Option<PathBuf>,
) -> PyResult<(String, Bound<'py, PyDict>, Option<String>)> {
    let s = scenario.inner.clone();
    let coupling = coupling.clone();
    let ran = py.detach(move || {
        coupling
            .with_runs(|runs| match &out {
                None => runs.run(&s).map_err(|e| failure(&e)),
                Some(dir) => match results::run_into(dir, &s, |s| runs.run(s)) {
                    Ok(r) => Ok(r),
                    Err(results::RunError::Folder(e)) if folder::is_refused(&e) => Err(bad(e)),
                    Err(results::RunError::Run(e)) => Err(failure(&e)),
                    // Failed partway or stopped: the trace so far, with its error.
                    Err(results::RunError::Failed {
                        report, outcome, ..
                    }) => Ok((*report, *outcome)),
                    Err(e) => Err(failed(e)),
                },
            })
            .map_err(|e| failure(&e))?
    });
    let (report, outcome) = ran?;
    let error = outcome.error.as_ref().map(|e| e.to_string());
    Ok((report_json(&report), trace_arrays(py, &outcome)?, error))
}

/// The certified plan of a scenario (K*, Phase 1's steps, the windows of Phase 2) as JSON,
/// made as a run makes it, within the same budget.
#[pyfunction]
fn plan(py: Python<'_>, scenario: &Scenario) -> PyResult<String> {
    let s = scenario.inner.clone();
    let planned = py.detach(move || {
        runs::plan_run_within(
            &s,
            s.steps(),
            esaa_controller::Budget::ending_in(std::time::Duration::from_secs_f64(
                runs::PLAN_BUDGET_S,
            )),
        )
    });
    let planned = planned.map_err(|e| failed(format!("cannot plan: {e}")))?;
    Ok(serde_json::to_string(&planned.summary).expect("a plan serialises"))
}

/// A controller for a loop of the caller's own: planned as a run plans it, then one tick per
/// measurement.
#[pyclass(module = "esaa._native")]
struct Controller {
    inner: esaa_controller::Controller,
    summary: String,
    step: u64,
    steps: u64,
}

#[pymethods]
impl Controller {
    #[new]
    fn new(py: Python<'_>, scenario: &Scenario) -> PyResult<Self> {
        let s = scenario.inner.clone();
        let steps = s.steps();
        let planned = py
            .detach(move || runs::plan_run(&s, steps))
            .map_err(|e| failed(format!("cannot plan: {e}")))?;
        Ok(Self {
            inner: planned.controller,
            summary: serde_json::to_string(&planned.summary).expect("a plan serialises"),
            step: 0,
            steps,
        })
    }

    /// The command for measurement `y` of the next step: (u, active, y_hat, y_ref).
    fn tick<'py>(
        &mut self,
        py: Python<'py>,
        y: f64,
    ) -> PyResult<(
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<bool>>,
        f64,
        f64,
    )> {
        if self.step >= self.steps {
            return Err(bad(format!(
                "y: step {} is past the scenario's {} steps",
                self.step, self.steps
            )));
        }
        let a = self.inner.tick(self.step, y).map_err(|e| match e {
            esaa_controller::TickError::Reweight { .. } => failed(e),
            e => bad(format!("y: {e}")),
        })?;
        let answer = (
            PyArray1::from_slice(py, a.u),
            PyArray1::from_slice(py, a.active),
            a.y_hat,
            a.y_ref,
        );
        self.step += 1;
        Ok(answer)
    }

    /// The controller's state as JSON: restored, it answers as this one would.
    fn state(&self) -> String {
        serde_json::to_string(&self.inner.tick_state()).expect("a state serialises")
    }

    /// Restores a state from [`Controller::state`] of a controller of the same plan.
    fn restore(&mut self, state: &str) -> PyResult<()> {
        let s: esaa_controller::TickState =
            serde_json::from_str(state).map_err(|e| bad(format!("state: {e}")))?;
        self.inner
            .restore(&s)
            .map_err(|e| bad(format!("state: {e}")))?;
        self.step = s.step;
        Ok(())
    }

    /// The plan as [`plan`] gives it.
    #[getter]
    fn plan(&self) -> String {
        self.summary.clone()
    }

    /// The next step expected.
    #[getter]
    fn step(&self) -> u64 {
        self.step
    }
}

fn matrix(a: &PyReadonlyArray2<'_, f64>, name: &str) -> PyResult<DMatrix<f64>> {
    let [r, c] = [a.shape()[0], a.shape()[1]];
    let data = a
        .as_slice()
        .map_err(|_| bad(format!("{name}: not a contiguous array")))?;
    Ok(DMatrix::from_row_slice(r, c, data))
}

fn array<'py>(py: Python<'py>, m: &DMatrix<f64>) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let rows: Vec<f64> = m.transpose().iter().copied().collect();
    PyArray1::from_vec(py, rows).reshape([m.nrows(), m.ncols()])
}

/// The stabilising solution of A'X + XA - XBR^-1B'X + Q = 0: (X, K = R^-1 B'X, the relative
/// residual, iterations).
#[pyfunction]
fn care<'py>(
    py: Python<'py>,
    a: PyReadonlyArray2<'py, f64>,
    b: PyReadonlyArray2<'py, f64>,
    q: PyReadonlyArray2<'py, f64>,
    r: PyReadonlyArray2<'py, f64>,
) -> PyResult<(
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<f64>>,
    f64,
    usize,
)> {
    let (a, b, q, r) = (
        matrix(&a, "A")?,
        matrix(&b, "B")?,
        matrix(&q, "Q")?,
        matrix(&r, "R")?,
    );
    let solved = py
        .detach(|| esaa_controller::solvers::care(&a, &b, &q, &r))
        .map_err(|e| failed(format!("care: {e}")))?;
    Ok((
        array(py, &solved.x)?,
        array(py, &solved.k)?,
        solved.residual,
        solved.iterations,
    ))
}

/// 0-based actuators of a 1-based set, each checked against the array's size.
fn zero_based(set: &[usize], n: usize) -> PyResult<Vec<usize>> {
    let mut out: Vec<usize> = Vec::with_capacity(set.len());
    for &i in set {
        if i == 0 || i > n {
            return Err(bad(format!("set: actuator {i}, must be 1..={n}")));
        }
        out.push(i - 1);
    }
    out.sort_unstable();
    out.dedup();
    if out.len() != set.len() {
        return Err(bad(format!("set: {set:?} names an actuator twice")));
    }
    if out.is_empty() {
        return Err(bad("set: empty, at least one actuator"));
    }
    Ok(out)
}

/// The discounted tracker of a scenario's design for the 1-based actuator `set`: a dict of
/// the gain K (u = -K Z), P, the cost J*(G), its tracking part, the residual, and the
/// augmented CARE (a, b, q, r) the structured solve answers, for other solvers.
#[pyfunction]
fn tracker<'py>(
    py: Python<'py>,
    scenario: &Scenario,
    set: Vec<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let s = &scenario.inner;
    let set = zero_based(&set, s.plant.actuators)?;
    let (plant, reference, design) = (s.plant.clone(), s.reference.clone(), s.controller.clone());
    let r = design.r;
    let (solved, (a, b, q)) = py
        .detach(move || {
            let lti = esaa_model::Lti::new(&plant);
            let problem = esaa_controller::TrackingProblem::new(&lti, &reference, &design);
            problem.solve(&set).map(|t| (t, problem.augmented(&set)))
        })
        .map_err(|e| failed(format!("tracker: {e}")))?;
    let r = nalgebra::DMatrix::<f64>::identity(b.ncols(), b.ncols()) * r;
    let d = PyDict::new(py);
    for (name, m) in [("a", &a), ("b", &b), ("q", &q), ("r", &r)] {
        d.set_item(name, array(py, m)?)?;
    }
    d.set_item("gain", array(py, &solved.gain)?)?;
    d.set_item("p", array(py, &solved.p())?)?;
    d.set_item("cost", solved.cost)?;
    d.set_item("tracking", solved.tracking)?;
    d.set_item("residual", solved.residual)?;
    Ok(d)
}

/// The Kalman gains of a scenario's estimator at its dt, one row a step until they converge:
/// (gains, converged).
#[pyfunction]
fn kalman<'py>(
    py: Python<'py>,
    scenario: &Scenario,
) -> PyResult<(Bound<'py, PyArray2<f64>>, bool)> {
    let s = scenario.inner.clone();
    let gains = py.detach(move || {
        let lti = esaa_model::Lti::new(&s.plant);
        let disc = esaa_model::discretize(&lti, s.controller.v, s.dt);
        let output = lti.states() / 2 - 1;
        let deadline =
            std::time::Instant::now() + std::time::Duration::from_secs_f64(runs::PLAN_BUDGET_S);
        esaa_controller::estimator::kalman_gains(
            &disc,
            output,
            s.controller.w,
            s.controller.p0,
            s.steps() as usize,
            Some(deadline),
        )
    });
    let gains = gains.map_err(|_| failed("kalman: past the planning budget"))?;
    let ns = gains.gains.first().map_or(0, |g| g.len());
    let flat: Vec<f64> = gains.gains.iter().flat_map(|g| g.iter().copied()).collect();
    let rows = gains.gains.len();
    Ok((
        PyArray1::from_vec(py, flat).reshape([rows, ns])?,
        gains.converged,
    ))
}

/// Phase 1 of the plan a run makes, as JSON (`esaa phase1 --json`'s), by the greedy alone:
/// none of the rest of a run's plan (Kalman gains, Phase 2, the thermal mode's trackers).
#[pyfunction]
fn phase1(py: Python<'_>, scenario: &Scenario) -> PyResult<String> {
    let s = scenario.inner.clone();
    let found = py.detach(move || {
        let lti = esaa_model::Lti::new(&s.plant);
        esaa_controller::plan_phase1(&lti, &s.reference, &s.controller, &s.selection)
    });
    let found = found.map_err(|e| failed(format!("cannot plan: {e}")))?;
    let report = esaa_cosim::summary::Phase1::from(&found);
    Ok(serde_json::to_string(&report).expect("phase 1 serialises"))
}

/// Writes the plant FMU of `actuators` actuators to `out` from `binary` (the plant library).
#[pyfunction]
#[pyo3(signature = (out, actuators, binary, fmi = 2))]
fn fmu_plant(out: PathBuf, actuators: usize, binary: PathBuf, fmi: u8) -> PyResult<String> {
    let package = esaa_fmu_package::plant_as(actuators, version(fmi)?).map_err(bad)?;
    write_package(&package, &out, &binary)
}

/// Writes the controller FMU of `scenario` to `out` from `binary` (the controller library),
/// with start values for its String parameters and its own modelIdentifier if given.
#[pyfunction]
#[pyo3(signature = (out, scenario, binary, set = BTreeMap::new(), identifier = None, fmi = 2))]
fn fmu_controller(
    out: PathBuf,
    scenario: &Scenario,
    binary: PathBuf,
    set: BTreeMap<String, String>,
    identifier: Option<String>,
    fmi: u8,
) -> PyResult<String> {
    let package =
        esaa_fmu_package::controller_as(&scenario.inner, set, identifier.as_deref(), version(fmi)?)
            .map_err(bad)?;
    write_package(&package, &out, &binary)
}

/// FMI version 2 or 3.
fn version(fmi: u8) -> PyResult<esaa_fmu_package::Fmi> {
    match fmi {
        2 => Ok(esaa_fmu_package::Fmi::V2),
        3 => Ok(esaa_fmu_package::Fmi::V3),
        _ => Err(bad(format!("fmi: {fmi}; 2 (FMI 2.0) or 3 (FMI 3.0)"))),
    }
}

fn write_package(
    package: &esaa_fmu_package::Package,
    out: &Path,
    binary: &Path,
) -> PyResult<String> {
    use esaa_fmu_package::PackageError;
    folder::check_output(out).map_err(bad)?;
    let lib = package.library(Some(binary)).map_err(bad)?;
    match package.write(&lib, out) {
        Ok(()) => Ok(package.guid.clone()),
        Err(
            e @ (PackageError::Actuators(_)
            | PackageError::NoSuchLibrary(_)
            | PackageError::NotALibrary { .. }
            | PackageError::NotAFile(_)),
        ) => Err(bad(e)),
        Err(e) => Err(failed(e)),
    }
}

/// A sweep: a base scenario over axes, its runs and how to run them.
#[pyclass(module = "esaa._native", frozen)]
struct Sweep {
    inner: sweep::Sweep,
    /// The paper's seeds when it is `esaa paper --seeds N`'s sweep (its claims are made).
    paper: Option<u64>,
}

/// The lock of a sweep's folder, held while runs made elsewhere are brought in.
#[pyclass(module = "esaa._native")]
struct Lock(Option<folder::Lock>);

#[pymethods]
impl Lock {
    fn release(&mut self) {
        self.0 = None;
    }
}

fn sweep_error(e: sweep::SweepError) -> PyErr {
    if e.is_bad_input() {
        bad(e)
    } else {
        failed(e)
    }
}

#[pymethods]
impl Sweep {
    /// Reads a sweep file, every run built and validated.
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        Ok(Self {
            inner: sweep::Sweep::load(&path).map_err(bad)?,
            paper: None,
        })
    }

    /// A sweep from a dict of what its file holds; a base file is looked for in `folder`.
    #[staticmethod]
    fn from_dict(values: &Bound<'_, PyDict>, folder: PathBuf) -> PyResult<Self> {
        let text = toml::to_string(&toml_table(values, "")?).map_err(bad)?;
        Ok(Self {
            inner: sweep::Sweep::parse(&text, &folder.join("<dict>")).map_err(bad)?,
            paper: None,
        })
    }

    /// The paper's five cases over seeds 1..=seeds (`esaa paper --seeds N`).
    #[staticmethod]
    fn paper(seeds: u64) -> PyResult<Self> {
        if !(1..=1000).contains(&seeds) {
            return Err(bad(format!("seeds: {seeds}, must be 1..=1000")));
        }
        Ok(Self {
            inner: sweep::Sweep::paper(seeds, sweep::Settings::default()),
            paper: Some(seeds),
        })
    }

    /// The same sweep with its [run] settings changed (None: the file's).
    #[pyo3(signature = (in_flight = None, retries = None, controllers = None))]
    fn with_settings(
        &self,
        in_flight: Option<usize>,
        retries: Option<u32>,
        controllers: Option<usize>,
    ) -> PyResult<Self> {
        let mut settings = self.inner.settings;
        settings.in_flight = in_flight.unwrap_or(settings.in_flight);
        settings.retries = retries.unwrap_or(settings.retries);
        settings.controllers = controllers.unwrap_or(settings.controllers);
        settings.validate().map_err(bad)?;
        Ok(Self {
            inner: sweep::Sweep {
                axes: self.inner.axes.clone(),
                jobs: self.inner.jobs.clone(),
                settings,
            },
            paper: self.paper,
        })
    }

    /// Only the `k`-th of `n` shares of the runs (`--shard K/N`).
    fn shard(&self, k: usize, n: usize) -> PyResult<Self> {
        let shard: sweep::Shard = format!("{k}/{n}").parse().map_err(bad)?;
        Ok(Self {
            inner: sweep::Sweep {
                axes: self.inner.axes.clone(),
                jobs: self.inner.jobs.clone(),
                settings: self.inner.settings,
            }
            .shard(shard),
            paper: self.paper,
        })
    }

    /// (id, scenario TOML) of every run, in order.
    #[getter]
    fn jobs(&self) -> Vec<(String, String)> {
        (self.inner.jobs.iter())
            .map(|j| (j.id.clone(), j.scenario_toml()))
            .collect()
    }

    /// Steps of all runs together (for progress).
    #[getter]
    fn steps(&self) -> u64 {
        self.inner.jobs.iter().map(|j| j.scenario.steps()).sum()
    }

    #[getter]
    fn retries(&self) -> u32 {
        self.inner.settings.retries
    }

    /// Runs every unfinished run into `out` here, as `esaa sweep` does: (finished before,
    /// ran now, [(id, error)] of runs that failed every attempt).
    fn execute(
        &self,
        py: Python<'_>,
        out: PathBuf,
        coupling: &Coupling,
    ) -> PyResult<(usize, usize, Vec<(String, String)>)> {
        let coupling = coupling.clone();
        let done = py.detach(|| {
            sweep::execute(&self.inner, &out, &coupling.inner, &|count, capacity| {
                Ok(coupling.children(count, capacity))
            })
        });
        let done = done.map_err(sweep_error)?;
        Ok((done.skipped, done.ran, done.failed))
    }

    /// Locks `out` as this sweep's folder (resumed, or new) and returns the lock and the
    /// indices of the runs still to do, for runs made elsewhere ([`Sweep::commit`]).
    fn prepare(&self, out: PathBuf) -> PyResult<(Lock, Vec<usize>)> {
        let (lock, todo) = sweep::prepare(&self.inner, &out).map_err(sweep_error)?;
        Ok((Lock(Some(lock)), todo))
    }

    /// Brings run `index`, made elsewhere by [`run_share`], into `out` (under the lock of
    /// [`Sweep::prepare`]): False when it was already there.
    fn commit(
        &self,
        out: PathBuf,
        index: usize,
        identity: &str,
        files: Vec<(String, Vec<u8>)>,
    ) -> PyResult<bool> {
        let job = (self.inner.jobs.get(index)).ok_or_else(|| {
            bad(format!(
                "index: {index}, the sweep has {}",
                self.inner.jobs.len()
            ))
        })?;
        let identity: folder::Identity =
            serde_json::from_str(identity).map_err(|e| bad(format!("identity: {e}")))?;
        sweep::commit_files(job, &out, &identity, &files).map_err(failed)
    }

    /// Brings the finished runs of `shares` into `out` by run identity: (kept, taken, missing).
    fn merge(&self, out: PathBuf, shares: Vec<PathBuf>) -> PyResult<(usize, usize, Vec<String>)> {
        let m = sweep::merge(&self.inner, &out, &shares).map_err(sweep_error)?;
        Ok((m.kept, m.taken, m.missing))
    }

    /// Writes sweep.csv, summary.json, front.md and the plots (and a paper sweep's
    /// claims.json); returns the claims' table for a paper sweep, else None.
    fn report(&self, py: Python<'_>, out: PathBuf) -> PyResult<Option<String>> {
        py.detach(|| {
            let runs = sweep::report(&self.inner, &out).map_err(failed)?;
            match self.paper {
                None => Ok(None),
                Some(_) => {
                    let (shown, written) = claims::report(&self.inner, &out, &runs);
                    written.map_err(failed)?;
                    Ok(Some(shown))
                }
            }
        })
    }
}

/// A share of a sweep's runs made together here (a Dask task): the scenarios run in flight as
/// `esaa sweep` runs them (on lanes; `controllers` local controller children, or the
/// coupling's network), each attempted `retries` times beyond the first. Returns, in order,
/// each run's (identity JSON, files) or the error of its last attempt, for [`Sweep::commit`].
#[pyfunction]
#[pyo3(signature = (scenario_tomls, coupling, retries = 0, controllers = 1))]
fn run_share(
    py: Python<'_>,
    scenario_tomls: Vec<String>,
    coupling: &Coupling,
    retries: u32,
    controllers: usize,
) -> PyResult<Vec<(Option<String>, Vec<(String, Py<PyBytes>)>, Option<String>)>> {
    let scenarios = (scenario_tomls.iter().enumerate())
        .map(|(i, text)| esaa_cosim::Scenario::parse(text, Path::new(&format!("<run {i}>"))))
        .collect::<Result<Vec<_>, _>>()
        .map_err(bad)?;
    let settings = sweep::Settings {
        in_flight: scenarios.len().max(1),
        retries,
        controllers,
    };
    let share = sweep::Sweep::of_scenarios(scenarios, settings).map_err(bad)?;
    let coupling = coupling.clone();
    let made = py
        .detach(|| {
            sweep::run_share(&share, &coupling.inner, &|count, capacity| {
                Ok(coupling.children(count, capacity))
            })
        })
        .map_err(sweep_error)?;
    Ok(made
        .into_iter()
        .map(|m| match m {
            Ok((identity, files)) => (
                Some(serde_json::to_string(&identity).expect("an identity serialises")),
                (files.into_iter())
                    .map(|(name, bytes)| (name, PyBytes::new(py, &bytes).unbind()))
                    .collect(),
                None,
            ),
            Err(e) => (None, Vec::new(), Some(e)),
        })
        .collect())
}

/// Steps completed by every run of this process so far (for progress).
#[pyfunction]
fn steps() -> u64 {
    esaa_cosim::watch::steps()
}

/// Asks every run of this process to end before its next step (Ctrl-C in a notebook).
#[pyfunction]
fn interrupt() {
    esaa_cosim::watch::stop();
}

/// Lets runs go on again after [`interrupt`].
#[pyfunction]
fn resume() {
    esaa_cosim::watch::resume();
}

/// Panics: for the test that a panic in Rust reaches Python as an exception (the build unwinds),
/// never an abort of the interpreter.
#[pyfunction]
fn _panic() {
    panic!("a panic asked for by esaa._native._panic");
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("BadInput", m.py().get_type::<BadInput>())?;
    m.add("RunFailed", m.py().get_type::<RunFailed>())?;
    m.add("INTERRUPTED", esaa_cosim::watch::INTERRUPTED)?;
    m.add_class::<Scenario>()?;
    m.add_class::<Coupling>()?;
    m.add_class::<Controller>()?;
    m.add_class::<Sweep>()?;
    m.add_class::<Lock>()?;
    for f in [
        wrap_pyfunction!(run, m)?,
        wrap_pyfunction!(plan, m)?,
        wrap_pyfunction!(care, m)?,
        wrap_pyfunction!(tracker, m)?,
        wrap_pyfunction!(kalman, m)?,
        wrap_pyfunction!(phase1, m)?,
        wrap_pyfunction!(fmu_plant, m)?,
        wrap_pyfunction!(fmu_controller, m)?,
        wrap_pyfunction!(run_share, m)?,
        wrap_pyfunction!(steps, m)?,
        wrap_pyfunction!(interrupt, m)?,
        wrap_pyfunction!(resume, m)?,
        wrap_pyfunction!(_panic, m)?,
    ] {
        m.add_function(f)?;
    }
    Ok(())
}
