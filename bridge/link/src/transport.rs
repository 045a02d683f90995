//! Zenoh sessions for the master and the controller peer: configuration from an optional zenoh
//! config file plus explicit endpoints, and one event channel per side into which the message
//! subscriber and the liveliness watch both feed (so one blocking receive sees either).

use crate::LinkError;
use std::path::PathBuf;
use std::sync::mpsc;
use zenoh::sample::SampleKind;
/// A zenoh session: the handle every run of one master (or one controller) shares.
pub use zenoh::Session;
use zenoh::Wait;

/// The namespace of a deployment that names none.
pub const DEFAULT_NAMESPACE: &str = "default";

/// Where and how to reach the other side (the command line of `esaa` and `esaa-controller`
/// fills it in).
#[derive(Clone, Debug)]
pub struct Network {
    /// Key prefix esaa/NAMESPACE/ of this deployment.
    pub namespace: String,
    /// A zenoh JSON5 config file (routers, timeouts, ...); the options below override it.
    pub config: Option<PathBuf>,
    /// Endpoint to listen on, e.g. tcp/0.0.0.0:7447 (repeatable).
    pub listen: Vec<String>,
    /// Endpoint of a peer or router to connect to, e.g. tcp/192.168.1.5:7447 (repeatable).
    pub connect: Vec<String>,
    /// Turn on UDP multicast scouting (off by default, so runs stay on their explicit endpoints).
    pub multicast: bool,
    pub security: Security,
    /// Open no listener (a master's own controller child, reached only through the session it
    /// connects to); otherwise a peer given no `listen` gets zenoh's default, every interface.
    pub listen_nowhere: bool,
}

/// Mutual TLS and user/password authentication: the settings of zenoh's
/// `transport/link/tls` and `transport/auth/usrpwd` a deployment needs (docs/protocol.md,
/// "Securing a deployment").
#[derive(Clone, Debug, Default)]
pub struct Security {
    /// The CA certificate (PEM) that signs every peer's certificate; with --tls-cert, tls/
    /// endpoints use mutual TLS.
    pub tls_ca: Option<PathBuf>,
    /// This peer's certificate (PEM), signed by --tls-ca; its common name is its identity for
    /// access control.
    pub tls_cert: Option<PathBuf>,
    /// The private key (PEM) of --tls-cert.
    pub tls_key: Option<PathBuf>,
    /// User name to authenticate with (zenoh usrpwd; with --password-file).
    pub user: Option<String>,
    /// A file holding the password of --user (its first line).
    pub password_file: Option<PathBuf>,
    /// On a listening side: the file of accepted `user:password` lines.
    pub users: Option<PathBuf>,
}

impl Default for Network {
    fn default() -> Self {
        Self {
            namespace: DEFAULT_NAMESPACE.into(),
            config: None,
            listen: Vec::new(),
            connect: Vec::new(),
            multicast: false,
            security: Security::default(),
            listen_nowhere: false,
        }
    }
}

impl Security {
    /// The zenoh settings, as (key, JSON value).
    fn settings(&self) -> Result<Vec<(&'static str, String)>, LinkError> {
        let path = |p: &PathBuf, flag: &str| -> Result<String, LinkError> {
            let p = std::fs::canonicalize(p)
                .map_err(|e| LinkError::setting(format_args!("{flag} {}", p.display()), e))?;
            Ok(serde_json::to_string(&p.to_string_lossy()).expect("a string"))
        };
        let mut out = Vec::new();
        if let (Some(ca), Some(cert), Some(key)) = (&self.tls_ca, &self.tls_cert, &self.tls_key) {
            let (ca, cert, key) = (
                path(ca, "--tls-ca")?,
                path(cert, "--tls-cert")?,
                path(key, "--tls-key")?,
            );
            out.push(("transport/link/tls/root_ca_certificate", ca));
            out.push(("transport/link/tls/listen_certificate", cert.clone()));
            out.push(("transport/link/tls/listen_private_key", key.clone()));
            out.push(("transport/link/tls/connect_certificate", cert));
            out.push(("transport/link/tls/connect_private_key", key));
            out.push(("transport/link/tls/enable_mtls", "true".into()));
            out.push(("transport/link/tls/verify_name_on_connect", "true".into()));
        }
        if let (Some(user), Some(file)) = (&self.user, &self.password_file) {
            let text = std::fs::read_to_string(file).map_err(|e| {
                LinkError::setting(format_args!("--password-file {}", file.display()), e)
            })?;
            let password = text.lines().next().unwrap_or("").trim_end();
            let json = |v: &str| serde_json::to_string(v).expect("a string");
            out.push(("transport/auth/usrpwd/user", json(user)));
            out.push(("transport/auth/usrpwd/password", json(password)));
        }
        if let Some(users) = &self.users {
            out.push((
                "transport/auth/usrpwd/dictionary_file",
                path(users, "--users")?,
            ));
        }
        Ok(out)
    }
}

impl Network {
    /// Whether the user said where the other side is (else the master starts its own).
    pub fn is_explicit(&self) -> bool {
        !self.connect.is_empty() || !self.listen.is_empty() || self.config.is_some()
    }
}

/// What a side's receive loop can see.
#[derive(Clone, Debug)]
pub enum Event {
    /// A payload on this side's message key.
    Message(Vec<u8>),
    /// A liveliness token of the other side appeared (key given).
    Alive(String),
    /// It disappeared: that process or its session is gone.
    Gone(String),
    /// A run's sealed message taken off the network by a lane, which delivers each run's
    /// command to that run.
    Sealed(esaa_wire::Sealed),
}

/// A peer session (master or controller) on `net`.
pub fn open(net: &Network) -> Result<Session, LinkError> {
    open_as(net, "peer")
}

/// A router session: forwards between the peers connected to it, under its config's access
/// control (`esaa router`).
pub fn open_router(net: &Network) -> Result<Session, LinkError> {
    // A router has no one else to tell: zenoh's own warnings (links closed, access denied) on
    // stderr, RUST_LOG for more.
    zenoh::init_log_from_env_or("warn");
    open_as(net, "router")
}

/// Zenoh's reassembly limit for one message, bytes: above [`MAX_MESSAGE`](esaa_wire::MAX_MESSAGE)
/// with room, far below zenoh's default of 1 GiB that one sender could make us hold.
const MAX_ZENOH_MESSAGE: usize = 1 << 20;

fn open_as(net: &Network, mode: &str) -> Result<Session, LinkError> {
    // zenoh's own log, when RUST_LOG asks for it.
    zenoh::try_init_log_from_env();
    esaa_wire::check_id(&net.namespace).map_err(|e| LinkError::setting("--namespace", e))?;
    let mut config = match &net.config {
        Some(path) => {
            zenoh::Config::from_file(path).map_err(|e| LinkError::setting(path.display(), e))?
        }
        None => zenoh::Config::default(),
    };
    let set = |config: &mut zenoh::Config, key: &str, value: String| {
        config
            .insert_json5(key, &value)
            .map_err(|e| LinkError::setting(format_args!("zenoh config {key} = {value}"), e))
    };
    // A config file may make a master or controller a zenoh client (docs/secure/peer.json5:
    // it then talks only through its router); otherwise it is a peer.
    if mode == "router" || net.config.is_none() {
        set(&mut config, "mode", format!("{mode:?}"))?;
    }
    set(
        &mut config,
        "transport/link/rx/max_message_size",
        MAX_ZENOH_MESSAGE.to_string(),
    )?;
    set(
        &mut config,
        "scouting/multicast/enabled",
        net.multicast.to_string(),
    )?;
    for (key, value) in net.security.settings()? {
        set(&mut config, key, value)?;
    }
    if net.listen_nowhere {
        set(&mut config, "listen/endpoints", "[]".into())?;
    } else if !net.listen.is_empty() {
        set(
            &mut config,
            "listen/endpoints",
            serde_json::to_string(&net.listen).expect("strings"),
        )?;
    }
    if one_io() {
        set(
            &mut config,
            "transport/link/tx/queue/size/data",
            ONE_IO_QUEUE.to_string(),
        )?;
    }
    if !net.connect.is_empty() {
        set(
            &mut config,
            "connect/endpoints",
            serde_json::to_string(&net.connect).expect("strings"),
        )?;
    }
    zenoh::open(config)
        .wait()
        .map_err(|e| LinkError::zenoh("cannot open a zenoh session", e))
}

/// The publisher of one side of a run: express (sent at once, not held for a batch: lockstep
/// has one message in flight per run) and blocking when the link's queue is full. Zenoh's
/// default drops then, and with many runs on one session a dropped measurement or command
/// stalls its run for the whole command timeout and fails it. A peer that stops reading cannot
/// block us for long: zenoh closes a link blocked for 5 s (`wait_before_close`).
pub fn lockstep_publisher(
    session: &Session,
    key: String,
) -> Result<zenoh::pubsub::Publisher<'static>, LinkError> {
    session
        .declare_publisher(key)
        .express(true)
        .congestion_control(zenoh::qos::CongestionControl::Block)
        .wait()
        .map_err(|e| LinkError::zenoh("publisher", e))
}

/// Publishes one message on `key` as [`lockstep_publisher`] does (express, blocking when the
/// link's queue is full): a start, an answer to one, or a plan's fragment that zenoh's default
/// dropped under load would leave its run waiting for a timeout.
pub fn put(session: &Session, key: String, bytes: Vec<u8>) -> Result<(), LinkError> {
    session
        .put(key, bytes)
        .express(true)
        .congestion_control(zenoh::qos::CongestionControl::Block)
        .wait()
        .map_err(|e| LinkError::zenoh("publish", e))
}

/// Messages on `key`, each handed with its key to `take` on zenoh's thread; one over
/// [`MAX_MESSAGE`](esaa_wire::MAX_MESSAGE) is not copied: `too_large` gets its key and
/// size instead. Lives as long as the returned subscriber.
pub fn on_messages(
    session: &Session,
    key: &str,
    take: impl Fn(&str, &[u8]) + Send + Sync + 'static,
    too_large: impl Fn(&str, usize) + Send + Sync + 'static,
) -> Result<zenoh::pubsub::Subscriber<()>, LinkError> {
    session
        .declare_subscriber(key)
        .callback(move |sample| {
            let (key, payload) = (sample.key_expr().as_str(), sample.payload());
            if payload.len() > esaa_wire::MAX_MESSAGE {
                too_large(key, payload.len());
            } else {
                take(key, &payload.to_bytes());
            }
        })
        .wait()
        .map_err(|e| LinkError::zenoh(format_args!("subscribe {key}"), e))
}

/// Messages on `key` into `tx` ([`on_messages`]; one too large is dropped).
pub fn subscribe(
    session: &Session,
    key: &str,
    tx: mpsc::Sender<Event>,
) -> Result<zenoh::pubsub::Subscriber<()>, LinkError> {
    on_messages(
        session,
        key,
        move |_, bytes| {
            let _ = tx.send(Event::Message(bytes.to_vec()));
        },
        |_, _| {},
    )
}

/// Liveliness changes of the tokens matching `pattern` (those already there included), each
/// handed to `on` on zenoh's thread.
pub fn on_liveliness(
    session: &Session,
    pattern: &str,
    on: impl Fn(Event) + Send + Sync + 'static,
) -> Result<zenoh::pubsub::Subscriber<()>, LinkError> {
    session
        .liveliness()
        .declare_subscriber(pattern)
        .history(true)
        .callback(move |sample| {
            let key = sample.key_expr().to_string();
            on(match sample.kind() {
                SampleKind::Put => Event::Alive(key),
                SampleKind::Delete => Event::Gone(key),
            });
        })
        .wait()
        .map_err(|e| LinkError::zenoh(format_args!("watch {pattern}"), e))
}

/// Liveliness changes into `tx` ([`on_liveliness`]).
pub fn watch_liveliness(
    session: &Session,
    pattern: &str,
    tx: mpsc::Sender<Event>,
) -> Result<zenoh::pubsub::Subscriber<()>, LinkError> {
    on_liveliness(session, pattern, move |e| {
        let _ = tx.send(e);
    })
}

/// The environment variable zenoh reads its runtimes' threads from.
const ZENOH_RUNTIME: &str = "ZENOH_RUNTIME";

/// Every zenoh runtime (rx, tx, acceptor, ...) handed over to one tokio worker.
pub const ONE_IO_THREAD: &str =
    "(rx: (handover: tx), acc: (handover: tx), app: (handover: tx), net: (handover: tx))";

/// Most runs a process on [one I/O thread](one_io_thread) may serve when every master it serves
/// is trusted to read: its answers are published from zenoh's callback, on the one thread that
/// also drains the link's queue, so a publish that finds the queue full waits for ever (until
/// zenoh closes the link, 5 s). Each run has at most one `ready` (the planner's thread) and one
/// answer or lane round in a link's queue at a time, so up to this many runs need at most twice
/// as many of its batches (an express message takes one).
pub const ONE_IO_MAX_RUNS: usize = 8;

/// The data queue of every link of a one-I/O-thread process, in batches: the messages of
/// [`ONE_IO_MAX_RUNS`] runs (zenoh's default is 2 and its most 16, of up to 64 KiB each).
const ONE_IO_QUEUE: usize = 2 * ONE_IO_MAX_RUNS;

/// Puts zenoh's I/O on one thread in a process that steps at most one lockstep run at a time.
/// With zenoh's pools, a message read from a socket wakes the thread of the runtime whose I/O
/// driver owns it (acc for an accepted link, net for a connected one), which wakes an rx
/// worker, which wakes the other; an answer published from the callback then wakes tx. On one
/// thread the message is read, answered and sent without waking anyone, which makes a
/// co-simulated step faster both spread and pinned (docs/benchmarks-log.md). Not for a process serving many runs: a callback blocked on a full
/// queue would hold every run's I/O, not one worker's. A ZENOH_RUNTIME of the user's is kept.
/// Call from `main` before any other thread exists (it sets the environment variable, which
/// children started later inherit). Confined to one CPU, the process also
/// [takes turns](esaa_cosim::sched::take_turns) on it.
pub fn one_io_thread() {
    if std::env::var_os(ZENOH_RUNTIME).is_none() {
        std::env::set_var(ZENOH_RUNTIME, ONE_IO_THREAD);
    }
    if esaa_cosim::sched::cpus() == 1 {
        esaa_cosim::sched::take_turns();
    }
}

/// As [`one_io_thread`], for a library inside another program's process (the controller FMU in
/// a host): zenoh's I/O on one thread for this library's own copy of zenoh, without touching
/// the process's environment, which is the host's (vendor/zenoh-runtime/PATCH.md). For a
/// library whose callbacks never block, as a master's do not: it publishes from its caller's
/// thread. A ZENOH_RUNTIME of the user's is kept; once this copy of zenoh has started, nothing
/// changes. True if its I/O is then on one thread.
pub fn one_io_thread_in_library() -> bool {
    zenoh_runtime::prefer_param(ONE_IO_THREAD) || one_io()
}

/// Whether this copy of zenoh has its I/O on one thread (its runtime parameters are read here,
/// as zenoh reads them).
fn one_io() -> bool {
    *zenoh_runtime::ZENOH_RUNTIME_ENV_STRING == ONE_IO_THREAD
}

/// The endpoints `session` listens on, as zenoh reports them (a port 0 listener's with the
/// port the system picked).
pub fn listening(session: &Session) -> Vec<String> {
    session
        .info()
        .locators()
        .wait()
        .into_iter()
        .map(|l| l.to_string())
        .collect()
}
