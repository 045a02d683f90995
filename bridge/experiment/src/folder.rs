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

pub use esaa_master::temp_prefix;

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

/// The revision of what esaa computes from a scenario and its inputs: raised whenever the same
/// scenario and files give other results, so that a folder of an older esaa is not taken for a
/// finished run of this one. 1: folders written before it was recorded. 2: the thermal mode's
/// gains take effect one period after their weights (docs/thermal.md).
pub const RESULTS: u32 = 2;

/// The revision of folders written before [`RESULTS`] was recorded.
fn first_results() -> u32 {
    1
}

/// The content of `done.json`.
#[derive(Debug, serde::Serialize, serde::Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
struct Done {
    /// SHA-256 of the scenario as TOML.
    scenario: String,
    /// The [`RESULTS`] revision of the esaa that wrote it.
    #[serde(default = "first_results")]
    results: u32,
    /// The files the run read beyond its scenario (the FMU, preloaded libraries): path ->
    /// SHA-256. Absent in folders of esaa before it recorded them: none read.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    inputs: BTreeMap<String, String>,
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

/// What a run's results depend on: its scenario (hashed as TOML), every file it reads beyond it
/// (the `[fmu]` plant and its preloaded libraries, hashed) and the [`RESULTS`] revision of esaa.
/// A folder of another FMU's run, or of an esaa that computes otherwise, is not a finished run
/// of this one.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Identity {
    scenario: String,
    results: u32,
    inputs: BTreeMap<String, String>,
}

impl Identity {
    /// The identity of a run of `s`, hashing the files it names (an error names the file and
    /// its field: it cannot be run either). `hashed` caches a file's hash by path across the
    /// runs of one command, which share their FMU.
    pub fn of(
        s: &esaa_cosim::Scenario,
        hashed: &mut BTreeMap<String, String>,
    ) -> Result<Self, std::io::Error> {
        let mut inputs = BTreeMap::new();
        if !s.fmu.path.is_empty() {
            let files = std::iter::once(("fmu.path", &s.fmu.path))
                .chain(s.fmu.preload.iter().map(|p| ("fmu.preload", p)));
            for (field, path) in files {
                let hash = match hashed.get(path) {
                    Some(h) => h.clone(),
                    None => {
                        let h = open_input(Path::new(path))
                            .and_then(|f| hash_file(f, &mut std::io::sink()))
                            .map_err(|e| refused_at(Path::new(path), field, e))?;
                        hashed.insert(path.clone(), h.clone());
                        h
                    }
                };
                inputs.insert(path.clone(), hash);
            }
        }
        Ok(Self {
            scenario: sha256(
                toml::to_string(s)
                    .expect("a scenario serialises")
                    .as_bytes(),
            ),
            results: RESULTS,
            inputs,
        })
    }

    /// The hash of an input file, by the path the scenario gives.
    pub fn input(&self, path: &str) -> Option<&str> {
        self.inputs.get(path).map(String::as_str)
    }
}

/// Copies the regular file `from` to `to` (made new), returning the copy's SHA-256: what is
/// hashed is what is copied.
pub fn copy_hashed(from: &Path, to: &Path) -> std::io::Result<String> {
    let src = open_input(from)?;
    let mut dst = std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(to)?;
    hash_file(src, &mut dst)
}

/// A path esaa will not read or write: a symlink, FIFO, device or folder where a regular file
/// belongs, a file where a folder belongs, a file it did not make. The command's input is at
/// fault (exit 2); nothing was touched.
#[derive(Debug, thiserror::Error)]
#[error("{}: {why}", path.display())]
pub struct Refused {
    pub path: PathBuf,
    pub why: String,
}

impl Refused {
    pub fn io(path: &Path, why: impl Into<String>) -> std::io::Error {
        std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            Self {
                path: path.to_path_buf(),
                why: why.into(),
            },
        )
    }
}

/// Whether `e` is a [`Refused`] path (bad input), not a failure of the machine.
pub fn is_refused(e: &std::io::Error) -> bool {
    e.get_ref().is_some_and(|inner| inner.is::<Refused>())
}

/// An input file that cannot be read, as a refusal naming its scenario field.
fn refused_at(path: &Path, field: &str, e: std::io::Error) -> std::io::Error {
    Refused::io(path, format!("{field}: {e}"))
}

/// Opens `path` for reading only if it is a regular file: never through a symlink, never
/// blocking on a FIFO or device (checked on the open file, so the path cannot be swapped).
pub fn open_regular(path: &Path) -> std::io::Result<std::fs::File> {
    use std::os::unix::fs::OpenOptionsExt;
    let file = std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NOFOLLOW | libc::O_NONBLOCK)
        .open(path)
        .map_err(|e| match e.raw_os_error() {
            Some(libc::ELOOP) => Refused::io(path, "a symlink; esaa does not follow links"),
            _ => e,
        })?;
    if !file.metadata()?.is_file() {
        return Err(Refused::io(path, "not a regular file"));
    }
    Ok(file)
}

/// The text of a regular file (as [`open_regular`]) of at most `max` bytes.
pub fn read_regular(path: &Path, max: u64) -> std::io::Result<String> {
    let mut text = String::new();
    open_regular(path)?
        .take(max + 1)
        .read_to_string(&mut text)?;
    if text.len() as u64 > max {
        return Err(Refused::io(path, format!("more than {max} bytes")));
    }
    Ok(text)
}

/// Largest done.json read, bytes (its run's files are a handful of names and hashes).
const MAX_DONE: u64 = 1 << 20;

/// The rule of every file esaa writes: `path` is absent or a regular file (which it replaces);
/// a symlink, FIFO, device or folder there is refused.
pub fn check_output(path: &Path) -> std::io::Result<()> {
    match std::fs::symlink_metadata(path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(at_path(path, e)),
        Ok(m) if m.file_type().is_file() => Ok(()),
        Ok(m) => Err(Refused::io(path, not_a(&m, "regular file"))),
    }
}

/// The rule of every folder esaa writes into: `dir` is absent (then made) or a folder, not a
/// symlink to one, nor a file.
pub fn real_dir(dir: &Path) -> std::io::Result<()> {
    match std::fs::symlink_metadata(dir) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            std::fs::create_dir_all(dir).map_err(|e| at_path(dir, e))
        }
        Err(e) => Err(at_path(dir, e)),
        Ok(m) if m.file_type().is_dir() => Ok(()),
        Ok(m) => Err(Refused::io(dir, not_a(&m, "folder"))),
    }
}

/// "a symlink, not a folder", and the like.
fn not_a(m: &std::fs::Metadata, wanted: &str) -> String {
    use std::os::unix::fs::FileTypeExt;
    let t = m.file_type();
    let what = if t.is_symlink() {
        "a symlink"
    } else if t.is_dir() {
        "a folder"
    } else if t.is_fifo() {
        "a FIFO"
    } else if t.is_block_device() || t.is_char_device() {
        "a device"
    } else if t.is_socket() {
        "a socket"
    } else {
        "a file"
    };
    format!("{what}, not a {wanted}; esaa writes no other kind and follows no links")
}

/// Hex SHA-256 of `bytes`.
pub fn sha256(bytes: &[u8]) -> String {
    hex(&Sha256::digest(bytes))
}

fn hex(d: &[u8]) -> String {
    d.iter().map(|b| format!("{b:02x}")).collect()
}

/// Hex SHA-256 of a file's bytes under a folder of ours, read in blocks (never through a link).
pub fn file_sha256(path: &Path) -> std::io::Result<String> {
    hash_file(open_regular(path)?, &mut std::io::sink())
}

/// Opens an input file (an FMU, a library): a link to a regular file is the user's to give
/// (libpython3.X.so is one), but a FIFO or device is refused, never blocked on.
fn open_input(path: &Path) -> std::io::Result<std::fs::File> {
    esaa_cosim::scenario::open_regular(path)
}

/// Hex SHA-256 of `f`'s bytes, read in blocks, each also written to `copy`.
fn hash_file(mut f: std::fs::File, copy: &mut impl std::io::Write) -> std::io::Result<String> {
    let mut h = Sha256::new();
    let mut buf = vec![0u8; 1 << 16];
    loop {
        let n = f.read(&mut buf)?;
        if n == 0 {
            return Ok(hex(&h.finalize()));
        }
        h.update(&buf[..n]);
        copy.write_all(&buf[..n])?;
    }
}

/// What `dir` holds for a run of `identity`.
pub fn state(dir: &Path, identity: &Identity) -> State {
    if std::fs::symlink_metadata(dir).is_err() {
        return State::Absent;
    }
    match std::fs::symlink_metadata(dir) {
        Ok(m) if m.is_dir() => {}
        _ => return State::Damaged("not a folder".into()),
    }
    let text = match read_regular(&dir.join(DONE), MAX_DONE) {
        Ok(t) => t,
        Err(e) => return State::Damaged(format!("{DONE}: {e}")),
    };
    let done: Done = match serde_json::from_str(&text) {
        Ok(d) => d,
        Err(e) => return State::Damaged(format!("{DONE}: {e}")),
    };
    if done.scenario != identity.scenario {
        return State::Foreign;
    }
    if done.results != identity.results {
        return State::Damaged(format!(
            "made by an esaa whose results differ (results revision {}, this one's {})",
            done.results, identity.results
        ));
    }
    if done.inputs != identity.inputs {
        return State::Damaged("made from other input files (an FMU or library changed)".into());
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

/// Copies the finished run at `from` (a run of `identity`, as [`state`] proves it) to `dest`,
/// which must not exist, sealed anew: only the files its done.json lists, each a plain name,
/// opened without following links, and checked against its hash as it is copied. False, and
/// nothing written, when `from` holds no finished run of `identity`.
pub fn adopt(from: &Path, identity: &Identity, dest: &Path) -> std::io::Result<bool> {
    if state(from, identity) != State::Finished {
        return Ok(false);
    }
    let text = read_regular(&from.join(DONE), MAX_DONE)?;
    let done: Done = serde_json::from_str(&text).map_err(std::io::Error::other)?;
    let (parent, name) = parent_and_name(dest);
    let staging = Staging::in_clean(&parent, &name)?;
    for (file, hash) in &done.files {
        let plain = Path::new(file)
            .file_name()
            .is_some_and(|n| n == file.as_str());
        if !plain || file == DONE {
            return Err(Refused::io(
                &from.join(DONE),
                format!("lists {file:?}, not a run's file"),
            ));
        }
        let mut to = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(staging.path().join(file))?;
        if hash_file(open_regular(&from.join(file))?, &mut to)? != *hash {
            return Err(std::io::Error::other(format!(
                "{}: changed while it was copied",
                from.join(file).display()
            )));
        }
    }
    staging.commit(identity, dest)?;
    Ok(true)
}

/// A staging folder beside a destination, removed on drop unless committed.
pub struct Staging {
    path: PathBuf,
    committed: bool,
}

/// `.{name}.partial-{pid}-{k}`: the one spelling of a staging name, which [`clean_stale`]
/// recognises exactly (a name of the user's that merely contains ".partial" is never touched).
fn staging_name(name: &str, k: u64) -> String {
    format!(".{name}.partial-{}-{k}", std::process::id())
}

/// The (name, pid, old) of a staging folder's or partial file's name, if it is spelled by
/// [`staging_name`] (with `-old` after it: the results it replaced, see [`replace`]).
fn parse_staging(entry: &str) -> Option<(&str, u32, bool)> {
    let (name, rest) = entry.strip_prefix('.')?.rsplit_once(".partial-")?;
    let (rest, old) = match rest.strip_suffix("-old") {
        Some(r) => (r, true),
        None => (rest, false),
    };
    let (pid, k) = rest.split_once('-')?;
    let digits = |t: &str| !t.is_empty() && t.bytes().all(|b| b.is_ascii_digit());
    (digits(pid) && digits(k) && !name.is_empty()).then_some(())?;
    Some((name, pid.parse().ok()?, old))
}

/// Whether the process `pid` that named a staging folder is gone: not running, or this very
/// process (a pid reused) that has no such folder registered. Where `/proc` is not there to
/// tell, a process is taken to run: nothing is removed.
fn left_by_dead(pid: u32, path: &Path) -> bool {
    if pid == std::process::id() {
        return !STAGING.lock().is_ok_and(|s| s.iter().any(|p| p == path));
    }
    Path::new("/proc/self").exists() && !Path::new("/proc").join(pid.to_string()).exists()
}

/// Removes from `parent` what a killed esaa left there: staging folders and partial files of
/// the destinations `mine` names, spelled exactly `.NAME.partial-PID-K`, made by a
/// process no longer running, holding nothing but esaa's files; says so on stderr. A folder
/// `-old` (results a run was replacing) goes only once its destination is in place again.
pub fn clean_stale(parent: &Path, mine: impl Fn(&str) -> bool) {
    let Ok(entries) = std::fs::read_dir(parent) else {
        return;
    };
    for entry in entries.flatten() {
        let file_name = entry.file_name();
        let Some(entry_name) = file_name.to_str() else {
            continue;
        };
        let Some((name, pid, old)) = parse_staging(entry_name) else {
            continue;
        };
        let path = entry.path();
        if !mine(name) || !left_by_dead(pid, &path) {
            continue;
        }
        if old && std::fs::symlink_metadata(parent.join(name)).is_err() {
            continue;
        }
        let Ok(kind) = entry.file_type() else {
            continue;
        };
        let removed = if kind.is_dir() && only_ours(&path).unwrap_or(false) {
            std::fs::remove_dir_all(&path)
        } else if kind.is_file() {
            std::fs::remove_file(&path)
        } else {
            continue;
        };
        if removed.is_ok() {
            eprintln!(
                "{}: removed, left by esaa process {pid}, which is gone",
                path.display()
            );
        }
    }
}

impl Staging {
    /// A new, uniquely named hidden folder beside `dest` (same file system: the rename is
    /// atomic), after removing the ones that killed processes left there.
    pub fn beside(dest: &Path) -> std::io::Result<Self> {
        let (parent, name) = parent_and_name(dest);
        std::fs::create_dir_all(&parent)?;
        clean_stale(&parent, |n| n == name);
        Self::in_clean(&parent, &name)
    }

    /// [`Staging::beside`] `parent/name` where [`clean_stale`] has already run (a sweep cleans
    /// its runs/ once, not once per run).
    pub fn in_clean(parent: &Path, name: &str) -> std::io::Result<Self> {
        static N: AtomicU64 = AtomicU64::new(0);
        let path = parent.join(staging_name(name, N.fetch_add(1, Ordering::Relaxed)));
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

    /// Seals the folder (done.json over every file in it, for a run of `identity`) and renames
    /// it to `dest`, which must not exist.
    pub fn commit(mut self, identity: &Identity, dest: &Path) -> std::io::Result<()> {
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
            scenario: identity.scenario.clone(),
            results: identity.results,
            inputs: identity.inputs.clone(),
            files,
        };
        let text = serde_json::to_string_pretty(&done).expect("json") + "\n";
        std::fs::write(self.path.join(DONE), text)?;
        std::fs::rename(&self.path, dest)?;
        self.committed = true;
        Ok(())
    }
}

/// The folder a path is in (`.` for a bare name) and its last component.
fn parent_and_name(path: &Path) -> (PathBuf, String) {
    let parent = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path
        .file_name()
        .map_or("out".into(), |n| n.to_string_lossy().into_owned());
    (parent, name)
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

/// Whether `dir` is a folder (not a link to one) whose every entry is a file esaa writes into a
/// run's folder.
pub fn only_ours(dir: &Path) -> std::io::Result<bool> {
    if !std::fs::symlink_metadata(dir)?.file_type().is_dir() {
        return Ok(false);
    }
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

/// Whether `dest` may be replaced by a run's results: absent, or a folder of esaa's files
/// only (a refusal otherwise, before anything is computed).
pub fn check_results_dir(dest: &Path) -> std::io::Result<()> {
    match std::fs::symlink_metadata(dest) {
        Err(_) => Ok(()),
        Ok(m) if !m.file_type().is_dir() => Err(Refused::io(dest, not_a(&m, "folder"))),
        Ok(_) if only_ours(dest).map_err(|e| at_path(dest, e))? => Ok(()),
        Ok(_) => Err(Refused::io(
            dest,
            "holds files esaa did not write; choose another --out",
        )),
    }
}

/// Replaces `dest` (absent, or a results folder of esaa's files only) by the committed staging:
/// the old folder is moved aside first and removed only once the new one is in place.
pub fn replace(staging: Staging, identity: &Identity, dest: &Path) -> std::io::Result<()> {
    let at = |e, p: &Path| at_path(p, e);
    check_results_dir(dest)?;
    let old = match std::fs::symlink_metadata(dest) {
        Err(_) => None,
        Ok(_) => {
            // Unique like the staging folder; kept (not registered for removal) should the
            // process die between the two renames: the previous results are never lost.
            let old = PathBuf::from(format!("{}-old", staging.path().display()));
            std::fs::rename(dest, &old).map_err(|e| at(e, dest))?;
            Some(old)
        }
    };
    if let Err(e) = staging.commit(identity, dest) {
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

/// Moves every file of `from` (a folder of ours) into `to`, each under [`check_output`]'s rule.
pub fn move_files(from: &Path, to: &Path) -> std::io::Result<()> {
    for entry in std::fs::read_dir(from).map_err(|e| at_path(from, e))? {
        let entry = entry.map_err(|e| at_path(from, e))?;
        let dest = to.join(entry.file_name());
        check_output(&dest)?;
        std::fs::rename(entry.path(), &dest).map_err(|e| at_path(&dest, e))?;
    }
    Ok(())
}

/// An exclusive lock on a folder, held until dropped: an advisory lock of the folder itself
/// (no lock file to be a FIFO or a link), which it makes if absent and refuses if it is not a
/// real folder. Waits, saying so, while another process holds it. A run replaces its folder
/// by a rename, so a lock taken on the folder it replaced is taken again on the new one.
pub struct Lock(#[allow(dead_code)] std::fs::File);

impl Lock {
    pub fn take(dir: &Path) -> std::io::Result<Self> {
        use std::os::unix::fs::{MetadataExt, OpenOptionsExt};
        let at = |e| at_path(dir, e);
        let mut said = false;
        loop {
            real_dir(dir)?;
            let file = std::fs::OpenOptions::new()
                .read(true)
                .custom_flags(libc::O_DIRECTORY | libc::O_NOFOLLOW)
                .open(dir)
                .map_err(at)?;
            match file.try_lock() {
                Ok(()) => {}
                Err(std::fs::TryLockError::WouldBlock) => {
                    if !said {
                        eprintln!(
                            "{}: another esaa is writing it; waiting for it to finish",
                            dir.display()
                        );
                        said = true;
                    }
                    file.lock().map_err(at)?;
                }
                Err(std::fs::TryLockError::Error(e)) => return Err(at(e)),
            }
            let held = file.metadata().map_err(at)?;
            match std::fs::symlink_metadata(dir) {
                Ok(now) if now.ino() == held.ino() && now.dev() == held.dev() => {
                    return Ok(Self(file))
                }
                _ => continue,
            }
        }
    }
}

/// Writes `path` whole or not at all: `write` fills a new file beside it, renamed over it once
/// written; on any failure the partial file is removed and `path` is as it was. `path` must be
/// absent or a regular file ([`check_output`]).
pub fn write_atomic_with<E: From<std::io::Error>>(
    path: &Path,
    write: impl FnOnce(&mut std::io::BufWriter<std::fs::File>) -> Result<(), E>,
) -> Result<(), E> {
    use std::os::unix::fs::OpenOptionsExt;
    static N: AtomicU64 = AtomicU64::new(0);
    check_output(path)?;
    let (parent, name) = parent_and_name(path);
    let partial = parent.join(staging_name(&name, N.fetch_add(1, Ordering::Relaxed)));
    let file = std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .custom_flags(libc::O_NOFOLLOW)
        .open(&partial)?;
    let written = (|| {
        let mut w = std::io::BufWriter::new(file);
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
    write_atomic_with(path, |w| std::io::Write::write_all(w, bytes)).map_err(|e| {
        if is_refused(&e) {
            e
        } else {
            at_path(path, e)
        }
    })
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
        let id = |name: &str| Identity {
            scenario: sha256(name.as_bytes()),
            results: RESULTS,
            inputs: BTreeMap::new(),
        };
        s.commit(&id("a"), &dest).unwrap();
        assert_eq!(state(&dest, &id("a")), State::Finished);
        assert_eq!(state(&dest, &id("b")), State::Foreign);
        let mut other_fmu = id("a");
        other_fmu
            .inputs
            .insert("p.fmu".into(), sha256(b"another plant"));
        assert!(matches!(state(&dest, &other_fmu), State::Damaged(_)));
        // A folder of an esaa that computed otherwise is not a finished run of this one: its
        // done.json as an esaa before the revision wrote it.
        let done = std::fs::read_to_string(dest.join(DONE)).unwrap();
        let mut old: serde_json::Value = serde_json::from_str(&done).unwrap();
        old.as_object_mut().unwrap().remove("results").unwrap();
        std::fs::write(dest.join(DONE), old.to_string()).unwrap();
        match state(&dest, &id("a")) {
            State::Damaged(why) => assert!(why.contains("results revision 1"), "{why}"),
            other => panic!("{other:?}"),
        }
        std::fs::write(dest.join(DONE), done).unwrap();
        assert_eq!(state(&dest, &id("a")), State::Finished);
        std::fs::write(dest.join("metrics.json"), "{").unwrap();
        assert!(matches!(state(&dest, &id("a")), State::Damaged(_)));
        assert_eq!(state(&dir.path().join("none"), &id("x")), State::Absent);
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
        let id = Identity {
            scenario: sha256(b"a"),
            results: RESULTS,
            inputs: BTreeMap::new(),
        };
        assert!(replace(s, &id, &dest).is_err());
        assert!(dest.join("thesis.tex").is_file());
        std::fs::remove_file(dest.join("thesis.tex")).unwrap();
        std::fs::write(dest.join("trace.csv"), "old").unwrap();
        let s = Staging::beside(&dest).unwrap();
        std::fs::write(s.path().join("trace.csv"), "new").unwrap();
        replace(s, &id, &dest).unwrap();
        assert_eq!(
            std::fs::read_to_string(dest.join("trace.csv")).unwrap(),
            "new"
        );
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }
}
