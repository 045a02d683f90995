//! Zenoh sessions for the master and the controller peer: configuration from an optional zenoh
//! config file plus explicit endpoints, and one event channel per side into which the message
//! subscriber and the liveliness watch both feed (so one blocking receive sees either).

use std::path::PathBuf;
use std::sync::mpsc;
use zenoh::sample::SampleKind;
use zenoh::{Session, Wait};

/// The namespace of a deployment that names none.
pub const DEFAULT_NAMESPACE: &str = "default";

/// Where and how to reach the other side; also the command-line options of `esaa` and
/// `esaa-controller` that say so.
#[derive(Clone, Debug, clap::Args)]
pub struct Network {
    /// Key prefix esaa/<NAMESPACE>/ of this deployment.
    #[arg(long, default_value = DEFAULT_NAMESPACE)]
    pub namespace: String,
    /// A zenoh JSON5 config file (routers, timeouts, ...); the options below override it.
    #[arg(long = "zenoh-config")]
    pub config: Option<PathBuf>,
    /// Endpoint to listen on, e.g. tcp/0.0.0.0:7447 (repeatable).
    #[arg(long)]
    pub listen: Vec<String>,
    /// Endpoint of a peer or router to connect to, e.g. tcp/192.168.1.5:7447 (repeatable).
    #[arg(long)]
    pub connect: Vec<String>,
    /// Turn on UDP multicast scouting (off by default, so runs stay on their explicit endpoints).
    #[arg(long)]
    pub multicast: bool,
}

impl Default for Network {
    fn default() -> Self {
        Self {
            namespace: DEFAULT_NAMESPACE.into(),
            config: None,
            listen: Vec::new(),
            connect: Vec::new(),
            multicast: false,
        }
    }
}

impl Network {
    /// Whether the user said where the other side is (else the master starts its own).
    pub fn is_explicit(&self) -> bool {
        !self.connect.is_empty() || !self.listen.is_empty() || self.config.is_some()
    }
}

/// What a side's receive loop can see.
#[derive(Debug)]
pub enum Event {
    /// A payload on this side's message key.
    Message(Vec<u8>),
    /// A liveliness token of the other side appeared (key given).
    Alive(String),
    /// It disappeared: that process or its session is gone.
    Gone(String),
}

pub fn open(net: &Network) -> Result<Session, String> {
    crate::protocol::check_id(&net.namespace).map_err(|e| format!("--namespace: {e}"))?;
    let mut config = match &net.config {
        Some(path) => {
            zenoh::Config::from_file(path).map_err(|e| format!("{}: {e}", path.display()))?
        }
        None => zenoh::Config::default(),
    };
    let set = |config: &mut zenoh::Config, key: &str, value: String| {
        config
            .insert_json5(key, &value)
            .map_err(|e| format!("zenoh config {key} = {value}: {e}"))
    };
    set(&mut config, "mode", "\"peer\"".into())?;
    set(
        &mut config,
        "scouting/multicast/enabled",
        net.multicast.to_string(),
    )?;
    if !net.listen.is_empty() {
        set(
            &mut config,
            "listen/endpoints",
            serde_json::to_string(&net.listen).expect("strings"),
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
        .map_err(|e| format!("cannot open a zenoh session: {e}"))
}

/// Messages on `key` into `tx`; one over [`MAX_MESSAGE`](crate::protocol::MAX_MESSAGE) is
/// dropped before it is copied. Lives as long as the returned subscriber.
pub fn subscribe(
    session: &Session,
    key: &str,
    tx: mpsc::Sender<Event>,
) -> Result<zenoh::pubsub::Subscriber<()>, String> {
    session
        .declare_subscriber(key)
        .callback(move |sample| {
            let payload = sample.payload();
            if payload.len() <= crate::protocol::MAX_MESSAGE {
                let _ = tx.send(Event::Message(payload.to_bytes().into_owned()));
            }
        })
        .wait()
        .map_err(|e| format!("subscribe {key}: {e}"))
}

/// Liveliness changes of the tokens matching `pattern` (those already there included), into `tx`.
pub fn watch_liveliness(
    session: &Session,
    pattern: &str,
    tx: mpsc::Sender<Event>,
) -> Result<zenoh::pubsub::Subscriber<()>, String> {
    session
        .liveliness()
        .declare_subscriber(pattern)
        .history(true)
        .callback(move |sample| {
            let key = sample.key_expr().to_string();
            let _ = tx.send(match sample.kind() {
                SampleKind::Put => Event::Alive(key),
                SampleKind::Delete => Event::Gone(key),
            });
        })
        .wait()
        .map_err(|e| format!("watch {pattern}: {e}"))
}

/// A free TCP port on loopback for a child controller to listen on.
pub fn free_loopback_port() -> Result<u16, String> {
    let l = std::net::TcpListener::bind("127.0.0.1:0")
        .map_err(|e| format!("no free loopback port: {e}"))?;
    l.local_addr().map(|a| a.port()).map_err(|e| e.to_string())
}
