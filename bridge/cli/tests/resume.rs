//! A sweep's folder is trusted only for what it proves: a finished run is recognised by its own
//! content (its scenario, hashed, and the files it wrote), never by its folder name; `--out` is
//! locked while a sweep writes it; what cannot be trusted is redone, and nothing of the user's
//! is deleted. In process, so that each case takes a second.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

mod common;
use common::{counts, stderr};

fn esaa() -> Command {
    Command::new(env!("CARGO_BIN_EXE_esaa"))
}

/// A small sweep file over controller.R with `values`, beside its own base scenario.
fn sweep_file(dir: &Path, name: &str, values: &str) -> PathBuf {
    std::fs::write(
        dir.join("base.toml"),
        "name = \"small\"\nduration = 1.0\n[plant]\nactuators = 4\n[selection]\nactive_time = 0.5\nrest_time = 0.25\nkstar = 2\n",
    )
    .unwrap();
    let file = dir.join(name);
    std::fs::write(
        &file,
        format!("base = \"base.toml\"\n[axes]\n\"controller.R\" = [{values}]\n"),
    )
    .unwrap();
    file
}

fn sweep(file: &Path, out: &Path) -> Output {
    esaa()
        .arg("sweep")
        .arg(file)
        .arg("--out")
        .arg(out)
        .arg("--in-process")
        .output()
        .unwrap()
}

#[test]
fn a_sweep_does_not_adopt_another_sweeps_runs() {
    let dir = tempfile::tempdir().unwrap();
    let a = sweep_file(dir.path(), "a.toml", "0.01, 0.02");
    let c = sweep_file(dir.path(), "c.toml", "1.0, 2.0");
    let out = dir.path().join("o");
    let o = sweep(&a, &out);
    assert!(o.status.success(), "{}", stderr(&o));
    let theirs = std::fs::read_to_string(out.join("runs/r0000/scenario.toml")).unwrap();
    std::fs::remove_file(out.join("sweep.json")).unwrap();
    let o = sweep(&c, &out);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("r0000"), "{}", stderr(&o));
    // Nothing of the first sweep was touched.
    let now = std::fs::read_to_string(out.join("runs/r0000/scenario.toml")).unwrap();
    assert_eq!(now, theirs);
    assert!(out.join("runs/r0001/metrics.json").is_file());
}

#[test]
fn two_identical_sweeps_at_once_compute_each_run_once() {
    let dir = tempfile::tempdir().unwrap();
    let file = sweep_file(dir.path(), "s.toml", "0.01, 0.02, 0.05, 0.1");
    let out = dir.path().join("o");
    let start = || {
        esaa()
            .arg("sweep")
            .arg(&file)
            .arg("--out")
            .arg(&out)
            .arg("--in-process")
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    };
    let (first, second) = (start(), start());
    let (first, second) = (
        first.wait_with_output().unwrap(),
        second.wait_with_output().unwrap(),
    );
    assert!(first.status.success(), "{}", stderr(&first));
    assert!(second.status.success(), "{}", stderr(&second));
    let (a, b) = (counts(&first), counts(&second));
    assert_eq!(
        a.1 + b.1,
        4,
        "{a:?} {b:?}: {} / {}",
        stderr(&first),
        stderr(&second)
    );
}

#[test]
fn resume_heals_what_it_can_and_deletes_nothing_of_the_users() {
    let dir = tempfile::tempdir().unwrap();
    let file = sweep_file(dir.path(), "s.toml", "0.01, 0.02, 0.05, 0.1");
    let out = dir.path().join("o");
    let o = sweep(&file, &out);
    assert!(o.status.success(), "{}", stderr(&o));
    let runs = out.join("runs");
    let golden = std::fs::read_to_string(runs.join("r0000/metrics.json")).unwrap();
    // r0000: metrics.json truncated; r0001: trace.csv deleted; r0002: a folder without
    // metrics, holding a note of the user's; a note of the user's beside the runs.
    let m = runs.join("r0000/metrics.json");
    std::fs::write(&m, &golden[..golden.len() / 2]).unwrap();
    std::fs::remove_file(runs.join("r0001/trace.csv")).unwrap();
    std::fs::remove_dir_all(runs.join("r0002")).unwrap();
    std::fs::create_dir(runs.join("r0002")).unwrap();
    std::fs::write(runs.join("r0002/mine.txt"), "my notes").unwrap();
    std::fs::write(runs.join("notes.txt"), "keep me").unwrap();
    let o = sweep(&file, &out);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(counts(&o), (1, 3), "{}", stderr(&o));
    // Redone, to the same numbers (in process, seeded).
    let mse = |text: &str| -> f64 {
        let v: serde_json::Value = serde_json::from_str(text).unwrap();
        v["mse_true_cm2"].as_f64().unwrap()
    };
    assert_eq!(mse(&std::fs::read_to_string(&m).unwrap()), mse(&golden));
    assert!(runs.join("r0001/trace.csv").is_file());
    assert!(runs.join("r0002/metrics.json").is_file());
    // The user's files are still there, somewhere under runs/, and the sweep said where.
    assert_eq!(
        std::fs::read_to_string(runs.join("notes.txt")).unwrap(),
        "keep me"
    );
    let kept: Vec<PathBuf> = std::fs::read_dir(&runs)
        .unwrap()
        .filter_map(|e| Some(e.ok()?.path().join("mine.txt")))
        .filter(|p| p.is_file())
        .collect();
    assert_eq!(kept.len(), 1, "{}", stderr(&o));
    assert!(stderr(&o).contains("r0002"), "{}", stderr(&o));
    // And a third time, everything is finished.
    let o = sweep(&file, &out);
    assert_eq!(counts(&o), (4, 0), "{}", stderr(&o));
}
