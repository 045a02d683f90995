//! `esaa sweep` through a zenoh router with two controller processes: a controller and then the
//! sweep itself are killed midway; a rerun completes it. Every run is there once and equals its
//! single run in process.

use std::path::Path;
use std::process::Stdio;
use std::time::Duration;

mod common;
use common::{esaa, root, wait_for, Logged, Reap};

/// Runs with a complete folder: sealed (done.json) and in place. A run is written into a hidden
/// staging folder beside its own and renamed; counting the staging folder too made this test
/// count a run the kill then lost (1 in a few runs under load).
fn finished(out: &Path) -> usize {
    std::fs::read_dir(out.join("runs"))
        .map(|d| {
            d.filter_map(Result::ok)
                .filter(|e| !e.file_name().to_string_lossy().starts_with('.'))
                .filter(|e| e.path().join("done.json").is_file())
                .count()
        })
        .unwrap_or(0)
}

fn number(v: &serde_json::Value, key: &str) -> f64 {
    v[key].as_f64().unwrap_or_else(|| panic!("{key} in {v}"))
}

#[test]
fn killed_controller_and_sweep_lose_nothing_and_a_rerun_completes() {
    let dir = tempfile::tempdir().unwrap();
    let router = Logged::spawn(esaa().args(["router", "--listen", "tcp/127.0.0.1:0"]));
    let router_at = router.endpoint("tcp");
    // Masters and controllers as the router's clients: they reach each other only through it.
    let client = format!("{}/docs/secure/peer.json5", root().display());
    let via = ["--zenoh-config", &client, "--connect", &router_at];
    let controller = |name: &str| {
        Reap(
            esaa()
                .args(["controller", "--name", name, "--quiet"])
                .args(via)
                .stderr(Stdio::null())
                .spawn()
                .unwrap(),
        )
    };
    let mut doomed = controller("doomed");
    let _steady = controller("steady");

    let file = dir.path().join("sweep.toml");
    std::fs::write(
        &file,
        "base = \"paper-case4\"\nseeds = 6\n[axes]\nduration = [1.5]\n\"selection.beta\" = [0.004, 0.02]\n[run]\nin_flight = 2\nretries = 3\n",
    )
    .unwrap();
    let out = dir.path().join("out");
    let sweep = || {
        let mut c = esaa();
        c.arg("sweep")
            .arg(&file)
            .arg("--out")
            .arg(&out)
            .args(via)
            .stdout(Stdio::null())
            .stderr(Stdio::piped());
        c
    };
    let total = 12;

    let mut first = Reap(sweep().spawn().unwrap());
    wait_for("two runs", Duration::from_secs(120), || finished(&out) >= 2);
    doomed.0.kill().unwrap();
    wait_for("six runs", Duration::from_secs(120), || finished(&out) >= 6);
    first.0.kill().unwrap();
    first.0.wait().unwrap();
    let before = finished(&out);
    assert!(before < total, "the sweep ended before it was killed");

    let rerun = sweep().output().unwrap();
    let log = String::from_utf8_lossy(&rerun.stderr);
    assert!(rerun.status.success(), "{log}");
    assert!(
        log.contains(&format!("{total} runs: {before} finished before")),
        "{log}"
    );

    // Every run once, no partial folder left, each equal to its single run in process.
    let names: Vec<String> = std::fs::read_dir(out.join("runs"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names.len(), total, "{names:?}");
    let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    assert_eq!(csv.lines().filter(|l| l.contains(",done,")).count(), total);
    for name in names {
        let run = out.join("runs").join(&name);
        let single = dir.path().join("single").join(&name);
        let o = esaa()
            .arg("run")
            .arg(run.join("scenario.toml"))
            .arg("--in-process")
            .arg("--out")
            .arg(&single)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let read = |d: &Path| -> serde_json::Value {
            serde_json::from_str(&std::fs::read_to_string(d.join("metrics.json")).unwrap()).unwrap()
        };
        let (a, b) = (read(&run), read(&single));
        for key in ["mse_est_cm2", "mse_true_cm2", "peak_temperature", "u_rms"] {
            let (x, y) = (number(&a, key), number(&b, key));
            assert!((x - y).abs() <= 1e-12 * y.abs(), "{name} {key}: {x} vs {y}");
        }
        assert_eq!(a["steps"], b["steps"], "{name}");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let groups = summary.as_array().unwrap();
    assert_eq!(groups.len(), 2, "one group per beta");
    for g in groups {
        assert_eq!(g["runs"], 6);
        let mse = &g["metrics"]["mse_true_cm2"];
        let (lo, mean, hi) = (
            mse["ci95"][0].as_f64().unwrap(),
            number(mse, "mean"),
            mse["ci95"][1].as_f64().unwrap(),
        );
        assert!(lo < mean && mean < hi, "{mse}");
    }
    assert!(out.join("plots/mse_vs_peak_temperature.png").is_file());
}

#[test]
fn a_bad_sweep_file_is_refused_naming_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        ("base = \"paper-case4\"\n[axes]\n\"selection.beta\" = [-1.0]\n", "selection.beta"),
        ("base = \"paper-case4\"\n[axes]\n\"plant.nonsense\" = [1]\n", "nonsense"),
        ("base = \"nowhere.toml\"\n", "base"),
        ("base = \"paper-case4\"\n[run]\nin_flight = 0\n", "run.in_flight"),
        (
            "base = \"paper-case4\"\nseeds = 1000\n[axes]\n\"selection.beta\" = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.1]\n",
            "at most",
        ),
        (
            "base = \"paper-case4\"\ncombine = \"list\"\n[axes]\nduration = [1.0, 2.0]\n\"plant.seed\" = [1]\n",
            "list",
        ),
    ];
    for (i, (text, field)) in cases.iter().enumerate() {
        let file = dir.path().join(format!("bad{i}.toml"));
        std::fs::write(&file, text).unwrap();
        let o = esaa()
            .arg("sweep")
            .arg(&file)
            .arg("--out")
            .arg(dir.path().join("out"))
            .arg("--in-process")
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{text}: {err}");
        assert!(
            err.contains(&format!("bad{i}.toml")) && err.contains(field),
            "{err}"
        );
    }
    // Nothing was run or written.
    assert!(!dir.path().join("out").exists());
}

#[test]
fn a_failed_run_is_reported_on_stderr_without_a_terminal() {
    // No controller answers to that id: each attempt fails. The output is a pipe, where a
    // progress bar is hidden; the failure must still be said.
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("sweep.toml");
    std::fs::write(
        &file,
        "base = \"paper-case4\"\n[axes]\nduration = [0.01]\n[run]\nretries = 1\ncontrollers = 1\n",
    )
    .unwrap();
    let o = esaa()
        .arg("sweep")
        .arg(&file)
        .arg("--out")
        .arg(dir.path().join("out"))
        .args(["--controller", "nobody", "--controller-timeout", "0.5"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("attempt 1 failed, retrying"), "{err}");
    assert!(err.contains("failed after 2 attempts"), "{err}");
    assert!(err.contains("controller \"nobody\""), "{err}");
}

/// sweep.csv and summary.json without the figures that time a run (wall time), which differ
/// from one execution to the next.
fn untimed(out: &Path) -> (Vec<String>, serde_json::Value) {
    let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let timed: Vec<usize> = (0..header.len())
        .filter(|&i| header[i].ends_with("time_s"))
        .collect();
    assert!(!timed.is_empty(), "{header:?}");
    let rows = csv
        .lines()
        .map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            let kept: Vec<&str> = (0..cells.len())
                .filter(|i| !timed.contains(i))
                .map(|i| cells[i])
                .collect();
            kept.join(",")
        })
        .collect();
    let mut summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    for g in summary.as_array_mut().unwrap() {
        let metrics = g["metrics"].as_object_mut().unwrap();
        metrics.retain(|k, _| !k.ends_with("time_s"));
    }
    (rows, summary)
}

#[test]
fn three_shards_merged_are_the_unsharded_sweep() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("s.toml");
    std::fs::write(
        &file,
        "base = \"paper-case4\"\nseeds = 2\n[axes]\n\"duration\" = [0.3]\n\
         \"selection.mode\" = [\"full\", \"thermal\"]\n",
    )
    .unwrap();
    let sweep = |out: &Path, extra: &[&std::ffi::OsStr]| {
        let o = esaa()
            .arg("sweep")
            .arg(&file)
            .arg("--in-process")
            .arg("--out")
            .arg(out)
            .args(extra)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        o
    };
    let whole = dir.path().join("whole");
    sweep(&whole, &[]);
    let shares: Vec<_> = (1..=3)
        .map(|k| dir.path().join(format!("share{k}")))
        .collect();
    for (k, share) in shares.iter().enumerate() {
        sweep(
            share,
            &["--shard".as_ref(), format!("{}/3", k + 1).as_ref()],
        );
    }
    let counted: usize = shares
        .iter()
        .map(|s| std::fs::read_dir(s.join("runs")).unwrap().count())
        .sum();
    assert_eq!(counted, 4, "every run in exactly one share");
    let merged = dir.path().join("merged");
    let mut args: Vec<&std::ffi::OsStr> = Vec::new();
    for share in &shares {
        args.extend(["--merge".as_ref(), share.as_os_str()]);
    }
    let o = sweep(&merged, &args);
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("4 taken from 3 folders"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(untimed(&merged), untimed(&whole));
    let front = |d: &Path| std::fs::read_to_string(d.join("front.md")).unwrap();
    assert_eq!(front(&merged), front(&whole));
    // A merge missing a share says which runs it lacks, and fails after writing the tables.
    let partial = dir.path().join("partial");
    let o = esaa()
        .arg("sweep")
        .arg(&file)
        .arg("--out")
        .arg(&partial)
        .arg("--merge")
        .arg(&shares[0])
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(String::from_utf8_lossy(&o.stderr).contains("finished in none"));
    assert!(partial.join("sweep.csv").is_file());
}
