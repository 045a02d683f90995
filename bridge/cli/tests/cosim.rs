//! The co-simulation equals the in-process loop: the esaa binary as master (plant FMU) and as
//! controller service, separate processes over loopback TCP; one run, many at once, a sweep.

mod common;
use common::cosim::*;

#[test]
fn cosimulated_paper_cases_equal_the_in_process_loop() {
    let dir = tempfile::tempdir().unwrap();
    let mut runs = vec![];
    for i in 1..=5 {
        runs.push((format!("paper-case{i}"), false));
    }
    runs.push(("paper-case4".into(), true)); // noise on: the same seed gives the same trace
                                             // The thermal mode's gains change every 0.1 s with the temperatures its commands predict:
                                             // the same gains on either side of the wire.
    runs.push(("thermal".into(), true));
    for (i, noise) in runs {
        let file = scenario(dir.path(), &i, 2.0, noise);
        let (a, b) = (
            dir.path().join(format!("in{i}{noise}")),
            dir.path().join(format!("co{i}{noise}")),
        );
        check(
            &esaa()
                .args(["run", "--in-process"])
                .arg(&file)
                .arg("--out")
                .arg(&a)
                .output()
                .unwrap(),
        );
        check(
            &esaa()
                .arg("run")
                .arg(&file)
                .arg("--out")
                .arg(&b)
                .output()
                .unwrap(),
        );
        let d = max_difference(&trace(&a), &trace(&b));
        assert!(d <= 1e-9, "case {i} noise {noise}: traces differ by {d:e}");
    }
}

#[test]
fn the_thermal_mode_beyond_fifty_actuators_over_the_wire_equals_the_in_process_loop() {
    // n = 60 was refused while the re-solve ran inside the tick; now it runs beside the run,
    // its gain in effect one period later on both sides. A re-solve takes about 35 ms here,
    // and each has 0.5 s of real time.
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(scenario(dir.path(), "thermal", 3.0, true)).unwrap();
    let mut s: toml::Value = toml::from_str(&text).unwrap();
    s["plant"]["actuators"] = 60.into();
    s["selection"]["reweight_period"] = 0.5.into();
    let file = dir.path().join("thermal-60.toml");
    std::fs::write(&file, toml::to_string(&s).unwrap()).unwrap();
    let (a, b) = (dir.path().join("in"), dir.path().join("co"));
    for (out, extra) in [(&a, &["--in-process"][..]), (&b, &[][..])] {
        check(
            &esaa()
                .arg("run")
                .args(extra)
                .arg(&file)
                .arg("--out")
                .arg(out)
                .output()
                .unwrap(),
        );
    }
    let (ta, tb) = (trace(&a), trace(&b));
    let d = max_difference(&ta, &tb);
    assert!(d <= 1e-9, "thermal n = 60: traces differ by {d:e}");
    // The weights did change the gain: the run differs from full actuation.
    s["selection"]["mode"] = "full".into();
    std::fs::write(&file, toml::to_string(&s).unwrap()).unwrap();
    let full = dir.path().join("full");
    check(
        &esaa()
            .args(["run", "--in-process"])
            .arg(&file)
            .arg("--out")
            .arg(&full)
            .output()
            .unwrap(),
    );
    assert!(
        max_difference(&ta, &trace(&full)) > 1e-6,
        "the thermal run is full actuation"
    );
}

#[test]
fn three_controllers_serve_six_concurrent_masters_each_equal_to_in_process() {
    let dir = tempfile::tempdir().unwrap();
    let a = Peer::start(&["--capacity", "2", "--name", "ctl-a"]);
    let b = esaa()
        .args([
            "controller",
            "--connect",
            &a.endpoint,
            "--capacity",
            "2",
            "--name",
            "ctl-b",
            "--quiet",
        ])
        .spawn()
        .unwrap();
    let c = esaa()
        .args([
            "controller",
            "--connect",
            &a.endpoint,
            "--capacity",
            "2",
            "--name",
            "ctl-c",
            "--quiet",
        ])
        .spawn()
        .unwrap();
    let _reap = (Reap(b), Reap(c));
    // Every controller up before the masters come (the masters would wait for them anyway).
    Raw::connect(&a.endpoint).controllers(3);
    let files: Vec<PathBuf> = (0..6)
        .map(|i| {
            let f = case(dir.path(), [1, 2, 3, 4, 5, 4][i], 1.0, i % 2 == 0);
            let g = dir.path().join(format!("m{i}.toml"));
            std::fs::copy(&f, &g).unwrap();
            g
        })
        .collect();
    let masters: Vec<(usize, Child)> = files
        .iter()
        .enumerate()
        .map(|(i, f)| {
            (
                i,
                master(f, &a.endpoint, &dir.path().join(format!("co{i}")), &[]),
            )
        })
        .collect();
    for (i, m) in masters {
        check(&m.wait_with_output().unwrap());
        let inproc = dir.path().join(format!("in{i}"));
        check(
            &esaa()
                .args(["run", "--in-process"])
                .arg(&files[i])
                .arg("--out")
                .arg(&inproc)
                .output()
                .unwrap(),
        );
        let d = max_difference(&trace(&inproc), &trace(&dir.path().join(format!("co{i}"))));
        assert!(d <= 1e-9, "master {i} differs by {d:e}");
    }
    let log = a.log();
    assert!(log.contains("controller ctl-a waiting"), "{log}");
}

#[test]
fn a_controller_without_lanes_serves_a_sweep_on_the_runs_own_keys() {
    let dir = tempfile::tempdir().unwrap();
    let (endpoint, old) = laneless_controller(3);
    sweep_equal_to_in_process(dir.path(), &short_sweep(dir.path(), 3), &endpoint, 3);
    old.join().unwrap();
}

/// A controller that refuses a run with `budget` (here: a budget of 1 ms) may be loaded rather
/// than the run too heavy: the master offers the run to the next controller, which plans it.
/// Controller b is busy (capacity 1, taken) until a has refused, so that a is asked whatever
/// order the master learns of them in.
#[test]
fn a_run_refused_for_its_budget_moves_on_to_another_controller() {
    let dir = tempfile::tempdir().unwrap();
    let b = Peer::start(&["--name", "b", "--capacity", "1", "--quiet"]);
    let mut raw = Raw::connect(&b.endpoint);
    raw.controllers(1);
    assert!(matches!(
        raw.start("b", "occupy", &short(0)),
        Message::Ready { .. }
    ));
    let a = Peer::start(&[
        "--name",
        "a",
        "--plan-budget",
        "0.001",
        "--connect",
        &b.endpoint,
    ]);
    raw.controllers(2);
    let file = case(dir.path(), 4, 1.0, false);
    let co = dir.path().join("co");
    let run = master(&file, &a.endpoint, &co, &[]);
    a.wait_for("cannot plan");
    // b is free again once the run that held it has lost its master.
    raw.tokens.clear();
    check(&run.wait_with_output().unwrap());
    let inproc = in_process(dir.path(), &file, "moved");
    assert!(max_difference(&trace(&inproc), &trace(&co)) <= 1e-9);
}

#[test]
fn a_sealed_stop_ends_the_run_and_frees_its_capacity_at_once() {
    // fmi2Terminate of the controller FMU sends it, while its session and token live on: the
    // controller's capacity must not wait for the token or the idle timeout.
    // Never idle within the test: only the stop can end the first run.
    let peer = Peer::start(&["--capacity", "1", "--idle-timeout", "100000"]);
    let mut raw = Raw::connect(&peer.endpoint);
    let cid = raw.controller();
    let mut s = short(3);
    s.duration = 1.0;
    assert!(matches!(
        raw.start(&cid, "first", &s),
        Message::Ready { .. }
    ));
    raw.measure("first", 0);
    assert!(matches!(
        raw.next(PATIENCE),
        Some(Message::Command { step: 0, .. })
    ));
    // A stop under a stranger's key changes nothing: the controller stays busy.
    let stop = |run: &str| Message::Stop {
        v: VERSION,
        run: run.into(),
    };
    raw.put(
        &protocol::to_controller("default", "first"),
        forged("first", 1, &stop("first")),
    );
    let (code, _) = refusal(raw.start(&cid, "second", &s));
    assert_eq!(code, protocol::ErrorCode::Busy);
    // The run's own stop ends it, and the next start is served, the first run's token still held.
    raw.send(&stop("first"));
    peer.wait_for("run first (paper-case4): stopped by its master at step 1 of 1000");
    assert!(matches!(
        raw.start(&cid, "third", &s),
        Message::Ready { .. }
    ));
}
