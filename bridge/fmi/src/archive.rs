//! An FMU unpacked into a temporary folder (removed on drop), with its model description and
//! the binary for this platform.

use super::schema::ModelDescription;
use std::path::{Path, PathBuf};

/// Why an FMU could not be opened; every variant names the file.
#[derive(Debug, thiserror::Error)]
pub enum OpenError {
    #[error("{path}: {reason}")]
    Io { path: PathBuf, reason: String },
    #[error("{path}: not an FMU (zip): {reason}")]
    Zip { path: PathBuf, reason: String },
    #[error("{path}: modelDescription.xml: {reason}")]
    Description { path: PathBuf, reason: String },
    #[error("{path}: FMI version {version} (this importer reads 2.0)")]
    Version { path: PathBuf, version: String },
    #[error("{path}: no CoSimulation interface")]
    NotCoSimulation { path: PathBuf },
    #[error("{path}: no binary for {platform} (binaries/{platform}/{file}); it has: {has}")]
    NoBinary {
        path: PathBuf,
        platform: String,
        file: String,
        has: String,
    },
    #[error("this importer has no FMI 2.0 platform name for {os}/{arch}")]
    Platform {
        os: &'static str,
        arch: &'static str,
    },
}

/// The FMI 2.0 platform folder (`binaries/<platform>`) and library suffix of this host.
pub fn platform() -> Result<(&'static str, &'static str), OpenError> {
    use std::env::consts::{ARCH, OS};
    Ok(match (OS, ARCH) {
        ("linux", "x86_64" | "aarch64") => ("linux64", "so"),
        ("linux", "x86" | "arm") => ("linux32", "so"),
        ("macos", _) => ("darwin64", "dylib"),
        ("windows", "x86_64") => ("win64", "dll"),
        ("windows", "x86") => ("win32", "dll"),
        (os, arch) => return Err(OpenError::Platform { os, arch }),
    })
}

pub struct Fmu {
    dir: tempfile::TempDir,
    pub description: ModelDescription,
    pub source: PathBuf,
    binary: PathBuf,
}

/// Largest FMU archive unpacked, bytes: far above any plant FMU, far below what would fill a
/// temporary folder by accident.
const MAX_UNPACKED: u64 = 2 << 30;

impl Fmu {
    /// Unpacks `path`, reads its modelDescription.xml and finds the binary for this platform.
    pub fn open(path: &Path) -> Result<Self, OpenError> {
        let io = |e: &dyn std::fmt::Display| OpenError::Io {
            path: path.into(),
            reason: e.to_string(),
        };
        let file = std::fs::File::open(path).map_err(|e| io(&e))?;
        let zip_err = |e: &dyn std::fmt::Display| OpenError::Zip {
            path: path.into(),
            reason: e.to_string(),
        };
        let mut zip = zip::ZipArchive::new(file).map_err(|e| zip_err(&e))?;
        let unpacked: u64 = (0..zip.len())
            .filter_map(|i| zip.by_index_raw(i).ok().map(|f| f.size()))
            .fold(0u64, u64::saturating_add);
        if unpacked > MAX_UNPACKED {
            return Err(zip_err(&format!(
                "unpacks to {unpacked} bytes, more than the {MAX_UNPACKED} this importer accepts"
            )));
        }
        let dir = tempfile::Builder::new()
            .prefix("esaa-fmu-")
            .tempdir()
            .map_err(|e| io(&e))?;
        zip.extract(dir.path()).map_err(|e| zip_err(&e))?;
        let described = |reason: String| OpenError::Description {
            path: path.into(),
            reason,
        };
        let xml = std::fs::read_to_string(dir.path().join("modelDescription.xml"))
            .map_err(|e| described(e.to_string()))?;
        let description = ModelDescription::parse(&xml).map_err(described)?;
        if description.fmi_version != "2.0" {
            return Err(OpenError::Version {
                path: path.into(),
                version: description.fmi_version,
            });
        }
        let Some(cs) = &description.co_simulation else {
            return Err(OpenError::NotCoSimulation { path: path.into() });
        };
        let (platform, suffix) = platform()?;
        let file = format!("{}.{suffix}", cs.model_identifier);
        let binary = dir.path().join("binaries").join(platform).join(&file);
        if !binary.is_file() {
            let mut has: Vec<String> = std::fs::read_dir(dir.path().join("binaries"))
                .map(|entries| {
                    entries
                        .filter_map(|e| e.ok())
                        .map(|e| e.file_name().to_string_lossy().into_owned())
                        .collect()
                })
                .unwrap_or_default();
            has.sort();
            return Err(OpenError::NoBinary {
                path: path.into(),
                platform: platform.into(),
                file,
                has: if has.is_empty() {
                    "no binaries".into()
                } else {
                    has.join(", ")
                },
            });
        }
        Ok(Self {
            dir,
            description,
            source: path.to_path_buf(),
            binary,
        })
    }

    pub fn model_identifier(&self) -> &str {
        &self
            .description
            .co_simulation
            .as_ref()
            .expect("checked in open")
            .model_identifier
    }

    /// The shared library for this platform (checked to exist in [`open`](Self::open)).
    pub fn binary(&self) -> &Path {
        &self.binary
    }

    /// The `file:` URI of the resources folder, as fmi2Instantiate wants it.
    pub fn resource_uri(&self) -> String {
        let path = self.dir.path().join("resources");
        let mut uri = String::from("file://");
        for b in path.to_string_lossy().bytes() {
            match b {
                b'A'..=b'Z' | b'a'..=b'z' | b'0'..=b'9' | b'/' | b'-' | b'_' | b'.' | b'~' => {
                    uri.push(b as char)
                }
                _ => uri.push_str(&format!("%{b:02X}")),
            }
        }
        uri
    }
}
