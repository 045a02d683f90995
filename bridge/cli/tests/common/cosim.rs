//! The co-simulation tests' own helpers: the controller service as a child, masters, raw
//! Zenoh sessions that forge messages, and the in-process references they are compared with.
#![allow(dead_code, unused_imports)]

pub use super::{esaa, poll, port, root, wait_for, Logged, Reap, PATIENCE};
pub use esaa_cosim::scenario::paper_case;
pub use esaa_link::transport::{self, Event, Network};
pub use esaa_wire::seal::{public_key, transcript};
pub use esaa_wire::{
    self as protocol, Batch, Direction, Envelope, Ephemeral, Hello, Message, PlantInfo, RunKey,
    Sealed, VERSION,
};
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
    scenario(dir, &format!("paper-case{i}"), duration, noise)
}

/// `scenarios/NAME.toml` cut to `duration`, noise on or off, written into `dir`.
pub fn scenario(dir: &Path, name: &str, duration: f64, noise: bool) -> PathBuf {
    let text = std::fs::read_to_string(root().join(format!("scenarios/{name}.toml"))).unwrap();
    let mut s: toml::Value = toml::from_str(&text).unwrap();
    s["duration"] = duration.into();
    s.as_table_mut()
        .unwrap()
        .entry("plant")
        .or_insert(toml::Value::Table(Default::default()))["noise"] = noise.into();
    let path = dir.join(format!("{name}-{noise}.toml"));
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
    /// The runs it started as a master, with their keys.
    pub runs: std::sync::Mutex<std::collections::HashMap<String, RawRun>>,
}

/// A run a [`Raw`] started: its key for the offer and, once agreed, the run key.
pub struct RawRun {
    pub ours: Ephemeral,
    pub cid: String,
    pub key: Option<RunKey>,
}

/// An envelope sealed under a key nobody holds, with counter `n`: what an attacker without the
/// run's key can send at best.
pub fn forged(run: &str, n: u64, m: &Message) -> Vec<u8> {
    let mut sealed = stranger_key(run).seal_one(&m.encode());
    sealed.n = n;
    Envelope::from(sealed).encode()
}

/// A run key agreed with a stranger's public key: valid crypto, nobody's run.
pub fn stranger_key(run: &str) -> RunKey {
    let (a, b) = (Ephemeral::new(), Ephemeral::new());
    a.agree(&b.public_bytes(), b"stranger", run, Direction::ToMaster)
        .unwrap()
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
            runs: Default::default(),
        }
    }

    pub fn listen(&mut self, key: &str) {
        let sub = transport::subscribe(&self.session, key, self.tx.clone()).unwrap();
        self.subs.push(sub);
    }

    /// Watches the controllers' tokens: each appears as an event.
    fn watch_controllers(&mut self) {
        let watch = transport::watch_liveliness(
            &self.session,
            &protocol::controllers_alive("default"),
            self.tx.clone(),
        )
        .unwrap();
        self.subs.push(watch);
    }

    /// Waits until `n` controllers have shown up.
    pub fn controllers(&mut self, n: usize) {
        self.watch_controllers();
        let mut seen = std::collections::HashSet::new();
        while seen.len() < n {
            if let Event::Alive(key) = self.events.recv_timeout(PATIENCE).unwrap() {
                seen.insert(key);
            }
        }
    }

    /// The id of the first controller to show up.
    pub fn controller(&mut self) -> String {
        self.watch_controllers();
        loop {
            if let Event::Alive(key) = self.events.recv_timeout(PATIENCE).unwrap() {
                return protocol::controller_of(&key).unwrap().to_owned();
            }
        }
    }

    pub fn put(&self, key: &str, bytes: Vec<u8>) {
        transport::put(&self.session, key.to_owned(), bytes).unwrap();
    }

    /// The next message within `timeout` that it can read: one of its own runs', opened under
    /// the run's key (agreed from the controller's hello), or one sent in the clear (a start, a
    /// version refusal of this version); `None` if none came.
    pub fn next(&self, timeout: Duration) -> Option<Message> {
        let deadline = Instant::now() + timeout;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            match self.events.recv_timeout(left) {
                Ok(Event::Message(bytes)) => {
                    if let Some(m) = self.read(&bytes) {
                        return Some(m);
                    }
                }
                Ok(_) => continue,
                Err(_) => return None,
            }
        }
    }

    /// What `bytes` says, if this side can read it.
    pub fn read(&self, bytes: &[u8]) -> Option<Message> {
        let Ok(envelope) = Envelope::decode(bytes) else {
            return Message::decode(bytes).ok();
        };
        self.open(&envelope.sealed, envelope.hello.as_ref())
    }

    /// Opens a sealed message of one of its runs (agreeing the key from `hello` first).
    pub fn open(&self, sealed: &Sealed, hello: Option<&Hello>) -> Option<Message> {
        let mut runs = self.runs.lock().unwrap();
        let r = runs.get_mut(&sealed.run)?;
        if r.key.is_none() {
            let hello = hello.filter(|h| h.controller == r.cid)?;
            let theirs = public_key(&hello.key).ok()?;
            let t = transcript(&sealed.run, &r.cid, &r.ours.public_bytes(), &theirs);
            r.key = Some(
                r.ours
                    .agree(&theirs, &t, &sealed.run, Direction::ToController)
                    .ok()?,
            );
        }
        let key = r.key.as_mut()?;
        let plain = if hello.is_some() {
            key.open_with_hello(sealed)
        } else {
            key.open(sealed)
        };
        Message::decode_opened(&plain.ok()??).ok()
    }

    /// `m` sealed under the key of its run, one of this side's.
    pub fn seal(&self, m: &Message) -> Sealed {
        let mut runs = self.runs.lock().unwrap();
        let key = runs.get_mut(m.run()).and_then(|r| r.key.as_mut());
        key.expect("a run of this side's, started")
            .seal_one(&m.encode())
    }

    /// Starts `run` of `s` on controller `cid` as a master would (holding the run's token) and
    /// returns the answer.
    pub fn start(&mut self, cid: &str, run: &str, s: &esaa_cosim::Scenario) -> Message {
        self.start_on(cid, run, s, None)
    }

    /// The start of `run` of `s` as a master sends it, its key remembered for the answer.
    pub fn start_message(
        &self,
        cid: &str,
        run: &str,
        s: &esaa_cosim::Scenario,
        lane: Option<&str>,
    ) -> Message {
        let ours = Ephemeral::new();
        let key = ours.public();
        self.runs.lock().unwrap().insert(
            run.into(),
            RawRun {
                ours,
                cid: cid.into(),
                key: None,
            },
        );
        Message::Start {
            v: VERSION,
            run: run.into(),
            key,
            plant: PlantInfo {
                actuators: s.plant.actuators,
                dt: s.dt,
                steps: s.steps(),
                model: "raw".into(),
            },
            scenario: Box::new(s.clone()),
            lane: lane.map(str::to_owned),
        }
    }

    /// Holds `run`'s master token and listens to its answers.
    pub fn hold(&mut self, run: &str) {
        let token = self
            .session
            .liveliness()
            .declare_token(protocol::master_alive("default", run))
            .wait()
            .unwrap();
        self.tokens.push(token);
        self.listen(&protocol::to_master("default", run));
    }

    /// [`Raw::start`], the run on `lane` when given: the answer after `accepted`.
    pub fn start_on(
        &mut self,
        cid: &str,
        run: &str,
        s: &esaa_cosim::Scenario,
        lane: Option<&str>,
    ) -> Message {
        self.hold(run);
        let start = self.start_message(cid, run, s, lane);
        self.put(&protocol::controller_start("default", cid), start.encode());
        loop {
            match self.next(Duration::from_secs(60)) {
                Some(Message::Accepted { .. }) => continue,
                Some(m) => return m,
                None => panic!("no answer to the start of {run}"),
            }
        }
    }

    pub fn measure(&self, run: &str, step: u64) {
        self.send(&Message::Measurement {
            v: VERSION,
            run: run.into(),
            step,
            t: step as f64 * 1e-3,
            y: 0.0,
        });
    }

    /// `m` sealed under its run's key (one of this side's) on the run's key to its controller.
    pub fn send(&self, m: &Message) {
        let frame = Envelope::from(self.seal(m)).encode();
        self.put(&protocol::to_controller("default", m.run()), frame);
    }

    /// A lane's measurements: (run, step) each, sealed under each run's key (a run not of this
    /// side's under a stranger's).
    pub fn measurements(&self, lane: &str, items: &[(&str, u64)]) -> Vec<u8> {
        let items = items
            .iter()
            .map(|&(run, step)| {
                let m = Message::Measurement {
                    v: VERSION,
                    run: run.into(),
                    step,
                    t: step as f64 * 1e-3,
                    y: 0.0,
                };
                if self.runs.lock().unwrap().contains_key(run) {
                    self.seal(&m)
                } else {
                    stranger_key(run).seal_one(&m.encode())
                }
            })
            .collect();
        Batch::Measurements {
            v: VERSION,
            lane: lane.into(),
            items,
        }
        .encode()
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

    /// A [`Flood`] of starts to `cid` from the ids `runs`, whose tokens she now holds, in turn:
    /// about 500 a second (one per 2 ms until told to stop), a rate this machine carries beside
    /// the master (flat out, the flood takes its cores).
    pub fn flood(mut self, cid: &str, runs: Vec<String>) -> Flood {
        for run in &runs {
            self.hold(run);
        }
        let (stop, stopped) = mpsc::channel::<()>();
        let key = protocol::controller_start("default", cid);
        let cid = cid.to_owned();
        let thread = std::thread::spawn(move || {
            let mut sent = 0u64;
            while let Err(mpsc::RecvTimeoutError::Timeout) =
                stopped.recv_timeout(Duration::from_millis(2))
            {
                let run = &runs[sent as usize % runs.len()];
                let start = self.start_message(&cid, run, &short(0), None);
                self.put(&key, start.encode());
                sent += 1;
            }
            sent
        });
        Flood { stop, thread }
    }
}

/// Eve's flood of light starts (paper case 1, 1 s) to a controller, from run ids whose tokens she
/// holds, until [`Flood::end`].
pub struct Flood {
    stop: mpsc::Sender<()>,
    thread: std::thread::JoinHandle<u64>,
}

impl Flood {
    /// Stops the flood; how many starts it sent.
    pub fn end(self) -> u64 {
        let _ = self.stop.send(());
        self.thread.join().unwrap()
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
        let got: Vec<(String, u64)> = match Batch::decode(&bytes) {
            Ok(Batch::Commands { items, .. }) => items
                .iter()
                .filter_map(|s| match raw.open(s, None) {
                    Some(Message::Command { run, step, .. }) => Some((format!("lane:{run}"), step)),
                    _ => None,
                })
                .collect(),
            _ => match raw.read(&bytes) {
                Some(Message::Command { run, step, .. }) => vec![(format!("own:{run}"), step)],
                _ => continue,
            },
        };
        for (who, st) in got {
            let done = who.split_once(':').unwrap().1 == run && st == step;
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

/// The controller's end of a run as a hand-written controller plays it: the key agreed from the
/// start, and its hello on the first message.
pub struct Answering {
    pub key: RunKey,
    pub hello: Option<Hello>,
}

impl Answering {
    /// Takes the start `m` as controller `cid` (None for anything but a start with a key).
    pub fn accept(cid: &str, m: &Message) -> Option<Self> {
        let Message::Start { run, key, .. } = m else {
            return None;
        };
        let theirs = public_key(key).ok()?;
        let ours = Ephemeral::new();
        let t = transcript(run, cid, &theirs, &ours.public_bytes());
        Some(Self {
            key: ours.agree(&theirs, &t, run, Direction::ToMaster).ok()?,
            hello: Some(Hello {
                controller: cid.into(),
                key: ours.public(),
                cert: None,
                sig: None,
            }),
        })
    }

    /// `m` sealed for the master: the envelopes to publish (several for a long message).
    pub fn envelopes(&mut self, m: &Message) -> Vec<Vec<u8>> {
        Envelope::frames(&mut self.key, self.hello.take(), m)
    }

    /// The master's message in `bytes`, if it opens under the run's key.
    pub fn open(&mut self, bytes: &[u8]) -> Option<Message> {
        let e = Envelope::decode(bytes).ok()?;
        Message::decode(&self.key.open(&e.sealed).ok()??).ok()
    }
}

/// What a fake controller sends: a message sealed under the run's key, or raw bytes.
pub enum Reply {
    Sealed(Message),
    /// As `Sealed`, each frame first as a copy re-marked `more` (by someone on the path).
    ReMarked(Message),
    Raw(Vec<u8>),
}

/// A hand-written controller `name` playing the protocol's crypto correctly: `answer` for
/// each message of a run it gets (the start, then what opens under the run's key), until
/// 15 s of silence.
pub fn answering_controller(
    name: &'static str,
    answer: impl Fn(Message) -> Vec<Reply> + Send + 'static,
) -> (String, std::thread::JoinHandle<()>) {
    hand_written_controller(name, move |session, rx| {
        let mut runs: std::collections::HashMap<String, Answering> = Default::default();
        while let Ok(e) = rx.recv_timeout(Duration::from_secs(15)) {
            let Event::Message(bytes) = e else { continue };
            let m = match Message::decode(&bytes) {
                Ok(m @ Message::Start { .. }) => {
                    let Some(a) = Answering::accept(name, &m) else {
                        continue;
                    };
                    runs.insert(m.run().to_owned(), a);
                    m
                }
                _ => {
                    let Ok(e) = Envelope::decode(&bytes) else {
                        continue;
                    };
                    let Some(m) = runs.get_mut(&e.sealed.run).and_then(|a| a.open(&bytes)) else {
                        continue;
                    };
                    m
                }
            };
            let run = m.run().to_owned();
            for reply in answer(m) {
                let out = match reply {
                    Reply::Sealed(m) => runs.get_mut(&run).unwrap().envelopes(&m),
                    Reply::ReMarked(m) => {
                        let frames = runs.get_mut(&run).unwrap().envelopes(&m);
                        let re_mark = |b: &Vec<u8>| {
                            let mut e = Envelope::decode(b).unwrap();
                            e.sealed.more = true;
                            e.encode()
                        };
                        frames
                            .iter()
                            .flat_map(|b| [re_mark(b), b.clone()])
                            .collect()
                    }
                    Reply::Raw(b) => vec![b],
                };
                for bytes in out {
                    transport::put(session, protocol::to_master("default", &run), bytes).unwrap();
                }
            }
        }
    })
}

/// A fake controller: `answer` for each message it gets.
pub fn fake_controller(answer: fn(Message) -> Vec<Reply>) -> (String, std::thread::JoinHandle<()>) {
    answering_controller("fake", answer)
}

/// A 1 s run of paper case 1 against a fake controller: it must fail (exit 1); its stderr and
/// the folder holding its output `out`.
pub fn master_against_fake(answer: fn(Message) -> Vec<Reply>) -> (String, tempfile::TempDir) {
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

/// The command a hostile controller answers with: 1000 cN on every actuator of ten.
pub fn forceful(run: String, step: u64) -> Message {
    Message::Command {
        v: VERSION,
        run,
        step,
        u: vec![1000.0; 10],
        active: vec![true; 10],
        y_hat: 0.0,
        y_ref: 0.0,
    }
}

pub fn implausible_ready(m: Message) -> Vec<Reply> {
    match m {
        Message::Start { run, .. } => vec![Reply::Sealed(Message::Ready {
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
        })],
        Message::Measurement { run, step, .. } => vec![Reply::Sealed(forceful(run, step))],
        _ => vec![],
    }
}

/// Runs `file` co-simulated through `endpoint` and in process; the largest trace difference.
pub fn equal_to_in_process(dir: &Path, file: &Path, endpoint: &str, tag: &str) -> f64 {
    equal_to_in_process_with(dir, file, endpoint, tag, &[])
}

/// [`equal_to_in_process`] with the master's `extra` arguments.
pub fn equal_to_in_process_with(
    dir: &Path,
    file: &Path,
    endpoint: &str,
    tag: &str,
    extra: &[&str],
) -> f64 {
    let co = dir.join(format!("co-{tag}"));
    check(
        &master(file, endpoint, &co, extra)
            .wait_with_output()
            .unwrap(),
    );
    max_difference(&trace(&in_process(dir, file, tag)), &trace(&co))
}

/// Runs `file` in process into `dir/in-TAG`, which it returns.
pub fn in_process(dir: &Path, file: &Path, tag: &str) -> PathBuf {
    let out = dir.join(format!("in-{tag}"));
    check(
        &esaa()
            .args(["run", "--in-process"])
            .arg(file)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap(),
    );
    out
}

/// The peak resident memory a controller's log gives for its first finished run, MiB.
/// Peak resident memory of process `pid`, MiB (VmHWM), read while it runs.
pub fn peak_rss_of(pid: u32) -> f64 {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap();
    let line = status.lines().find(|l| l.starts_with("VmHWM:")).unwrap();
    line.split_whitespace()
        .nth(1)
        .unwrap()
        .parse::<f64>()
        .unwrap()
        / 1024.0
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
            let (run, reply) = match Message::decode(&bytes) {
                Ok(m @ Message::Start { .. }) => {
                    let a = Answering::accept("old", &m).unwrap();
                    let Message::Start {
                        run,
                        plant,
                        scenario,
                        ..
                    } = m
                    else {
                        unreachable!()
                    };
                    let planned = esaa_cosim::run::plan_run(&scenario, plant.steps).unwrap();
                    serving.insert(run.clone(), (planned.controller, a));
                    let ready = Message::Ready {
                        v: VERSION,
                        run: run.clone(),
                        controller: "old".into(),
                        lane: None,
                        plan: planned.summary,
                    };
                    (run.clone(), ready)
                }
                _ => {
                    let Ok(e) = Envelope::decode(&bytes) else {
                        continue;
                    };
                    let run = e.sealed.run.clone();
                    let Some((controller, a)) = serving.get_mut(&run) else {
                        continue;
                    };
                    match a.open(&bytes) {
                        Some(Message::Measurement { step, y, .. }) => {
                            let c = controller.tick(step, y).unwrap();
                            let command = Message::Command {
                                v: VERSION,
                                run: run.clone(),
                                step,
                                u: c.u.to_vec(),
                                active: c.active.to_vec(),
                                y_hat: c.y_hat,
                                y_ref: c.y_ref,
                            };
                            (run, command)
                        }
                        Some(Message::Stop { .. }) => {
                            finished += usize::from(serving.remove(&run).is_some());
                            continue;
                        }
                        _ => continue,
                    }
                }
            };
            let key = protocol::to_master("default", &run);
            for bytes in serving.get_mut(&run).unwrap().1.envelopes(&reply) {
                transport::put(session, key.clone(), bytes).unwrap();
            }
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
