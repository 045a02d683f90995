//! Results folders that are whole or absent, and that prove what they hold.
//!
//! A run's results are written into a staging folder beside their destination and renamed into
//! place, so a run killed mid-write leaves the previous results untouched. The last file written
//! is `done.json`: the SHA-256 of the scenario the run was made from and of every file beside
//! it. A folder is a finished run of a scenario only when its `done.json` names that scenario
//! and every file still has its hash: a truncated metrics.json, a deleted trace.csv or another
//! sweep's run are told apart from a finished one.

use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;

/// The staging folders this process is writing, for [`on_interrupt`] to remove.
static STAGING: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// The prefix of this process's temporary folders (`esaa-run-<pid>-...`): the interrupt handler
/// finds them by it, whichever crate made them (the importer's are `esaa-fmu-<pid>-`).
pub fn temp_prefix(kind: &str) -> String {
    format!("esaa-{kind}-{}-", std::process::id())
}

/// On Ctrl-C or SIGTERM, removes what this process was writing (its staging folders and its
/// temporary folders) and exits 130: an interrupted command leaves no partial results and
/// nothing in the temporary folder.
pub fn on_interrupt() {
    let handler = || {
        let staging = STAGING.lock().map(|s| s.clone()).unwrap_or_default();
        for dir in staging {
            remove_while_written(&dir);
        }
        let tmp = std::env::temp_dir();
        let mine = format!("-{}-", std::process::id());
        for entry in std::fs::read_dir(&tmp).into_iter().flatten().flatten() {
            let name = entry.file_name().to_string_lossy().into_owned();
            if name.starts_with("esaa-") && name.contains(&mine) {
                remove_while_written(&entry.path());
            }
        }
        eprintln!("esaa: interrupted; nothing partial is left");
        std::process::exit(130);
    };
    if let Err(e) = ctrlc::set_handler(handler) {
        log::warn!("no interrupt handler ({e}): Ctrl-C may leave partial folders");
    }
}

/// Removes a folder that another thread of this process may still be writing into (an FMU
/// being unpacked, results being written): renamed away first, so that no new entry can appear
/// in it by its old path, then removed, again while files opened before the rename still add
/// entries (a few tries; each removes more).
fn remove_while_written(dir: &Path) {
    static DOOMED: AtomicU64 = AtomicU64::new(0);
    let name = format!(
        ".esaa-removing-{}-{}",
        std::process::id(),
        DOOMED.fetch_add(1, Ordering::Relaxed)
    );
    let away = dir.with_file_name(name);
    let target = if std::fs::rename(dir, &away).is_ok() {
        away
    } else {
        dir.to_path_buf()
    };
    for _ in 0..100 {
        if std::fs::remove_dir_all(&target).is_ok() || !target.exists() {
            return;
        }
    }
}

/// The proof a results folder ends with.
pub const DONE: &str = "done.json";

/// The names of the files esaa writes into a run's folder; anything else is the user's.
const OURS: [&str; 8] = [
    "trace.csv",
    "metrics.json",
    "scenario.toml",
    "tracking.png",
    "effort.png",
    "activation.png",
    "temperature.png",
    DONE,
];

/// The content of `done.json`.
#[derive(Debug, serde::Serialize, serde::Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
struct Done {
    /// SHA-256 of the scenario as TOML.
    scenario: String,
    /// file name -> SHA-256 of its bytes.
    files: BTreeMap<String, String>,
}

/// What a folder holds, as far as it proves.
#[derive(Debug, PartialEq)]
pub enum State {
    /// Nothing there.
    Absent,
    /// A finished run of this scenario, every file intact.
    Finished,
    /// A finished run of another scenario (another sweep's): never to be taken or replaced.
    Foreign,
    /// Something else: unfinished, damaged (the reason), or not esaa's.
    Damaged(String),
}

/// Hex SHA-256 of `bytes`.
pub fn sha256(bytes: &[u8]) -> String {
    hex(&Sha256::digest(bytes))
}

fn hex(d: &[u8]) -> String {
    d.iter().map(|b| format!("{b:02x}")).collect()
}

/// Hex SHA-256 of a file's bytes, read in blocks.
fn file_sha256(path: &Path) -> std::io::Result<String> {
    let mut f = std::fs::File::open(path)?;
    let mut h = Sha256::new();
    let mut buf = vec![0u8; 1 << 16];
    loop {
        let n = f.read(&mut buf)?;
        if n == 0 {
            return Ok(hex(&h.finalize()));
        }
        h.update(&buf[..n]);
    }
}

/// What `dir` holds for the scenario whose TOML hashes to `scenario`.
pub fn state(dir: &Path, scenario: &str) -> State {
    if std::fs::symlink_metadata(dir).is_err() {
        return State::Absent;
    }
    let text = match std::fs::read_to_string(dir.join(DONE)) {
        Ok(t) => t,
        Err(e) => return State::Damaged(format!("{DONE}: {e}")),
    };
    let done: Done = match serde_json::from_str(&text) {
        Ok(d) => d,
        Err(e) => return State::Damaged(format!("{DONE}: {e}")),
    };
    if done.scenario != scenario {
        return State::Foreign;
    }
    for (name, hash) in &done.files {
        match file_sha256(&dir.join(name)) {
            Ok(h) if &h == hash => {}
            Ok(_) => return State::Damaged(format!("{name} has changed")),
            Err(e) => return State::Damaged(format!("{name}: {e}")),
        }
    }
    State::Finished
}

/// A staging folder beside a destination, removed on drop unless committed.
pub struct Staging {
    path: PathBuf,
    committed: bool,
}

impl Staging {
    /// A new, uniquely named hidden folder beside `dest` (same file system: the rename is atomic).
    pub fn beside(dest: &Path) -> std::io::Result<Self> {
        static N: AtomicU64 = AtomicU64::new(0);
        let parent = match dest.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        std::fs::create_dir_all(&parent)?;
        let name = dest
            .file_name()
            .map_or("out".into(), |n| n.to_string_lossy());
        let path = parent.join(format!(
            ".{name}.partial-{}-{}",
            std::process::id(),
            N.fetch_add(1, Ordering::Relaxed)
        ));
        std::fs::create_dir(&path)?;
        if let Ok(mut s) = STAGING.lock() {
            s.push(path.clone());
        }
        Ok(Self {
            path,
            committed: false,
        })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Seals the folder (done.json over every file in it, for the scenario `toml`) and renames
    /// it to `dest`, which must not exist.
    pub fn commit(mut self, scenario_toml: &str, dest: &Path) -> std::io::Result<()> {
        let mut files = BTreeMap::new();
        for entry in std::fs::read_dir(&self.path)? {
            let p = entry?.path();
            let name = p
                .file_name()
                .expect("a file")
                .to_string_lossy()
                .into_owned();
            files.insert(name, file_sha256(&p)?);
        }
        let done = Done {
            scenario: sha256(scenario_toml.as_bytes()),
            files,
        };
        let text = serde_json::to_string_pretty(&done).expect("json") + "\n";
        std::fs::write(self.path.join(DONE), text)?;
        std::fs::rename(&self.path, dest)?;
        self.committed = true;
        Ok(())
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        if let Ok(mut s) = STAGING.lock() {
            s.retain(|p| p != &self.path);
        }
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.path);
        }
    }
}

/// Whether every entry of `dir` is a file esaa writes into a run's folder.
pub fn only_ours(dir: &Path) -> std::io::Result<bool> {
    for entry in std::fs::read_dir(dir)? {
        let entry = entry?;
        let name = entry.file_name();
        let ours = OURS.iter().any(|o| name == *o);
        if !ours || !entry.file_type()?.is_file() {
            return Ok(false);
        }
    }
    Ok(true)
}

/// Moves `dir` aside to the first free `<dir>.set-aside-K` and returns where it went (nothing is
/// deleted: it may hold files of the user's).
pub fn set_aside(dir: &Path) -> std::io::Result<PathBuf> {
    let name = dir.file_name().expect("a folder").to_string_lossy();
    for k in 1..10_000 {
        let to = dir.with_file_name(format!("{name}.set-aside-{k}"));
        if std::fs::symlink_metadata(&to).is_err() {
            std::fs::rename(dir, &to)?;
            return Ok(to);
        }
    }
    Err(std::io::Error::other("10 000 folders set aside already"))
}

/// An error that names the file or folder it happened to (`e` an I/O error or any other).
pub(crate) fn at_path(path: &Path, e: impl std::fmt::Display) -> std::io::Error {
    std::io::Error::other(format!("{}: {e}", path.display()))
}

/// Replaces `dest` (absent, or a results folder of esaa's files only) by the committed staging:
/// the old folder is moved aside first and removed only once the new one is in place.
pub fn replace(staging: Staging, scenario_toml: &str, dest: &Path) -> std::io::Result<()> {
    let at = |e, p: &Path| at_path(p, e);
    let old = match std::fs::symlink_metadata(dest) {
        Err(_) => None,
        Ok(m) if m.is_dir() && only_ours(dest).map_err(|e| at(e, dest))? => {
            // Unique like the staging folder; kept (not registered for removal) should the
            // process die between the two renames: the previous results are never lost.
            let old = PathBuf::from(format!("{}-old", staging.path().display()));
            std::fs::rename(dest, &old).map_err(|e| at(e, dest))?;
            Some(old)
        }
        Ok(_) => {
            return Err(std::io::Error::other(format!(
                "{}: holds files esaa did not write; choose another --out",
                dest.display()
            )))
        }
    };
    if let Err(e) = staging.commit(scenario_toml, dest) {
        if let Some(old) = &old {
            let _ = std::fs::rename(old, dest);
        }
        return Err(at(e, dest));
    }
    if let Some(old) = old {
        let _ = std::fs::remove_dir_all(old);
    }
    Ok(())
}

/// An exclusive lock on a folder (its `.lock` file), held until dropped; waits, saying so, while
/// another process holds it.
pub struct Lock(#[allow(dead_code)] std::fs::File);

impl Lock {
    pub fn take(dir: &Path) -> std::io::Result<Self> {
        let path = dir.join(".lock");
        let at = |e| at_path(&path, e);
        std::fs::create_dir_all(dir).map_err(|e| at_path(dir, e))?;
        let file = std::fs::OpenOptions::new()
            .create(true)
            .truncate(false)
            .write(true)
            .open(&path)
            .map_err(at)?;
        match file.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                eprintln!(
                    "{}: another esaa is writing it; waiting for it to finish",
                    dir.display()
                );
                file.lock().map_err(at)?;
            }
            Err(std::fs::TryLockError::Error(e)) => return Err(at(e)),
        }
        Ok(Self(file))
    }
}

/// Writes `path` whole or not at all: `write` fills a file beside it, renamed over it once
/// written; on any failure the partial file is removed and `path` is as it was.
pub fn write_atomic_with<E: From<std::io::Error>>(
    path: &Path,
    write: impl FnOnce(&mut std::io::BufWriter<std::fs::File>) -> Result<(), E>,
) -> Result<(), E> {
    let partial = path.with_extension(format!("partial-{}", std::process::id()));
    let written = (|| {
        let mut w = std::io::BufWriter::new(std::fs::File::create(&partial)?);
        write(&mut w)?;
        std::io::Write::flush(&mut w)?;
        std::fs::rename(&partial, path)?;
        Ok::<(), E>(())
    })();
    if written.is_err() {
        let _ = std::fs::remove_file(&partial);
    }
    written
}

/// [`write_atomic_with`] of `bytes`; the error names `path`.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    write_atomic_with(path, |w| std::io::Write::write_all(w, bytes)).map_err(|e| at_path(path, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_committed_folder_proves_its_scenario_and_files() {
        let dir = tempfile::tempdir().unwrap();
        let dest = dir.path().join("r0000");
        let s = Staging::beside(&dest).unwrap();
        std::fs::write(s.path().join("metrics.json"), "{}").unwrap();
        s.commit("a = 1", &dest).unwrap();
        assert_eq!(state(&dest, &sha256(b"a = 1")), State::Finished);
        assert_eq!(state(&dest, &sha256(b"a = 2")), State::Foreign);
        std::fs::write(dest.join("metrics.json"), "{").unwrap();
        assert!(matches!(state(&dest, &sha256(b"a = 1")), State::Damaged(_)));
        assert_eq!(state(&dir.path().join("none"), "x"), State::Absent);
        // No staging folder is left behind.
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn a_folder_still_being_written_is_removed_whole() {
        // The interrupt handler removes folders the main thread may be filling (an FMU being
        // unpacked): a remove racing new entries failed with "Directory not empty" and left it.
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("esaa-fmu-1-x");
        std::fs::create_dir(&dir).unwrap();
        let writer = {
            let dir = dir.clone();
            std::thread::spawn(move || {
                // Bounded, should the folder survive (the defect): the test then fails, not hangs.
                let mut made = 0;
                while made < 20_000
                    && std::fs::create_dir(dir.join(format!("d{made}"))).is_ok()
                    && std::fs::write(dir.join(format!("d{made}/f")), "x").is_ok()
                {
                    made += 1;
                }
                made
            })
        };
        while std::fs::read_dir(&dir).map_or(0, |d| d.count()) < 50 {
            std::thread::yield_now();
        }
        remove_while_written(&dir);
        assert!(writer.join().unwrap() >= 25);
        assert!(!dir.exists());
        assert_eq!(std::fs::read_dir(tmp.path()).unwrap().count(), 0);
    }

    #[test]
    fn a_staging_folder_dropped_uncommitted_is_removed() {
        let dir = tempfile::tempdir().unwrap();
        let s = Staging::beside(&dir.path().join("out")).unwrap();
        std::fs::write(s.path().join("trace.csv"), "t").unwrap();
        drop(s);
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }

    #[test]
    fn replace_keeps_a_folder_with_the_users_files() {
        let dir = tempfile::tempdir().unwrap();
        let dest = dir.path().join("out");
        std::fs::create_dir(&dest).unwrap();
        std::fs::write(dest.join("thesis.tex"), "mine").unwrap();
        let s = Staging::beside(&dest).unwrap();
        assert!(replace(s, "a", &dest).is_err());
        assert!(dest.join("thesis.tex").is_file());
        std::fs::remove_file(dest.join("thesis.tex")).unwrap();
        std::fs::write(dest.join("trace.csv"), "old").unwrap();
        let s = Staging::beside(&dest).unwrap();
        std::fs::write(s.path().join("trace.csv"), "new").unwrap();
        replace(s, "a", &dest).unwrap();
        assert_eq!(
            std::fs::read_to_string(dest.join("trace.csv")).unwrap(),
            "new"
        );
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }
}
