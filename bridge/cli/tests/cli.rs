//! The `esaa` command: outputs on disk, Phase 1 JSON, and clear errors on bad input.
// This test drives a C ABI (or the OS) directly; each unsafe block says why it is sound.
#![allow(unsafe_code)]

use std::os::unix::fs::FileTypeExt;
use std::path::Path;
use std::process::{Command, Output};

fn esaa(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_esaa"))
        .args(args)
        .output()
        .unwrap()
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}

/// Runs `esaa args`, which must refuse as bad input (exit 2) with a message holding every one
/// of `expected`; returns the message.
fn refused(args: &[&str], expected: &[&str]) -> String {
    let o = esaa(args);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    for e in expected {
        assert!(err.contains(e), "{args:?}: no {e:?} in {err}");
    }
    err
}

#[test]
fn run_writes_trace_metrics_and_plots() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(
        dir.path(),
        "short.toml",
        "name = \"short\"\nduration = 12.0\n[reference]\nkind = \"sinusoid\"\n",
    );
    let out = dir.path().join("out");
    let o = esaa(&["run", &file, "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(out.join("trace.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(header.starts_with("t,y,y_ref,y_true,y_hat,u1,"), "{header}");
    assert!(header.ends_with(",T10"));
    assert_eq!(csv.lines().count(), 12_001);
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    for key in [
        "mse_est_cm2",
        "mse_true_cm2",
        "peak_temperature",
        "mean_temperature",
        "u_rms",
        "kstar",
        "sets",
        "wall_time_s",
    ] {
        assert!(m.get(key).is_some(), "metrics.json lacks {key}");
    }
    let first = &m["sets"][0];
    assert_eq!(first["t_on"], 0.0);
    assert!(first["set"]
        .as_array()
        .unwrap()
        .iter()
        .all(|v| (1..=10).contains(&v.as_u64().unwrap())));
    for png in [
        "tracking.png",
        "effort.png",
        "activation.png",
        "temperature.png",
    ] {
        let bytes = std::fs::read(out.join(png)).unwrap();
        assert_eq!(&bytes[1..4], b"PNG", "{png}");
    }
}

#[test]
fn phase1_prints_the_documented_json() {
    let o = esaa(&[
        "phase1",
        &esaa_testkit::root()
            .join("scenarios/paper-case1.toml")
            .to_string_lossy(),
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["kstar"], 3);
    // Case 1 stops after k = 4 of 5: the floor proves k = 5 cannot win.
    let steps = v["steps"].as_array().unwrap();
    assert_eq!(steps.len(), 4);
    assert!(v["floor"].as_f64().unwrap() > 0.0);
    assert_eq!(steps[0]["k"], 1);
    assert_eq!(steps[0]["set"], serde_json::json!([10]));
    assert!(steps[2]["total"].as_f64().unwrap() > 0.0);
}

#[test]
fn bad_input_gets_a_clear_error_and_exit_code() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        ("malformed.toml", "[plant\nk1 = 1", "malformed.toml"),
        ("zero.toml", "[plant]\nactuators = 0", "plant.actuators"),
        ("mass.toml", "[plant]\nm = -2.94e-3", "plant.m"),
        ("nan.toml", "[plant]\nc2 = nan", "plant.c2"),
        ("beta.toml", "[selection]\nbeta = -0.1", "selection.beta"),
        (
            "unknown.toml",
            "[controller]\nQQ = 1",
            "controller.QQ: line",
        ),
        (
            "overlap.toml",
            "[selection]\noverlap_time = 3.0",
            "selection.overlap_time",
        ),
        // Each of these crashed, stalled or exhausted a command before it was bounded.
        (
            "huge.toml",
            "[plant]\nactuators = 4294967296",
            "plant.actuators",
        ),
        (
            "wide.toml",
            "[plant]\nactuators = 100000",
            "plant.actuators",
        ),
        ("long.toml", "duration = 1e12", "duration"),
        ("fine.toml", "dt = 1e-9", "dt"),
        (
            "grid.toml",
            "[plant]\nnoise_step = 1e-12",
            "plant.noise_step",
        ),
        ("escape.toml", "name = \"../../x\"", "name"),
        ("abs.toml", "name = \"/tmp/x\"", "name"),
        (
            "far.toml",
            "[reference]\nkind = \"step\"\namplitude = 1e300",
            "reference.amplitude",
        ),
    ];
    for (name, text, expected) in cases {
        let file = write(dir.path(), name, text);
        // Every command that reads a scenario: the same code and the same message.
        let mut messages = Vec::new();
        for args in [
            vec![
                "run",
                &file,
                "--out",
                dir.path().join("o").to_str().unwrap(),
            ],
            vec![
                "run",
                &file,
                "--in-process",
                "--out",
                dir.path().join("o").to_str().unwrap(),
            ],
            vec!["phase1", &file],
        ] {
            let o = esaa(&args);
            let err = String::from_utf8_lossy(&o.stderr).into_owned();
            assert_eq!(o.status.code(), Some(2), "{name} {args:?}: {err}");
            assert!(err.contains(expected), "{name}: {err}");
            assert!(err.contains(name), "{name}: the file is not named: {err}");
            assert!(err.starts_with("esaa: error: "), "{name}: {err}");
            assert!(!err.contains("panicked"), "{name}: {err}");
            messages.push(err);
        }
        assert!(messages.windows(2).all(|w| w[0] == w[1]), "{messages:?}");
    }
    assert!(!dir.path().join("x").exists() && !Path::new("/tmp/x/metrics.json").exists());
    let o = esaa(&["run", "/nonexistent/x.toml"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("/nonexistent/x.toml"));
}

#[test]
fn fmu_and_replay_refuse_bad_input_clearly() {
    let dir = tempfile::tempdir().unwrap();
    let o = esaa(&[
        "fmu",
        "--actuators",
        "0",
        "--out",
        dir.path().join("x.fmu").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("actuators must be 1..=200, got 0"));
    let o = esaa(&[
        "fmu",
        "--binary",
        "/nonexistent.so",
        "--out",
        dir.path().join("x.fmu").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("/nonexistent.so: no such file"));
    // A target that cannot take the FMU (a folder) is refused as bad input, and neither a
    // partial file nor a change to the folder is left behind.
    let busy = dir.path().join("busy.fmu");
    std::fs::create_dir(&busy).unwrap();
    let o = esaa(&["fmu", "--out", busy.to_str().unwrap()]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(String::from_utf8_lossy(&o.stderr).contains("busy.fmu"));
    let names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(
        !names.iter().any(|n| n.contains("partial")),
        "no half-written FMU is left behind: {names:?}"
    );
    assert!(busy.is_dir() && std::fs::read_dir(&busy).unwrap().next().is_none());
    let schedule = write(
        dir.path(),
        "s.csv",
        // A blank line before the bad row: the line named is still the file's.
        "time,u[1],u[2]\n0.0,0.1,0.2\n\n0.001,oops,0\n",
    );
    let o = esaa(&[
        "replay",
        &schedule,
        "--stop",
        "0.01",
        "--set",
        "actuators=2",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("s.csv: line 4: not a number"), "{err}");
    let o = esaa(&[
        "replay",
        &schedule,
        "--stop",
        "1e300",
        "--set",
        "actuators=2",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("points, at most"));
    let big = dir.path().join("big.toml");
    std::fs::write(&big, format!("# {}\n", "x".repeat(2 << 20))).unwrap();
    let o = esaa(&["phase1", big.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("big.toml: larger than"));
    let o = esaa(&["replay", &schedule, "--stop", "0.01", "--set", "k1=-4"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("parameter k1"));
    let good = write(
        dir.path(),
        "g.csv",
        "time,u[1],u[2]\n0.0,0.1,0.2\n0.0025,0.0,0.3\n",
    );
    let o = esaa(&[
        "replay",
        &good,
        "--stop",
        "0.005",
        "--set",
        "actuators=2",
        "--set",
        "noise=false",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = String::from_utf8(o.stdout).unwrap();
    let times: Vec<&str> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap())
        .collect();
    assert_eq!(
        times,
        ["0.0", "0.001", "0.002", "0.0025", "0.003", "0.004", "0.005"]
    );
}

/// An installed esaa (the binary copied alone, as `cargo install` does) never builds anything:
/// without the plant library it says how to get one; with ESAA_PLANT_LIBRARY it packages.
#[test]
fn an_installed_binary_finds_the_plant_library_or_says_how_to_build_it() {
    let dir = tempfile::tempdir().unwrap();
    let bin = dir.path().join("esaa");
    // Copied by a child process: a copy written here is open for writing while the other tests
    // of this process fork, and a child of theirs still holding it between its fork and its
    // exec makes executing the copy fail with "Text file busy" (ETXTBSY).
    let copied = Command::new("cp")
        .arg(env!("CARGO_BIN_EXE_esaa"))
        .arg(&bin)
        .status()
        .unwrap();
    assert!(copied.success());
    let built = Path::new(env!("CARGO_BIN_EXE_esaa"))
        .parent()
        .unwrap()
        .join("libesaa_plant.so");
    let fmu = dir.path().join("p.fmu");
    let run = |lib: Option<&Path>| {
        let mut c = Command::new(&bin);
        c.args(["fmu", "--out", fmu.to_str().unwrap()])
            .env_remove("ESAA_PLANT_LIBRARY")
            // No cargo to fall back on: nothing in PATH.
            .env("PATH", dir.path());
        if let Some(lib) = lib {
            c.env("ESAA_PLANT_LIBRARY", lib);
        }
        c.output().unwrap()
    };
    let o = run(None);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("cargo build --release"), "{err}");
    assert!(err.contains("ESAA_PLANT_LIBRARY"), "{err}");
    assert!(!fmu.exists());
    let o = run(Some(&built));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(fmu.is_file());
    // And the library beside the binary is found with no variable at all.
    std::fs::copy(&built, dir.path().join("libesaa_plant.so")).unwrap();
    std::fs::remove_file(&fmu).unwrap();
    assert!(run(None).status.success());
    assert!(fmu.is_file());
}

#[test]
fn an_fmu_plant_is_never_silently_replaced_by_esaas_own_in_process() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(
        dir.path(),
        "ext.toml",
        "name = \"ext\"\nduration = 0.1\n[fmu]\npath = \"some.fmu\"\n",
    );
    // A file there, which a sweep hashes as its runs' input before it refuses to run it.
    write(dir.path(), "some.fmu", "not run");
    let sweep = write(dir.path(), "s.toml", "base = \"ext.toml\"\nseeds = 2\n");
    let out = dir.path().join("o");
    for args in [
        vec!["run", &file, "--in-process", "--out", out.to_str().unwrap()],
        vec![
            "sweep",
            &sweep,
            "--in-process",
            "--out",
            out.to_str().unwrap(),
        ],
    ] {
        refused(&args, &["fmu.path", "in-process"]);
    }
    assert!(!out.join("metrics.json").exists());
}

/// Entries of `dir` whose names contain `part`.
fn named(dir: &Path, part: &str) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(part))
        .collect()
}

/// Starts `esaa args` with its own TMPDIR, waits until `ready` holds (or it has exited), sends it
/// SIGINT and returns its exit status.
fn interrupt(
    args: &[&str],
    tmp: &Path,
    mut ready: impl FnMut() -> bool,
) -> std::process::ExitStatus {
    // Killed and reaped if the wait panics.
    let mut reaped = esaa_testkit::Reap::spawn(
        Command::new(env!("CARGO_BIN_EXE_esaa"))
            .args(args)
            .env("TMPDIR", tmp)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null()),
    );
    let child = &mut reaped.0;
    // Polled until it holds or the command ends, within a deadline: never a fixed wait.
    let what = format!("{args:?} to be ready or finish within 120 s");
    let ended = esaa_testkit::poll(what, std::time::Duration::from_secs(120), || {
        match child.try_wait().unwrap() {
            Some(status) => Some(Some(status)),
            None => ready().then_some(None),
        }
    });
    if let Some(status) = ended {
        return status;
    }
    // SAFETY: a signal to our own child, not yet reaped.
    unsafe { libc::kill(child.id() as i32, libc::SIGINT) };
    child.wait().unwrap()
}

#[test]
fn an_interrupted_rerun_leaves_the_previous_results_whole_and_nothing_temporary() {
    let dir = tempfile::tempdir().unwrap();
    let tmp = dir.path().join("tmp");
    std::fs::create_dir(&tmp).unwrap();
    let file = write(
        dir.path(),
        "r.toml",
        "name = \"r\"\nduration = 120.0\n[plant]\nactuators = 2\n[selection]\nkstar = 1\nmode = \"full\"\n",
    );
    let out = dir.path().join("o");
    let o = esaa(&["run", &file, "--in-process", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let before = |name: &str| std::fs::read(out.join(name)).unwrap();
    let (trace, metrics) = (before("trace.csv"), before("metrics.json"));
    let whole = |status: std::process::ExitStatus| {
        // Interrupted: the old results; finished first: the new ones, whole (same trace,
        // seeded). Never a mix, never a staging folder or temporary folder left.
        let now = std::fs::read(out.join("metrics.json")).unwrap();
        assert_eq!(std::fs::read(out.join("trace.csv")).unwrap(), trace);
        if status.code() == Some(130) {
            assert_eq!(now, metrics);
        }
        assert!(
            named(dir.path(), "partial").is_empty(),
            "{:?}",
            named(dir.path(), "")
        );
        assert!(named(&tmp, "").is_empty(), "{:?}", named(&tmp, ""));
    };
    // Interrupted while it writes its results.
    let args = ["run", &file, "--in-process", "--out", out.to_str().unwrap()];
    let status = interrupt(&args, &tmp, || !named(dir.path(), "partial").is_empty());
    whole(status);
    // Interrupted while it co-simulates: the FMU's and the run's temporary folders go too.
    let short = write(
        dir.path(),
        "r.toml",
        "name = \"r\"\nduration = 30.0\n[plant]\nactuators = 2\n[selection]\nkstar = 1\nmode = \"full\"\n",
    );
    let args = ["run", &short, "--out", out.to_str().unwrap()];
    let status = interrupt(&args, &tmp, || !named(&tmp, "esaa-fmu-").is_empty());
    assert_eq!(status.code(), Some(130));
    whole(status);
    // A folder holding files of the user's is never written into.
    std::fs::write(out.join("thesis.tex"), "mine").unwrap();
    let o = esaa(&["run", &file, "--in-process", "--out", out.to_str().unwrap()]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(out.join("thesis.tex").is_file());
}

#[test]
fn a_fifo_as_scenario_schedule_or_sweep_is_refused_not_blocked_on() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("pipe.toml");
    let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
    // SAFETY: mkfifo on a path of our own temporary folder.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
    let f = fifo.to_str().unwrap();
    for args in [
        vec!["run", f],
        vec!["phase1", f],
        vec!["sweep", f],
        vec!["replay", f, "--stop", "1"],
    ] {
        refused(&args, &["not a regular file", "pipe.toml"]);
    }
}

#[test]
fn an_fmus_unpacked_files_stay_as_long_as_an_instance_of_it() {
    // A master keeps the instance, not the opened archive (esaa's own kept only the plant):
    // the FMU's files, its resources among them, must stay until the last instance is gone.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("p.fmu");
    let o = esaa(&["fmu", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let fmu = esaa_fmi::Fmu::open(&out).unwrap_or_else(|e| panic!("{e}"));
    let binary = fmu.binary().to_path_buf();
    let instance = esaa_fmi::Instance::new(&fmu, "kept").unwrap_or_else(|e| panic!("{e}"));
    drop(fmu);
    assert!(binary.is_file(), "the unpacked FMU went with the archive");
    drop(instance);
    assert!(
        !binary.exists(),
        "the unpacked FMU outlived its last instance"
    );
}

#[test]
fn fmu_packaging_is_safe_against_a_second_packager_and_odd_targets() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("same.fmu");
    let start = || {
        Command::new(env!("CARGO_BIN_EXE_esaa"))
            .args(["fmu", "--actuators", "200", "--out", out.to_str().unwrap()])
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap()
    };
    let (a, b) = (start(), start());
    for o in [a.wait_with_output().unwrap(), b.wait_with_output().unwrap()] {
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    // Whole, whichever won: it opens as an FMU.
    let fmu = esaa_fmi::Fmu::open(&out).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(fmu.model_identifier(), "esaa_plant");
    let names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, ["same.fmu"]);
    // A FIFO (or any non-regular file) is refused and left as it is.
    let fifo = dir.path().join("pipe.fmu");
    let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
    // SAFETY: mkfifo on a path of our own temporary folder.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
    let o = esaa(&["fmu", "--out", fifo.to_str().unwrap()]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(std::fs::symlink_metadata(&fifo)
        .unwrap()
        .file_type()
        .is_fifo());
    // A --binary that is not an FMI library is refused.
    let text = write(dir.path(), "lib.so", "not a library");
    let args = ["fmu", "--binary", &text, "--out", out.to_str().unwrap()];
    refused(&args, &["lib.so", "not an FMI 2.0"]);
}

#[test]
fn a_sampled_loop_that_would_diverge_is_refused_the_same_way_in_every_command() {
    let dir = tempfile::tempdir().unwrap();
    // Case 4 at dt = 0.01 planned and diverged (T[10] NaN at 65.7 s).
    let case4 =
        std::fs::read_to_string(esaa_testkit::root().join("scenarios/paper-case4.toml")).unwrap();
    let coarse: String = case4
        .lines()
        .map(|l| {
            if l.starts_with("dt =") {
                "dt = 0.01"
            } else {
                l
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    let file = write(dir.path(), "coarse.toml", &coarse);
    let out = dir.path().join("o");
    let mut reasons = Vec::new();
    for args in [
        vec!["run", &file, "--in-process", "--out", out.to_str().unwrap()],
        vec!["run", &file, "--out", out.to_str().unwrap()],
        vec!["phase1", &file],
    ] {
        let o = esaa(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
        assert!(
            err.contains("cannot plan") && err.contains("sampled closed loop"),
            "{err}"
        );
        assert!(err.contains("coarse.toml"), "{err}");
        // The reason whole: the co-simulation's came cut to "... (140 bytes)".
        assert!(!err.contains("bytes)"), "{err}");
        let reason = err
            .split("sampled closed loop")
            .nth(1)
            .unwrap_or("")
            .to_string();
        reasons.push(reason.trim_end().trim_end_matches('"').to_string());
    }
    assert!(
        reasons[0].len() > 20 && reasons[1].starts_with(&reasons[0]),
        "{reasons:?}"
    );
    assert!(!out.join("trace.csv").exists());
    // Q = 0 never planned: now refused as bad input, in every command alike.
    let q0 = write(
        dir.path(),
        "q0.toml",
        "duration = 1.0\n[controller]\nQ = 0.0\n",
    );
    for args in [vec!["run", &q0, "--in-process"], vec!["phase1", &q0]] {
        refused(&args, &["controller.Q"]);
    }
    // a = 5e-324 turned T NaN at the first steps.
    let a = write(
        dir.path(),
        "a.toml",
        "name = \"a\"\nduration = 1.0\n[plant]\na = 5e-324\n",
    );
    let o = esaa(&["run", &a, "--in-process", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn messages_name_the_field_and_quote_nothing_of_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let typed = write(dir.path(), "typed.toml", "[plant]\nactuators = \"ten\"\n");
    refused(&["phase1", &typed], &["plant.actuators", "line 2"]);
    // A base that is some other file: named, never quoted.
    let secret = write(dir.path(), "secret.txt", "root:x:0:0:the first line\n");
    let sweep = write(dir.path(), "s.toml", &format!("base = {secret:?}\n"));
    let err = refused(&["sweep", &sweep, "--in-process"], &["secret.txt"]);
    assert!(!err.contains("root:x"), "{err}");
    let schedule = write(dir.path(), "u.csv", "time,u[1]\n0,0.1\n");
    for (set, expected) in [("seed=-1", "seed"), ("k1=1\nk2=2", "one TOML value")] {
        let args = [
            "replay",
            &schedule,
            "--stop",
            "0.01",
            "--set",
            "actuators=1",
            "--set",
            set,
        ];
        refused(&args, &[expected]);
    }
}

#[test]
fn every_fmu_section_mistake_is_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = dir.path().join("plant.fmu");
    let o = esaa(&["fmu", "--actuators", "2", "--out", fmu.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for (section, expected) in [
        ("output = \"nope\"", "fmu.output"),
        ("input = \"y\"", "fmu.input"),
        ("temperature = \"T[{i}]x\"", "fmu.temperature"),
        ("preload = [\"/nonexistent/libx.so\"]", "fmu.preload"),
        ("path = \"missing.fmu\"", "missing.fmu"),
    ] {
        let text = format!(
            "name = \"f\"\nduration = 0.1\n[plant]\nactuators = 2\n[selection]\nmode = \"full\"\n[fmu]\npath = \"plant.fmu\"\n{section}\n"
        );
        // A later `path` overrides the first: TOML refuses a duplicate key, so drop it.
        let text = if section.starts_with("path") {
            text.replacen("path = \"plant.fmu\"\n", "", 1)
        } else {
            text
        };
        let file = write(dir.path(), "f.toml", &text);
        let out = dir.path().join("o");
        refused(&["run", &file, "--out", out.to_str().unwrap()], &[expected]);
    }
}

#[test]
fn a_sweep_with_more_axes_than_a_scenario_has_fields_is_refused_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let mut text = String::from("base = \"paper-case4\"\n[axes]\n");
    for i in 0..60_000 {
        text += &format!("\"a{i}\" = [1]\n");
    }
    let file = write(dir.path(), "wide.toml", &text);
    // Refused before any grid is built (building it took minutes: quadratic in the axes).
    refused(&["sweep", &file, "--in-process"], &["60000 axes"]);
}

#[test]
fn a_sweep_whose_claims_cannot_be_written_fails() {
    // claims.json could not be written (here a folder holds its name): the error was printed
    // and the command exited 0. It is now refused before any run, as bad input.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    std::fs::create_dir_all(out.join("claims.json")).unwrap();
    let o = esaa(&[
        "paper",
        "--seeds",
        "2",
        "--in-process",
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("claims.json"), "{err}");
    assert!(!out.join("runs/r0000").exists(), "{err}");
}

#[test]
fn the_controller_fmu_is_packaged_from_its_scenario_and_bad_input_is_refused_clearly() {
    let dir = tempfile::tempdir().unwrap();
    let bad = write(dir.path(), "bad.toml", "name = \"bad\"\nduration = -1.0\n");
    refused(
        &["fmu", "--controller", "--scenario", &bad],
        &["bad.toml", "duration"],
    );
    refused(
        &["fmu", "--controller", "--actuators", "0"],
        &["paper-case4", "plant.actuators"],
    );
    // --scenario and --set belong to the controller FMU.
    refused(&["fmu", "--scenario", &bad], &["--controller"]);
    refused(&["fmu", "--set", "endpoint=x"], &["--controller"]);
    refused(
        &["fmu", "--controller", "--set", "speed=1"],
        &["--set speed", "endpoint, namespace"],
    );
    refused(
        &["fmu", "--controller", "--set", "scenario=x.toml"],
        &["--set scenario"],
    );
    refused(
        &["fmu", "--controller", "--set", "endpoint"],
        &["NAME=VALUE"],
    );
    let xml = dir.path().join("md.xml");
    let o = esaa(&[
        "fmu",
        "--controller",
        "--actuators",
        "25",
        "--description",
        xml.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&xml).unwrap();
    assert!(text.contains(r#"modelIdentifier="esaa_control""#));
    let o = esaa(&[
        "fmu",
        "--controller",
        "--set",
        "endpoint=tls/10.0.0.7:7447",
        "--description",
        xml.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let set = std::fs::read_to_string(&xml).unwrap();
    assert!(
        set.contains(r#"<String start="tls/10.0.0.7:7447"/>"#),
        "{set}"
    );
    assert!(text.contains(r#"name="u[25]""#) && !text.contains(r#"name="u[26]""#));
    let fmu = dir.path().join("c.fmu");
    let o = esaa(&["fmu", "--controller", "--out", fmu.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut zip = zip::ZipArchive::new(std::fs::File::open(&fmu).unwrap()).unwrap();
    for name in [
        "modelDescription.xml",
        "binaries/linux64/esaa_control.so",
        "resources/config.json",
        "resources/scenario.toml",
    ] {
        assert!(zip.by_name(name).is_ok(), "{name}");
    }
}

#[test]
fn an_fmi3_plant_over_zenoh_gives_the_trace_of_the_fmi2_plant() {
    // The importer reads the version from the description; the scenario names the same
    // variables (u[{i}], T[{i}]: elements of FMI 3.0's arrays u and T).
    let dir = tempfile::tempdir().unwrap();
    // The trace of `esaa run` with the plant packaged as FMI `fmi` for `made` actuators, in
    // a scenario of 1 s with `plant` as its [plant] section.
    let trace = |tag: &str, fmi: &str, made: &str, plant: &str| {
        let fmu = dir.path().join(format!("{tag}.fmu"));
        let o = esaa(&[
            "fmu",
            "--fmi",
            fmi,
            "--actuators",
            made,
            "--out",
            fmu.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let text = format!(
            "name = \"{tag}\"\nduration = 1.0\n[plant]\n{plant}\n[fmu]\npath = \"{}\"\n",
            fmu.display()
        );
        let file = write(dir.path(), &format!("{tag}.toml"), &text);
        let out = dir.path().join(tag);
        let o = esaa(&["run", &file, "--out", out.to_str().unwrap()]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        std::fs::read(out.join("trace.csv")).unwrap()
    };
    assert!(
        trace("plant2", "2", "10", "") == trace("plant3", "3", "10", ""),
        "the FMI 3.0 plant's trace differs"
    );
    // The 3.0 plant made for 10, in a scenario of 4 actuators: the master sets its structural
    // parameter `actuators` (a [plant] name) in configuration mode, and the run is the one of
    // the 2.0 plant made for 4.
    let four = "actuators = 4";
    assert!(
        trace("four2", "2", "4", four) == trace("four3", "3", "10", four),
        "the re-sized FMI 3.0 plant's trace differs"
    );
    // An array named whole is not a scalar input.
    let fmu = dir.path().join("plant3.fmu");
    let text = format!(
        "name = \"q\"\nduration = 0.1\n[fmu]\npath = \"{}\"\ninput = \"u\"\n",
        fmu.display()
    );
    let file = write(dir.path(), "q.toml", &text);
    let out = dir.path().join("q");
    refused(
        &["run", &file, "--out", out.to_str().unwrap()],
        &["fmu.input"],
    );
}

#[test]
fn the_predicted_full_actuation_run_is_what_twenty_seeded_runs_average_to() {
    // `esaa predict` computes the expected run; 20 seeds of the same scenario in process
    // average to it: the MSE within three standard errors of their mean, every actuator's peak
    // temperature within 5% (the peak of the mean temperature, where the runs average their
    // peaks: the realised ones are higher by the noise on T, about 1% here).
    let dir = tempfile::tempdir().unwrap();
    let scenario = |seed: u32| {
        format!(
            "name = \"full\"\nduration = 10.0\ndt = 0.001\n[plant]\nactuators = 10\nnoise = true\nseed = {seed}\n\
             [reference]\nkind = \"sinusoid\"\namplitude = 1.0\nfrequency = 0.2\n[controller]\nR = 0.3\n\
             [selection]\nmode = \"full\"\n"
        )
    };
    let file = write(dir.path(), "p.toml", &scenario(1));
    refused(
        &["predict", &file, "--weights", "1,2"],
        &["--weights: 2 values for 10"],
    );
    refused(
        &["predict", &file, "--weights", "1,1,1,1,1,1,1,1,1,0"],
        &["R_10 = 0"],
    );
    let clipped = write(
        dir.path(),
        "c.toml",
        &scenario(1).replace("[plant]\n", "[plant]\nu_max = 3.0\n"),
    );
    let o = esaa(&["predict", &clipped]);
    assert_eq!(
        o.status.code(),
        Some(1),
        "a clipped loop has no exact prediction"
    );
    assert!(String::from_utf8_lossy(&o.stderr).contains("u_max = 3 clips the forces"));
    let o = esaa(&["predict", &file, "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let p: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let (mse, peak) = (p["mse_true_cm2"].as_f64().unwrap(), &p["peak"]);
    let (mut mses, mut peaks) = (Vec::new(), vec![Vec::new(); 10]);
    for seed in 1..=20 {
        let file = write(dir.path(), &format!("s{seed}.toml"), &scenario(seed));
        let out = dir.path().join(format!("o{seed}"));
        let o = esaa(&["run", "--in-process", &file, "--out", out.to_str().unwrap()]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let m: serde_json::Value =
            serde_json::from_slice(&std::fs::read(out.join("metrics.json")).unwrap()).unwrap();
        mses.push(m["mse_true_cm2"].as_f64().unwrap());
        let trace = std::fs::read_to_string(out.join("trace.csv")).unwrap();
        let head: Vec<&str> = trace.lines().next().unwrap().split(',').collect();
        for (i, p) in peaks.iter_mut().enumerate() {
            let col = head
                .iter()
                .position(|h| *h == format!("T{}", i + 1))
                .unwrap();
            let max = trace
                .lines()
                .skip(1)
                .map(|l| l.split(',').nth(col).unwrap().parse::<f64>().unwrap())
                .fold(f64::MIN, f64::max);
            p.push(max);
        }
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let (m, k) = (mean(&mses), mses.len() as f64);
    let se = (mses.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (k - 1.0) / k).sqrt();
    assert!(
        (mse - m).abs() <= 3.0 * se,
        "MSE predicted {mse}, simulated {m} +- {se}"
    );
    for (i, realised) in peaks.iter().enumerate() {
        let (predicted, realised) = (peak[i].as_f64().unwrap(), mean(realised));
        assert!(
            (predicted - realised).abs() <= 0.05 * realised,
            "actuator {}: peak predicted {predicted}, simulated {realised}",
            i + 1
        );
    }
}
