//! Nothing is written outside `--out`, nothing of the user's is removed, nothing blocks on a
//! special file, and a run's identity covers every file it reads (issue 32, part 1). In process
//! where the item allows, so that each case takes about a second.

#![allow(unsafe_code)] // mkfifo, to plant FIFOs where esaa writes.
use std::os::unix::fs::symlink;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::Duration;

mod common;
use common::{counts, esaa, poll, stderr, Logged};

/// The command's exit status and stderr (stdout is not read), or a failure naming the command
/// if it has not ended within `limit`: a FIFO blocked on must fail the test, not hang it. The
/// child is killed and reaped whatever happens.
fn bounded(mut c: Command, limit: Duration) -> Output {
    let what = format!("{c:?} to end within {limit:?}");
    let mut child = Logged::spawn(c.stdout(Stdio::null()));
    let status = poll(what, limit, || child.child().try_wait().unwrap());
    Output {
        status,
        stdout: Vec::new(),
        stderr: child.log().into_bytes(),
    }
}

fn mkfifo(path: &Path) {
    assert!(try_mkfifo(path), "mkfifo {}", path.display());
}

/// A FIFO at `path`, if one can be made there (its parent a folder).
fn try_mkfifo(path: &Path) -> bool {
    let c = std::ffi::CString::new(path.to_str().unwrap()).unwrap();
    // SAFETY: mkfifo on a path of our own temporary folder.
    unsafe { libc::mkfifo(c.as_ptr(), 0o600) == 0 }
}

const BASE: &str = "name = \"small\"\nduration = 0.5\n[plant]\nactuators = 4\n[selection]\nactive_time = 0.25\nrest_time = 0.125\nkstar = 2\n";

/// A sweep over controller.R with `values`, beside its base scenario.
fn sweep_file(dir: &Path, name: &str, values: &str) -> PathBuf {
    std::fs::write(dir.join("base.toml"), BASE).unwrap();
    let file = dir.join(name);
    std::fs::write(
        &file,
        format!("base = \"base.toml\"\n[axes]\n\"controller.R\" = [{values}]\n"),
    )
    .unwrap();
    file
}

fn sweep_cmd(file: &Path, out: &Path) -> Command {
    let mut c = esaa();
    c.arg("sweep")
        .arg(file)
        .arg("--out")
        .arg(out)
        .arg("--in-process");
    c
}

fn sweep(file: &Path, out: &Path) -> Output {
    bounded(sweep_cmd(file, out), Duration::from_secs(300))
}

/// Every file under `dir` with its bytes (links as their targets), to show nothing changed.
fn snapshot(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut all = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            let m = std::fs::symlink_metadata(&p).unwrap();
            if m.is_dir() {
                stack.push(p);
            } else if m.file_type().is_symlink() {
                all.push((
                    p.clone(),
                    std::fs::read_link(&p)
                        .unwrap()
                        .into_os_string()
                        .into_encoded_bytes(),
                ));
            } else if m.is_file() {
                all.push((p.clone(), std::fs::read(&p).unwrap()));
            } else {
                all.push((p, b"special".to_vec()));
            }
        }
    }
    all.sort();
    all
}

#[test]
fn a_refused_sweep_leaves_the_folder_to_its_owner() {
    let dir = tempfile::tempdir().unwrap();
    let a = sweep_file(dir.path(), "a.toml", "0.01, 0.02");
    let c = sweep_file(dir.path(), "c.toml", "1.0, 2.0");
    let out = dir.path().join("o");
    assert!(sweep(&a, &out).status.success());
    std::fs::remove_file(out.join("sweep.json")).unwrap();
    let o = sweep(&c, &out);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    // The owner's sweep still runs there: the refused one wrote nothing.
    let o = sweep(&a, &out);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(counts(&o), (2, 0), "{}", stderr(&o));
}

#[test]
fn a_truncated_sweep_json_is_healed() {
    let dir = tempfile::tempdir().unwrap();
    let a = sweep_file(dir.path(), "a.toml", "0.01, 0.02");
    let out = dir.path().join("o");
    assert!(sweep(&a, &out).status.success());
    let text = std::fs::read_to_string(out.join("sweep.json")).unwrap();
    std::fs::write(out.join("sweep.json"), &text[..text.len() / 2]).unwrap();
    let o = sweep(&a, &out);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(counts(&o), (2, 0), "{}", stderr(&o));
    assert_eq!(
        std::fs::read_to_string(out.join("sweep.json")).unwrap(),
        text
    );
}

#[test]
fn links_planted_under_out_are_not_written_through() {
    let dir = tempfile::tempdir().unwrap();
    let a = sweep_file(dir.path(), "a.toml", "0.01, 0.02");
    let victim = dir.path().join("victim");
    std::fs::create_dir(&victim).unwrap();
    std::fs::write(victim.join("front.png"), "the user's").unwrap();
    let before = snapshot(&victim);
    // plots/ a link to the victim's folder; a link where .lock, a result file and a plot go.
    let out = dir.path().join("o");
    std::fs::create_dir(&out).unwrap();
    symlink(&victim, out.join("plots")).unwrap();
    symlink(victim.join("x"), out.join(".lock")).unwrap();
    let o = sweep(&a, &out);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("plots"), "{}", stderr(&o));
    assert_eq!(snapshot(&victim), before);
    std::fs::remove_file(out.join("plots")).unwrap();
    symlink(victim.join("summary.json"), out.join("summary.json")).unwrap();
    let o = sweep(&a, &out);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert_eq!(snapshot(&victim), before);
    std::fs::remove_file(out.join("summary.json")).unwrap();
    std::fs::create_dir(out.join("plots")).unwrap();
    symlink(victim.join("front.png"), out.join("plots/front.png")).unwrap();
    let o = sweep(&a, &out);
    assert_ne!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(snapshot(&victim), before);
}

#[test]
fn fifos_under_out_are_refused_or_set_aside_never_blocked_on() {
    let dir = tempfile::tempdir().unwrap();
    let a = sweep_file(dir.path(), "a.toml", "0.01, 0.02");
    let out = dir.path().join("o");
    assert!(sweep(&a, &out).status.success());
    // A FIFO for sweep.json: refused at once.
    std::fs::remove_file(out.join("sweep.json")).unwrap();
    mkfifo(&out.join("sweep.json"));
    let o = sweep(&a, &out);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    std::fs::remove_file(out.join("sweep.json")).unwrap();
    // FIFOs for a run's done.json and trace.csv: those runs are not finished, and the FIFOs,
    // not esaa's, are set aside with their folders; the runs are redone.
    for (run, file) in [("r0000", "done.json"), ("r0001", "trace.csv")] {
        let p = out.join("runs").join(run).join(file);
        std::fs::remove_file(&p).unwrap();
        mkfifo(&p);
    }
    let o = sweep(&a, &out);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(counts(&o), (0, 2), "{}", stderr(&o));
    let aside = std::fs::read_dir(out.join("runs"))
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .file_name()
                .to_string_lossy()
                .contains("set-aside")
        })
        .count();
    assert_eq!(aside, 2, "{}", stderr(&o));
}

#[test]
fn the_users_partial_files_and_folders_are_kept() {
    let dir = tempfile::tempdir().unwrap();
    let a = sweep_file(dir.path(), "a.toml", "0.01, 0.02");
    let out = dir.path().join("o");
    assert!(sweep(&a, &out).status.success());
    let runs = out.join("runs");
    std::fs::create_dir(runs.join("thesis.partial")).unwrap();
    std::fs::write(runs.join("thesis.partial/draft.tex"), "mine").unwrap();
    std::fs::write(runs.join("r0000.partial"), "mine too").unwrap();
    // Spelled like a staging folder, but of a run this sweep does not have.
    std::fs::create_dir(runs.join(".r9999.partial-1-0")).unwrap();
    let o = sweep(&a, &out);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = sweep(&a, &out);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(runs.join("thesis.partial/draft.tex").is_file());
    assert!(runs.join("r0000.partial").is_file());
    assert!(runs.join(".r9999.partial-1-0").is_dir());
}

/// The pid of a process that has ended.
fn dead_pid() -> u32 {
    let mut c = Command::new("true").spawn().unwrap();
    let pid = c.id();
    c.wait().unwrap();
    pid
}

fn run_cmd(file: &Path, out: &Path) -> Command {
    let mut c = esaa();
    c.arg("run")
        .arg(file)
        .arg("--in-process")
        .arg("--out")
        .arg(out);
    c
}

#[test]
fn a_killed_runs_staging_folder_is_removed_by_the_next_run() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("base.toml");
    std::fs::write(&file, BASE).unwrap();
    let out = dir.path().join("out");
    let pid = dead_pid();
    let stale = dir.path().join(format!(".out.partial-{pid}-0"));
    std::fs::create_dir(&stale).unwrap();
    std::fs::write(stale.join("trace.csv"), "half a trace").unwrap();
    // One with a file of the user's in it is not esaa's alone: kept.
    let kept = dir.path().join(format!(".out.partial-{pid}-1"));
    std::fs::create_dir(&kept).unwrap();
    std::fs::write(kept.join("notes.txt"), "mine").unwrap();
    let o = bounded(run_cmd(&file, &out), Duration::from_secs(300));
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!stale.exists(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains(&format!("left by esaa process {pid}")),
        "{}",
        stderr(&o)
    );
    assert!(kept.join("notes.txt").is_file());
    assert!(out.join("done.json").is_file());
}

#[test]
fn bad_out_targets_are_refused_before_anything_runs() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("base.toml");
    std::fs::write(&file, BASE).unwrap();
    let a = sweep_file(dir.path(), "a.toml", "0.01");
    let plain = dir.path().join("plain");
    std::fs::write(&plain, "a file of the user's").unwrap();
    let fifo = dir.path().join("fifo");
    mkfifo(&fifo);
    let link = dir.path().join("link");
    let target = dir.path().join("target");
    std::fs::create_dir(&target).unwrap();
    symlink(&target, &link).unwrap();
    for out in [&plain, &fifo, &link] {
        for cmd in [run_cmd(&file, out), sweep_cmd(&a, out)] {
            let o = bounded(cmd, Duration::from_secs(60));
            assert_eq!(
                o.status.code(),
                Some(2),
                "{}: {}",
                out.display(),
                stderr(&o)
            );
            assert!(
                stderr(&o).contains(&out.display().to_string()),
                "{}",
                stderr(&o)
            );
            assert!(!stderr(&o).contains("results in"), "{}", stderr(&o));
        }
    }
    assert_eq!(
        std::fs::read_to_string(&plain).unwrap(),
        "a file of the user's"
    );
    assert_eq!(std::fs::read_dir(&target).unwrap().count(), 0);
}

#[test]
fn two_runs_into_one_folder_both_land() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("base.toml");
    std::fs::write(&file, BASE).unwrap();
    let out = dir.path().join("out");
    for _ in 0..3 {
        let spawn = || {
            run_cmd(&file, &out)
                .stdout(Stdio::null())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap()
        };
        let (a, b) = (spawn(), spawn());
        for o in [a.wait_with_output().unwrap(), b.wait_with_output().unwrap()] {
            assert!(o.status.success(), "{}", stderr(&o));
        }
        assert!(out.join("done.json").is_file());
    }
    // Only the results folder is left: no staging, no lock file.
    let names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names.len(), 2, "{names:?}");
}

#[test]
fn replay_and_description_refuse_special_files_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let schedule = dir.path().join("u.csv");
    std::fs::write(&schedule, "time,u[1]\n0,0.1\n").unwrap();
    let fifo = dir.path().join("fifo");
    mkfifo(&fifo);
    let link = dir.path().join("link");
    let victim = dir.path().join("victim.csv");
    std::fs::write(&victim, "the user's").unwrap();
    symlink(&victim, &link).unwrap();
    for out in [&fifo, &link] {
        let mut replay = esaa();
        replay
            .args(["replay", "--set", "actuators=1", "--stop", "0.01", "--out"])
            .arg(out)
            .arg(&schedule);
        let mut description = esaa();
        description.args(["fmu", "--description"]).arg(out);
        for cmd in [replay, description] {
            let o = bounded(cmd, Duration::from_secs(60));
            assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
            assert!(stderr(&o).contains("not a regular file"), "{}", stderr(&o));
        }
        assert!(
            std::fs::symlink_metadata(out)
                .unwrap()
                .file_type()
                .is_symlink()
                || out == &fifo
        );
    }
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "the user's");
}

#[test]
fn replay_names_the_line_of_a_late_error_and_checks_its_header() {
    let dir = tempfile::tempdir().unwrap();
    let mut text = String::from("time,u[1]\n");
    for i in 0..200_000 {
        text.push_str(&format!("{},0.1\n", i as f64 * 1e-3));
    }
    text.push_str("1e9,oops\n");
    let schedule = dir.path().join("u.csv");
    std::fs::write(&schedule, &text).unwrap();
    let mut c = esaa();
    c.args(["replay", "--set", "actuators=1", "--stop", "0.01"])
        .arg(&schedule);
    let o = bounded(c, Duration::from_secs(120));
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("line 200002"), "{}", stderr(&o));
    for (body, expected) in [
        ("0,0.1\n", "the header is \"0,0.1\""),
        ("a,b\n0,0.1\n", "the header is \"a,b\""),
        ("time,u[1]\n", "line 2: no rows"),
    ] {
        std::fs::write(&schedule, body).unwrap();
        let mut c = esaa();
        c.args(["replay", "--set", "actuators=1", "--stop", "0.01"])
            .arg(&schedule);
        let o = bounded(c, Duration::from_secs(60));
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert!(stderr(&o).contains(expected), "{body:?}: {}", stderr(&o));
    }
}

#[test]
fn phase1_refuses_the_fmu_plants_run_refuses_and_in_process_refuses_a_mapping() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("missing.toml");
    std::fs::write(&missing, "[fmu]\npath = \"nowhere.fmu\"\n").unwrap();
    let junk = dir.path().join("junk.toml");
    std::fs::write(dir.path().join("junk.fmu"), "not a zip").unwrap();
    std::fs::write(&junk, "[fmu]\npath = \"junk.fmu\"\n").unwrap();
    for file in [&missing, &junk] {
        let mut c = esaa();
        c.arg("phase1").arg(file);
        let o = bounded(c, Duration::from_secs(120));
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert!(stderr(&o).contains(".fmu"), "{}", stderr(&o));
    }
    let mapped = dir.path().join("mapped.toml");
    std::fs::write(&mapped, format!("{BASE}[fmu]\noutput = \"y_true\"\n")).unwrap();
    let o = bounded(
        run_cmd(&mapped, &dir.path().join("o")),
        Duration::from_secs(60),
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("fmu.output"), "{}", stderr(&o));
}

/// `fmu` with one more entry: other bytes, the same plant.
fn with_a_note(fmu: &Path) {
    let bytes = std::fs::read(fmu).unwrap();
    let mut zip = zip::ZipArchive::new(std::io::Cursor::new(bytes)).unwrap();
    let mut w = zip::ZipWriter::new(std::fs::File::create(fmu).unwrap());
    for i in 0..zip.len() {
        w.raw_copy_file(zip.by_index(i).unwrap()).unwrap();
    }
    w.start_file(
        "documentation/note.txt",
        zip::write::SimpleFileOptions::default(),
    )
    .unwrap();
    std::io::Write::write_all(&mut w, b"a changed FMU").unwrap();
    w.finish().unwrap();
}

#[test]
fn a_sweep_redoes_the_runs_of_an_fmu_that_changed() {
    let dir = tempfile::tempdir().unwrap();
    // Given through a link, as input files may be (libpython3.X.so is one).
    let fmu = dir.path().join("real.fmu");
    let o = esaa()
        .args(["fmu", "--actuators", "4", "--out"])
        .arg(&fmu)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    symlink(&fmu, dir.path().join("plant.fmu")).unwrap();
    std::fs::write(
        dir.path().join("base.toml"),
        format!("{BASE}[fmu]\npath = \"plant.fmu\"\n"),
    )
    .unwrap();
    let file = dir.path().join("s.toml");
    std::fs::write(
        &file,
        "base = \"base.toml\"\nseeds = 2\n[run]\nin_flight = 2\ncontrollers = 1\n",
    )
    .unwrap();
    let out = dir.path().join("o");
    let cosim = || {
        let mut c = esaa();
        c.arg("sweep").arg(&file).arg("--out").arg(&out);
        bounded(c, Duration::from_secs(300))
    };
    let o = cosim();
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(counts(&o), (0, 2), "{}", stderr(&o));
    let done = std::fs::read_to_string(out.join("runs/r0000/done.json")).unwrap();
    assert!(done.contains("plant.fmu"), "{done}");
    let o = cosim();
    assert_eq!(counts(&o), (2, 0), "{}", stderr(&o));
    with_a_note(&fmu);
    let o = cosim();
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(counts(&o), (0, 2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("an FMU or library changed"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn options_and_axes_are_named_as_given() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    let mut c = esaa();
    c.args([
        "paper",
        "--seeds",
        "2",
        "--in-flight",
        "0",
        "--in-process",
        "--out",
    ])
    .arg(&out);
    let o = bounded(c, Duration::from_secs(60));
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--in-flight: 0"), "{}", stderr(&o));
    let file = dir.path().join("ax.toml");
    std::fs::write(
        &file,
        "base = \"paper-case4\"\n[axes]\nname = [\"a\", \"b\"]\n",
    )
    .unwrap();
    let o = bounded(sweep_cmd(&file, &out), Duration::from_secs(60));
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("axes.name"), "{}", stderr(&o));
}

/// Where the folder fuzz plants things, under `--out` (and one beside it).
const PLACES: [&str; 17] = [
    ".lock",
    "sweep.json",
    "sweep.csv",
    "summary.json",
    "front.md",
    "plots",
    "plots/front.png",
    "plots/mse_true_cm2_vs_controller_R.png",
    "runs",
    "runs/r0000",
    "runs/r0000/done.json",
    "runs/r0000/trace.csv",
    "runs/r0001/metrics.json",
    "runs/.r0000.partial-1-0",
    "runs/thesis.partial",
    "runs/r0001.partial",
    "../.o.partial-1-0",
];

/// The places of [`PLACES`] that are esaa's own output files.
const ESAAS: [&str; 9] = [
    "sweep.json",
    "sweep.csv",
    "summary.json",
    "front.md",
    "plots/front.png",
    "plots/mse_true_cm2_vs_controller_R.png",
    "runs/r0000/done.json",
    "runs/r0000/trace.csv",
    "runs/r0001/metrics.json",
];

/// What the fuzz plants at a place.
#[derive(Clone, Copy, Debug)]
enum Hazard {
    LinkToVictimFolder,
    LinkToVictimFile,
    DanglingLinkIntoVictim,
    Fifo,
    UsersFile,
    UsersFolder,
}

const HAZARDS: [Hazard; 6] = [
    Hazard::LinkToVictimFolder,
    Hazard::LinkToVictimFile,
    Hazard::DanglingLinkIntoVictim,
    Hazard::Fifo,
    Hazard::UsersFile,
    Hazard::UsersFolder,
];

/// Seeded: a finished sweep's folder with symlinks, FIFOs and the user's own files planted in
/// it, rerun. Whatever the exit code, nothing outside `--out` changes (a victim folder beside
/// it keeps its bytes and gains nothing), every file of the user's is still under the sweep's
/// folder, and no case blocks. `ESAA_FUZZ_FOLDERS` cases (default 12), seed `ESAA_FUZZ_SEED`.
#[test]
fn planted_links_fifos_and_files_never_escape_block_or_vanish() {
    use rand::{Rng, SeedableRng};
    let env = |name: &str, default: u64| {
        std::env::var(name)
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(default)
    };
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(env("ESAA_FUZZ_SEED", 32));
    let template = tempfile::tempdir().unwrap();
    let file = sweep_file(template.path(), "s.toml", "0.01, 0.02");
    let finished = template.path().join("o");
    assert!(sweep(&file, &finished).status.success());
    for case in 0..env("ESAA_FUZZ_FOLDERS", 12) {
        let dir = tempfile::tempdir().unwrap();
        let victim = dir.path().join("victim");
        std::fs::create_dir(&victim).unwrap();
        std::fs::write(victim.join("front.png"), "the user's").unwrap();
        std::fs::write(victim.join("sweep.json"), "{}").unwrap();
        let out = dir.path().join("o");
        let copied = Command::new("cp")
            .arg("-a")
            .arg(&finished)
            .arg(&out)
            .status()
            .unwrap();
        assert!(copied.success());
        let mut planted = Vec::new();
        for k in 0..rng.random_range(1..4) {
            let place = PLACES[rng.random_range(0..PLACES.len())];
            let hazard = HAZARDS[rng.random_range(0..HAZARDS.len())];
            let at = out.join(place);
            if std::fs::symlink_metadata(&at).is_ok_and(|m| m.is_dir()) {
                std::fs::rename(&at, dir.path().join(format!("moved-{k}"))).unwrap();
            } else {
                let _ = std::fs::remove_file(&at);
            }
            if let Some(parent) = at.parent() {
                if std::fs::symlink_metadata(parent).is_err() {
                    let _ = std::fs::create_dir_all(parent);
                }
            }
            let mine = format!(
                "the user's {case}-{} at {place} ({hazard:?})",
                planted.len()
            );
            let made = match hazard {
                Hazard::LinkToVictimFolder => symlink(&victim, &at).is_ok(),
                Hazard::LinkToVictimFile => symlink(victim.join("front.png"), &at).is_ok(),
                Hazard::DanglingLinkIntoVictim => symlink(victim.join("new"), &at).is_ok(),
                Hazard::Fifo => try_mkfifo(&at),
                Hazard::UsersFile => std::fs::write(&at, &mine).is_ok(),
                Hazard::UsersFolder => {
                    std::fs::create_dir(&at).is_ok()
                        && std::fs::write(at.join("notes.txt"), &mine).is_ok()
                }
            };
            // A file at one of esaa's own names is esaa's to replace; anything else is the user's.
            let ours = matches!(hazard, Hazard::UsersFile) && ESAAS.contains(&place);
            if made && !ours && matches!(hazard, Hazard::UsersFile | Hazard::UsersFolder) {
                planted.push(mine);
            }
        }
        let before = snapshot(&victim);
        let o = bounded(sweep_cmd(&file, &out), Duration::from_secs(120));
        let code = o.status.code();
        assert!(
            matches!(code, Some(0..=2)),
            "case {case}: {code:?}: {}",
            stderr(&o)
        );
        assert_eq!(snapshot(&victim), before, "case {case}: {}", stderr(&o));
        let kept: Vec<Vec<u8>> = snapshot(dir.path()).into_iter().map(|(_, b)| b).collect();
        for mine in &planted {
            assert!(
                kept.iter().any(|b| b == mine.as_bytes()),
                "case {case}: {mine:?} is gone: {}",
                stderr(&o)
            );
        }
    }
}
