//! A secured deployment for real, with the shipped files of docs/secure: certificates by
//! make-certs.sh, a router with mutual TLS and the access control of router.json5, a controller
//! and masters connecting through it with peer.json5; user/password on top.

use esaa_link::transport::{self, Event, Network, Security};
use esaa_wire::{self as protocol, Envelope, Message, VERSION};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::mpsc;
use std::time::Duration;
use zenoh::Wait;

mod common;
use common::cosim::Answering;
use common::{esaa, port, root, Logged, Reap};

/// Certificates for router, controller, master and intruder in `dir/certs`.
fn certificates(dir: &Path) -> PathBuf {
    let certs = dir.join("certs");
    let o = Command::new("bash")
        .arg(format!("{}/docs/secure/make-certs.sh", root().display()))
        .arg(&certs)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    certs
}

fn tls_args(certs: &Path, role: &str) -> Vec<String> {
    let f = |name: &str| certs.join(name).to_string_lossy().into_owned();
    vec![
        "--tls-ca".into(),
        f("ca.pem"),
        "--tls-cert".into(),
        f(&format!("{role}.pem")),
        "--tls-key".into(),
        f(&format!("{role}.key")),
    ]
}

/// The router on a port the system picks, and its endpoint once it listens (a zenoh client
/// fails at once without one), by the name in its certificate.
fn router(certs: &Path, extra: &[&str]) -> (Logged, String) {
    let child = Logged::spawn(
        esaa()
            .args(["router", "--listen", "tls/localhost:0", "--zenoh-config"])
            .arg(root().join("docs/secure/router.json5"))
            .args(tls_args(certs, "router"))
            .args(extra),
    );
    let endpoint = format!("tls/localhost:{}", port(&child.endpoint("tls")));
    (child, endpoint)
}

/// The honest controller `ctl` with the controller's certificate, on `network` (where it
/// listens or connects, and any other option), straight to its peers (no router).
fn ctl(certs: &Path, network: &[&str]) -> Logged {
    Logged::spawn(
        esaa()
            .args(["controller", "--name", "ctl"])
            .args(network)
            .args(tls_args(certs, "controller")),
    )
}

fn peer_config() -> String {
    format!("{}/docs/secure/peer.json5", root().display())
}

fn controller(certs: &Path, endpoint: &str, extra: &[&str]) -> Reap {
    Reap(
        esaa()
            .args([
                "controller",
                "--quiet",
                "--connect",
                endpoint,
                "--zenoh-config",
            ])
            .arg(peer_config())
            .args(tls_args(certs, "controller"))
            .args(extra)
            .spawn()
            .unwrap(),
    )
}

/// `esaa run` of a 1 s paper case 1 through the router as `role`.
fn master(dir: &Path, certs: &Path, endpoint: &str, role: &str, extra: &[&str]) -> Output {
    let scenario = dir.join("s.toml");
    std::fs::write(
        &scenario,
        "name = \"secured\"\nduration = 1.0\n[plant]\nnoise = false\n",
    )
    .unwrap();
    esaa()
        .arg("run")
        .arg(&scenario)
        .args(["--connect", endpoint, "--zenoh-config"])
        .arg(peer_config())
        .args(tls_args(certs, role))
        .args(["--controller-timeout", "4", "--out"])
        .arg(dir.join(format!("out-{role}")))
        .args(extra)
        .output()
        .unwrap()
}

/// An intruder with a valid certificate but no permission, posing as a controller that would
/// answer every start with a plan and 1000 cN on every actuator.
fn fake_controller(certs: &Path, endpoint: &str) -> std::thread::JoinHandle<usize> {
    let net = Network {
        connect: vec![endpoint.into()],
        config: Some(peer_config().into()),
        security: Security {
            tls_ca: Some(certs.join("ca.pem")),
            tls_cert: Some(certs.join("intruder.pem")),
            tls_key: Some(certs.join("intruder.key")),
            ..Security::default()
        },
        ..Network::default()
    };
    let session = transport::open(&net).unwrap();
    std::thread::spawn(move || {
        let _token = session
            .liveliness()
            .declare_token(protocol::controller_alive("default", "evil"))
            .wait()
            .unwrap();
        let (tx, rx) = mpsc::channel();
        let _s = transport::subscribe(
            &session,
            &protocol::controller_start("default", "evil"),
            tx.clone(),
        )
        .unwrap();
        let _m = transport::subscribe(&session, "esaa/default/run/*/to_controller", tx).unwrap();
        let mut seen = 0;
        let mut runs: std::collections::HashMap<String, Answering> = Default::default();
        while let Ok(Event::Message(bytes)) = rx.recv_timeout(Duration::from_secs(8)) {
            seen += 1;
            let (run, reply) = match Message::decode(&bytes) {
                Ok(m @ Message::Start { .. }) => {
                    let a = Answering::accept("evil", &m).unwrap();
                    let Message::Start { run, scenario, .. } = m else {
                        unreachable!()
                    };
                    runs.insert(run.clone(), a);
                    let ready = Message::Ready {
                        v: VERSION,
                        run: run.clone(),
                        controller: "evil".into(),
                        lane: None,
                        plan: esaa_cosim::run::plan_run(&scenario, scenario.steps())
                            .unwrap()
                            .summary,
                    };
                    (run, ready)
                }
                _ => {
                    let Ok(e) = Envelope::decode(&bytes) else {
                        continue;
                    };
                    let run = e.sealed.run.clone();
                    let Some(Message::Measurement { step, .. }) =
                        runs.get_mut(&run).and_then(|a| a.open(&bytes))
                    else {
                        continue;
                    };
                    let command = Message::Command {
                        v: VERSION,
                        run: run.clone(),
                        step,
                        u: vec![1000.0; 10],
                        active: vec![true; 10],
                        y_hat: 0.0,
                        y_ref: 0.0,
                    };
                    (run, command)
                }
            };
            for bytes in runs.get_mut(&run).unwrap().envelopes(&reply) {
                let _ = session
                    .put(protocol::to_master("default", &run), bytes)
                    .wait();
            }
        }
        seen
    })
}

#[test]
fn a_secured_run_works_and_outsiders_cannot_connect_or_command() {
    let dir = tempfile::tempdir().unwrap();
    let certs = certificates(dir.path());
    let (_router, endpoint) = router(&certs, &[]);
    // The intruder poses as a controller first: the access control keeps its token and its
    // answers from every master, which therefore finds no controller at all.
    let fake = fake_controller(&certs, &endpoint);
    let o = master(dir.path(), &certs, &endpoint, "master", &[]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("no free controller"), "{stderr}");
    assert_eq!(fake.join().unwrap(), 0, "the intruder received messages");
    // With the real controller: the run goes through the router, equal to the in-process run.
    let _controller = controller(&certs, &endpoint, &[]);
    let o = master(dir.path(), &certs, &endpoint, "master", &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let inproc = dir.path().join("in");
    let o2 = esaa()
        .arg("run")
        .arg(dir.path().join("s.toml"))
        .args(["--in-process", "--out"])
        .arg(&inproc)
        .output()
        .unwrap();
    assert!(o2.status.success());
    assert_eq!(
        std::fs::read_to_string(inproc.join("trace.csv"))
            .unwrap()
            .lines()
            .count(),
        1001
    );
    let (a, b) = (
        std::fs::read_to_string(inproc.join("trace.csv")).unwrap(),
        std::fs::read_to_string(dir.path().join("out-master/trace.csv")).unwrap(),
    );
    assert_eq!(a, b, "the secured run differs from the in-process run");
    // A sweep through the same router: its runs travel on lanes, which the access control
    // lets a master and a controller use as their own run keys.
    let sweep = dir.path().join("sweep.toml");
    std::fs::write(
        &sweep,
        "base = \"s.toml\"\nseeds = 3\n[axes]\nduration = [0.2]\n",
    )
    .unwrap();
    let o = esaa()
        .arg("sweep")
        .arg(&sweep)
        .args(["--in-flight", "3", "--connect", &endpoint, "--zenoh-config"])
        .arg(peer_config())
        .args(tls_args(&certs, "master"))
        .args(["--controller-timeout", "4", "--out"])
        .arg(dir.path().join("sweep"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rows = std::fs::read_to_string(dir.path().join("sweep/sweep.csv")).unwrap();
    assert_eq!(rows.lines().count(), 4, "{rows}");
    // A peer without a certificate cannot connect; one with a valid certificate but the
    // intruder's name gets no controller.
    let o = esaa()
        .arg("run")
        .arg(dir.path().join("s.toml"))
        .args(["--connect", &endpoint, "--controller-timeout", "3", "--out"])
        .arg(dir.path().join("nocert"))
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let o = master(dir.path(), &certs, &endpoint, "intruder", &[]);
    assert_eq!(
        o.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

#[test]
fn a_wrong_password_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let certs = certificates(dir.path());
    let users = dir.path().join("users.txt");
    std::fs::write(&users, "master:right-horse\ncontroller:battery-staple\n").unwrap();
    for (name, text) in [
        ("master.pw", "right-horse\n"),
        ("controller.pw", "battery-staple\n"),
        ("wrong.pw", "wrong\n"),
    ] {
        std::fs::write(dir.path().join(name), text).unwrap();
    }
    let (_router, endpoint) = router(&certs, &["--users", users.to_str().unwrap()]);
    let pw = |name: &str| dir.path().join(name).to_string_lossy().into_owned();
    let _controller = controller(
        &certs,
        &endpoint,
        &[
            "--user",
            "controller",
            "--password-file",
            &pw("controller.pw"),
        ],
    );
    let o = master(
        dir.path(),
        &certs,
        &endpoint,
        "master",
        &["--user", "master", "--password-file", &pw("master.pw")],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = master(
        dir.path(),
        &certs,
        &endpoint,
        "master",
        &["--user", "master", "--password-file", &pw("wrong.pw")],
    );
    assert_eq!(
        o.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// Findings 3 and 7 of the run-security issue: on plain TCP, a fake controller that takes the
/// honest controller's name (and answers first, with 1000 cN on every actuator) captured
/// `--controller NAME`. A master holding the deployment's CA now takes only a hello signed by a
/// controller's certificate: the fake's answers are refused and the honest controller's run
/// equals the in-process one.
#[test]
fn a_squatting_controller_without_a_certificate_is_refused_on_plain_tcp() {
    use common::cosim::{
        answering_controller, case, check, forceful, in_process, max_difference, trace, Reply,
    };
    let dir = tempfile::tempdir().unwrap();
    let certs = certificates(dir.path());
    let honest = ctl(&certs, &["--listen", "tcp/127.0.0.1:0"]);
    let honest_at = format!("tcp/127.0.0.1:{}", port(&honest.endpoint("tcp")));
    let (fake_at, fake) = answering_controller("ctl", |m| match m {
        Message::Start { run, scenario, .. } => vec![Reply::Sealed(Message::Ready {
            v: VERSION,
            run,
            controller: "ctl".into(),
            lane: None,
            plan: esaa_cosim::run::plan_run(&scenario, scenario.steps())
                .unwrap()
                .summary,
        })],
        Message::Measurement { run, step, .. } => vec![Reply::Sealed(forceful(run, step))],
        _ => vec![],
    });
    let file = case(dir.path(), 4, 1.0, false);
    let out = dir.path().join("co");
    let o = esaa()
        .arg("run")
        .arg(&file)
        .args(["--connect", &fake_at, "--connect", &honest_at])
        .args(["--controller", "ctl"])
        // Certificates, over plain TCP: the CA checks the controller's hello.
        .args(tls_args(&certs, "master"))
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    check(&o);
    let stderr = String::from_utf8_lossy(&o.stderr);
    let inproc = in_process(dir.path(), &file, "in");
    let d = max_difference(&trace(&inproc), &trace(&out));
    assert!(
        d <= 1e-9,
        "the run differs from in process by {d:e}: {stderr}"
    );
    drop(honest);
    fake.join().unwrap();
}

/// Finding 2 of the run-security issue: the access control let both roles subscribe to
/// `esaa/**`, so a second `master` certificate saw every start, measurement and command and
/// could end other masters' runs. Now a master subscribes only to what masters read, and a run's
/// messages are sealed: a rival master sees no start and no byte of a run's payload, and its
/// forged messages change nothing.
#[test]
fn another_master_certificate_reads_nothing_of_a_run_and_cannot_end_it() {
    use common::cosim::forged;
    let dir = tempfile::tempdir().unwrap();
    let certs = certificates(dir.path());
    let (_router, endpoint) = router(&certs, &[]);
    let _controller = controller(&certs, &endpoint, &[]);
    let net = Network {
        connect: vec![endpoint.clone()],
        config: Some(peer_config().into()),
        security: Security {
            tls_ca: Some(certs.join("ca.pem")),
            tls_cert: Some(certs.join("master.pem")),
            tls_key: Some(certs.join("master.key")),
            ..Security::default()
        },
        ..Network::default()
    };
    let session = transport::open(&net).unwrap();
    let (tx, rx) = mpsc::channel();
    let mut subs = Vec::new();
    for key in [
        "esaa/**",
        "esaa/default/controller/*/start",
        "esaa/default/run/*/to_controller",
        "esaa/default/run/*/to_master",
    ] {
        // Refused by the router, or accepted and fed: either way declared here.
        if let Ok(s) = transport::subscribe(&session, key, tx.clone()) {
            subs.push(s);
        }
    }
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let rival = {
        let stop = stop.clone();
        std::thread::spawn(move || {
            let mut seen: Vec<Vec<u8>> = Vec::new();
            while !stop.load(std::sync::atomic::Ordering::Relaxed) {
                let Ok(Event::Message(bytes)) = rx.recv_timeout(Duration::from_millis(200)) else {
                    continue;
                };
                if let Ok(e) = Envelope::decode(&bytes) {
                    let run = e.sealed.run.clone();
                    let m = Message::Stop {
                        v: VERSION,
                        run: run.clone(),
                    };
                    for key in [
                        protocol::to_controller("default", &run),
                        protocol::to_master("default", &run),
                    ] {
                        let _ = session.put(&key, forged(&run, e.sealed.n + 1, &m)).wait();
                        let _ = session.put(&key, bytes.clone()).wait();
                    }
                }
                seen.push(bytes);
            }
            seen
        })
    };
    let o = master(dir.path(), &certs, &endpoint, "master", &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    let seen = rival.join().unwrap();
    drop(subs);
    assert!(!seen.is_empty(), "the rival saw the run's messages pass");
    for bytes in &seen {
        let e = Envelope::decode(bytes).expect("only sealed messages");
        let text = String::from_utf8_lossy(bytes);
        assert!(
            !text.contains("\"step\"")
                && !text.contains("secured")
                && e.hello.is_some() == (e.sealed.n == 0),
            "a payload in the clear: {text:.200}"
        );
    }
    let inproc = dir.path().join("in");
    assert!(esaa()
        .args(["run", "--in-process"])
        .arg(dir.path().join("s.toml"))
        .arg("--out")
        .arg(&inproc)
        .status()
        .unwrap()
        .success());
    assert_eq!(
        std::fs::read_to_string(inproc.join("trace.csv")).unwrap(),
        std::fs::read_to_string(dir.path().join("out-master/trace.csv")).unwrap(),
        "the run differs from the in-process run"
    );
}

/// Issue 34, finding 1: a squatter holding `controller/ctl/alive` without a certificate,
/// declared before the honest ctl starts, made every `--tls-ca --controller ctl` master started
/// meanwhile fail with "no controller": it refused the squatter's hello and passed over the id
/// for good, and the honest token, a twin of the squatter's, was never seen as new. Now a passed
/// over id is offered again, with a fresh key, until the controller timeout: the honest ctl
/// takes the run, equal to the in-process one, every time.
#[test]
fn a_squatter_declared_before_the_honest_controller_does_not_refuse_its_runs() {
    use common::cosim::{
        case, check, hand_written_controller, in_process, master, max_difference, trace, Answering,
    };
    let dir = tempfile::tempdir().unwrap();
    let certs = certificates(dir.path());
    let (started_tx, started) = mpsc::channel();
    let (done_tx, done) = mpsc::channel::<()>();
    // Answers every start with a plan under an unsigned hello, until the test is done with it.
    let (squatter_at, squatter) = hand_written_controller("ctl", move |session, rx| {
        while matches!(done.try_recv(), Err(mpsc::TryRecvError::Empty)) {
            let Ok(Event::Message(bytes)) = rx.recv_timeout(Duration::from_millis(100)) else {
                continue;
            };
            let Ok(m @ Message::Start { .. }) = Message::decode(&bytes) else {
                continue;
            };
            let _ = started_tx.send(());
            let mut a = Answering::accept("ctl", &m).unwrap();
            let Message::Start { run, scenario, .. } = m else {
                unreachable!()
            };
            let ready = Message::Ready {
                v: VERSION,
                run: run.clone(),
                controller: "ctl".into(),
                lane: None,
                plan: esaa_cosim::run::plan_run(&scenario, scenario.steps())
                    .unwrap()
                    .summary,
            };
            for bytes in a.envelopes(&ready) {
                let _ = transport::put(session, protocol::to_master("default", &run), bytes);
            }
        }
    });
    let file = case(dir.path(), 4, 1.0, false);
    let inproc = trace(&in_process(dir.path(), &file, "in"));
    let mut tls = tls_args(&certs, "master");
    tls.extend(["--controller".into(), "ctl".into()]);
    tls.extend(["--controller-timeout".into(), "30".into()]);
    let tls: Vec<&str> = tls.iter().map(String::as_str).collect();
    let first = dir.path().join("first");
    let run = master(&file, &squatter_at, &first, &tls);
    started
        .recv_timeout(Duration::from_secs(60))
        .expect("the start reached the squatter");
    // The honest ctl comes up while that master waits, its token a twin of the squatter's.
    let _honest = ctl(&certs, &["--quiet", "--connect", &squatter_at]);
    let o = run.wait_with_output().unwrap();
    check(&o);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(stderr.contains("passed over"), "{stderr}");
    assert!(max_difference(&inproc, &trace(&first)) <= 1e-9, "{stderr}");
    // With both up before the master, too.
    each_equal(
        &inproc,
        1..tries(),
        (dir.path(), "both"),
        &file,
        &squatter_at,
        &tls,
    );
    done_tx.send(()).unwrap();
    squatter.join().unwrap();
}

/// Issue 34, finding 2, from outside: a peer without a certificate that sees every run's token
/// and sends at once a start of that run id under its own key. Each `--tls-ca` master's run
/// still equals the in-process run (it failed 2 runs in 8 before, after 20 s).
#[test]
fn a_run_id_pre_emptor_leaves_every_secured_run_to_its_master() {
    use common::cosim::{case, in_process, short, trace};
    use esaa_wire::{Ephemeral, PlantInfo};
    let dir = tempfile::tempdir().unwrap();
    let certs = certificates(dir.path());
    let honest = ctl(&certs, &["--listen", "tcp/127.0.0.1:0"]);
    let at = format!("tcp/127.0.0.1:{}", port(&honest.endpoint("tcp")));
    let session = transport::open(&Network {
        connect: vec![at.clone()],
        ..Network::default()
    })
    .unwrap();
    let (tx, rx) = mpsc::channel();
    let _watch =
        transport::watch_liveliness(&session, &protocol::masters_alive("default"), tx).unwrap();
    let tries = tries();
    let eve = std::thread::spawn(move || {
        let mut sent = 0;
        while sent < tries {
            let Ok(e) = rx.recv_timeout(Duration::from_secs(60)) else {
                break;
            };
            let Event::Alive(key) = e else { continue };
            let Some(run) = protocol::run_of(&key) else {
                continue;
            };
            let s = short(0);
            let start = Message::Start {
                v: VERSION,
                run: run.into(),
                key: Ephemeral::new().public(),
                plant: PlantInfo {
                    actuators: s.plant.actuators,
                    dt: s.dt,
                    steps: s.steps(),
                    model: "eve".into(),
                },
                scenario: Box::new(s),
                lane: None,
            };
            let start_key = protocol::controller_start("default", "ctl");
            transport::put(&session, start_key, start.encode()).unwrap();
            sent += 1;
        }
        sent
    });
    let file = case(dir.path(), 1, 1.0, false);
    let inproc = trace(&in_process(dir.path(), &file, "in"));
    let tls = tls_args(&certs, "master");
    let tls: Vec<&str> = tls.iter().map(String::as_str).collect();
    each_equal(&inproc, 0..tries, (dir.path(), "co"), &file, &at, &tls);
    assert_eq!(eve.join().unwrap(), tries, "eve raced every run");
}

/// Issue 34, finding 4, from outside: a peer holding four run tokens floods a controller of
/// capacity 2 with light starts (about 500 a second); its runs are planned, never stepped, and
/// end at the idle timeout, so a place frees about every second. Each `--tls-ca` master hears
/// `busy`, offers again, gets a place as one frees (a flooding id reaches the controller at
/// most once in 150 ms while it is full) and its run equals the in-process run.
#[test]
fn a_flood_of_starts_leaves_every_secured_master_its_run() {
    use common::cosim::{case, in_process, trace, Raw};
    let dir = tempfile::tempdir().unwrap();
    let certs = certificates(dir.path());
    let honest = ctl(
        &certs,
        &[
            "--quiet",
            "--listen",
            "tcp/127.0.0.1:0",
            "--capacity",
            "2",
            "--idle-timeout",
            "2",
        ],
    );
    let at = format!("tcp/127.0.0.1:{}", port(&honest.endpoint("tcp")));
    let mut eve = Raw::connect(&at);
    let cid = eve.controller();
    let flood = eve.flood(&cid, (0..4).map(|i| format!("flood{i}")).collect());
    let file = case(dir.path(), 1, 1.0, false);
    let inproc = trace(&in_process(dir.path(), &file, "in"));
    let mut tls = tls_args(&certs, "master");
    tls.extend(["--controller-timeout".into(), "30".into()]);
    let tls: Vec<&str> = tls.iter().map(String::as_str).collect();
    each_equal(&inproc, 0..tries(), (dir.path(), "co"), &file, &at, &tls);
    assert!(flood.end() > 1000, "the flood ran");
}

/// Runs `file` through `at` as a master with `args`, once for each try of `tries` (into the
/// folders TAG-i of `dir`): each run must equal the in-process trace `inproc`.
fn each_equal(
    inproc: &[Vec<f64>],
    tries: std::ops::Range<usize>,
    (dir, tag): (&Path, &str),
    file: &Path,
    at: &str,
    args: &[&str],
) {
    use common::cosim::{check, master, max_difference, trace};
    for i in tries {
        let out = dir.join(format!("{tag}-{i}"));
        let o = master(file, at, &out, args).wait_with_output().unwrap();
        check(&o);
        assert!(
            max_difference(inproc, &trace(&out)) <= 1e-9,
            "try {i}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
}

/// How many times the tests that race an outsider try: 5, or `ESAA_TRIES` (the figures
/// are from 20).
fn tries() -> usize {
    std::env::var("ESAA_TRIES")
        .ok()
        .and_then(|t| t.parse().ok())
        .unwrap_or(5)
}
