//! The co-simulation for real: the esaa binary as master (plant FMU) and as controller peer,
//! separate processes talking Zenoh over loopback TCP. Equality with the in-process loop, and
//! the faults: a controller killed, late, a master killed, bad messages.

use esaa_cosim::protocol::{self, Message, PlantInfo, VERSION};
use esaa_cosim::scenario::paper_case;
use esaa_cosim::transport::{self, Event, Network};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};
use zenoh::Wait;

fn esaa() -> Command {
    Command::new(env!("CARGO_BIN_EXE_esaa"))
}

fn check(o: &Output) {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

fn trace(dir: &Path) -> Vec<Vec<f64>> {
    let text = std::fs::read_to_string(dir.join("trace.csv")).unwrap();
    text.lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect()
}

fn max_difference(a: &[Vec<f64>], b: &[Vec<f64>]) -> f64 {
    assert_eq!(a.len(), b.len(), "trace lengths");
    a.iter()
        .zip(b)
        .flat_map(|(x, y)| x.iter().zip(y).map(|(p, q)| (p - q).abs()))
        .fold(0.0, f64::max)
}

/// Paper case `i` (1-based) shortened to `duration`, with noise on or off.
fn case(dir: &Path, i: usize, duration: f64, noise: bool) -> PathBuf {
    let text = std::fs::read_to_string(format!("../scenarios/paper-case{i}.toml")).unwrap();
    let mut s: toml::Value = toml::from_str(&text).unwrap();
    s["duration"] = duration.into();
    s.as_table_mut()
        .unwrap()
        .entry("plant")
        .or_insert(toml::Value::Table(Default::default()))["noise"] = noise.into();
    let path = dir.join(format!("case{i}-{noise}.toml"));
    std::fs::write(&path, toml::to_string(&s).unwrap()).unwrap();
    path
}

#[test]
fn cosimulated_paper_cases_equal_the_in_process_loop() {
    let dir = tempfile::tempdir().unwrap();
    let mut runs = vec![];
    for i in 1..=5 {
        runs.push((i, false));
    }
    runs.push((4, true)); // noise on: the same seed gives the same trace
    for (i, noise) in runs {
        let file = case(dir.path(), i, 2.0, noise);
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

/// A controller peer on a free loopback port, killed when dropped.
struct Peer {
    child: Option<Child>,
    endpoint: String,
    log: std::sync::Arc<std::sync::Mutex<String>>,
}

impl Peer {
    fn start(extra: &[&str]) -> Peer {
        let port = transport::free_loopback_port().unwrap();
        let endpoint = format!("tcp/127.0.0.1:{port}");
        let mut child = esaa()
            .args(["controller", "--listen", &endpoint])
            .args(extra)
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let log = std::sync::Arc::new(std::sync::Mutex::new(String::new()));
        let (stderr, sink) = (child.stderr.take().unwrap(), log.clone());
        std::thread::spawn(move || {
            use std::io::BufRead;
            for line in std::io::BufReader::new(stderr)
                .lines()
                .map_while(Result::ok)
            {
                sink.lock().unwrap().push_str(&(line + "\n"));
            }
        });
        Peer {
            child: Some(child),
            endpoint,
            log,
        }
    }

    /// Waits until the peer has logged `text`.
    fn wait_for(&self, text: &str) {
        let deadline = Instant::now() + Duration::from_secs(60);
        while !self.log.lock().unwrap().contains(text) {
            let log = self.log.lock().unwrap().clone();
            assert!(
                Instant::now() < deadline,
                "the peer never logged {text:?}: {log}"
            );
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    fn kill(&mut self) {
        if let Some(c) = self.child.as_mut() {
            let _ = c.kill();
        }
    }

    /// Stops the peer and returns what it logged.
    fn log(mut self) -> String {
        self.kill();
        let _ = self.child.take().unwrap().wait();
        std::thread::sleep(Duration::from_millis(100));
        let text = self.log.lock().unwrap().clone();
        text
    }
}

impl Drop for Peer {
    fn drop(&mut self) {
        if let Some(mut c) = self.child.take() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

fn master(file: &Path, endpoint: &str, out: &Path, extra: &[&str]) -> Child {
    esaa()
        .arg("run")
        .arg(file)
        .args(["--connect", endpoint, "--out"])
        .arg(out)
        .args(extra)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

#[test]
fn a_killed_controller_is_detected_within_a_second_and_the_trace_is_kept() {
    let dir = tempfile::tempdir().unwrap();
    let file = case(dir.path(), 2, 30.0, true);
    let mut peer = Peer::start(&[]);
    let out = dir.path().join("out");
    let m = master(&file, &peer.endpoint, &out, &[]);
    peer.wait_for("planned");
    std::thread::sleep(Duration::from_millis(1000));
    peer.kill();
    let killed = Instant::now();
    let o = m.wait_with_output().unwrap();
    let noticed = killed.elapsed();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(noticed < Duration::from_millis(1500), "took {noticed:?}");
    assert!(stderr.contains("controller"), "{stderr}");
    let rows = trace(&out);
    assert!(
        !rows.is_empty() && rows.len() < 30_000,
        "{} rows kept",
        rows.len()
    );
}

#[test]
fn a_late_controller_is_waited_for() {
    let dir = tempfile::tempdir().unwrap();
    let file = case(dir.path(), 1, 1.0, false);
    let port = transport::free_loopback_port().unwrap();
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let out = dir.path().join("out");
    // The master listens, the controller connects to it 1.5 s later.
    let m = esaa()
        .arg("run")
        .arg(&file)
        .args(["--listen", &endpoint, "--out"])
        .arg(&out)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(1500));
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
    let o = m.wait_with_output().unwrap();
    check(&o);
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
    peer.wait_for("planned");
    std::thread::sleep(Duration::from_millis(1000));
    m.kill().unwrap();
    m.wait().unwrap();
    std::thread::sleep(Duration::from_millis(500));
    let o = master(&short, &peer.endpoint, &dir.path().join("b"), &[])
        .wait_with_output()
        .unwrap();
    check(&o);
    let log = peer.log();
    assert!(log.contains("the master went away"), "{log}");
    assert!(log.contains("finished after 1000 steps"), "{log}");
}

/// A hand-written peer on the master's side of the protocol, to send what a correct master
/// never would.
struct RawMaster {
    events: mpsc::Receiver<Event>,
    publisher: zenoh::pubsub::Publisher<'static>,
    _subs: (zenoh::pubsub::Subscriber<()>, zenoh::pubsub::Subscriber<()>),
    _session: zenoh::Session,
}

impl RawMaster {
    fn connect(endpoint: &str) -> RawMaster {
        let net = Network {
            connect: vec![endpoint.into()],
            ..Network::default()
        };
        let session = transport::open(&net).unwrap();
        let (tx, events) = mpsc::channel();
        let subs = transport::feed(
            &session,
            &protocol::to_master("default"),
            &protocol::controller_token("default"),
            tx,
        )
        .unwrap();
        let publisher = session
            .declare_publisher(protocol::to_controller("default"))
            .wait()
            .unwrap();
        let m = RawMaster {
            events,
            publisher,
            _subs: subs,
            _session: session,
        };
        loop {
            if let Event::Alive(_) = m.events.recv_timeout(Duration::from_secs(10)).unwrap() {
                return m;
            }
        }
    }

    fn send(&self, bytes: Vec<u8>) {
        self.publisher.put(bytes).wait().unwrap();
    }

    fn reply(&self) -> Message {
        loop {
            match self
                .events
                .recv_timeout(Duration::from_secs(30))
                .expect("a reply")
            {
                Event::Message(bytes) => return Message::decode(&bytes).unwrap(),
                _ => continue,
            }
        }
    }

    fn start(&self, run: &str) {
        let mut s = paper_case(0);
        s.duration = 0.01;
        let plant = PlantInfo {
            actuators: 10,
            dt: s.dt,
            steps: s.steps(),
            model: "raw".into(),
        };
        self.send(
            Message::Start {
                v: VERSION,
                run: run.into(),
                plant,
                scenario: Box::new(s),
            }
            .encode(),
        );
        assert!(matches!(self.reply(), Message::Ready { .. }));
    }
}

fn error_text(m: Message) -> String {
    match m {
        Message::Error { message, .. } => message,
        other => panic!("expected an error, got {other:?}"),
    }
}

#[test]
fn wrong_steps_versions_and_garbage_are_rejected_and_the_controller_lives_on() {
    let peer = Peer::start(&["--quiet"]);
    let raw = RawMaster::connect(&peer.endpoint);
    raw.start("r1");
    raw.send(
        Message::Measurement {
            v: VERSION,
            run: "r1".into(),
            step: 5,
            t: 0.005,
            y: 0.0,
        }
        .encode(),
    );
    assert!(error_text(raw.reply()).contains("measurement for step 5, expected step 0"));
    raw.send(br#"{"type":"stop","v":99,"run":"r1"}"#.to_vec());
    assert!(error_text(raw.reply()).contains("protocol version 99 received"));
    raw.send(b"\x00\x01 not json".to_vec());
    assert!(error_text(raw.reply()).contains("malformed message"));
    // Still serving: a correct run goes through.
    raw.start("r2");
    raw.send(
        Message::Measurement {
            v: VERSION,
            run: "r2".into(),
            step: 0,
            t: 0.0,
            y: 0.0,
        }
        .encode(),
    );
    assert!(matches!(raw.reply(), Message::Command { step: 0, .. }));
}

/// A fake controller: ready at once, then answering every measurement with `answer(run)`; the
/// master's exit code and stderr.
fn master_against_fake(answer: fn(String) -> Vec<u8>) -> (Option<i32>, String) {
    let port = transport::free_loopback_port().unwrap();
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let net = Network {
        listen: vec![endpoint.clone()],
        ..Network::default()
    };
    let session = transport::open(&net).unwrap();
    let _token = session
        .liveliness()
        .declare_token(protocol::controller_token("default"))
        .wait()
        .unwrap();
    let publisher = session
        .declare_publisher(protocol::to_master("default"))
        .wait()
        .unwrap();
    let (tx, rx) = mpsc::channel();
    let _subs = transport::feed(
        &session,
        &protocol::to_controller("default"),
        &protocol::master_tokens("default"),
        tx,
    )
    .unwrap();
    let fake = std::thread::spawn(move || {
        while let Ok(e) = rx.recv_timeout(Duration::from_secs(30)) {
            let Event::Message(bytes) = e else { continue };
            let reply = match Message::decode(&bytes).unwrap() {
                Message::Start { run, .. } => Message::Ready {
                    v: VERSION,
                    run,
                    plan: protocol::PlanSummary {
                        kstar: 1,
                        kstar_pinned: false,
                        phase1: protocol::Phase1 {
                            kstar: 1,
                            steps: vec![],
                        },
                        sets: vec![],
                        plan_time_s: 0.0,
                    },
                }
                .encode(),
                Message::Measurement { run, .. } => answer(run),
                _ => return,
            };
            publisher.put(reply).wait().unwrap();
        }
    });
    let dir = tempfile::tempdir().unwrap();
    let file = case(dir.path(), 1, 1.0, false);
    let o = master(&file, &endpoint, &dir.path().join("out"), &[])
        .wait_with_output()
        .unwrap();
    fake.join().unwrap();
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn a_controller_answering_the_wrong_step_fails_the_master_clearly() {
    let (code, stderr) = master_against_fake(|run| {
        Message::Command {
            v: VERSION,
            run,
            step: 7,
            u: vec![0.0; 10],
            active: vec![false; 10],
            y_hat: 0.0,
            y_ref: 0.0,
        }
        .encode()
    });
    assert_eq!(code, Some(1), "{stderr}");
    assert!(
        stderr.contains("command for step 7 while step 0 was asked"),
        "{stderr}"
    );
}

#[test]
fn malformed_or_old_replies_fail_the_master_clearly_not_fatally() {
    let (code, stderr) =
        master_against_fake(|_| b"{\"type\": \"command\", \"v\": 1, \"u\": ".to_vec());
    assert_eq!(code, Some(1), "{stderr}");
    assert!(stderr.contains("malformed message"), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    let (code, stderr) =
        master_against_fake(|run| format!(r#"{{"type":"stop","v":2,"run":"{run}"}}"#).into_bytes());
    assert_eq!(code, Some(1), "{stderr}");
    assert!(
        stderr.contains("protocol version 2 received, this peer speaks version 1"),
        "{stderr}"
    );
}
