//! An FMU unpacked into a temporary folder (removed on drop), with its model description.

use super::schema::ModelDescription;
use std::path::{Path, PathBuf};

pub struct Fmu {
    dir: tempfile::TempDir,
    pub description: ModelDescription,
    pub source: PathBuf,
}

impl Fmu {
    /// Unpacks `path` and reads its modelDescription.xml; errors name the file.
    pub fn open(path: &Path) -> Result<Self, String> {
        let at = |e: &dyn std::fmt::Display| format!("{}: {e}", path.display());
        let file = std::fs::File::open(path).map_err(|e| at(&e))?;
        let mut zip =
            zip::ZipArchive::new(file).map_err(|e| at(&format!("not an FMU (zip): {e}")))?;
        let dir = tempfile::Builder::new()
            .prefix("esaa-fmu-")
            .tempdir()
            .map_err(|e| at(&e))?;
        zip.extract(dir.path()).map_err(|e| at(&e))?;
        let xml = std::fs::read_to_string(dir.path().join("modelDescription.xml"))
            .map_err(|e| at(&format!("modelDescription.xml: {e}")))?;
        let description =
            ModelDescription::parse(&xml).map_err(|e| at(&format!("modelDescription.xml: {e}")))?;
        if description.fmi_version != "2.0" {
            return Err(at(&format!(
                "FMI version {} (this importer reads 2.0)",
                description.fmi_version
            )));
        }
        if description.co_simulation.is_none() {
            return Err(at(&"no CoSimulation interface"));
        }
        Ok(Self {
            dir,
            description,
            source: path.to_path_buf(),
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

    /// The shared library for this platform.
    pub fn binary(&self) -> PathBuf {
        self.dir
            .path()
            .join("binaries/linux64")
            .join(format!("{}.so", self.model_identifier()))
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
