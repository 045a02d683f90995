//! Packaging esaa's FMUs, each a [`Package`]: its modelDescription.xml (generated from its
//! variable table), its shared library as `binaries/linux64/<identifier>.so` and its resources.
//! - The plant, `esaa_plant.fmu` ([`plant`]): resources/config.json holds n, which the binary
//!   reads to check the GUID.
//! - The controller, `esaa_controller.fmu` ([`controller`]): resources/config.json (n, the
//!   default experiment) and resources/scenario.toml, the `scenario` parameter's start value.
//!
//! A library is a build artifact, never built here: [`Package::library`] finds it in one
//! documented order (an explicit path, its environment variable, beside the running binary) and
//! otherwise says which command builds it.

pub use esaa_fmi_export::variables::Fmi;
use esaa_plant::description::{guid_as, model_description_as, MODEL_IDENTIFIER};
use esaa_plant::esaa::{Config, CONFIG_FILE};
pub use esaa_plant::variables::MAX_ACTUATORS;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The environment variable naming the plant library.
pub const LIBRARY_VAR: &str = "ESAA_PLANT_LIBRARY";
/// The environment variable naming the FMI 3.0 plant library.
pub const LIBRARY3_VAR: &str = "ESAA_PLANT3_LIBRARY";
/// The build artifact of the FMI 3.0 plant (`libesaa_plant3.so`; in the FMU it is
/// `esaa_plant.so`, after its modelIdentifier).
pub const PLANT3_ARTIFACT: &str = "esaa_plant3";
/// The environment variable naming the controller FMU's library.
pub const CONTROLLER_LIBRARY_VAR: &str = "ESAA_CONTROLLER_LIBRARY";
/// The environment variable naming the controller FMU's FMI 3.0 library.
pub const CONTROLLER_LIBRARY3_VAR: &str = "ESAA_CONTROLLER3_LIBRARY";
/// The build artifact of the FMI 3.0 controller FMU (`libesaa_control3.so`).
pub const CONTROLLER3_ARTIFACT: &str = "esaa_control3";

/// An FMU to write.
pub struct Package {
    /// modelIdentifier: the library is `binaries/linux64/<identifier>.so`.
    pub identifier: String,
    /// The build artifact's name (`lib<artifact>.so` beside the esaa binary), the identifier
    /// of the package by default.
    pub artifact: &'static str,
    /// The environment variable that may name the library.
    pub library_var: &'static str,
    /// The FMU's file name by default.
    pub file: &'static str,
    /// The array size it is made for.
    pub actuators: usize,
    /// The FMI version of its description and library.
    pub fmi: Fmi,
    pub description: String,
    pub guid: String,
    /// (path under resources/, bytes).
    pub resources: Vec<(String, Vec<u8>)>,
}

/// The FMI 2.0 plant FMU for `actuators`.
pub fn plant(actuators: usize) -> Result<Package, PackageError> {
    plant_as(actuators, Fmi::V2)
}

/// The plant FMU for `actuators`, as FMI version `fmi`: the same model, variables and
/// resources; in 3.0 its arrays are arrays.
pub fn plant_as(actuators: usize, fmi: Fmi) -> Result<Package, PackageError> {
    check(actuators)?;
    let config = serde_json::to_vec(&Config { actuators }).expect("plain data");
    let (artifact, library_var, file) = match fmi {
        Fmi::V2 => (MODEL_IDENTIFIER, LIBRARY_VAR, "esaa_plant.fmu"),
        Fmi::V3 => (PLANT3_ARTIFACT, LIBRARY3_VAR, "esaa_plant_fmi3.fmu"),
    };
    Ok(Package {
        identifier: MODEL_IDENTIFIER.into(),
        artifact,
        library_var,
        file,
        actuators,
        fmi,
        description: model_description_as(actuators, fmi),
        guid: guid_as(actuators, fmi),
        resources: vec![(CONFIG_FILE.into(), config)],
    })
}

/// The controller FMU for `scenario` (validated by the caller), packaged as its `scenario`
/// parameter's start value without its `[fmu]` section (the plant is the master's): the array
/// size and default experiment are the scenario's; `parameters` are start values of its String
/// parameters (an endpoint, say); `identifier` its modelIdentifier and library name, if not
/// the default `esaa_control`. The GUID covers all of them and the scenario's text.
pub fn controller(
    scenario: &esaa_cosim::Scenario,
    parameters: std::collections::BTreeMap<String, String>,
    identifier: Option<&str>,
) -> Result<Package, PackageError> {
    controller_as(scenario, parameters, identifier, Fmi::V2)
}

/// [`controller`] as FMI version `fmi`.
pub fn controller_as(
    scenario: &esaa_cosim::Scenario,
    parameters: std::collections::BTreeMap<String, String>,
    identifier: Option<&str>,
    fmi: Fmi,
) -> Result<Package, PackageError> {
    use esaa_controller_fmu::{description, variables, Config, CONFIG_FILE, SCENARIO_FILE};
    check(scenario.plant.actuators)?;
    let text = toml::to_string(&esaa_cosim::Scenario {
        fmu: Default::default(),
        ..scenario.clone()
    })
    .expect("a scenario serialises");
    variables::check_starts(&parameters)?;
    if let Some(name) = identifier {
        check_identifier(name)?;
    }
    let config = Config {
        actuators: scenario.plant.actuators,
        stop: scenario.duration,
        step: scenario.dt,
        parameters,
        identifier: identifier
            .filter(|&n| n != description::MODEL_IDENTIFIER)
            .map(str::to_owned),
        scenario_sha256: Some(esaa_controller_fmu::sha256(text.as_bytes())),
    };
    Ok(Package {
        identifier: identifier
            .unwrap_or(description::MODEL_IDENTIFIER)
            .to_owned(),
        artifact: match fmi {
            Fmi::V2 => description::MODEL_IDENTIFIER,
            Fmi::V3 => CONTROLLER3_ARTIFACT,
        },
        library_var: match fmi {
            Fmi::V2 => CONTROLLER_LIBRARY_VAR,
            Fmi::V3 => CONTROLLER_LIBRARY3_VAR,
        },
        file: match fmi {
            Fmi::V2 => "esaa_controller.fmu",
            Fmi::V3 => "esaa_controller_fmi3.fmu",
        },
        actuators: config.actuators,
        fmi,
        description: description::model_description(&config, fmi),
        guid: description::guid(&config, fmi),
        resources: vec![
            (
                CONFIG_FILE.into(),
                serde_json::to_vec(&config).expect("plain data"),
            ),
            (SCENARIO_FILE.into(), text.into_bytes()),
        ],
    })
}

/// Longest modelIdentifier given, bytes.
pub const MAX_IDENTIFIER: usize = 64;

/// A modelIdentifier is a C identifier (FMI 2.0, 2.2.1: it names the binary and may prefix
/// its functions), here of at most [`MAX_IDENTIFIER`] bytes.
fn check_identifier(name: &str) -> Result<(), PackageError> {
    let mut bytes = name.bytes();
    let first = bytes
        .next()
        .is_some_and(|b| b.is_ascii_alphabetic() || b == b'_');
    if first
        && name.len() <= MAX_IDENTIFIER
        && bytes.all(|b| b.is_ascii_alphanumeric() || b == b'_')
    {
        Ok(())
    } else {
        Err(PackageError::Identifier(name.chars().take(80).collect()))
    }
}

#[derive(Debug, thiserror::Error)]
pub enum PackageError {
    #[error("--identifier {0:?}: a C identifier (letters, digits, _; not starting with a digit) of at most {MAX_IDENTIFIER} bytes")]
    Identifier(String),
    #[error("actuators must be 1..={MAX_ACTUATORS}, got {0}")]
    Actuators(usize),
    #[error("{0}: no such file")]
    NoSuchLibrary(PathBuf),
    #[error("--set {0}")]
    Parameter(#[from] esaa_controller_fmu::variables::BadStart),
    #[error("the FMU library {path} is not beside the esaa binary and {var} is not set; build it with `cargo build --release` in the esaa workspace (it lands beside target/release/esaa), or set {var} or --binary to its path")]
    NotFound { path: String, var: &'static str },
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: not an FMI {version} Co-Simulation library: {reason}")]
    NotALibrary {
        path: PathBuf,
        version: &'static str,
        reason: String,
    },
    #[error("{0}: exists and is not a regular file; the FMU is written only to a new path or over a file")]
    NotAFile(PathBuf),
    #[error("{path}: {source}")]
    Zip {
        path: PathBuf,
        source: zip::result::ZipError,
    },
}

/// The folder of the binaries for this platform: FMI 2.0 names it `linux64`, FMI 3.0 by its
/// platform tuple.
pub fn platform(fmi: Fmi) -> &'static str {
    match fmi {
        Fmi::V2 => "linux64",
        Fmi::V3 => "x86_64-linux",
    }
}

/// Checks that `bytes` (read from `path`) are a shared library exporting every Co-Simulation
/// function of `fmi`, read from its symbol table, without loading it.
fn check_library(path: &Path, bytes: &[u8], fmi: Fmi) -> Result<(), PackageError> {
    use object::{Object, ObjectKind, ObjectSymbol};
    let bad = |reason: String| PackageError::NotALibrary {
        path: path.into(),
        version: match fmi {
            Fmi::V2 => "2.0",
            Fmi::V3 => "3.0",
        },
        reason,
    };
    let file = object::File::parse(bytes).map_err(|e| bad(e.to_string()))?;
    if file.kind() != ObjectKind::Dynamic {
        return Err(bad(format!(
            "a {:?} object, not a shared library",
            file.kind()
        )));
    }
    let exported: std::collections::HashSet<&[u8]> = file
        .dynamic_symbols()
        .filter(|s| s.is_definition() && s.is_global())
        .filter_map(|s| s.name_bytes().ok())
        .collect();
    let functions = match fmi {
        Fmi::V2 => esaa_fmi::library::FUNCTIONS,
        Fmi::V3 => esaa_fmi::library::FUNCTIONS3,
    };
    let missing: Vec<&str> = (functions.iter().copied())
        .filter(|f| !exported.contains(f.as_bytes()))
        .collect();
    if !missing.is_empty() {
        return Err(bad(format!(
            "{} of the {} functions are not exported ({}{})",
            missing.len(),
            functions.len(),
            missing[..missing.len().min(5)].join(", "),
            if missing.len() > 5 { ", ..." } else { "" }
        )));
    }
    Ok(())
}

fn library_file(identifier: &str) -> String {
    use std::env::consts::{DLL_PREFIX, DLL_SUFFIX};
    format!("{DLL_PREFIX}{identifier}{DLL_SUFFIX}")
}

/// The plant's shared library ([`Package::library`] of the plant).
pub fn plant_library(explicit: Option<&Path>) -> Result<PathBuf, PackageError> {
    find_library(explicit, LIBRARY_VAR, MODEL_IDENTIFIER)
}

/// `explicit` if given, else `$var`, else the file beside the running binary (where `cargo
/// build` puts them all).
fn find_library(
    explicit: Option<&Path>,
    var: &'static str,
    identifier: &str,
) -> Result<PathBuf, PackageError> {
    let named = explicit
        .map(Path::to_path_buf)
        .or_else(|| std::env::var_os(var).map(PathBuf::from));
    if let Some(p) = named {
        return if p.is_file() {
            Ok(p)
        } else {
            Err(PackageError::NoSuchLibrary(p))
        };
    }
    let name = library_file(identifier);
    let beside = std::env::current_exe()
        .ok()
        .and_then(|exe| exe.parent().map(|d| d.join(&name)));
    let path = match beside {
        Some(lib) if lib.is_file() => return Ok(lib),
        Some(lib) => lib.display().to_string(),
        None => name,
    };
    Err(PackageError::NotFound { path, var })
}

fn check(actuators: usize) -> Result<(), PackageError> {
    if (1..=MAX_ACTUATORS).contains(&actuators) {
        Ok(())
    } else {
        Err(PackageError::Actuators(actuators))
    }
}

/// How an FMU's files are written into its archive.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Packing {
    /// Deflated: the FMU a user is given.
    Deflated,
    /// Stored as they are: an FMU that only esaa's own runs load, from a folder of their own.
    /// Deflating the 7 MB library took 0.3 s of a sweep, and every run's unpacking inflated it
    /// again.
    Stored,
}

impl Package {
    /// Its shared library: `explicit` if given, else its environment variable's, else the file
    /// beside the running binary.
    pub fn library(&self, explicit: Option<&Path>) -> Result<PathBuf, PackageError> {
        find_library(explicit, self.library_var, self.artifact)
    }

    /// Writes the FMU to `out` with the shared library `binary`. Written beside the target and
    /// renamed, and the partial file removed on any failure, so a failure never leaves a half
    /// FMU behind and never touches an FMU already at `out`.
    pub fn write(&self, binary: &Path, out: &Path) -> Result<(), PackageError> {
        self.write_packed(binary, out, Packing::Deflated)
    }

    /// [`Self::write`], its files packed as `packing` says.
    pub fn write_packed(
        &self,
        binary: &Path,
        out: &Path,
        packing: Packing,
    ) -> Result<(), PackageError> {
        let io = |path: &Path| {
            let path = path.to_path_buf();
            move |source| PackageError::Io { path, source }
        };
        let library = std::fs::read(binary).map_err(io(binary))?;
        check_library(binary, &library, self.fmi)?;
        // A device node, FIFO, folder or symlink at `out` is never replaced.
        match std::fs::symlink_metadata(out) {
            Ok(m) if !m.file_type().is_file() => return Err(PackageError::NotAFile(out.into())),
            _ => {}
        }
        if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(io(dir))?;
        }
        // Unique per process and call: two packagers writing one path at once never share a
        // partial file (the last rename wins, with a whole FMU).
        static CALL: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
        let call = CALL.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let partial = out.with_extension(format!("fmu.partial-{}-{call}", std::process::id()));
        let written = self
            .write_zip(&library, &partial, packing)
            .and_then(|()| std::fs::rename(&partial, out).map_err(io(out)));
        if written.is_err() {
            let _ = std::fs::remove_file(&partial);
        }
        written
    }

    fn write_zip(&self, library: &[u8], path: &Path, packing: Packing) -> Result<(), PackageError> {
        let io = |source| PackageError::Io {
            path: path.to_path_buf(),
            source,
        };
        let zip_err = |source| PackageError::Zip {
            path: path.to_path_buf(),
            source,
        };
        let file = std::fs::File::create(path).map_err(io)?;
        let mut zip = zip::ZipWriter::new(file);
        let options = zip::write::SimpleFileOptions::default()
            .compression_method(match packing {
                Packing::Deflated => zip::CompressionMethod::Deflated,
                Packing::Stored => zip::CompressionMethod::Stored,
            })
            .unix_permissions(0o644);
        let mut entries: Vec<(String, &[u8])> = vec![
            ("modelDescription.xml".into(), self.description.as_bytes()),
            (
                format!("binaries/{}/{}.so", platform(self.fmi), self.identifier),
                library,
            ),
        ];
        for (name, bytes) in &self.resources {
            entries.push((format!("resources/{name}"), bytes));
        }
        for (name, bytes) in entries {
            let options = if name.ends_with(".so") {
                options.unix_permissions(0o755)
            } else {
                options
            };
            zip.start_file(name, options).map_err(zip_err)?;
            zip.write_all(bytes).map_err(io)?;
        }
        zip.finish().map_err(zip_err)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_file_that_is_not_an_fmi_library_is_refused_and_nothing_is_written() {
        let dir = tempfile::tempdir().unwrap();
        let lib = dir.path().join("lib.so");
        std::fs::write(&lib, b"not really a library").unwrap();
        let out = dir.path().join("x.fmu");
        let err = plant(10).unwrap().write(&lib, &out).unwrap_err();
        assert!(matches!(err, PackageError::NotALibrary { .. }), "{err}");
        // This test's own executable is an ELF object, but exports no FMI function.
        let exe = std::env::current_exe().unwrap();
        let err = plant(10).unwrap().write(&exe, &out).unwrap_err();
        assert!(matches!(err, PackageError::NotALibrary { .. }), "{err}");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }
}
