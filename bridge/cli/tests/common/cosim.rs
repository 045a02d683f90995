//! The co-simulation tests' own helpers: the controller service as a child, masters, raw
//! Zenoh sessions that forge messages, and the in-process references they are compared with.
#![allow(dead_code, unused_imports)]

pub use super::{esaa, poll, port, root, wait_for, Logged, Reap, PATIENCE};
pub use esaa_cosim::scenario::paper_case;
pub use esaa_link::transport::{self, Event, Network};
pub use esaa_wire::{self as protocol, Batch, Message, PlantInfo, VERSION};
pub use std::path::{Path, PathBuf};
pub use std::process::{Child, Command, Output, Stdio};
pub use std::sync::mpsc;
pub use std::time::{Duration, Instant};
pub use zenoh::Wait;

pub fn check(o: &Output) {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

pub fn trace(dir: &Path) -> Vec<Vec<f64>> {
    let text = std::fs::read_to_string(dir.join("trace.csv")).unwrap();
    text.lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect()
}

pub fn max_difference(a: &[Vec<f64>], b: &[Vec<f64>]) -> f64 {
    assert_eq!(a.len(), b.len(), "trace lengths");
    a.iter()
        .zip(b)
        .flat_map(|(x, y)| x.iter().zip(y).map(|(p, q)| (p - q).abs()))
        .fold(0.0, f64::max)
}

/// Paper case `i` (1-based) shortened to `duration`, with noise on or off.
pub fn case(dir: &Path, i: usize, duration: f64, noise: bool) -> PathBuf {
    let text =
        std::fs::read_to_string(root().join(format!("scenarios/paper-case{i}.toml"))).unwrap();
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

/// A controller peer on a loopback port the system picks, killed when dropped.
pub struct Peer {
    pub proc: Logged,
    pub endpoint: String,
}

impl Peer {
    pub fn start(extra: &[&str]) -> Peer {
        Self::start_with(extra, |_| {})
    }

    /// With the command adjusted by `adjust` before it starts.
    pub fn start_with(extra: &[&str], adjust: impl FnOnce(&mut Command)) -> Peer {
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

    pub fn id(&self) -> u32 {
        self.proc.id()
    }

    /// Waits until the peer has logged `text`.
    pub fn wait_for(&self, text: &str) {
        self.proc.wait_for(text)
    }

    pub fn kill(&mut self) {
        self.proc.kill()
    }

    /// Stops the peer and returns all it logged: its stderr read to the end, not for a while.
    pub fn log(self) -> String {
        self.proc.log()
    }
}

pub fn master(file: &Path, endpoint: &str, out: &Path, extra: &[&str]) -> Child {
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
pub fn zenoh_threads(pid: u32) -> Vec<String> {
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

/// The scheduling policy of process `pid`'s main thread (field 41 of /proc/PID/stat).
#[cfg(target_os = "linux")]
pub fn policy(pid: u32) -> i32 {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap();
    // The fields after the command name, which is in parentheses and may hold spaces.
    let rest = &stat[stat.rfind(')').unwrap() + 2..];
    rest.split(' ').nth(41 - 3).unwrap().parse().unwrap()
}

/// The local addresses (hex, as /proc/net/tcp gives them) process `pid` listens on.
#[cfg(target_os = "linux")]
pub fn listening(pid: u32) -> Vec<String> {
    sockets(pid, "0A")
}

/// The local addresses of process `pid`'s TCP sockets in `state` (/proc/net/tcp's hex: 0A
/// listening, 01 established).
#[cfg(target_os = "linux")]
pub fn sockets(pid: u32, state: &str) -> Vec<String> {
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
pub fn children(pid: u32) -> Vec<u32> {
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
pub fn connected(pid: u32) -> bool {
    !sockets(pid, "01").is_empty()
}

/// Runs a sweep of `runs` runs of `duration` s, case 4, with `args`, and gathers every zenoh
/// thread name and every listening socket its controller children have while it runs.
#[cfg(target_os = "linux")]
pub fn sweep_children(runs: usize, duration: f64, args: &[&str]) -> (Vec<String>, Vec<String>) {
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
    let status = poll("the sweep to end", Duration::from_secs(300), || {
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

/// A hand-written zenoh peer, to send what a correct master or controller never would and to
/// watch what goes by, as an attacker on the same network can.
pub struct Raw {
    pub session: zenoh::Session,
    pub events: mpsc::Receiver<Event>,
    pub tx: mpsc::Sender<Event>,
    pub subs: Vec<zenoh::pubsub::Subscriber<()>>,
    pub tokens: Vec<zenoh::liveliness::LivelinessToken>,
}

impl Raw {
    pub fn connect(endpoint: &str) -> Raw {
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

    pub fn listen(&mut self, key: &str) {
        let sub = transport::subscribe(&self.session, key, self.tx.clone()).unwrap();
        self.subs.push(sub);
    }

    /// The id of the first controller to show up.
    pub fn controller(&mut self) -> String {
        let watch = transport::watch_liveliness(
            &self.session,
            &protocol::controllers_alive("default"),
            self.tx.clone(),
        )
        .unwrap();
        self.subs.push(watch);
        loop {
            if let Event::Alive(key) = self.events.recv_timeout(PATIENCE).unwrap() {
                return protocol::controller_of(&key).unwrap().to_owned();
            }
        }
    }

    pub fn put(&self, key: &str, bytes: Vec<u8>) {
        self.session.put(key, bytes).wait().unwrap();
    }

    /// The next decodable message within `timeout`, or `None`.
    pub fn next(&self, timeout: Duration) -> Option<Message> {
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
    pub fn start(&mut self, cid: &str, run: &str, s: &esaa_cosim::Scenario) -> Message {
        self.start_on(cid, run, s, None)
    }

    /// [`Raw::start`], the run on `lane` when given.
    pub fn start_on(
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

    pub fn measure(&self, run: &str, step: u64) {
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
    pub fn attack(self, mut forge: impl FnMut(&Raw) -> bool + Send + 'static) -> Attack {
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

pub struct Attack {
    pub stop: std::sync::Arc<std::sync::atomic::AtomicBool>,
    pub thread: std::thread::JoinHandle<u64>,
}

impl Attack {
    /// Stops the attack; how many times it forged.
    pub fn end(self) -> u64 {
        self.stop.store(true, std::sync::atomic::Ordering::Relaxed);
        self.thread.join().unwrap()
    }
}

/// A lane's measurements: (run, step) each, the nonce 1000 step + the run's last letter.
pub fn measurements(lane: &str, items: &[(&str, u64)]) -> Vec<u8> {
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

pub fn nonce(run: &str, step: u64) -> u64 {
    1000 * step + u64::from(*run.as_bytes().last().unwrap())
}

/// What came back, in order, until (and with) the first reply that answers `run`'s `step`:
/// (key kind, run, step) of every command, in a lane's message or its own.
pub fn replies_until(raw: &Raw, run: &str, step: u64) -> Vec<(String, u64)> {
    let mut seen = Vec::new();
    let deadline = Instant::now() + PATIENCE;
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

pub fn short(i: usize) -> esaa_cosim::Scenario {
    let mut s = paper_case(i);
    s.duration = 0.01;
    s
}

pub fn refusal(m: Message) -> (protocol::ErrorCode, String) {
    match m {
        Message::Error { code, message, .. } => (code, message),
        other => panic!("expected an error, got {other:?}"),
    }
}

/// A hand-written controller `name` on a loopback port the system picks: its token, and its start key and
/// every run's measurements into the receiver that `serve` answers from, on a thread of its own.
pub fn hand_written_controller(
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
pub fn fake_controller(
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
pub fn master_against_fake(answer: fn(Message) -> Option<Vec<u8>>) -> (String, tempfile::TempDir) {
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

pub fn implausible_ready(m: Message) -> Option<Vec<u8>> {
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

/// Runs `file` co-simulated through `endpoint` and in process; the largest trace difference.
pub fn equal_to_in_process(dir: &Path, file: &Path, endpoint: &str, tag: &str) -> f64 {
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
pub fn laneless_controller(runs: usize) -> (String, std::thread::JoinHandle<()>) {
    hand_written_controller("old", move |session, rx| {
        let mut serving = std::collections::HashMap::new();
        let mut finished = 0;
        while finished < runs {
            let Ok(Event::Message(bytes)) = rx.recv_timeout(PATIENCE) else {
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
pub fn sweep_equal_to_in_process(dir: &Path, sweep: &Path, endpoint: &str, runs: usize) {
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
pub fn short_sweep(dir: &Path, seeds: usize) -> PathBuf {
    let sweep = dir.join("sweep.toml");
    let text = format!("base = \"paper-case4\"\nseeds = {seeds}\n[axes]\nduration = [0.3]\n");
    std::fs::write(&sweep, text).unwrap();
    sweep
}
