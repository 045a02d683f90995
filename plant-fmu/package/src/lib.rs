//! Packaging the plant FMU: `esaa_plant.fmu` = modelDescription.xml (generated from the variable
//! table for n actuators), binaries/linux64/esaa_plant.so (the esaa-plant-fmu cdylib) and
//! resources/config.json (n, which the binary reads to check the GUID).
//!
//! The library is a build artifact, never built here: [`plant_library`] finds it in one
//! documented order (an explicit path, `$ESAA_PLANT_LIBRARY`, beside the running binary) and
//! otherwise says which command builds it.

use esaa_plant::description::{guid, model_description, MODEL_IDENTIFIER};
use esaa_plant::esaa::{Config, CONFIG_FILE};
pub use esaa_plant::variables::MAX_ACTUATORS;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The environment variable naming the plant library.
pub const LIBRARY_VAR: &str = "ESAA_PLANT_LIBRARY";

#[derive(Debug, thiserror::Error)]
pub enum PackageError {
    #[error("actuators must be 1..={MAX_ACTUATORS}, got {0}")]
    Actuators(usize),
    #[error("{0}: no such file")]
    NoSuchLibrary(PathBuf),
    #[error("the plant library {0} is not beside the esaa binary and {LIBRARY_VAR} is not set; build it with `cargo build --release` in the esaa workspace (it lands beside target/release/esaa), or set {LIBRARY_VAR} or --binary to its path")]
    NotFound(String),
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: not an FMI 2.0 Co-Simulation library: {reason}")]
    NotALibrary { path: PathBuf, reason: String },
    #[error("{0}: exists and is not a regular file; the FMU is written only to a new path or over a file")]
    NotAFile(PathBuf),
    #[error("{path}: {source}")]
    Zip {
        path: PathBuf,
        source: zip::result::ZipError,
    },
}

/// Checks that `bytes` (read from `path`) are a shared library exporting every FMI 2.0
/// Co-Simulation function, read from its symbol table, without loading it.
fn check_library(path: &Path, bytes: &[u8]) -> Result<(), PackageError> {
    use object::{Object, ObjectKind, ObjectSymbol};
    let bad = |reason: String| PackageError::NotALibrary {
        path: path.into(),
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
    let missing: Vec<&str> = (esaa_fmi::library::FUNCTIONS.iter().copied())
        .filter(|f| !exported.contains(f.as_bytes()))
        .collect();
    if !missing.is_empty() {
        return Err(bad(format!(
            "{} of the {} functions are not exported ({}{})",
            missing.len(),
            esaa_fmi::library::FUNCTIONS.len(),
            missing[..missing.len().min(5)].join(", "),
            if missing.len() > 5 { ", ..." } else { "" }
        )));
    }
    Ok(())
}

/// The plant library's file name on this platform (`libesaa_plant.so` on Linux).
pub fn library_name() -> String {
    use std::env::consts::{DLL_PREFIX, DLL_SUFFIX};
    format!("{DLL_PREFIX}{MODEL_IDENTIFIER}{DLL_SUFFIX}")
}

/// The plant's shared library: `explicit` if given, else `$ESAA_PLANT_LIBRARY`, else the file
/// beside the running binary (where `cargo build` puts both).
pub fn plant_library(explicit: Option<&Path>) -> Result<PathBuf, PackageError> {
    let named = explicit
        .map(Path::to_path_buf)
        .or_else(|| std::env::var_os(LIBRARY_VAR).map(PathBuf::from));
    if let Some(p) = named {
        return if p.is_file() {
            Ok(p)
        } else {
            Err(PackageError::NoSuchLibrary(p))
        };
    }
    let beside = std::env::current_exe()
        .ok()
        .and_then(|exe| exe.parent().map(|d| d.join(library_name())));
    match beside {
        Some(lib) if lib.is_file() => Ok(lib),
        Some(lib) => Err(PackageError::NotFound(lib.display().to_string())),
        None => Err(PackageError::NotFound(library_name())),
    }
}

/// The modelDescription.xml of the plant for `actuators`.
pub fn description(actuators: usize) -> Result<String, PackageError> {
    check(actuators)?;
    Ok(model_description(actuators))
}

/// The GUID of the plant FMU for `actuators` (valid n only).
pub fn fmu_guid(actuators: usize) -> Result<String, PackageError> {
    check(actuators)?;
    Ok(guid(actuators))
}

fn check(actuators: usize) -> Result<(), PackageError> {
    if (1..=MAX_ACTUATORS).contains(&actuators) {
        Ok(())
    } else {
        Err(PackageError::Actuators(actuators))
    }
}

/// Writes the FMU for `actuators` to `out` with the shared library `binary`. Written beside the
/// target and renamed, and the partial file removed on any failure, so a failure never leaves
/// a half FMU behind and never touches an FMU already at `out`.
pub fn write_fmu(actuators: usize, binary: &Path, out: &Path) -> Result<(), PackageError> {
    let description = description(actuators)?;
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| PackageError::Io { path, source }
    };
    let library = std::fs::read(binary).map_err(io(binary))?;
    check_library(binary, &library)?;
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
    let written = write_zip(actuators, &description, &library, &partial)
        .and_then(|()| std::fs::rename(&partial, out).map_err(io(out)));
    if written.is_err() {
        let _ = std::fs::remove_file(&partial);
    }
    written
}

fn write_zip(
    actuators: usize,
    description: &str,
    library: &[u8],
    path: &Path,
) -> Result<(), PackageError> {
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
        .compression_method(zip::CompressionMethod::Deflated)
        .unix_permissions(0o644);
    let config = serde_json::to_string(&Config { actuators }).expect("plain data");
    let entries: [(String, &[u8]); 3] = [
        ("modelDescription.xml".into(), description.as_bytes()),
        (format!("binaries/linux64/{MODEL_IDENTIFIER}.so"), library),
        (format!("resources/{CONFIG_FILE}"), config.as_bytes()),
    ];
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_file_that_is_not_an_fmi_library_is_refused_and_nothing_is_written() {
        let dir = tempfile::tempdir().unwrap();
        let lib = dir.path().join("lib.so");
        std::fs::write(&lib, b"not really a library").unwrap();
        let out = dir.path().join("x.fmu");
        let err = write_fmu(10, &lib, &out).unwrap_err();
        assert!(matches!(err, PackageError::NotALibrary { .. }), "{err}");
        // This test's own executable is an ELF object, but exports no FMI function.
        let exe = std::env::current_exe().unwrap();
        let err = write_fmu(10, &exe, &out).unwrap_err();
        assert!(matches!(err, PackageError::NotALibrary { .. }), "{err}");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }
}
