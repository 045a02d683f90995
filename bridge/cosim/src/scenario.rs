//! Scenario files (TOML): plant, reference, controller design and selection, with defaults.

use esaa_controller::{Design, Reference, Selection};
use esaa_model::Params;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// A run: every field has a default, so an empty file is the paper's case 2.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Scenario {
    pub name: String,
    pub description: String,
    /// Simulated time, s.
    pub duration: f64,
    /// Sample and communication step, s.
    pub dt: f64,
    pub plant: Params,
    pub reference: Reference,
    pub controller: Design,
    pub selection: Selection,
    /// The plant FMU of a co-simulation and how its variables map to the loop's signals.
    pub fmu: FmuSection,
}

/// `[fmu]`: which FMU plays the plant. Variable names are patterns in which `{i}` stands for
/// the actuator number 1..n.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FmuSection {
    /// Path of an FMI 2.0 Co-Simulation FMU, relative to the scenario file; empty: esaa's own
    /// plant FMU, packaged for `plant.actuators`.
    pub path: String,
    /// Force input of actuator i.
    pub input: String,
    /// Measured output fed to the controller.
    pub output: String,
    /// True output for the trace (empty: none; the trace then repeats `output`).
    pub true_output: String,
    /// Temperature of actuator i (empty: none; the trace then holds zeros).
    pub temperature: String,
    /// Set the [plant] values on FMU parameters of the same names (k1, V, seed, noise, ...).
    pub parameters: bool,
    /// Shared libraries to load, with their symbols global, before the FMU's binary: for FMUs
    /// that expect their host to provide them, e.g. pythonfmu FMUs need libpython3.X.so.
    pub preload: Vec<String>,
}

impl Default for FmuSection {
    fn default() -> Self {
        Self {
            path: String::new(),
            input: "u[{i}]".into(),
            output: "y".into(),
            true_output: "y_true".into(),
            temperature: "T[{i}]".into(),
            parameters: true,
            preload: Vec::new(),
        }
    }
}

impl Default for Scenario {
    fn default() -> Self {
        Self {
            name: "scenario".into(),
            description: String::new(),
            duration: 30.0,
            dt: 1e-3,
            plant: Params::default(),
            reference: Reference::default(),
            controller: Design::default(),
            selection: Selection::default(),
            fmu: FmuSection::default(),
        }
    }
}

/// A scenario that cannot be used, with the file and (when known) the field.
#[derive(Debug, thiserror::Error)]
#[error("{}: {message}", file.display())]
pub struct ScenarioError {
    pub file: PathBuf,
    pub message: String,
}

impl Scenario {
    /// Reads and validates a scenario file.
    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        let text = std::fs::read_to_string(path).map_err(|e| ScenarioError {
            file: path.into(),
            message: format!("cannot read: {e}"),
        })?;
        Self::parse(&text, path)
    }

    /// Parses and validates scenario text; `origin` names it in errors.
    pub fn parse(text: &str, origin: &Path) -> Result<Self, ScenarioError> {
        let fail = |message: String| ScenarioError {
            file: origin.into(),
            message,
        };
        let mut s: Scenario = toml::from_str(text).map_err(|e| fail(e.to_string()))?;
        s.validate().map_err(fail)?;
        if !s.fmu.path.is_empty() && Path::new(&s.fmu.path).is_relative() {
            let dir = origin.parent().unwrap_or(Path::new(""));
            s.fmu.path = dir.join(&s.fmu.path).to_string_lossy().into_owned();
        }
        Ok(s)
    }

    /// Checks every value; the message starts with the field's path.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.duration.is_finite() && self.duration > 0.0) {
            return Err(format!(
                "duration: must be finite and > 0, got {}",
                self.duration
            ));
        }
        if !(self.dt.is_finite() && self.dt > 0.0 && self.dt <= self.duration) {
            return Err(format!(
                "dt: must be finite, > 0 and at most the duration, got {}",
                self.dt
            ));
        }
        self.plant.validate().map_err(|e| format!("plant.{e}"))?;
        self.reference
            .validate()
            .map_err(|(f, r)| format!("reference.{f}: {r}"))?;
        self.controller
            .validate()
            .map_err(|e| format!("controller.{e}"))?;
        self.selection
            .validate(self.plant.actuators)
            .map_err(|e| format!("selection.{e}"))?;
        for (field, pattern) in [
            ("input", &self.fmu.input),
            ("temperature", &self.fmu.temperature),
        ] {
            if !pattern.is_empty() && !pattern.contains("{i}") {
                return Err(format!(
                    "fmu.{field}: {pattern:?} must contain {{i}}, the actuator number"
                ));
            }
        }
        if self.fmu.output.is_empty() {
            return Err("fmu.output: must name the measured output".into());
        }
        Ok(())
    }

    /// Number of control steps, duration / dt rounded to the nearest whole step.
    pub fn steps(&self) -> u64 {
        (self.duration / self.dt).round().max(1.0) as u64
    }
}

/// The paper's five cases, embedded so `esaa paper` needs no files.
pub const PAPER_CASES: [(&str, &str); 5] = [
    (
        "paper-case1",
        include_str!("../../../scenarios/paper-case1.toml"),
    ),
    (
        "paper-case2",
        include_str!("../../../scenarios/paper-case2.toml"),
    ),
    (
        "paper-case3",
        include_str!("../../../scenarios/paper-case3.toml"),
    ),
    (
        "paper-case4",
        include_str!("../../../scenarios/paper-case4.toml"),
    ),
    (
        "paper-case5",
        include_str!("../../../scenarios/paper-case5.toml"),
    ),
];

/// Loads an embedded paper case by index 0..5.
pub fn paper_case(i: usize) -> Scenario {
    let (name, text) = PAPER_CASES[i];
    Scenario::parse(text, Path::new(&format!("scenarios/{name}.toml")))
        .expect("embedded paper scenarios are valid")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Scenario, ScenarioError> {
        Scenario::parse(text, Path::new("bad.toml"))
    }

    #[test]
    fn empty_file_is_all_defaults() {
        assert_eq!(parse("").unwrap(), Scenario::default());
    }

    #[test]
    fn paper_cases_load() {
        for i in 0..5 {
            let s = paper_case(i);
            assert_eq!(s.steps(), 30_000);
        }
    }

    #[test]
    fn errors_name_the_file_and_the_field() {
        let cases = [
            ("[plant]\nactuators = 0", "plant.actuators"),
            ("[plant]\nm = -1.0", "plant.m"),
            ("[plant]\nk1 = nan", "plant.k1"),
            ("[selection]\nbeta = -0.1", "selection.beta"),
            ("[selection]\nkstar = 11", "selection.kstar"),
            ("[plant]\nmass = 1.0", "mass"),
            ("dt = 0.0", "dt"),
            (
                "[reference]\nkind = \"sinusoid\"\nfrequency = -1.0",
                "reference.frequency",
            ),
            ("duration = \"long\"", "duration"),
            ("[controller\n", "bad.toml"),
        ];
        for (text, field) in cases {
            let err = parse(text).unwrap_err().to_string();
            assert!(err.starts_with("bad.toml: "), "{err}");
            assert!(err.contains(field), "{text:?} gave {err}");
        }
    }
}
