//! Scenario files (TOML): plant, reference, controller design and selection, with defaults.

use esaa_controller::{Design, Mode, Reference, Selection};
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
    /// Set the `[plant]` values on FMU parameters of the same names (k1, V, seed, noise, ...).
    pub parameters: bool,
    /// Shared libraries to load, with their symbols global, before the FMU's binary: for FMUs
    /// that expect their host to provide them, e.g. pythonfmu FMUs need libpython3.X.so.
    pub preload: Vec<String>,
}

impl FmuSection {
    fn validate(&self) -> Result<(), String> {
        use limits::{MAX_PATH, MAX_PATTERN, MAX_PRELOAD};
        if self.path.len() > MAX_PATH {
            return Err(format!(
                "path: {} bytes, at most {MAX_PATH}",
                self.path.len()
            ));
        }
        for (field, pattern) in [
            ("input", &self.input),
            ("output", &self.output),
            ("true_output", &self.true_output),
            ("temperature", &self.temperature),
        ] {
            if pattern.len() > MAX_PATTERN {
                return Err(format!(
                    "{field}: {} bytes, at most {MAX_PATTERN}",
                    pattern.len()
                ));
            }
        }
        for (field, pattern) in [("input", &self.input), ("temperature", &self.temperature)] {
            if !pattern.is_empty() && !pattern.contains("{i}") {
                return Err(format!(
                    "{field}: {pattern:?} must contain {{i}}, the actuator number"
                ));
            }
        }
        if self.output.is_empty() {
            return Err("output: must name the measured output".into());
        }
        if self.preload.len() > MAX_PRELOAD || self.preload.iter().any(|p| p.len() > MAX_PATH) {
            return Err(format!(
                "preload: at most {MAX_PRELOAD} paths of at most {MAX_PATH} bytes"
            ));
        }
        Ok(())
    }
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
        let fail = |message: String| ScenarioError {
            file: path.into(),
            message,
        };
        let text = read_bounded(path, limits::MAX_FILE).map_err(|e| fail(e.to_string()))?;
        Self::parse(&text, path)
    }

    /// Parses and validates scenario text; `origin` names it in errors.
    pub fn parse(text: &str, origin: &Path) -> Result<Self, ScenarioError> {
        let fail = |message: String| ScenarioError {
            file: origin.into(),
            message,
        };
        let mut s: Scenario = from_toml(text).map_err(|e| fail(e.to_string()))?;
        s.validate().map_err(|e| fail(e.to_string()))?;
        if !s.fmu.path.is_empty() && Path::new(&s.fmu.path).is_relative() {
            let dir = origin.parent().unwrap_or(Path::new(""));
            s.fmu.path = dir.join(&s.fmu.path).to_string_lossy().into_owned();
        }
        Ok(s)
    }

    /// Checks every value against its range and the run's total size against [`limits`]; the
    /// message starts with the field's path. The one validation of scenario files and of the
    /// scenarios in `start` messages.
    pub fn validate(&self) -> Result<(), Invalid> {
        use limits::*;
        check_name(&self.name).map_err(|e| Invalid(format!("name: {e}")))?;
        if self.description.len() > MAX_TEXT {
            return Err(Invalid(format!(
                "description: {} bytes, at most {MAX_TEXT}",
                self.description.len()
            )));
        }
        if !(self.duration.is_finite() && self.duration > 0.0 && self.duration <= MAX_DURATION) {
            return Err(Invalid(format!(
                "duration: must be > 0 and <= {MAX_DURATION:e} s, got {:?}",
                self.duration
            )));
        }
        if !(self.dt.is_finite() && self.dt >= MIN_DT && self.dt <= self.duration) {
            return Err(Invalid(format!(
                "dt: must be >= {MIN_DT:e} s and at most the duration, got {:?}",
                self.dt
            )));
        }
        let steps = self.duration / self.dt;
        if steps.round() > MAX_STEPS as f64 {
            return Err(Invalid(format!(
                "dt: duration / dt = {steps:.3e} steps, at most {MAX_STEPS:e}"
            )));
        }
        self.plant
            .validate()
            .map_err(|e| Invalid(format!("plant.{e}")))?;
        let n = self.plant.actuators;
        // Checked: n <= MAX_ACTUATORS and steps <= MAX_STEPS, so this is far from overflow.
        let trace = self.steps().saturating_mul(5 + 3 * n as u64);
        if trace > MAX_TRACE_VALUES {
            return Err(Invalid(format!(
                "duration: {} steps of {n} actuators make a trace of {trace:.3e} values, at most {MAX_TRACE_VALUES:e} (shorten the run or lengthen dt)",
                self.steps()
            )));
        }
        let intervals = self.duration / self.plant.noise_step;
        if intervals > MAX_NOISE_INTERVALS {
            return Err(Invalid(format!(
                "plant.noise_step: the run spans {intervals:.3e} noise intervals, at most {MAX_NOISE_INTERVALS:e}"
            )));
        }
        self.reference
            .validate()
            .map_err(|(f, r)| Invalid(format!("reference.{f}: {r}")))?;
        if let Reference::Sinusoid { frequency, .. } = &self.reference {
            let frequency = *frequency;
            if frequency * self.dt > 0.5 {
                return Err(Invalid(format!(
                    "reference.frequency: {frequency} Hz is above the Nyquist frequency 1/(2 dt) = {} Hz",
                    0.5 / self.dt
                )));
            }
        }
        self.controller
            .validate()
            .map_err(|e| Invalid(format!("controller.{e}")))?;
        self.selection
            .validate(n)
            .map_err(|e| Invalid(format!("selection.{e}")))?;
        let windows = self.duration / self.selection.switch_period();
        if self.selection.mode == Mode::Switching && windows > MAX_WINDOWS {
            return Err(Invalid(format!(
                "selection.active_time: the run has {windows:.3e} switching windows, at most {MAX_WINDOWS:e}"
            )));
        }
        self.fmu.validate().map_err(|e| Invalid(format!("fmu.{e}")))
    }

    /// Number of control steps, duration / dt rounded to the nearest whole step.
    pub fn steps(&self) -> u64 {
        (self.duration / self.dt).round().max(1.0) as u64
    }
}

/// Upper bounds of a scenario: what one run may cost in steps, memory and planning. Every
/// scenario, from a file or a network message, is held to them.
pub mod limits {
    /// Simulated time, s (27.8 h).
    pub const MAX_DURATION: f64 = 1e5;
    /// Smallest communication step, s.
    pub const MIN_DT: f64 = 1e-6;
    /// Lockstep steps of one run.
    pub const MAX_STEPS: u64 = 10_000_000;
    /// Values of one trace, steps x (5 + 3 n): 2 GB of f64 at most.
    pub const MAX_TRACE_VALUES: u64 = 250_000_000;
    /// Noise intervals the plant draws for over the run.
    pub const MAX_NOISE_INTERVALS: f64 = 1e8;
    /// Phase 2 switching windows of one run.
    pub const MAX_WINDOWS: f64 = 1e5;
    /// Longest scenario name; names are also folder names.
    pub const MAX_NAME: usize = 64;
    /// Longest description, bytes.
    pub const MAX_TEXT: usize = 4096;
    /// Longest FMU or library path, bytes.
    pub const MAX_PATH: usize = 4096;
    /// Longest variable-name pattern of the `[fmu]` section, bytes.
    pub const MAX_PATTERN: usize = 256;
    /// Most libraries to preload.
    pub const MAX_PRELOAD: usize = 16;
    /// Largest scenario file, bytes.
    pub const MAX_FILE: u64 = 1 << 20;
}

/// A scenario value out of its range or of the wrong form; the message starts with the field's
/// dotted path (`plant.actuators: ...`).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct Invalid(pub String);

/// A file that could not be read as a bounded text file.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    #[error("cannot read: {0}")]
    Io(std::io::Error),
    #[error("larger than {0} bytes")]
    TooLarge(u64),
}

/// TOML that does not make the value: the field's dotted path, line and column, the reason;
/// none of the text quoted.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct TomlError(pub String);

/// A text file of at most `max` bytes, read without reading more.
pub fn read_bounded(path: &Path, max: u64) -> Result<String, ReadError> {
    use std::io::Read;
    let file = open_regular(path).map_err(ReadError::Io)?;
    let mut text = String::new();
    file.take(max + 1)
        .read_to_string(&mut text)
        .map_err(ReadError::Io)?;
    if text.len() as u64 > max {
        return Err(ReadError::TooLarge(max));
    }
    Ok(text)
}

/// Reads TOML into `T`; an error names the field by its dotted path (`plant.actuators`) and its
/// line and column, and quotes none of the text (which may be any file: `base = "/etc/passwd"`).
pub fn from_toml<T: serde::de::DeserializeOwned>(text: &str) -> Result<T, TomlError> {
    let de = toml::Deserializer::new(text);
    serde_path_to_error::deserialize(de).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        let at = inner.span().map_or(String::new(), |span| {
            let before = &text[..span.start.min(text.len())];
            let line = before.matches('\n').count() + 1;
            let column = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
            format!("line {line}, column {column}: ")
        });
        let message = inner.message();
        // serde names a missing or unknown field in its message, under the section's path:
        // named in the path too when it is a bare key (never an echo of arbitrary text).
        let missing = ["missing field `", "unknown field `"]
            .iter()
            .find_map(|p| message.strip_prefix(p))
            .and_then(|m| m.split('`').next())
            .filter(|k| {
                !k.is_empty()
                    && k.len() <= 64
                    && k.bytes()
                        .all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-')
            });
        let field = match (path.as_str(), missing) {
            (".", Some(name)) => format!("{name}: "),
            // An unknown key's path already ends with it.
            (p, Some(name)) if p == name || p.ends_with(&format!(".{name}")) => format!("{p}: "),
            (_, Some(name)) => format!("{path}.{name}: "),
            // A value the TOML parser itself refuses (an integer past i64) reaches serde
            // without a path: the key is read off the line it is on.
            (".", None) => inner
                .span()
                .and_then(|span| key_at(text, span.start))
                .map_or(String::new(), |k| format!("{k}: ")),
            _ => format!("{path}: "),
        };
        TomlError(format!("{field}{at}{message}"))
    })
}

/// "section.key" of the `key = value` line holding byte `at`, when the key and its section are
/// bare TOML keys (letters, digits, `_`, `-`; at most 64 bytes): a field name, never an echo of
/// arbitrary text from the file.
fn key_at(text: &str, at: usize) -> Option<String> {
    let at = at.min(text.len());
    let start = text[..at].rfind('\n').map_or(0, |i| i + 1);
    let line = &text[start..];
    let line = &line[..line.find('\n').unwrap_or(line.len())];
    let bare = |k: &str| {
        !k.is_empty()
            && k.len() <= 64
            && k.bytes()
                .all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-')
    };
    let key = line.split_once('=')?.0.trim();
    if !bare(key) {
        return None;
    }
    let section = text[..start].lines().rev().find_map(|l| {
        let l = l.trim();
        l.strip_prefix('[')?.strip_suffix(']').map(str::trim)
    });
    match section {
        None => Some(key.to_owned()),
        Some(s) if s.split('.').all(bare) => Some(format!("{s}.{key}")),
        Some(_) => None,
    }
}

/// Opens `path` for reading only if it is a regular file: a FIFO, device or folder is refused
/// at once instead of blocked on or read without end. Opened without blocking and checked on the
/// open file itself, so the path cannot be swapped between the check and the read.
pub fn open_regular(path: &Path) -> std::io::Result<std::fs::File> {
    use std::os::unix::fs::OpenOptionsExt;
    let file = std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NONBLOCK)
        .open(path)?;
    if !file.metadata()?.is_file() {
        return Err(std::io::Error::other("not a regular file"));
    }
    Ok(file)
}

/// A scenario name: 1..=64 of `A-Z a-z 0-9 . _ -`, not starting with `.` or `-`, so that
/// `results/<name>` is always a folder inside `results/`.
pub fn check_name(name: &str) -> Result<(), Invalid> {
    use limits::MAX_NAME;
    let ok_char = |c: char| c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-');
    if name.is_empty() || name.len() > MAX_NAME {
        return Err(Invalid(format!(
            "must have 1 to {MAX_NAME} characters, got {}",
            name.len()
        )));
    }
    if !name.chars().all(ok_char) || name.starts_with(['.', '-']) {
        let shown: String = name.chars().take(MAX_NAME).collect();
        return Err(Invalid(format!(
            "{shown:?}: only letters, digits, '.', '_' and '-', not first '.' or '-'"
        )));
    }
    Ok(())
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
    fn every_error_names_its_field_and_shows_numbers_short() {
        let err = |text: &str| {
            Scenario::parse(text, Path::new("s.toml"))
                .unwrap_err()
                .to_string()
        };
        let e = err("[reference]\nkind = \"step\"\n[reference2]\n");
        assert!(e.contains("s.toml"), "{e}");
        let e = err("[reference]\namplitude = 1.0\n");
        assert!(e.contains("reference.kind: "), "{e}");
        let e = err("[reference]\nkind = \"step\"\nlevels = [1.0]\n");
        assert!(e.contains("reference.levels: "), "{e}");
        let e = err("[plant]\nseed = 99999999999999999999\n");
        assert!(e.contains("plant.seed: line 2"), "{e}");
        let e = err("[controller]\nQ = 5e-324\n");
        assert!(
            e.contains("controller.Q") && e.contains("got 5e-324"),
            "{e}"
        );
        assert!(e.len() < 120, "{e}");
        // A key that is not a bare name is not echoed.
        let e = err("[plant]\n\"root:x:0:0\" = 99999999999999999999\n");
        assert!(!e.contains("root:x"), "{e}");
    }

    #[test]
    fn a_huge_name_is_refused_and_echoed_bounded() {
        let name = "a".repeat(50 << 20);
        let err = parse(&format!("name = \"{name}\""))
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("name: must have 1 to 64 characters"),
            "{}",
            &err[..200]
        );
        assert!(err.len() < 200, "the error echoes {} bytes", err.len());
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
            // Hostile sizes: each would crash, stall or exhaust a peer if it passed.
            ("[plant]\nactuators = 4294967296", "plant.actuators"),
            ("[plant]\nactuators = 2305843009213693952", "plant.actuators"),
            ("[plant]\nactuators = 1000000000000", "plant.actuators"),
            ("[plant]\nactuators = 100000", "plant.actuators"),
            ("duration = 1e12", "duration"),
            ("dt = 1e-9", "dt"),
            ("duration = 20000.0\ndt = 1e-3", "dt"),
            ("[plant]\nnoise_step = 1e-12", "plant.noise_step"),
            ("duration = 1000.0\n[plant]\nnoise_step = 1e-6", "plant.noise_step"),
            ("name = \"../../x\"", "name"),
            ("name = \"/tmp/x\"", "name"),
            ("name = \"\"", "name"),
            ("[reference]\nkind = \"step\"\namplitude = 1e300", "reference.amplitude"),
            ("[reference]\nkind = \"sinusoid\"\nfrequency = 900.0", "reference.frequency"),
            ("[selection]\noverlap_time = 3.0", "selection.overlap_time"),
            ("[selection]\nrest_time = 1.0", "selection.overlap_time"),
            ("[controller]\nR = 1e300", "controller.R"),
            ("[fmu]\npreload = [\"a\",\"a\",\"a\",\"a\",\"a\",\"a\",\"a\",\"a\",\"a\",\"a\",\"a\",\"a\",\"a\",\"a\",\"a\",\"a\",\"a\"]", "fmu.preload"),
        ];
        for (text, field) in cases {
            let err = parse(text).unwrap_err().to_string();
            assert!(err.starts_with("bad.toml: "), "{err}");
            assert!(err.contains(field), "{text:?} gave {err}");
        }
    }
}
