//! The `esaa` command: outputs on disk, Phase 1 JSON, and clear errors on bad input.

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
    let o = esaa(&["phase1", "../scenarios/paper-case1.toml", "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["kstar"], 3);
    let steps = v["steps"].as_array().unwrap();
    assert_eq!(steps.len(), 5);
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
        ("unknown.toml", "[controller]\nQQ = 1", "QQ"),
        ("overlap.toml", "[selection]\noverlap_time = 3.0", "overlap"),
    ];
    for (name, text, expected) in cases {
        let file = write(dir.path(), name, text);
        let o = esaa(&[
            "run",
            &file,
            "--out",
            dir.path().join("o").to_str().unwrap(),
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{name}: {err}");
        assert!(err.contains(expected), "{name}: {err}");
        assert!(err.starts_with("esaa: error: "), "{name}: {err}");
        assert!(!err.contains("panicked"), "{name}: {err}");
    }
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
    assert!(String::from_utf8_lossy(&o.stderr).contains("actuators must be 1..=999, got 0"));
    let o = esaa(&[
        "fmu",
        "--binary",
        "/nonexistent.so",
        "--out",
        dir.path().join("x.fmu").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("/nonexistent.so: no such file"));
    assert!(
        !dir.path().join("x.fmu").exists(),
        "no half-written FMU is left behind"
    );
    let schedule = write(
        dir.path(),
        "s.csv",
        "time,u[1],u[2]\n0.0,0.1,0.2\n0.001,oops,0\n",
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
    assert!(err.contains("s.csv: line 3: not a number"), "{err}");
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
