//! The co-simulation for real: the esaa binary as master (plant FMU) and as controller peer,
//! separate processes talking Zenoh over loopback TCP. Equality with the in-process loop, and
//! the faults: a controller killed, late, a master killed, bad messages.
// This test drives a C ABI (or the OS) directly; each unsafe block says why it is sound.
#![allow(unsafe_code)]

use esaa_cosim::scenario::paper_case;
use esaa_link::transport::{self, Event, Network};
use esaa_wire::{self as protocol, Batch, Message, PlantInfo, VERSION};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};
use zenoh::Wait;

mod common;
use common::{esaa, port, wait_for, Logged, Reap};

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
    let text =
        std::fs::read_to_string(common::root().join(format!("scenarios/paper-case{i}.toml")))
            .unwrap();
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

/// A controller peer on a loopback port the system picks, killed when dropped.
struct Peer {
    proc: Logged,
    endpoint: String,
}

impl Peer {
    fn start(extra: &[&str]) -> Peer {
        Self::start_with(extra, |_| {})
    }

    /// With the command adjusted by `adjust` before it starts.
    fn start_with(extra: &[&str], adjust: impl FnOnce(&mut Command)) -> Peer {
        let mut command = esaa();
        command
            .args(["controller", "--listen", "tcp/127.0.0.1:0"])
            .args(extra)
            // zenoh's threads as the command chooses them, whatever the test's environment.
            .env_remove("ZENOH_RUNTIME");
        adjust(&mut command);
        let proc = Logged::spawn(&mut command);
        let endpoint = proc.endpoint("tcp");
        Peer { proc, endpoint }
    }

    fn id(&self) -> u32 {
        self.proc.id()
    }

    /// Waits until the peer has logged `text`.
    fn wait_for(&self, text: &str) {
        self.proc.wait_for(text)
    }

    fn kill(&mut self) {
        self.proc.kill()
    }

    /// Stops the peer and returns all it logged: its stderr read to the end, not for a while.
    fn log(self) -> String {
        self.proc.log()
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

/// The names of zenoh's runtime threads in process `pid` (rx-0, tx-0, ...), sorted.
#[cfg(target_os = "linux")]
fn zenoh_threads(pid: u32) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(format!("/proc/{pid}/task"))
        .into_iter()
        .flatten()
        .filter_map(|t| std::fs::read_to_string(t.ok()?.path().join("comm")).ok())
        .map(|n| n.trim().to_owned())
        .filter(|n| {
            ["rx-", "tx-", "acc-", "app-", "net-"]
                .iter()
                .any(|p| n.starts_with(p))
        })
        .collect();
    names.sort();
    names
}

#[cfg(target_os = "linux")]
#[test]
fn a_controller_of_capacity_one_does_all_its_zenoh_io_on_one_thread() {
    let dir = tempfile::tempdir().unwrap();
    let file = case(dir.path(), 2, 0.05, false);
    for capacity in ["1", "2"] {
        let peer = Peer::start(&["--capacity", capacity]);
        let out = dir.path().join(format!("out{capacity}"));
        let o = master(&file, &peer.endpoint, &out, &[])
            .wait_with_output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        // After a whole run: every runtime it needed has started its threads. Handed over,
        // they are all tx's (its worker, and a blocking thread for zenoh's waits).
        let threads = zenoh_threads(peer.id());
        if capacity == "1" {
            assert!(
                !threads.is_empty() && threads.iter().all(|t| t.starts_with("tx-")),
                "capacity 1: {threads:?}"
            );
        } else {
            assert!(
                threads.iter().any(|t| t.starts_with("rx-")) && threads.contains(&"tx-0".into()),
                "capacity 2 keeps zenoh's pools: {threads:?}"
            );
        }
    }
}

/// The scheduling policy of process `pid`'s main thread (field 41 of /proc/PID/stat).
#[cfg(target_os = "linux")]
fn policy(pid: u32) -> i32 {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap();
    // The fields after the command name, which is in parentheses and may hold spaces.
    let rest = &stat[stat.rfind(')').unwrap() + 2..];
    rest.split(' ').nth(41 - 3).unwrap().parse().unwrap()
}

#[cfg(target_os = "linux")]
#[test]
fn a_controller_of_capacity_one_pinned_to_one_cpu_takes_turns_on_it() {
    // The first CPU this test may use (a machine's cpuset need not hold CPU 0).
    // SAFETY: sched_getaffinity fills the zeroed set it is given.
    let cpu = unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        libc::sched_getaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &mut set);
        (0..libc::CPU_SETSIZE as usize)
            .find(|&c| libc::CPU_ISSET(c, &set))
            .unwrap()
    };
    let pin = move |c: &mut Command| {
        use std::os::unix::process::CommandExt;
        // SAFETY: sched_setaffinity on the child itself, between fork and exec.
        unsafe {
            c.pre_exec(move || {
                let mut set: libc::cpu_set_t = std::mem::zeroed();
                libc::CPU_SET(cpu, &mut set);
                libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set);
                Ok(())
            });
        }
    };
    let pinned = Peer::start_with(&["--capacity", "1"], pin);
    let spread = Peer::start_with(&["--capacity", "1"], |_| {});
    let pooled = Peer::start_with(&["--capacity", "2"], pin);
    for p in [&pinned, &spread, &pooled] {
        p.wait_for("waiting for runs");
    }
    let id = |p: &Peer| p.id();
    assert_eq!(policy(id(&pinned)), libc::SCHED_BATCH);
    if std::thread::available_parallelism().unwrap().get() > 1 {
        assert_eq!(policy(id(&spread)), libc::SCHED_OTHER);
    }
    assert_eq!(policy(id(&pooled)), libc::SCHED_OTHER);
}

/// The local addresses (hex, as /proc/net/tcp gives them) process `pid` listens on.
#[cfg(target_os = "linux")]
fn listening(pid: u32) -> Vec<String> {
    sockets(pid, "0A")
}

/// The local addresses of process `pid`'s TCP sockets in `state` (/proc/net/tcp's hex: 0A
/// listening, 01 established).
#[cfg(target_os = "linux")]
fn sockets(pid: u32, state: &str) -> Vec<String> {
    let inodes: Vec<String> = std::fs::read_dir(format!("/proc/{pid}/fd"))
        .into_iter()
        .flatten()
        .filter_map(|fd| std::fs::read_link(fd.ok()?.path()).ok())
        .filter_map(|l| {
            let l = l.to_string_lossy().into_owned();
            Some(l.strip_prefix("socket:[")?.strip_suffix(']')?.to_owned())
        })
        .collect();
    ["tcp", "tcp6"]
        .iter()
        .filter_map(|t| std::fs::read_to_string(format!("/proc/{pid}/net/{t}")).ok())
        .flat_map(|text| text.lines().skip(1).map(str::to_owned).collect::<Vec<_>>())
        .filter_map(|line| {
            let f: Vec<&str> = line.split_whitespace().collect();
            (f.len() > 9 && f[3] == state && inodes.iter().any(|i| i == f[9]))
                .then(|| f[1].to_owned())
        })
        .collect()
}

/// The controller children of process `pid` (of any of its threads) that have exec'd: a child
/// sampled between fork and exec still runs the parent's image and holds the parent's sockets,
/// so it is told apart by its command line, which exec replaces (`esaa controller --child`).
#[cfg(target_os = "linux")]
fn children(pid: u32) -> Vec<u32> {
    std::fs::read_dir(format!("/proc/{pid}/task"))
        .into_iter()
        .flatten()
        .filter_map(|t| std::fs::read_to_string(t.ok()?.path().join("children")).ok())
        .flat_map(|c| {
            c.split_whitespace()
                .filter_map(|p| p.parse().ok())
                .collect::<Vec<u32>>()
        })
        .filter(|c| {
            std::fs::read(format!("/proc/{c}/cmdline"))
                .is_ok_and(|line| line.split(|&b| b == 0).any(|arg| arg == b"--child"))
        })
        .collect()
}

/// Whether process `pid` has a TCP connection established.
#[cfg(target_os = "linux")]
fn connected(pid: u32) -> bool {
    !sockets(pid, "01").is_empty()
}

#[cfg(target_os = "linux")]
#[test]
fn the_controller_child_of_a_run_listens_nowhere() {
    let dir = tempfile::tempdir().unwrap();
    let file = case(dir.path(), 4, 30.0, false);
    let master = Reap(
        esaa()
            .arg("run")
            .arg(&file)
            .arg("--out")
            .arg(dir.path().join("out"))
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    );
    let mut child = None;
    wait_for(
        "the controller child's connection",
        Duration::from_secs(30),
        || {
            child = children(master.0.id()).into_iter().find(|&c| connected(c));
            child.is_some()
        },
    );
    // It listened before it connected, had it been going to (zenoh opens listeners first).
    let listening = listening(child.unwrap());
    assert!(listening.is_empty(), "{listening:?}");
}

/// Runs a sweep of `runs` runs of `duration` s, case 4, with `args`, and gathers every zenoh
/// thread name and every listening socket its controller children have while it runs.
#[cfg(target_os = "linux")]
fn sweep_children(runs: usize, duration: f64, args: &[&str]) -> (Vec<String>, Vec<String>) {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("sweep.toml");
    std::fs::write(
        &file,
        format!("base = \"paper-case4\"\nseeds = {runs}\n[axes]\nduration = [{duration}]\n"),
    )
    .unwrap();
    let mut sweep = Reap::spawn(
        esaa()
            .arg("sweep")
            .arg(&file)
            .arg("--out")
            .arg(dir.path().join("out"))
            .args(args)
            .stderr(Stdio::piped()),
    );
    let (mut threads, mut listeners) = (Vec::new(), Vec::new());
    // The children's threads and listeners sampled until the sweep ends.
    let status = common::poll("the sweep to end", Duration::from_secs(300), || {
        for c in children(sweep.0.id()) {
            threads.extend(zenoh_threads(c));
            listeners.extend(listening(c));
        }
        sweep.0.try_wait().unwrap()
    });
    let mut stderr = String::new();
    std::io::Read::read_to_string(&mut sweep.0.stderr.take().unwrap(), &mut stderr).unwrap();
    assert!(status.success(), "{stderr}");
    threads.sort();
    threads.dedup();
    (threads, listeners)
}

#[cfg(target_os = "linux")]
#[test]
fn a_sweeps_controller_children_listen_nowhere_and_up_to_8_runs_do_their_zenoh_io_on_one_thread() {
    // 4 in flight: one group of 4 on the first of two children.
    let (threads, listeners) = sweep_children(4, 1.0, &["--in-flight", "4"]);
    assert!(listeners.is_empty(), "{listeners:?}");
    assert!(!threads.is_empty(), "no zenoh thread seen");
    assert!(threads.iter().all(|t| t.starts_with("tx-")), "{threads:?}");
    // 16 in flight on one child: 16 runs, zenoh's pools.
    let (threads, listeners) =
        sweep_children(16, 0.5, &["--in-flight", "16", "--controllers", "1"]);
    assert!(listeners.is_empty(), "{listeners:?}");
    assert!(threads.iter().any(|t| t.starts_with("rx-")), "{threads:?}");
}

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

/// A hand-written zenoh peer, to send what a correct master or controller never would and to
/// watch what goes by, as an attacker on the same network can.
struct Raw {
    session: zenoh::Session,
    events: mpsc::Receiver<Event>,
    tx: mpsc::Sender<Event>,
    subs: Vec<zenoh::pubsub::Subscriber<()>>,
    tokens: Vec<zenoh::liveliness::LivelinessToken>,
}

impl Raw {
    fn connect(endpoint: &str) -> Raw {
        let net = Network {
            connect: vec![endpoint.into()],
            ..Network::default()
        };
        let session = transport::open(&net).unwrap();
        let (tx, events) = mpsc::channel();
        Raw {
            session,
            events,
            tx,
            subs: Vec::new(),
            tokens: Vec::new(),
        }
    }

    fn listen(&mut self, key: &str) {
        let sub = transport::subscribe(&self.session, key, self.tx.clone()).unwrap();
        self.subs.push(sub);
    }

    /// The id of the first controller to show up.
    fn controller(&mut self) -> String {
        let watch = transport::watch_liveliness(
            &self.session,
            &protocol::controllers_alive("default"),
            self.tx.clone(),
        )
        .unwrap();
        self.subs.push(watch);
        loop {
            if let Event::Alive(key) = self.events.recv_timeout(Duration::from_secs(20)).unwrap() {
                return protocol::controller_of(&key).unwrap().to_owned();
            }
        }
    }

    fn put(&self, key: &str, bytes: Vec<u8>) {
        self.session.put(key, bytes).wait().unwrap();
    }

    /// The next decodable message within `timeout`, or `None`.
    fn next(&self, timeout: Duration) -> Option<Message> {
        let deadline = Instant::now() + timeout;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            match self.events.recv_timeout(left) {
                Ok(Event::Message(bytes)) => {
                    if let Ok(m) = Message::decode(&bytes) {
                        return Some(m);
                    }
                }
                Ok(_) => continue,
                Err(_) => return None,
            }
        }
    }

    /// Starts `run` of `s` on controller `cid` as a master would (holding the run's token) and
    /// returns the answer.
    fn start(&mut self, cid: &str, run: &str, s: &esaa_cosim::Scenario) -> Message {
        self.start_on(cid, run, s, None)
    }

    /// [`Raw::start`], the run on `lane` when given.
    fn start_on(
        &mut self,
        cid: &str,
        run: &str,
        s: &esaa_cosim::Scenario,
        lane: Option<&str>,
    ) -> Message {
        let token = self
            .session
            .liveliness()
            .declare_token(protocol::master_alive("default", run))
            .wait()
            .unwrap();
        self.tokens.push(token);
        self.listen(&protocol::to_master("default", run));
        let plant = PlantInfo {
            actuators: s.plant.actuators,
            dt: s.dt,
            steps: s.steps(),
            model: "raw".into(),
        };
        self.put(
            &protocol::controller_start("default", cid),
            Message::Start {
                v: VERSION,
                run: run.into(),
                plant,
                scenario: Box::new(s.clone()),
                lane: lane.map(str::to_owned),
            }
            .encode(),
        );
        self.next(Duration::from_secs(60))
            .expect("an answer to the start")
    }

    fn measure(&self, run: &str, step: u64) {
        self.put(
            &protocol::to_controller("default", run),
            Message::Measurement {
                v: VERSION,
                run: run.into(),
                step,
                nonce: step,
                t: step as f64 * 1e-3,
                y: 0.0,
            }
            .encode(),
        );
    }

    /// Eve on a thread of her own: `forge` (which waits for what it answers) is called until
    /// [`Attack::end`]; it says whether it forged anything.
    fn attack(self, mut forge: impl FnMut(&Raw) -> bool + Send + 'static) -> Attack {
        let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
        let thread = {
            let stop = stop.clone();
            std::thread::spawn(move || {
                let mut forged = 0u64;
                while !stop.load(std::sync::atomic::Ordering::Relaxed) {
                    forged += u64::from(forge(&self));
                }
                forged
            })
        };
        Attack { stop, thread }
    }
}

struct Attack {
    stop: std::sync::Arc<std::sync::atomic::AtomicBool>,
    thread: std::thread::JoinHandle<u64>,
}

impl Attack {
    /// Stops the attack; how many times it forged.
    fn end(self) -> u64 {
        self.stop.store(true, std::sync::atomic::Ordering::Relaxed);
        self.thread.join().unwrap()
    }
}

/// A lane's measurements: (run, step) each, the nonce 1000 step + the run's last letter.
fn measurements(lane: &str, items: &[(&str, u64)]) -> Vec<u8> {
    Batch::Measurements {
        v: VERSION,
        lane: lane.into(),
        items: items
            .iter()
            .map(|&(run, step)| protocol::Measured {
                run: run.into(),
                step,
                nonce: nonce(run, step),
                t: step as f64 * 1e-3,
                y: 0.0,
            })
            .collect(),
    }
    .encode()
}

fn nonce(run: &str, step: u64) -> u64 {
    1000 * step + u64::from(*run.as_bytes().last().unwrap())
}

/// What came back, in order, until (and with) the first reply that answers `run`'s `step`:
/// (key kind, run, step) of every command, in a lane's message or its own.
fn replies_until(raw: &Raw, run: &str, step: u64) -> Vec<(String, u64)> {
    let mut seen = Vec::new();
    let deadline = Instant::now() + Duration::from_secs(20);
    loop {
        let left = deadline.saturating_duration_since(Instant::now());
        let Ok(Event::Message(bytes)) = raw.events.recv_timeout(left) else {
            panic!("no reply for {run} step {step}; seen {seen:?}");
        };
        let got: Vec<(String, u64, u64)> = match (Batch::decode(&bytes), Message::decode(&bytes)) {
            (Ok(Batch::Commands { items, .. }), _) => items
                .into_iter()
                .map(|c| (format!("lane:{}", c.run), c.step, c.nonce))
                .collect(),
            (
                _,
                Ok(Message::Command {
                    run, step, nonce, ..
                }),
            ) => vec![(format!("own:{run}"), step, nonce)],
            _ => continue,
        };
        for (who, st, n) in got {
            let r = who.split_once(':').unwrap().1.to_owned();
            if who.starts_with("lane:") {
                assert_eq!(n, nonce(&r, st), "the nonce echoed");
            }
            let done = r == run && st == step;
            seen.push((who, st));
            if done {
                return seen;
            }
        }
    }
}

#[test]
fn lanes_answer_their_own_runs_in_one_message_and_nothing_else() {
    let peer = Peer::start(&["--quiet"]);
    let mut raw = Raw::connect(&peer.endpoint);
    let cid = raw.controller();
    for (run, lane) in [
        ("ra", Some("L1")),
        ("rb", Some("L1")),
        ("rc", None),
        ("rd", Some("L2")),
    ] {
        assert!(
            matches!(
                raw.start_on(&cid, run, &short(0), lane),
                Message::Ready { .. }
            ),
            "{run}"
        );
    }
    raw.listen(&protocol::lane_to_master("default", &cid, "L1"));
    raw.listen(&protocol::lane_to_master("default", &cid, "L2"));
    let on = |lane: &str| protocol::lane_to_controller("default", &cid, lane);
    // One message for both runs of L1; the run on its own keys, the run of another lane, a
    // repeat and an unknown run in it are not answered.
    raw.put(
        &on("L1"),
        measurements(
            "L1",
            &[
                ("ra", 0),
                ("rb", 0),
                ("rc", 0),
                ("rd", 0),
                ("ra", 0),
                ("zz", 0),
            ],
        ),
    );
    let seen = replies_until(&raw, "rb", 0);
    assert_eq!(
        seen,
        [("lane:ra".to_string(), 0), ("lane:rb".to_string(), 0)]
    );
    // A laned run takes nothing on its own keys; a lane message whose lane is not its key's,
    // garbage, another version and a command sent to the controller change nothing.
    raw.measure("ra", 1);
    raw.put(&on("L1"), measurements("L2", &[("rd", 0)]));
    raw.put(&on("L2"), b"\xff{garbage".to_vec());
    raw.put(
        &on("L2"),
        br#"{"type":"measurements","v":3,"lane":"L2","items":[]}"#.to_vec(),
    );
    raw.put(&on("nolane"), measurements("nolane", &[("rd", 0)]));
    raw.put(
        &on("L2"),
        Batch::Commands {
            v: VERSION,
            lane: "L2".into(),
            items: Vec::new(),
        }
        .encode(),
    );
    raw.put(&on("L2"), measurements("L2", &[("rd", 0)]));
    assert_eq!(replies_until(&raw, "rd", 0), [("lane:rd".to_string(), 0)]);
    // The runs go on where they were: ra and rb at step 1, rc on its own keys at 0.
    raw.put(&on("L1"), measurements("L1", &[("rb", 1), ("ra", 1)]));
    assert_eq!(
        replies_until(&raw, "ra", 1),
        [("lane:rb".to_string(), 1), ("lane:ra".to_string(), 1)]
    );
    raw.measure("rc", 0);
    assert_eq!(replies_until(&raw, "rc", 0), [("own:rc".to_string(), 0)]);
}

fn short(i: usize) -> esaa_cosim::Scenario {
    let mut s = paper_case(i);
    s.duration = 0.01;
    s
}

fn refusal(m: Message) -> (protocol::ErrorCode, String) {
    match m {
        Message::Error { code, message, .. } => (code, message),
        other => panic!("expected an error, got {other:?}"),
    }
}

#[test]
fn crash_and_memory_starts_are_refused_and_the_controller_serves_on() {
    let peer = Peer::start(&["--quiet"]);
    let mut raw = Raw::connect(&peer.endpoint);
    let cid = raw.controller();
    // Each of these crashed or exhausted the controller before scenarios were bounded.
    for (i, n) in [1usize << 32, 1 << 61, 1_000_000_000_000, 100_000]
        .into_iter()
        .enumerate()
    {
        let mut s = short(0);
        s.plant.actuators = n;
        let (code, message) = refusal(raw.start(&cid, &format!("crash{i}"), &s));
        assert_eq!(code, protocol::ErrorCode::BadScenario, "{message}");
        assert!(message.contains("plant.actuators"), "{message}");
    }
    let mut s = short(0);
    s.duration = 1e12;
    let (code, message) = refusal(raw.start(&cid, "memory", &s));
    assert_eq!(code, protocol::ErrorCode::BadScenario);
    assert!(message.contains("duration"), "{message}");
    // Still serving, and a second start of the active run is ignored.
    assert!(matches!(
        raw.start(&cid, "ok", &short(0)),
        Message::Ready { .. }
    ));
    raw.put(
        &protocol::controller_start("default", &cid),
        br#"{"type":"start","v":2,"run":"ok"}"#.to_vec(),
    );
    raw.measure("ok", 0);
    assert!(matches!(
        raw.next(Duration::from_secs(10)),
        Some(Message::Command { step: 0, .. })
    ));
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
    let token = raw
        .session
        .liveliness()
        .declare_token(protocol::master_alive("default", heavy_run))
        .wait()
        .unwrap();
    raw.listen(&protocol::to_master("default", heavy_run));
    raw.put(
        &protocol::controller_start("default", &cid),
        Message::Start {
            v: VERSION,
            run: heavy_run.into(),
            plant: PlantInfo {
                actuators: 200,
                dt: heavy.dt,
                steps: heavy.steps(),
                model: "raw".into(),
            },
            scenario: Box::new(heavy),
            lane: None,
        }
        .encode(),
    );
    peer.wait_for("run heavy (paper-case4): planning");
    // Meanwhile an honest run is planned and served to the end, equal to the in-process run.
    let file = case(dir.path(), 4, 2.0, false);
    let out = dir.path().join("co");
    check(
        &master(&file, &peer.endpoint, &out, &[])
            .wait_with_output()
            .unwrap(),
    );
    let inproc = dir.path().join("in");
    check(
        &esaa()
            .args(["run", "--in-process"])
            .arg(&file)
            .arg("--out")
            .arg(&inproc)
            .output()
            .unwrap(),
    );
    assert!(max_difference(&trace(&inproc), &trace(&out)) <= 1e-9);
    let (code, message) = refusal(raw.next(Duration::from_secs(60)).expect("the heavy answer"));
    assert_eq!(code, protocol::ErrorCode::Budget, "{message}");
    drop(token);
    // Logged once the master's token has gone, after the master exited.
    peer.wait_for("finished after 2000 steps");
}

/// A hand-written controller `name` on a loopback port the system picks: its token, and its start key and
/// every run's measurements into the receiver that `serve` answers from, on a thread of its own.
fn hand_written_controller(
    name: &'static str,
    serve: impl FnOnce(&zenoh::Session, mpsc::Receiver<Event>) + Send + 'static,
) -> (String, std::thread::JoinHandle<()>) {
    let net = Network {
        listen: vec!["tcp/127.0.0.1:0".into()],
        ..Network::default()
    };
    let session = transport::open(&net).unwrap();
    let endpoint = format!("tcp/127.0.0.1:{}", port(&transport::listening(&session)[0]));
    let handle = std::thread::spawn(move || {
        let _token = session
            .liveliness()
            .declare_token(protocol::controller_alive("default", name))
            .wait()
            .unwrap();
        let (tx, rx) = mpsc::channel();
        let start = protocol::controller_start("default", name);
        let _a = transport::subscribe(&session, &start, tx.clone()).unwrap();
        let _b = transport::subscribe(&session, "esaa/default/run/*/to_controller", tx).unwrap();
        serve(&session, rx);
    });
    (endpoint, handle)
}

/// A fake controller: `answer` for each message it gets.
fn fake_controller(
    answer: fn(Message) -> Option<Vec<u8>>,
) -> (String, std::thread::JoinHandle<()>) {
    hand_written_controller("fake", move |session, rx| {
        while let Ok(e) = rx.recv_timeout(Duration::from_secs(15)) {
            let Event::Message(bytes) = e else { continue };
            let Ok(m) = Message::decode(&bytes) else {
                continue;
            };
            let run = m.run().to_owned();
            if let Some(reply) = answer(m) {
                session
                    .put(protocol::to_master("default", &run), reply)
                    .wait()
                    .unwrap();
            }
        }
    })
}

/// A 1 s run of paper case 1 against a fake controller: it must fail (exit 1); its stderr and
/// the folder holding its output `out`.
fn master_against_fake(answer: fn(Message) -> Option<Vec<u8>>) -> (String, tempfile::TempDir) {
    let (endpoint, fake) = fake_controller(answer);
    let dir = tempfile::tempdir().unwrap();
    let file = case(dir.path(), 1, 1.0, false);
    let out = dir.path().join("out");
    let o = master(&file, &endpoint, &out, &[])
        .wait_with_output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    fake.join().unwrap();
    (stderr, dir)
}

fn implausible_ready(m: Message) -> Option<Vec<u8>> {
    match m {
        Message::Start { run, .. } => Some(
            Message::Ready {
                v: VERSION,
                run,
                controller: "fake".into(),
                lane: None,
                plan: protocol::PlanSummary {
                    kstar: 1,
                    kstar_pinned: false,
                    phase1: protocol::Phase1 {
                        kstar: 1,
                        steps: vec![],
                        floor: None,
                    },
                    sets: vec![],
                    plan_time_s: 0.0,
                },
            }
            .encode(),
        ),
        Message::Measurement {
            run, step, nonce, ..
        } => Some(
            Message::Command {
                v: VERSION,
                run,
                step,
                nonce,
                u: vec![1000.0; 10],
                active: vec![true; 10],
                y_hat: 0.0,
                y_ref: 0.0,
            }
            .encode(),
        ),
        _ => None,
    }
}

#[test]
fn a_fake_controller_with_an_implausible_plan_is_refused_and_nothing_is_applied() {
    let (stderr, dir) = master_against_fake(implausible_ready);
    assert!(stderr.contains("implausible plan"), "{stderr}");
    assert!(
        !dir.path().join("out/trace.csv").exists(),
        "no step was taken"
    );
}

#[test]
fn nonsense_from_a_controller_fails_the_master_clearly_not_fatally() {
    // A controller that answers every measurement with garbage, another version, a command for
    // the wrong step or without the measurement's nonce: never applied, the run fails in time.
    fn garbage(m: Message) -> Option<Vec<u8>> {
        match m {
            // A genuine plan, so that only the commands are wrong.
            Message::Start { run, scenario, .. } => Some(
                Message::Ready {
                    v: VERSION,
                    run,
                    controller: "fake".into(),
                    lane: None,
                    plan: esaa_cosim::run::plan_run(&scenario, scenario.steps())
                        .unwrap()
                        .summary,
                }
                .encode(),
            ),
            Message::Measurement { run, step, .. } => Some(match step % 4 {
                0 => b"{\"type\": \"command\", \"v\": 2, \"u\": ".to_vec(),
                1 => format!(r#"{{"type":"stop","v":1,"run":"{run}"}}"#).into_bytes(),
                2 => Message::Command {
                    v: VERSION,
                    run,
                    step: step + 7,
                    nonce: 0,
                    u: vec![0.0; 10],
                    active: vec![false; 10],
                    y_hat: 0.0,
                    y_ref: 0.0,
                }
                .encode(),
                _ => Message::Command {
                    v: VERSION,
                    run,
                    step,
                    nonce: 12345,
                    u: vec![0.0; 10],
                    active: vec![false; 10],
                    y_hat: 0.0,
                    y_ref: 0.0,
                }
                .encode(),
            }),
            _ => None,
        }
    }
    let (stderr, dir) = master_against_fake(garbage);
    assert!(
        stderr.contains("no command from the controller"),
        "{stderr}"
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(
        trace(&dir.path().join("out")).is_empty(),
        "nothing was applied"
    );
}

/// Runs `file` co-simulated through `endpoint` and in process; the largest trace difference.
fn equal_to_in_process(dir: &Path, file: &Path, endpoint: &str, tag: &str) -> f64 {
    let (co, inproc) = (dir.join(format!("co-{tag}")), dir.join(format!("in-{tag}")));
    check(&master(file, endpoint, &co, &[]).wait_with_output().unwrap());
    check(
        &esaa()
            .args(["run", "--in-process"])
            .arg(file)
            .arg("--out")
            .arg(&inproc)
            .output()
            .unwrap(),
    );
    max_difference(&trace(&inproc), &trace(&co))
}

/// A controller from before lanes: it plans for real and answers on each run's own keys, and
/// its `ready` names no lane. Returns its endpoint; the thread ends once `runs` runs are
/// over, each when its master says `stop` (after its last command arrived: a controller gone
/// before then would fail it).
fn laneless_controller(runs: usize) -> (String, std::thread::JoinHandle<()>) {
    hand_written_controller("old", move |session, rx| {
        let mut serving = std::collections::HashMap::new();
        let mut finished = 0;
        while finished < runs {
            let Ok(Event::Message(bytes)) = rx.recv_timeout(Duration::from_secs(20)) else {
                panic!("the master went silent");
            };
            let reply = match Message::decode(&bytes) {
                Ok(Message::Start {
                    run,
                    plant,
                    scenario,
                    ..
                }) => {
                    let planned = esaa_cosim::run::plan_run(&scenario, plant.steps).unwrap();
                    serving.insert(run.clone(), planned.controller);
                    Message::Ready {
                        v: VERSION,
                        run,
                        controller: "old".into(),
                        lane: None,
                        plan: planned.summary,
                    }
                }
                Ok(Message::Measurement {
                    run,
                    step,
                    nonce,
                    y,
                    ..
                }) => {
                    let c = serving.get_mut(&run).unwrap().tick(step, y).unwrap();
                    Message::Command {
                        v: VERSION,
                        run,
                        step,
                        nonce,
                        u: c.u.to_vec(),
                        active: c.active.to_vec(),
                        y_hat: c.y_hat,
                        y_ref: c.y_ref,
                    }
                }
                Ok(Message::Stop { run, .. }) => {
                    finished += usize::from(serving.remove(&run).is_some());
                    continue;
                }
                _ => continue,
            };
            let key = protocol::to_master("default", reply.run());
            session.put(key, reply.encode()).wait().unwrap();
        }
    })
}

/// Runs `sweep` co-simulated through `endpoint` (3 in flight) and in process; the first `runs`
/// runs' traces must be the same.
fn sweep_equal_to_in_process(dir: &Path, sweep: &Path, endpoint: &str, runs: usize) {
    let (co, inproc) = (dir.join("co"), dir.join("in"));
    let o = esaa()
        .arg("sweep")
        .arg(sweep)
        .args(["--in-flight", "3", "--connect", endpoint, "--out"])
        .arg(&co)
        .output()
        .unwrap();
    check(&o);
    check(
        &esaa()
            .args(["sweep", "--in-process", "--out"])
            .arg(&inproc)
            .arg(sweep)
            .output()
            .unwrap(),
    );
    for i in 0..runs {
        let run = format!("r{i:04}");
        let (a, b) = (
            trace(&co.join("runs").join(&run)),
            trace(&inproc.join("runs").join(&run)),
        );
        assert_eq!(a.len(), 300, "{run}");
        assert!(
            max_difference(&a, &b) < 1e-9,
            "{run} differs from in process"
        );
    }
}

/// `seeds` runs of case 4 shortened to 0.3 s.
fn short_sweep(dir: &Path, seeds: usize) -> PathBuf {
    let sweep = dir.join("sweep.toml");
    let text = format!("base = \"paper-case4\"\nseeds = {seeds}\n[axes]\nduration = [0.3]\n");
    std::fs::write(&sweep, text).unwrap();
    sweep
}

#[test]
fn a_controller_without_lanes_serves_a_sweep_on_the_runs_own_keys() {
    let dir = tempfile::tempdir().unwrap();
    let (endpoint, old) = laneless_controller(3);
    sweep_equal_to_in_process(dir.path(), &short_sweep(dir.path(), 3), &endpoint, 3);
    old.join().unwrap();
}

#[test]
fn forged_lane_commands_change_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let peer = Peer::start(&["--quiet"]);
    // Eve watches the lanes' commands and answers each with her own for the next step (no
    // nonce to echo), 1000 cN on every actuator, and garbage.
    let mut eve = Raw::connect(&peer.endpoint);
    let cid = eve.controller();
    eve.listen(&format!("esaa/default/controller/{cid}/lane/*/to_master"));
    let attack = eve.attack(move |eve| {
        let Ok(Event::Message(bytes)) = eve.events.recv_timeout(Duration::from_millis(200)) else {
            return false;
        };
        let Ok(Batch::Commands { lane, items, .. }) = Batch::decode(&bytes) else {
            return false;
        };
        let key = protocol::lane_to_master("default", &cid, &lane);
        let items = items
            .into_iter()
            .map(|c| protocol::Commanded {
                step: c.step + 1,
                nonce: 0,
                u: vec![1000.0; c.u.len()],
                active: vec![true; c.u.len()],
                ..c
            })
            .collect();
        eve.put(
            &key,
            Batch::Commands {
                v: VERSION,
                lane,
                items,
            }
            .encode(),
        );
        eve.put(&key, b"\x00garbage".to_vec());
        true
    });
    let sweep = short_sweep(dir.path(), 3);
    sweep_equal_to_in_process(dir.path(), &sweep, &peer.endpoint, 3);
    assert!(attack.end() > 100, "the attack hardly ran");
}

#[test]
fn forged_and_run_killing_messages_change_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let peer = Peer::start(&["--quiet"]);
    // Eve, on the same network with no credentials, sees every run's traffic.
    let mut eve = Raw::connect(&peer.endpoint);
    let cid = eve.controller();
    eve.listen("esaa/default/run/*/to_master");
    let attack = eve.attack(move |eve| {
        let Some(Message::Command {
            run, step, active, ..
        }) = eve.next(Duration::from_millis(200))
        else {
            return false;
        };
        let to_master = protocol::to_master("default", &run);
        let to_controller = protocol::to_controller("default", &run);
        // Injection: the next step's command, 1000 cN on the active set, at once.
        let command = |step: u64, nonce: u64| Message::Command {
            v: VERSION,
            run: run.clone(),
            step,
            nonce,
            u: active
                .iter()
                .map(|&on| if on { 1000.0 } else { 0.0 })
                .collect(),
            active: active.clone(),
            y_hat: 0.0,
            y_ref: 0.0,
        };
        eve.put(&to_master, command(step + 1, 0).encode());
        if step % 50 == 0 {
            // The messages that each killed a run before.
            eve.put(&to_master, b"\x00garbage".to_vec());
            eve.put(&to_controller, b"{not json".to_vec());
            let error = Message::Error {
                v: VERSION,
                run: run.clone(),
                step: None,
                code: protocol::ErrorCode::Other,
                message: "forged".into(),
            };
            eve.put(&to_master, error.encode());
            eve.put(
                &to_controller,
                Message::Stop {
                    v: VERSION,
                    run: run.clone(),
                }
                .encode(),
            );
            eve.measure(&run, step + 1_000_000); // out of order, never current
            let start = Message::Start {
                v: VERSION,
                run: run.clone(),
                plant: PlantInfo {
                    actuators: 10,
                    dt: 1e-3,
                    steps: 10,
                    model: "x".into(),
                },
                scenario: Box::new(short(0)),
                lane: None,
            };
            eve.put(&protocol::controller_start("default", &cid), start.encode());
        }
        true
    });
    let file = case(dir.path(), 4, 2.0, false);
    let d = equal_to_in_process(dir.path(), &file, &peer.endpoint, "attacked");
    let forged = attack.end();
    assert!(forged > 1000, "the attacker forged only {forged} commands");
    assert!(
        d <= 1e-9,
        "the attacked run differs from the in-process run by {d:e}"
    );
    let rows = trace(&dir.path().join("co-attacked"));
    assert!(
        rows.iter()
            .all(|r| r[5..15].iter().all(|u| u.abs() < 100.0)),
        "a forged force was applied"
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
    let mut raw = Raw::connect(&a.endpoint);
    let watch = transport::watch_liveliness(
        &raw.session,
        &protocol::controllers_alive("default"),
        raw.tx.clone(),
    )
    .unwrap();
    raw.subs.push(watch);
    let mut seen = std::collections::HashSet::new();
    while seen.len() < 3 {
        if let Event::Alive(key) = raw.events.recv_timeout(Duration::from_secs(20)).unwrap() {
            seen.insert(key);
        }
    }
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
fn a_flood_and_fuzzed_starts_get_no_reply_bounded_logs_and_the_controller_serves_on() {
    use rand::{Rng, SeedableRng};
    let dir = tempfile::tempdir().unwrap();
    let peer = Peer::start(&[]);
    let mut eve = Raw::connect(&peer.endpoint);
    let cid = eve.controller();
    eve.listen("esaa/**");
    let start_key = protocol::controller_start("default", &cid);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    // Huge messages, and the 1 MB run id that was echoed into replies and logs.
    let huge_id = format!(
        r#"{{"type":"start","v":2,"run":"{}"}}"#,
        "x".repeat(1 << 20)
    );
    for _ in 0..100 {
        eve.put(&start_key, huge_id.clone().into_bytes());
        eve.put(
            &protocol::v1::to_controller("default"),
            huge_id.clone().into_bytes(),
        );
    }
    // Arbitrary bytes, and valid starts with one field replaced by an arbitrary JSON value.
    let valid: serde_json::Value = serde_json::from_slice(
        &Message::Start {
            v: VERSION,
            run: "fuzz".into(),
            plant: PlantInfo {
                actuators: 10,
                dt: 1e-3,
                steps: 10,
                model: "m".into(),
            },
            scenario: Box::new(short(0)),
            lane: None,
        }
        .encode(),
    )
    .unwrap();
    let paths = [
        "/plant/actuators",
        "/plant/dt",
        "/plant/steps",
        "/scenario/duration",
        "/scenario/dt",
        "/scenario/plant/actuators",
        "/scenario/plant/noise_step",
        "/scenario/plant/m",
        "/scenario/plant/k1",
        "/scenario/name",
        "/scenario/reference/amplitude",
        "/scenario/selection/kstar",
        "/scenario/selection/active_time",
        "/scenario/controller/R",
    ];
    let mut fuzzed = 0;
    for i in 0..3000 {
        if i % 3 == 0 {
            let len = rng.random_range(0..300);
            eve.put(&start_key, (0..len).map(|_| rng.random::<u8>()).collect());
            continue;
        }
        let mut m = valid.clone();
        m["run"] = format!("fuzz{i}").into();
        let value: serde_json::Value = match rng.random_range(0..7) {
            0 => serde_json::json!(rng.random::<u64>()),
            1 => serde_json::json!(rng.random::<i64>()),
            2 => serde_json::json!(f64::from_bits(rng.random::<u64>()).to_string()),
            3 => serde_json::json!(rng.random::<f64>() * 10f64.powi(rng.random_range(-300..300))),
            4 => serde_json::json!("../".repeat(rng.random_range(1..100))),
            5 => serde_json::json!([1, 2, {"a": null}]),
            _ => serde_json::json!(null),
        };
        *m.pointer_mut(paths[rng.random_range(0..paths.len())])
            .unwrap() = value;
        eve.put(&start_key, serde_json::to_vec(&m).unwrap());
        fuzzed += 1;
    }
    // The honest run, meanwhile and after: served, equal to the in-process run.
    let file = case(dir.path(), 1, 1.0, false);
    let d = equal_to_in_process(dir.path(), &file, &peer.endpoint, "flood");
    assert!(d <= 1e-9);
    // Replies: only errors to fuzzed starts (each to its own run), never to garbage.
    let mut replies = 0;
    while let Some(m) = eve.next(Duration::from_millis(500)) {
        match m {
            // The honest master may hear `busy` while fuzzed starts fill the slots (on a
            // loaded machine they plan for longer): it waits and retries, as specified.
            Message::Error {
                code: protocol::ErrorCode::Busy,
                ..
            } => {}
            Message::Error { run, .. } => {
                assert!(run.starts_with("fuzz") || run == "x", "an error to {run}");
                replies += 1;
            }
            Message::Start { .. } | Message::Measurement { .. } | Message::Stop { .. } => {}
            Message::Ready { run, .. } | Message::Command { run, .. } => {
                assert!(
                    !run.starts_with("fuzz"),
                    "a fuzzed start was planned: {run}"
                )
            }
        }
    }
    assert!(
        replies <= fuzzed,
        "{replies} replies to {fuzzed} fuzzed starts"
    );
    let log = peer.log();
    assert!(
        log.len() < 2 * fuzzed * 200,
        "the log grew to {} bytes",
        log.len()
    );
    assert!(
        !log.contains(&"x".repeat(100)),
        "the huge id was echoed into the log"
    );
    let rss: f64 = log
        .lines()
        .find_map(|l| l.split("peak resident memory ").nth(1))
        .and_then(|r| r.split(' ').next())
        .and_then(|v| v.parse().ok())
        .expect("the finished run logs its memory");
    assert!(rss < 300.0, "controller peak memory {rss} MiB");
}

#[test]
fn a_version_1_master_gets_a_clear_refusal() {
    let peer = Peer::start(&["--quiet"]);
    let mut raw = Raw::connect(&peer.endpoint);
    raw.controller();
    raw.listen(&protocol::v1::to_master("default"));
    raw.put(
        &protocol::v1::to_controller("default"),
        br#"{"type":"start","v":1,"run":"old-master","plant":{},"scenario":{}}"#.to_vec(),
    );
    let (code, message) = refusal(raw.next(Duration::from_secs(20)).expect("a refusal"));
    assert_eq!(code, protocol::ErrorCode::Version);
    assert!(message.contains("protocol version 2"), "{message}");
}
