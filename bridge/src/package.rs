//! Packaging the plant FMU: `esaa_plant.fmu` = modelDescription.xml (generated from the variable
//! table for n actuators), binaries/linux64/esaa_plant.so (the esaa-plant-fmu cdylib) and
//! resources/config.json (n, which the binary reads to check the GUID).

use esaa_plant::description::{model_description, MODEL_IDENTIFIER};
use esaa_plant::esaa::{Config, CONFIG_FILE};
use esaa_plant::variables::MAX_ACTUATORS;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

#[derive(Debug, thiserror::Error)]
pub enum PackageError {
    #[error("actuators must be 1..={MAX_ACTUATORS}, got {0}")]
    Actuators(usize),
    #[error("{0}")]
    Binary(String),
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

const LIBRARY: &str = "libesaa_plant.so";

/// The workspace this binary was built from, if it is still there.
fn workspace() -> Option<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()?
        .to_path_buf();
    root.join("plant-fmu/Cargo.toml").exists().then_some(root)
}

/// The plant's shared library: `explicit` if given; else built (or confirmed fresh) with cargo
/// in the workspace this binary came from, into the target folder this binary runs from.
pub fn plant_binary(explicit: Option<&Path>) -> Result<PathBuf, PackageError> {
    if let Some(p) = explicit {
        return if p.is_file() {
            Ok(p.to_path_buf())
        } else {
            Err(PackageError::Binary(format!(
                "{}: no such file",
                p.display()
            )))
        };
    }
    let exe = std::env::current_exe()
        .map_err(|e| PackageError::Binary(format!("cannot locate the esaa binary: {e}")))?;
    let target_profile = exe.parent().map(Path::to_path_buf).unwrap_or_default();
    let release = target_profile.file_name().is_some_and(|n| n == "release");
    if let Some(root) = workspace() {
        let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
        let mut cmd = Command::new(cargo);
        cmd.current_dir(&root)
            .args(["build", "-q", "-p", "esaa-plant-fmu"]);
        if release {
            cmd.arg("--release");
        }
        if let Some(target_dir) = target_profile.parent() {
            cmd.arg("--target-dir").arg(target_dir);
        }
        match cmd.status() {
            Ok(status) if !status.success() => {
                return Err(PackageError::Binary(format!(
                    "cargo build -p esaa-plant-fmu failed ({status})"
                )))
            }
            Ok(_) => {}
            // No cargo here: a library built earlier beside this binary will do.
            Err(e) => eprintln!(
                "esaa: cannot run cargo to refresh the plant library ({e}); using the built one"
            ),
        }
    }
    let lib = target_profile.join(LIBRARY);
    if lib.is_file() {
        Ok(lib)
    } else {
        Err(PackageError::Binary(format!(
            "{} not found; build it with `cargo build --release -p esaa-plant-fmu` or pass --binary",
            lib.display()
        )))
    }
}

/// Writes the FMU for `actuators` to `out` with the shared library `binary`.
pub fn write_fmu(actuators: usize, binary: &Path, out: &Path) -> Result<(), PackageError> {
    if !(1..=MAX_ACTUATORS).contains(&actuators) {
        return Err(PackageError::Actuators(actuators));
    }
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| PackageError::Io { path, source }
    };
    let zip_err = |source| PackageError::Zip {
        path: out.to_path_buf(),
        source,
    };
    let library = std::fs::read(binary).map_err(io(binary))?;
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(io(dir))?;
    }
    // Written beside the target and renamed, so a failure never leaves a half FMU behind.
    let partial = out.with_extension("fmu.partial");
    let file = std::fs::File::create(&partial).map_err(io(&partial))?;
    let mut zip = zip::ZipWriter::new(file);
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .unix_permissions(0o644);
    let config = serde_json::to_string(&Config { actuators }).expect("plain data");
    let description = model_description(actuators);
    let entries: [(String, &[u8]); 3] = [
        ("modelDescription.xml".into(), description.as_bytes()),
        (format!("binaries/linux64/{MODEL_IDENTIFIER}.so"), &library),
        (format!("resources/{CONFIG_FILE}"), config.as_bytes()),
    ];
    for (name, bytes) in entries {
        let options = if name.ends_with(".so") {
            options.unix_permissions(0o755)
        } else {
            options
        };
        zip.start_file(name, options).map_err(zip_err)?;
        zip.write_all(bytes).map_err(io(&partial))?;
    }
    zip.finish().map_err(zip_err)?;
    std::fs::rename(&partial, out).map_err(io(out))
}
