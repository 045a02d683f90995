//! The ends come and go: a controller killed or late, a master killed, a heavy plan beside a
//! light run; each is noticed and the trace kept.

mod common;
use common::cosim::*;

#[test]
fn a_killed_controller_is_detected_by_its_token_and_the_trace_is_kept() {
    let dir = tempfile::tempdir().unwrap();
    let file = case(dir.path(), 2, 30.0, true);
    let mut peer = Peer::start(&[]);
    let out = dir.path().join("out");
    let m = master(&file, &peer.endpoint, &out, &[]);
    // Killed once it steps: noticed by its liveliness token, not by the command timeout (the
    // message says which; how soon is the token's lease, a benchmark's matter, not a test's).
    peer.wait_for("stepping");
    peer.kill();
    let o = m.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("the controller went away"), "{stderr}");
    let text = std::fs::read_to_string(out.join("trace.csv")).unwrap();
    assert!(text.starts_with("t,y,y_ref"), "{text:.80}");
    let rows = trace(&out);
    assert!(rows.len() < 30_000, "{} rows kept", rows.len());
}

#[test]
fn a_late_controller_is_waited_for() {
    let dir = tempfile::tempdir().unwrap();
    let file = case(dir.path(), 1, 1.0, false);
    let out = dir.path().join("out");
    // The master listens and waits; the controller comes once it is listening.
    let mut m = Logged::spawn(
        esaa()
            .arg("run")
            .arg(&file)
            .args(["--listen", "tcp/127.0.0.1:0", "--out"])
            .arg(&out),
    );
    let endpoint = m.endpoint("tcp");
    let peer = esaa()
        .args([
            "controller",
            "--connect",
            &endpoint,
            "--runs",
            "1",
            "--quiet",
        ])
        .spawn()
        .unwrap();
    let status = m.child().wait().unwrap();
    assert!(status.success(), "{}", m.log());
    let mut peer = peer;
    assert!(peer.wait().unwrap().success());
    assert_eq!(trace(&out).len(), 1000);
}

#[test]
fn a_dead_master_is_noticed_and_the_controller_serves_the_next_run() {
    let dir = tempfile::tempdir().unwrap();
    let long = case(dir.path(), 2, 30.0, true);
    let short = case(dir.path(), 1, 1.0, false);
    let peer = Peer::start(&[]);
    let mut m = master(&long, &peer.endpoint, &dir.path().join("a"), &[]);
    peer.wait_for("stepping");
    m.kill().unwrap();
    m.wait().unwrap();
    peer.wait_for("the master went away");
    let o = master(&short, &peer.endpoint, &dir.path().join("b"), &[])
        .wait_with_output()
        .unwrap();
    check(&o);
    // The peer ends a run when its master's token goes, after the master has exited.
    peer.wait_for("finished after 1000 steps");
    let log = peer.log();
    assert!(log.contains("the master went away"), "{log}");
}

#[test]
fn a_heavy_plan_neither_delays_another_run_nor_outlives_its_budget() {
    let dir = tempfile::tempdir().unwrap();
    let peer = Peer::start(&["--plan-budget", "5"]);
    let mut raw = Raw::connect(&peer.endpoint);
    let cid = raw.controller();
    // 200 actuators: valid, and most of a minute of Phase 1 on two cores, far past the budget
    // of 5 s. Its answer comes later.
    let mut heavy = paper_case(3);
    heavy.plant.actuators = 200;
    heavy.selection.kstar = None;
    let heavy_run = "heavy";
    raw.hold(heavy_run);
    let start = raw.start_message(&cid, heavy_run, &heavy, None);
    raw.put(&protocol::controller_start("default", &cid), start.encode());
    assert!(matches!(raw.next(PATIENCE), Some(Message::Accepted { .. })));
    peer.wait_for("run heavy (paper-case4): planning");
    // Meanwhile an honest run is planned and served to the end, equal to the in-process run.
    let file = case(dir.path(), 4, 2.0, false);
    assert!(equal_to_in_process(dir.path(), &file, &peer.endpoint, "honest") <= 1e-9);
    let (code, message) = refusal(raw.next(Duration::from_secs(60)).expect("the heavy answer"));
    assert_eq!(code, protocol::ErrorCode::Budget, "{message}");
    raw.tokens.clear();
    // Logged once the master's token has gone, after the master exited.
    peer.wait_for("finished after 2000 steps");
}

/// Finding 4 of the run-security issue: one tokenless 200-actuator start held the shared rayon
/// pool, and an honest n = 10 plan (0.18 s alone) was refused `cannot_plan` after 138 s; 16 such
/// starts filled the capacity. Now a start whose master holds no token is never planned (nor
/// answered), and a heavy plan whose master does hold one runs on a pool of its own: an honest
/// run beside 16 tokenless heavy starts and one planned heavy start is served and equals the
/// in-process run.
#[test]
fn heavy_starts_neither_fill_the_capacity_nor_starve_an_honest_plan() {
    let dir = tempfile::tempdir().unwrap();
    let peer = Peer::start(&["--plan-budget", "60"]);
    let mut raw = Raw::connect(&peer.endpoint);
    let cid = raw.controller();
    let mut heavy = paper_case(3);
    heavy.plant.actuators = 200;
    heavy.selection.kstar = None;
    for i in 0..16 {
        let start = raw.start_message(&cid, &format!("tokenless{i}"), &heavy, None);
        raw.put(&protocol::controller_start("default", &cid), start.encode());
    }
    raw.hold("held");
    let start = raw.start_message(&cid, "held", &heavy, None);
    raw.put(&protocol::controller_start("default", &cid), start.encode());
    peer.wait_for("run held (paper-case4): planning");
    let file = case(dir.path(), 4, 2.0, false);
    assert!(equal_to_in_process(dir.path(), &file, &peer.endpoint, "honest") <= 1e-9);
    let metrics = std::fs::read_to_string(dir.path().join("co-honest/metrics.json")).unwrap();
    let plan_s =
        serde_json::from_str::<serde_json::Value>(&metrics).unwrap()["plan_time_s"].clone();
    eprintln!("honest plan beside the heavy starts: {plan_s} s");
    raw.tokens.clear();
    let log = peer.log();
    // (Dropped unanswered after a while, the tokenless starts are logged as ignored.)
    assert!(
        !log.lines()
            .any(|l| l.contains("run tokenless") && l.contains("planning")),
        "a tokenless start was planned: {log}"
    );
}
