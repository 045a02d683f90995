//! An FMU unpacked into a temporary folder (removed on drop), with its model description and
//! the binary for this platform.

use super::schema::ModelDescription;
use std::borrow::Cow;
use std::io::Read;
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
    #[error("{path}: FMI version {version} (this importer reads 2.0 and 3.0)")]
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
    #[error("this importer has no FMI platform name for {os}/{arch}")]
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

/// The FMI 3.0 platform folder (`binaries/<arch>-<os>`, its platform tuple) and library suffix
/// of this host.
pub fn platform3() -> Result<(&'static str, &'static str), OpenError> {
    use std::env::consts::{ARCH, OS};
    Ok(match (OS, ARCH) {
        ("linux", "x86_64") => ("x86_64-linux", "so"),
        ("linux", "aarch64") => ("aarch64-linux", "so"),
        ("linux", "x86") => ("x86-linux", "so"),
        ("macos", "x86_64") => ("x86_64-darwin", "dylib"),
        ("macos", "aarch64") => ("aarch64-darwin", "dylib"),
        ("windows", "x86_64") => ("x86_64-windows", "dll"),
        ("windows", "x86") => ("x86-windows", "dll"),
        (os, arch) => return Err(OpenError::Platform { os, arch }),
    })
}

#[derive(Clone)]
pub struct Fmu {
    /// The unpacked archive, shared with every [`Instance`](crate::Instance) made of it: an
    /// instance may read its resources (or its binary's neighbours) as long as it lives, which
    /// can be longer than this.
    dir: std::sync::Arc<tempfile::TempDir>,
    pub description: ModelDescription,
    pub source: PathBuf,
    binary: PathBuf,
}

/// Largest FMU archive unpacked, bytes: far above any plant FMU, far below what would fill a
/// temporary folder by accident.
const MAX_UNPACKED: u64 = 2 << 30;

/// Most entries an FMU archive may hold: a plant FMU has a dozen; reading the central directory
/// of hundreds of thousands of empty entries alone takes seconds.
pub const MAX_ENTRIES: usize = 10_000;

/// Largest modelDescription.xml read, bytes: esaa's plant at 1 000 actuators describes itself
/// in well under 1 MiB; it is read and parsed whole.
pub const MAX_DESCRIPTION: u64 = 16 << 20;

const DESCRIPTION: &str = "modelDescription.xml";

/// The entry count the archive's end-of-central-directory record claims, read from its tail
/// before the directory itself is parsed (`None`: no such record, which the zip reader then
/// reports). A ZIP64 count (0xFFFF) is above any bound and reported as such.
fn entries_claimed(file: &mut std::fs::File) -> std::io::Result<Option<u64>> {
    use std::io::{Seek, SeekFrom};
    const EOCD: [u8; 4] = [0x50, 0x4b, 0x05, 0x06];
    let len = file.seek(SeekFrom::End(0))?;
    let tail = len.min(22 + 0xFFFF);
    file.seek(SeekFrom::Start(len - tail))?;
    let mut bytes = Vec::with_capacity(tail as usize);
    (&mut *file).take(tail).read_to_end(&mut bytes)?;
    file.seek(SeekFrom::Start(0))?;
    let Some(at) = (0..bytes.len().saturating_sub(21))
        .rev()
        .find(|&i| bytes[i..i + 4] == EOCD)
    else {
        return Ok(None);
    };
    Ok(Some(u64::from(u16::from_le_bytes([
        bytes[at + 10],
        bytes[at + 11],
    ]))))
}

/// Makes the folders `relative` names under `root`, one at a time, never `root` itself: where
/// `root` is gone (removed by the interrupt handler while this thread unpacks), this fails
/// instead of bringing its path back, as `create_dir_all` would.
fn make_within(root: &Path, relative: &Path) -> std::io::Result<()> {
    let mut at = root.to_path_buf();
    for part in relative.components() {
        at.push(part);
        match std::fs::create_dir(&at) {
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists && at.is_dir() => {}
            other => other?,
        }
    }
    Ok(())
}

/// Writes every entry of `zip` under `dir`: only regular files and folders whose paths stay
/// inside it (no symlink, device or `..`), and at most `max` bytes counted as they are written
/// (an archive's own size fields may lie).
fn unpack(zip: &mut zip::ZipArchive<std::fs::File>, dir: &Path, max: u64) -> Result<(), String> {
    const TYPE: u32 = 0o170000;
    const REGULAR: u32 = 0o100000;
    const FOLDER: u32 = 0o040000;
    let mut written = 0u64;
    for i in 0..zip.len() {
        let mut entry = zip.by_index(i).map_err(|e| e.to_string())?;
        let name = entry.name().to_owned();
        let Some(relative) = entry.enclosed_name() else {
            return Err(format!("{name}: a path outside the archive's folder"));
        };
        let kind = entry.unix_mode().map(|m| m & TYPE).filter(|&t| t != 0);
        let folder = match kind {
            None => entry.is_dir(),
            Some(FOLDER) => true,
            Some(REGULAR) if !entry.is_dir() => false,
            Some(_) => {
                return Err(format!(
                    "{name}: not a regular file or folder (a symlink or device)"
                ))
            }
        };
        let target = dir.join(&relative);
        let folders = if folder {
            Some(relative.as_path())
        } else {
            relative.parent()
        };
        if let Some(folders) = folders {
            make_within(dir, folders).map_err(|e| format!("{name}: {e}"))?;
        }
        if folder {
            continue;
        }
        let mut out = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&target)
            .map_err(|e| format!("{name}: {e}"))?;
        let room = max - written;
        // The description is read whole: bounded on its own, far below the archive's bound.
        if relative == Path::new(DESCRIPTION) {
            let n = std::io::copy(&mut (&mut entry).take(MAX_DESCRIPTION + 1), &mut out)
                .map_err(|e| format!("{name}: {e}"))?;
            if n > MAX_DESCRIPTION {
                return Err(format!(
                    "{DESCRIPTION}: more than the {MAX_DESCRIPTION} bytes this importer reads"
                ));
            }
            written += n;
            if written > max {
                return Err(format!(
                    "unpacks to more than the {max} bytes this importer accepts"
                ));
            }
            continue;
        }
        let n = std::io::copy(&mut (&mut entry).take(room + 1), &mut out)
            .map_err(|e| format!("{name}: {e}"))?;
        written += n;
        if written > max {
            return Err(format!(
                "unpacks to more than the {max} bytes this importer accepts"
            ));
        }
    }
    Ok(())
}

impl Fmu {
    /// Unpacks `path`, reads its modelDescription.xml and finds the binary for this platform.
    pub fn open(path: &Path) -> Result<Self, OpenError> {
        let io = |e: &dyn std::fmt::Display| OpenError::Io {
            path: path.into(),
            reason: e.to_string(),
        };
        // Not blocking on a FIFO, checked on the open file (the path cannot be swapped after).
        let file = {
            use std::os::unix::fs::OpenOptionsExt;
            std::fs::OpenOptions::new()
                .read(true)
                .custom_flags(libc::O_NONBLOCK)
                .open(path)
                .map_err(|e| io(&e))?
        };
        if !file.metadata().is_ok_and(|m| m.is_file()) {
            return Err(io(&"not a regular file"));
        }
        let zip_err = |e: &dyn std::fmt::Display| OpenError::Zip {
            path: path.into(),
            reason: e.to_string(),
        };
        let mut file = file;
        let claimed = entries_claimed(&mut file).map_err(|e| io(&e))?;
        let too_many = |n: u64| zip_err(&format!("{n} entries, at most {MAX_ENTRIES}"));
        if let Some(n) = claimed.filter(|&n| n > MAX_ENTRIES as u64) {
            return Err(too_many(n));
        }
        let mut zip = zip::ZipArchive::new(file).map_err(|e| zip_err(&e))?;
        if zip.len() > MAX_ENTRIES {
            return Err(too_many(zip.len() as u64));
        }
        // The pid in the name lets an interrupted `esaa` find and remove its own folders.
        let dir = tempfile::Builder::new()
            .prefix(&format!("esaa-fmu-{}-", std::process::id()))
            .tempdir()
            .map_err(|e| io(&e))?;
        unpack(&mut zip, dir.path(), MAX_UNPACKED).map_err(|e| zip_err(&e))?;
        let described = |reason: String| OpenError::Description {
            path: path.into(),
            reason,
        };
        // Unpacked as a regular file above, so its size is bounded and reading it cannot block.
        let xml = std::fs::read_to_string(dir.path().join(DESCRIPTION))
            .map_err(|e| described(e.to_string()))?;
        let description = ModelDescription::parse(&xml).map_err(described)?;
        if description.fmi_version != "2.0" && description.fmi_version != "3.0" {
            return Err(OpenError::Version {
                path: path.into(),
                version: description.fmi_version,
            });
        }
        let Some(cs) = &description.co_simulation else {
            return Err(OpenError::NotCoSimulation { path: path.into() });
        };
        let (platform, suffix) = if description.is_fmi3() {
            platform3()?
        } else {
            platform()?
        };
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
            dir: std::sync::Arc::new(dir),
            description,
            source: path.to_path_buf(),
            binary,
        })
    }

    /// The same FMU, its description as it stands once a master has set the structural
    /// parameters of `sizes` (value reference, value) in FMI 3.0's configuration mode: its
    /// arrays sized by those values, bounded as in [`open`](Self::open). This one itself when
    /// `sizes` is empty.
    pub fn sized(&self, sizes: &[(u32, u64)]) -> Result<Cow<'_, Self>, OpenError> {
        if sizes.is_empty() {
            return Ok(Cow::Borrowed(self));
        }
        let described = |reason: String| OpenError::Description {
            path: self.source.clone(),
            reason,
        };
        let xml = std::fs::read_to_string(self.dir.path().join(DESCRIPTION))
            .map_err(|e| described(e.to_string()))?;
        Ok(Cow::Owned(Self {
            description: ModelDescription::parse_sized(&xml, sizes).map_err(described)?,
            ..self.clone()
        }))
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

    /// The unpacked archive, for an instance to keep.
    pub(crate) fn unpacked(&self) -> std::sync::Arc<tempfile::TempDir> {
        self.dir.clone()
    }

    /// The resources folder as fmi3InstantiateCoSimulation wants it: a path ending in a
    /// separator.
    pub fn resource_path(&self) -> String {
        format!("{}/", self.dir.path().join("resources").display())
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

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;
    use zip::write::SimpleFileOptions;

    /// A zip at `path` with `entries` written by `add`.
    fn archive(path: &Path, add: impl FnOnce(&mut zip::ZipWriter<std::fs::File>)) {
        let mut w = zip::ZipWriter::new(std::fs::File::create(path).unwrap());
        add(&mut w);
        w.finish().unwrap();
    }

    fn open_err(path: &Path) -> String {
        match Fmu::open(path) {
            Ok(_) => panic!("{} opened", path.display()),
            Err(e) => e.to_string(),
        }
    }

    /// A modelDescription.xml with `version` and, when `cs`, a Co-Simulation interface.
    fn description(version: &str, cs: bool) -> String {
        let interface = if cs {
            r#"<CoSimulation modelIdentifier="m"/>"#
        } else {
            ""
        };
        format!(
            r#"<fmiModelDescription fmiVersion="{version}" modelName="m" guid="{{g}}">{interface}<ModelVariables/></fmiModelDescription>"#
        )
    }

    #[test]
    fn each_way_an_fmu_can_be_unusable_is_its_own_error_naming_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let fmu = |name: &str, files: &[(&str, &str)]| {
            let path = dir.path().join(name);
            archive(&path, |w| {
                for (file, text) in files {
                    w.start_file(*file, SimpleFileOptions::default()).unwrap();
                    w.write_all(text.as_bytes()).unwrap();
                }
            });
            path
        };
        let not_zip = dir.path().join("text.fmu");
        std::fs::write(&not_zip, "not a zip").unwrap();
        let cases = [
            (not_zip, "not an FMU (zip)"),
            (
                fmu("none.fmu", &[("other.txt", "x")]),
                "modelDescription.xml",
            ),
            (
                fmu(
                    "bad.fmu",
                    &[("modelDescription.xml", "<fmiModelDescription")],
                ),
                "modelDescription.xml:",
            ),
            (
                fmu(
                    "v1.fmu",
                    &[("modelDescription.xml", &description("1.0", true))],
                ),
                "FMI version 1.0",
            ),
            (
                fmu(
                    "me.fmu",
                    &[("modelDescription.xml", &description("2.0", false))],
                ),
                "no CoSimulation interface",
            ),
            (
                fmu(
                    "win.fmu",
                    &[
                        ("modelDescription.xml", &description("2.0", true)),
                        ("binaries/win64/m.dll", "MZ"),
                    ],
                ),
                "it has: win64",
            ),
            (
                fmu(
                    "empty.fmu",
                    &[("modelDescription.xml", &description("2.0", true))],
                ),
                "no binaries",
            ),
        ];
        for (path, expected) in cases {
            let err = open_err(&path);
            let name = path.file_name().unwrap().to_string_lossy().into_owned();
            assert!(
                err.contains(&name) && err.contains(expected),
                "{name}: {err}"
            );
        }
    }

    #[test]
    fn symlinks_and_paths_outside_are_refused_before_anything_is_read() {
        let dir = tempfile::tempdir().unwrap();
        let link = dir.path().join("link.fmu");
        archive(&link, |w| {
            w.add_symlink(
                "modelDescription.xml",
                "/dev/zero",
                SimpleFileOptions::default(),
            )
            .unwrap();
        });
        let e = open_err(&link);
        assert!(e.contains("symlink"), "{e}");
        let outside = dir.path().join("outside.fmu");
        archive(&outside, |w| {
            w.start_file("../escaped.txt", SimpleFileOptions::default())
                .unwrap();
            w.write_all(b"x").unwrap();
        });
        let e = open_err(&outside);
        assert!(e.contains("outside"), "{e}");
        assert!(!dir.path().join("escaped.txt").exists());
    }

    #[test]
    fn the_unpack_limit_counts_the_bytes_written_not_the_sizes_claimed() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("bomb.fmu");
        archive(&path, |w| {
            let o =
                SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
            w.start_file("resources/zeros", o).unwrap();
            w.write_all(&vec![0u8; 1 << 20]).unwrap();
        });
        // The central directory's and the local header's uncompressed sizes claim 1 byte.
        let mut bytes = std::fs::read(&path).unwrap();
        let size = (1u32 << 20).to_le_bytes();
        let spots: Vec<usize> = (0..bytes.len() - 4)
            .filter(|&i| bytes[i..i + 4] == size)
            .collect();
        assert!(!spots.is_empty());
        for i in spots {
            bytes[i..i + 4].copy_from_slice(&1u32.to_le_bytes());
        }
        std::fs::write(&path, bytes).unwrap();
        let mut zip = zip::ZipArchive::new(std::fs::File::open(&path).unwrap()).unwrap();
        let into = tempfile::tempdir().unwrap();
        let r = unpack(&mut zip, into.path(), 4096);
        let written = std::fs::metadata(into.path().join("resources/zeros")).map_or(0, |m| m.len());
        assert!(
            written <= 4097,
            "{written} bytes written under a 4096 limit ({r:?})"
        );
        assert!(r.is_err(), "a lying archive unpacked");
    }

    #[test]
    fn a_folder_removed_while_unpacking_is_not_made_again() {
        // The interrupt handler renames the folder away and removes it while another thread
        // may still unpack into it: a nested entry must not bring its path back.
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("nested.fmu");
        archive(&path, |w| {
            w.add_directory("resources/deep/", SimpleFileOptions::default())
                .unwrap();
            w.start_file("binaries/linux64/x.so", SimpleFileOptions::default())
                .unwrap();
            w.write_all(b"x").unwrap();
        });
        let gone = dir.path().join("gone");
        for entry in 0..2 {
            let mut zip = zip::ZipArchive::new(std::fs::File::open(&path).unwrap()).unwrap();
            let r = match entry {
                0 => unpack(&mut zip, &gone, 4096),
                _ => {
                    // The file entry alone: its parents are made for it.
                    let only = dir.path().join("file.fmu");
                    archive(&only, |w| {
                        w.start_file("binaries/linux64/x.so", SimpleFileOptions::default())
                            .unwrap();
                        w.write_all(b"x").unwrap();
                    });
                    let mut zip =
                        zip::ZipArchive::new(std::fs::File::open(&only).unwrap()).unwrap();
                    unpack(&mut zip, &gone, 4096)
                }
            };
            assert!(
                r.is_err() && !gone.exists(),
                "{r:?}: the removed folder came back"
            );
        }
        // Where the folder stands, both unpack.
        let here = tempfile::tempdir().unwrap();
        let mut zip = zip::ZipArchive::new(std::fs::File::open(&path).unwrap()).unwrap();
        unpack(&mut zip, here.path(), 4096).unwrap();
        assert!(here.path().join("resources/deep").is_dir());
        assert!(here.path().join("binaries/linux64/x.so").is_file());
    }

    #[test]
    fn entries_and_the_description_are_bounded_before_they_are_read() {
        let dir = tempfile::tempdir().unwrap();
        let many = dir.path().join("many.fmu");
        archive(&many, |w| {
            for i in 0..=MAX_ENTRIES {
                w.start_file(format!("e{i}"), SimpleFileOptions::default())
                    .unwrap();
            }
        });
        let e = open_err(&many);
        assert!(e.contains("many.fmu") && e.contains("entries"), "{e}");
        let big = dir.path().join("big.fmu");
        archive(&big, |w| {
            let o =
                SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
            w.start_file(DESCRIPTION, o).unwrap();
            let block = vec![b' '; 1 << 20];
            for _ in 0..=(MAX_DESCRIPTION >> 20) {
                w.write_all(&block).unwrap();
            }
        });
        let e = open_err(&big);
        assert!(
            e.contains("big.fmu") && e.contains("bytes this importer reads"),
            "{e}"
        );
    }

    #[test]
    fn a_fifo_is_refused_not_blocked_on() {
        let dir = tempfile::tempdir().unwrap();
        let fifo = dir.path().join("plant.fmu");
        let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
        // SAFETY: mkfifo on a path of our own temporary folder.
        assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
        let e = open_err(&fifo);
        assert!(e.contains("not a regular file"), "{e}");
    }
}
