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
    #[error("{path}: {source}")]
    Zip {
        path: PathBuf,
        source: zip::result::ZipError,
    },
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
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(io(dir))?;
    }
    let partial = out.with_extension("fmu.partial");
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
    fn a_failed_write_leaves_no_partial_file_and_keeps_what_was_there() {
        let dir = tempfile::tempdir().unwrap();
        let lib = dir.path().join("lib.so");
        std::fs::write(&lib, b"not really a library").unwrap();
        // The target is a folder: the zip is written, the rename fails.
        let out = dir.path().join("busy.fmu");
        std::fs::create_dir(&out).unwrap();
        std::fs::write(out.join("keep"), b"x").unwrap();
        let err = write_fmu(10, &lib, &out).unwrap_err();
        assert!(matches!(err, PackageError::Io { .. }), "{err}");
        assert!(!dir.path().join("busy.fmu.partial").exists());
        assert!(out.join("keep").exists());
        // And a good write leaves the FMU and nothing else.
        let good = dir.path().join("good.fmu");
        write_fmu(3, &lib, &good).unwrap();
        assert!(good.is_file() && !dir.path().join("good.fmu.partial").exists());
    }
}
