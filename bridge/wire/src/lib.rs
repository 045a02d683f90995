//! The wire protocol between a co-simulation master and a controller peer: one schema, in
//! serde, versioned, documented for other implementations (the Python master) in
//! docs/protocol.md, with its threat model.
//!
//! Version 4 is addressed and sealed (version 3 left a frame's flags outside what its seal
//! authenticates). Each controller has an identity `cid` in its liveliness
//! token [`controller_alive`] and its start key [`controller_start`]; a master picks one, sends
//! its `start` there, and from then on master and controller talk on the keys of that run alone
//! ([`to_controller`], [`to_master`]), the master holding the run's token [`master_alive`].
//! Everything after the start travels sealed under the run's key ([`seal`]), agreed in the start
//! and the controller's first answer: an [`Envelope`] on a run's keys, a [`Sealed`] item in a
//! lane's [`Batch`]. Ids are short words ([`check_id`]) and every sample is at most
//! [`MAX_MESSAGE`] bytes, so no key or echo can be made large.

pub mod seal;

pub use esaa_cosim::summary::{one_based, windows, Phase1, Phase1Step, PlanSummary, Window};
use esaa_cosim::Scenario;
pub use seal::{Direction, Ephemeral, RunKey, SealError, Sealed};
use serde::{Deserialize, Serialize};

/// Bumped on any change a peer of the previous version would misread.
pub const VERSION: u32 = 4;

/// Largest message either side reads, bytes (a `start` with its scenario is about 2 KB).
pub const MAX_MESSAGE: usize = 64 * 1024;

/// Longest controller or run id.
pub const MAX_ID: usize = 64;

/// A controller or run id: 1..=64 of `A-Z a-z 0-9 _ -` (a key chunk, safe to echo).
pub fn check_id(id: &str) -> Result<(), NotAnId> {
    if !id.is_empty()
        && id.len() <= MAX_ID
        && id
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-')
    {
        Ok(())
    } else {
        Err(NotAnId(bounded(id)))
    }
}

/// Text that is not an id, as shown (bounded).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{0}: not an id (1 to {MAX_ID} of A-Z a-z 0-9 _ -)")]
pub struct NotAnId(pub String);

/// Characters of untrusted text that logs and error messages show at most.
pub const SHOWN: usize = 80;

/// Characters of a controller's reason (a refusal, the end of a run) shown at most: a
/// `cannot plan` names its cause in about 150, which [`SHOWN`] cut short.
pub const REASON_SHOWN: usize = 1000;

/// At most [`SHOWN`] characters of untrusted text, for logs and error messages.
pub fn bounded(text: &str) -> String {
    bounded_to(text, SHOWN)
}

/// A controller's reason, as [`bounded`] shows text but up to [`REASON_SHOWN`] characters.
pub fn bounded_reason(text: &str) -> String {
    bounded_to(text, REASON_SHOWN)
}

fn bounded_to(text: &str, most: usize) -> String {
    if text.chars().count() <= most {
        format!("{text:?}")
    } else {
        let head: String = text.chars().take(most).collect();
        format!("{head:?}... ({} bytes)", text.len())
    }
}

/// The head of an untrusted message (its first [`SHOWN`] bytes, as text), as [`bounded`] shows it.
pub fn bounded_head(bytes: &[u8]) -> String {
    bounded(&String::from_utf8_lossy(&bytes[..bytes.len().min(SHOWN)]))
}

/// A controller's liveliness token: present while it serves.
pub fn controller_alive(namespace: &str, cid: &str) -> String {
    format!("esaa/{namespace}/controller/{cid}/alive")
}

/// Every controller's token in a namespace.
pub fn controllers_alive(namespace: &str) -> String {
    format!("esaa/{namespace}/controller/*/alive")
}

/// The controller id of a [`controller_alive`] key.
pub fn controller_of(key: &str) -> Option<&str> {
    let rest = key.strip_prefix("esaa/")?;
    let (_ns, rest) = rest.split_once("/controller/")?;
    let cid = rest.strip_suffix("/alive")?;
    check_id(cid).ok().map(|()| cid)
}

/// Where a controller takes `start` messages.
pub fn controller_start(namespace: &str, cid: &str) -> String {
    format!("esaa/{namespace}/controller/{cid}/start")
}

/// Master -> controller, one run.
pub fn to_controller(namespace: &str, run: &str) -> String {
    format!("esaa/{namespace}/run/{run}/to_controller")
}

/// Controller -> master, one run.
pub fn to_master(namespace: &str, run: &str) -> String {
    format!("esaa/{namespace}/run/{run}/to_master")
}

/// The master's liveliness token of a run.
pub fn master_alive(namespace: &str, run: &str) -> String {
    format!("esaa/{namespace}/run/{run}/master")
}

/// Every master's token in a namespace, for the controller's watch.
pub fn masters_alive(namespace: &str) -> String {
    format!("esaa/{namespace}/run/*/master")
}

/// The run id of a [`master_alive`] key.
pub fn run_of(key: &str) -> Option<&str> {
    let rest = key.strip_prefix("esaa/")?;
    let (_ns, rest) = rest.split_once("/run/")?;
    let run = rest.strip_suffix("/master")?;
    check_id(run).ok().map(|()| run)
}

/// Master -> controller, the measurements of every run of one lane (a master's runs on one
/// controller that travel together: one message, one wake-up, for many runs).
pub fn lane_to_controller(namespace: &str, cid: &str, lane: &str) -> String {
    format!("esaa/{namespace}/controller/{cid}/lane/{lane}/to_controller")
}

/// Every lane's measurements to one controller, for its one subscriber.
pub fn lanes_to_controller(namespace: &str, cid: &str) -> String {
    format!("esaa/{namespace}/controller/{cid}/lane/*/to_controller")
}

/// Controller -> master, the commands of one lane.
pub fn lane_to_master(namespace: &str, cid: &str, lane: &str) -> String {
    format!("esaa/{namespace}/controller/{cid}/lane/{lane}/to_master")
}

/// The lane id of a [`lane_to_controller`] key.
pub fn lane_of(key: &str) -> Option<&str> {
    let rest = key.strip_prefix("esaa/")?;
    let (_ns, rest) = rest.split_once("/controller/")?;
    let (_cid, rest) = rest.split_once("/lane/")?;
    let lane = rest.strip_suffix("/to_controller")?;
    check_id(lane).ok().map(|()| lane)
}

/// Version 1's keys, only to answer a version-1 master with a clear refusal.
pub mod v1 {
    pub fn to_controller(namespace: &str) -> String {
        format!("esaa/{namespace}/to_controller")
    }

    pub fn to_master(namespace: &str) -> String {
        format!("esaa/{namespace}/to_master")
    }
}

/// What the master tells the controller about the plant it runs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlantInfo {
    /// Number of force inputs.
    pub actuators: usize,
    /// Communication step, s.
    pub dt: f64,
    /// Steps the run will take.
    pub steps: u64,
    /// Model name from the FMU's description (information only).
    pub model: String,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum Message {
    /// Master -> controller: begin a run. The scenario's plant section is the controller's
    /// model of the plant; `plant` describes the plant actually simulated.
    Start {
        v: u32,
        run: String,
        /// The master's X25519 public key for this offer (base64).
        key: String,
        plant: PlantInfo,
        scenario: Box<Scenario>,
        /// The lane the run's measurements will come on (and its commands go back on)
        /// instead of the run's own keys.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        lane: Option<String>,
    },
    /// Controller -> master, at once: the start is taken and being planned; `ready` follows.
    Accepted { v: u32, run: String },
    /// Controller -> master: planned and ready for step 0.
    Ready {
        v: u32,
        run: String,
        /// The controller's id, as in its token.
        controller: String,
        /// The start's lane, echoed when the controller serves the run on it (a controller
        /// without lanes leaves it out, and the run stays on its own keys).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        lane: Option<String>,
        #[serde(flatten)]
        plan: PlanSummary,
    },
    /// Master -> controller: the measurement of step k at t = t0 + k dt.
    Measurement {
        v: u32,
        run: String,
        step: u64,
        t: f64,
        y: f64,
    },
    /// Controller -> master: the forces for step k, the active set, the estimate and reference.
    Command {
        v: u32,
        run: String,
        step: u64,
        u: Vec<f64>,
        active: Vec<bool>,
        y_hat: f64,
        y_ref: f64,
    },
    /// Master -> controller: the run is over (finished or abandoned). Advisory: the run ends
    /// for good when the master's token goes away.
    Stop { v: u32, run: String },
    /// Either way: the run cannot go on; `step` when it concerns one.
    Error {
        v: u32,
        run: String,
        step: Option<u64>,
        #[serde(default)]
        code: ErrorCode,
        message: String,
    },
}

/// Why a controller refused or ended a run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ErrorCode {
    /// At capacity: try another controller or later.
    Busy,
    /// The scenario fails validation or does not fit the plant described.
    BadScenario,
    /// Valid, but Phase 1 / Phase 2 / a gain could not be computed.
    CannotPlan,
    /// Planning exceeded the controller's time budget.
    Budget,
    /// The peer speaks another protocol version.
    Version,
    /// Anything else (a measurement the tick refused, ...).
    #[default]
    Other,
}

impl ErrorCode {
    /// The code as the wire spells it.
    pub fn name(self) -> &'static str {
        match self {
            ErrorCode::Busy => "busy",
            ErrorCode::BadScenario => "bad_scenario",
            ErrorCode::CannotPlan => "cannot_plan",
            ErrorCode::Budget => "budget",
            ErrorCode::Version => "version",
            ErrorCode::Other => "other",
        }
    }
}

/// Why bytes are not a message this peer takes.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum DecodeError {
    #[error("message of {0} bytes, more than its bound")]
    TooLarge(usize),
    #[error("malformed message ({reason}): {head}")]
    Malformed { reason: String, head: String },
    #[error("protocol version {got} received, this peer speaks version {VERSION}")]
    Version {
        got: u32,
        /// The sender's run id, when it is a valid id.
        run: Option<String>,
        /// The message type, when it had one.
        kind: Option<String>,
    },
    #[error("bad run id: {0}")]
    Id(NotAnId),
}

impl Message {
    pub fn run(&self) -> &str {
        match self {
            Message::Start { run, .. }
            | Message::Accepted { run, .. }
            | Message::Ready { run, .. }
            | Message::Measurement { run, .. }
            | Message::Command { run, .. }
            | Message::Stop { run, .. }
            | Message::Error { run, .. } => run,
        }
    }

    /// The `type` of the message.
    pub fn kind(&self) -> &'static str {
        match self {
            Message::Start { .. } => "start",
            Message::Accepted { .. } => "accepted",
            Message::Ready { .. } => "ready",
            Message::Measurement { .. } => "measurement",
            Message::Command { .. } => "command",
            Message::Stop { .. } => "stop",
            Message::Error { .. } => "error",
        }
    }

    pub fn version(&self) -> u32 {
        match self {
            Message::Start { v, .. }
            | Message::Accepted { v, .. }
            | Message::Ready { v, .. }
            | Message::Measurement { v, .. }
            | Message::Command { v, .. }
            | Message::Stop { v, .. }
            | Message::Error { v, .. } => *v,
        }
    }

    pub fn encode(&self) -> Vec<u8> {
        serde_json::to_vec(self).expect("messages are plain data")
    }

    /// Parses a message within [`MAX_MESSAGE`], of this version, with a valid run id.
    pub fn decode(bytes: &[u8]) -> Result<Self, DecodeError> {
        Self::decode_within(bytes, MAX_MESSAGE)
    }

    /// [`Message::decode`] of a message opened under a run key: reassembled from fragments, it
    /// may be up to [`seal::MAX_SEALED`] bytes (a long plan).
    pub fn decode_opened(bytes: &[u8]) -> Result<Self, DecodeError> {
        Self::decode_within(bytes, seal::MAX_SEALED)
    }

    fn decode_within(bytes: &[u8], most: usize) -> Result<Self, DecodeError> {
        if bytes.len() > most {
            return Err(DecodeError::TooLarge(bytes.len()));
        }
        // The common case in one parse (two for a step's messages); only a payload that fails
        // it is read again for its version, so that another version's message is named as such.
        let fast = Head::of(bytes).and_then(|head| match (head.kind.as_deref()?, head.v?) {
            ("measurement", v) => Some(serde_json::from_slice::<Measured>(bytes).ok()?.message(v)),
            ("command", v) => Some(serde_json::from_slice::<Commanded>(bytes).ok()?.message(v)),
            _ => None,
        });
        let m: Message = match fast.map_or_else(|| serde_json::from_slice(bytes), Ok) {
            Ok(m) => m,
            Err(e) => {
                return Err(other_version(bytes).unwrap_or_else(|| malformed(e, bytes)));
            }
        };
        if m.version() != VERSION {
            return Err(DecodeError::Version {
                got: m.version(),
                run: check_id(m.run()).is_ok().then(|| m.run().to_owned()),
                kind: Some(m.kind().into()),
            });
        }
        check_id(m.run()).map_err(DecodeError::Id)?;
        if let Message::Start { lane: Some(l), .. } = &m {
            check_id(l).map_err(DecodeError::Id)?;
        }
        Ok(m)
    }
}

/// The error for a JSON message of another version than this one (named with its run and type,
/// when they are ids), if `bytes` is one.
fn other_version(bytes: &[u8]) -> Option<DecodeError> {
    match serde_json::from_slice::<Head>(bytes).ok()? {
        Head {
            v: Some(got),
            kind,
            run,
        } if got != VERSION => Some(DecodeError::Version {
            got,
            run: run.map(|r| r.into_owned()).filter(|r| check_id(r).is_ok()),
            kind: kind.map(|k| k.into_owned()).filter(|k| check_id(k).is_ok()),
        }),
        _ => None,
    }
}

/// A payload's type and version (and run), read without keeping the rest. The messages of every
/// step are then read as the plain structs they carry: serde's internally tagged enums first
/// buffer every field of a payload, several times slower per step (`cargo bench -p esaa-wire
/// --bench protocol`, docs/benchmarks-log.md). A payload either way reads
/// the same, and one that fails the plain read is read by the enum, for the same errors.
#[derive(Deserialize)]
struct Head<'a> {
    #[serde(rename = "type", borrow)]
    kind: Option<std::borrow::Cow<'a, str>>,
    v: Option<u32>,
    #[serde(borrow)]
    run: Option<std::borrow::Cow<'a, str>>,
}

impl<'a> Head<'a> {
    /// The head of a JSON object (an array could also fill a struct: left to the enum).
    fn of(bytes: &'a [u8]) -> Option<Self> {
        (bytes.trim_ascii_start().first() == Some(&b'{'))
            .then(|| serde_json::from_slice(bytes).ok())
            .flatten()
    }
}

/// A measurement's fields beside its type and version (its plain read).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Measured {
    pub run: String,
    pub step: u64,
    pub t: f64,
    pub y: f64,
}

/// A command's fields beside its type and version: the fields of [`Message::Command`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Commanded {
    pub run: String,
    pub step: u64,
    pub u: Vec<f64>,
    pub active: Vec<bool>,
    pub y_hat: f64,
    pub y_ref: f64,
}

impl Measured {
    /// The same measurement as its run's own message of version `v`.
    fn message(self, v: u32) -> Message {
        Message::Measurement {
            v,
            run: self.run,
            step: self.step,
            t: self.t,
            y: self.y,
        }
    }
}

impl Commanded {
    /// The same command as its run's own message.
    pub fn into_message(self) -> Message {
        self.message(VERSION)
    }

    /// The command `m` carries (the inverse of [`Commanded::into_message`]); None for any
    /// other kind of message.
    pub fn from_message(m: Message) -> Option<Self> {
        match m {
            Message::Command {
                run,
                step,
                u,
                active,
                y_hat,
                y_ref,
                ..
            } => Some(Self {
                run,
                step,
                u,
                active,
                y_hat,
                y_ref,
            }),
            _ => None,
        }
    }

    /// The same command as its run's own message of version `v`.
    fn message(self, v: u32) -> Message {
        Message::Command {
            v,
            run: self.run,
            step: self.step,
            u: self.u,
            active: self.active,
            y_hat: self.y_hat,
            y_ref: self.y_ref,
        }
    }
}

/// The messages of a lane: many runs' measurements, or their commands, in one sample, each
/// sealed under its own run's key.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum Batch {
    /// Master -> controller.
    Measurements {
        v: u32,
        lane: String,
        items: Vec<Sealed>,
    },
    /// Controller -> master.
    Commands {
        v: u32,
        lane: String,
        items: Vec<Sealed>,
    },
}

/// A malformed payload described with bounded text: serde's own text quotes what it read, which
/// comes from the network.
fn malformed(e: serde_json::Error, bytes: &[u8]) -> DecodeError {
    DecodeError::Malformed {
        reason: cut(&e.to_string()),
        head: bounded_head(bytes),
    }
}

/// At most [`SHOWN`] characters of `text` (which may quote untrusted text), unquoted.
pub fn cut(text: &str) -> String {
    if text.chars().count() <= SHOWN {
        text.to_owned()
    } else {
        let head: String = text.chars().take(SHOWN).collect();
        format!("{head}...")
    }
}

impl Batch {
    pub fn encode(&self) -> Vec<u8> {
        serde_json::to_vec(self).expect("messages are plain data")
    }

    /// Parses a lane message within [`MAX_MESSAGE`], of this version, with valid lane and run
    /// ids.
    pub fn decode(bytes: &[u8]) -> Result<Self, DecodeError> {
        if bytes.len() > MAX_MESSAGE {
            return Err(DecodeError::TooLarge(bytes.len()));
        }
        let b: Batch = serde_json::from_slice(bytes).map_err(|e| malformed(e, bytes))?;
        let (Batch::Measurements { v, lane, items } | Batch::Commands { v, lane, items }) = &b;
        if *v != VERSION {
            return Err(DecodeError::Version {
                got: *v,
                run: None,
                kind: None,
            });
        }
        check_id(lane).map_err(DecodeError::Id)?;
        items
            .iter()
            .try_for_each(|i| check_id(&i.run))
            .map_err(DecodeError::Id)?;
        Ok(b)
    }
}

/// How the controller introduces itself in its first message of a run (counter 0): its id, its
/// public key for the run and, where it holds a certificate, the certificate (DER, base64) and
/// its signature (base64) over the run's [`seal::transcript`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Hello {
    pub controller: String,
    pub key: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cert: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sig: Option<String>,
}

/// A run's sealed message (or fragment) on the run's own keys.
///
/// It travels as a binary frame, not JSON: a step's messages are the protocol's hot path, and
/// JSON would add base64 and a second parse to each. The frame is [`FRAME`], a flags byte
/// (1: more fragments follow, 2: a hello is present), the counter n (8 bytes big-endian), the
/// run id's length (1 byte) and the run id, then, with a hello, its JSON's length (2 bytes
/// big-endian) and the JSON, then the ciphertext with its tag. Its first byte is never `{`,
/// so it cannot be taken for a JSON message (a refusal of another version).
#[derive(Clone, Debug, PartialEq)]
pub struct Envelope {
    pub sealed: Sealed,
    pub hello: Option<Hello>,
}

/// The first byte of a sealed frame: "sealed, version 4".
pub const FRAME: u8 = 0xE4;

impl From<Sealed> for Envelope {
    /// A step's message: no hello.
    fn from(sealed: Sealed) -> Self {
        Self {
            sealed,
            hello: None,
        }
    }
}

impl Envelope {
    /// `m` sealed under `key` as the frames that carry it on a run's own keys (several for a
    /// long message), `hello` in the first.
    pub fn frames(key: &mut RunKey, mut hello: Option<Hello>, m: &Message) -> Vec<Vec<u8>> {
        key.seal_message(&m.encode(), hello.is_some())
            .into_iter()
            .map(|sealed| {
                Envelope {
                    sealed,
                    hello: hello.take(),
                }
                .encode()
            })
            .collect()
    }

    pub fn encode(&self) -> Vec<u8> {
        let Sealed {
            run,
            n,
            more,
            sealed,
        } = &self.sealed;
        let hello = self
            .hello
            .as_ref()
            .map(|h| serde_json::to_vec(h).expect("plain data"));
        let mut out = seal::header(
            run,
            *n,
            seal::flags(*more, hello.is_some()),
            sealed.len() + hello.as_ref().map_or(0, |h| h.len() + 2),
        );
        // A hello is a few kB at most.
        if let Some(h) = hello {
            out.extend_from_slice(&u16::try_from(h.len()).expect("a hello").to_be_bytes());
            out.extend_from_slice(&h);
        }
        out.extend_from_slice(sealed);
        out
    }

    /// Parses a sealed frame within [`MAX_MESSAGE`] with a valid run id (and controller id, in
    /// a hello); a JSON message of another version (a refusal) is named as such.
    pub fn decode(bytes: &[u8]) -> Result<Self, DecodeError> {
        if bytes.len() > MAX_MESSAGE {
            return Err(DecodeError::TooLarge(bytes.len()));
        }
        let malformed = |reason: &str| DecodeError::Malformed {
            reason: reason.into(),
            head: bounded_head(bytes),
        };
        if bytes.first() != Some(&FRAME) {
            return Err(other_version(bytes).unwrap_or_else(|| malformed("not a sealed frame")));
        }
        let short = || malformed("a sealed frame cut short");
        let (&flags, rest) = bytes[1..].split_first().ok_or_else(short)?;
        if flags & !(seal::MORE | seal::HELLO) != 0 {
            return Err(malformed("unknown flags in a sealed frame"));
        }
        let (n, rest) = rest.split_first_chunk::<8>().ok_or_else(short)?;
        let (&len, rest) = rest.split_first().ok_or_else(short)?;
        let (run, mut rest) = rest.split_at_checked(len.into()).ok_or_else(short)?;
        let run = std::str::from_utf8(run).map_err(|_| malformed("a run id not in UTF-8"))?;
        check_id(run).map_err(DecodeError::Id)?;
        let hello = if flags & seal::HELLO != 0 {
            let (len, after) = rest.split_first_chunk::<2>().ok_or_else(short)?;
            let (json, after) = after
                .split_at_checked(u16::from_be_bytes(*len).into())
                .ok_or_else(short)?;
            rest = after;
            let h: Hello =
                serde_json::from_slice(json).map_err(|e| malformed(&cut(&e.to_string())))?;
            check_id(&h.controller).map_err(DecodeError::Id)?;
            Some(h)
        } else {
            None
        };
        Ok(Self {
            sealed: Sealed {
                run: run.to_owned(),
                n: u64::from_be_bytes(*n),
                more: flags & seal::MORE != 0,
                sealed: rest.to_vec(),
            },
            hello,
        })
    }
}

/// Why [`decode_start`] took no start.
#[derive(Debug)]
pub enum StartError {
    /// Not a start of this version naming its run and key: what [`Message::decode`] makes of it.
    Unreadable(DecodeError),
    /// A start of this version that names its run and key, with a field wrong or one no start
    /// has (named with its path, bounded): answered `bad_scenario`.
    Field {
        run: String,
        key: String,
        why: String,
    },
}

/// A `start` read in one parse, every field of it checked and none other allowed (a start of
/// another version, or anything else, is read as [`Message::decode`] reads it).
pub fn decode_start(bytes: &[u8]) -> Result<Message, StartError> {
    #[derive(Deserialize)]
    struct Named {
        #[serde(rename = "type")]
        kind: String,
        v: u32,
        run: String,
        key: String,
    }
    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Fields {
        #[serde(rename = "type")]
        kind: String,
        v: u32,
        run: String,
        key: String,
        plant: PlantInfo,
        scenario: Box<Scenario>,
        #[serde(default)]
        lane: Option<String>,
    }
    // What Message::decode makes of what is not a start of this version.
    let unreadable = || {
        StartError::Unreadable(Message::decode(bytes).map_or_else(
            |e| e,
            |m| DecodeError::Malformed {
                reason: format!("a {} on the start key", m.kind()),
                head: bounded_head(bytes),
            },
        ))
    };
    // An object only: serde would fill a struct from an array too.
    if bytes.len() > MAX_MESSAGE || bytes.trim_ascii_start().first() != Some(&b'{') {
        return Err(unreadable());
    }
    let mut json = serde_json::Deserializer::from_slice(bytes);
    let problem = match serde_path_to_error::deserialize::<_, Fields>(&mut json) {
        Ok(f) if f.kind == "start" && f.v == VERSION => {
            if let Err(e) = check_id(&f.run) {
                return Err(StartError::Unreadable(DecodeError::Id(e)));
            }
            match f.lane.as_deref().map(check_id) {
                Some(Err(e)) => format!("lane: {e}"),
                _ => {
                    return Ok(Message::Start {
                        v: f.v,
                        run: f.run,
                        key: f.key,
                        plant: f.plant,
                        scenario: f.scenario,
                        lane: f.lane,
                    })
                }
            }
        }
        Ok(_) => return Err(unreadable()),
        Err(e) => {
            let path = e.path().to_string();
            format!("{}: {}", cut(&path), cut(&e.into_inner().to_string()))
        }
    };
    // Only a start of this version that names its run and key is answered with the problem.
    match serde_json::from_slice::<Named>(bytes) {
        Ok(n) if n.kind == "start" && n.v == VERSION && check_id(&n.run).is_ok() => {
            Err(StartError::Field {
                run: n.run,
                key: n.key,
                why: problem,
            })
        }
        _ => Err(unreadable()),
    }
}

/// The run id of a start of this version, read from its head alone (no scenario parsed): to
/// triage starts before they are decoded.
pub fn start_run(bytes: &[u8]) -> Option<String> {
    let head = Head::of(bytes)?;
    let start = head.kind.as_deref() == Some("start") && head.v == Some(VERSION);
    start.then(|| head.run.map(std::borrow::Cow::into_owned))?
}

/// The refusal of a start of another protocol version, as version `form`'s JSON error (the
/// form its master reads): the only message sent unsealed besides a start.
pub fn version_refusal(form: u32, run: &str, message: &str) -> Vec<u8> {
    serde_json::to_vec(&serde_json::json!({
        "type": "error", "v": form, "run": run, "step": null, "code": "version",
        "message": message,
    }))
    .expect("plain data")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_start_is_read_in_one_parse_and_an_unknown_field_is_named() {
        let start = Message::Start {
            v: VERSION,
            run: "r1".into(),
            key: "k".into(),
            plant: PlantInfo {
                actuators: 10,
                dt: 1e-3,
                steps: 10,
                model: "m".into(),
            },
            scenario: Box::default(),
            lane: None,
        };
        let bytes = start.encode();
        assert_eq!(decode_start(&bytes).unwrap(), start);
        let mut json: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
        json["padding"] = 1.into();
        match decode_start(&serde_json::to_vec(&json).unwrap()) {
            Err(StartError::Field { run, why, .. }) => {
                assert_eq!(run, "r1");
                assert!(why.contains("padding"), "{why}");
            }
            other => panic!("{other:?}"),
        }
        let v2 = br#"{"type":"start","v":2,"run":"r1"}"#;
        assert!(matches!(
            decode_start(v2),
            Err(StartError::Unreadable(DecodeError::Version { got: 2, .. }))
        ));
        let stop = Message::Stop {
            v: VERSION,
            run: "r1".into(),
        };
        assert!(matches!(
            decode_start(&stop.encode()),
            Err(StartError::Unreadable(DecodeError::Malformed { .. }))
        ));
    }

    #[test]
    fn a_starts_run_is_read_from_its_head_alone() {
        let start = br#"{"type":"start","v":4,"run":"r1","scenario":{"not":"read"}}"#;
        assert_eq!(start_run(start).as_deref(), Some("r1"));
        assert_eq!(start_run(br#"{"type":"start","v":2,"run":"r1"}"#), None);
        assert_eq!(start_run(br#"{"type":"stop","v":4,"run":"r1"}"#), None);
        assert_eq!(start_run(b"\xe3garbage"), None);
    }

    #[test]
    fn untrusted_text_is_shown_by_one_bound_everywhere() {
        // The peer cut message heads at 60 bytes, decoding at 80: one bound now.
        let huge = vec![b'x'; 1 << 20];
        let head = bounded_head(&huge);
        assert_eq!(head, format!("{:?}", "x".repeat(SHOWN)));
        let text = bounded(&"y".repeat(1000));
        assert!(
            text.starts_with(&format!("{:?}", "y".repeat(SHOWN))) && text.ends_with("(1000 bytes)")
        );
        assert_eq!(bounded_head(b"\xff{"), format!("{:?}", "\u{fffd}{"));
    }

    /// A step's messages read as plain structs equal what the tagged enum reads, payload by
    /// payload, and what the enum refuses is refused.
    #[test]
    fn the_plain_read_of_a_steps_messages_equals_the_enums() {
        let mut payloads: Vec<String> = Vec::new();
        for (step, x) in [(0, 0.0), (7, -0.0), (u64::MAX, 1e308)] {
            let command = Commanded {
                run: "r1".into(),
                step,
                u: vec![x, 5e-324, -x],
                active: vec![true, false, true],
                y_hat: x,
                y_ref: 0.1,
            };
            let measured = Measured {
                run: "r1".into(),
                step,
                t: x,
                y: 5e-324,
            };
            let bytes = |m: Message| String::from_utf8(m.encode()).unwrap();
            let message = command.clone().into_message();
            assert_eq!(
                Commanded::from_message(message.clone()),
                Some(command.clone())
            );
            assert_eq!(
                Commanded::from_message(measured.clone().message(VERSION)),
                None
            );
            payloads.push(bytes(message));
            payloads.push(bytes(measured.clone().message(VERSION)));
        }
        let m = r#""run":"r1","step":1,"t":0.5"#;
        for odd in [
            format!(r#"{{"v":4,{m},"y":1.5,"type":"measurement"}}"#),
            format!(r#"  {{"type":"measurement","v":4,{m},"y":1.5,"x":{{"a":[1]}}}}"#),
            format!(r#"{{"type":"measurement","v":4,{m},"y":1.5,"y":2.5}}"#),
            format!(r#"{{"type":"measurement","type":"measurement","v":4,{m},"y":1.5}}"#),
            format!(r#"{{"type":"measurement","v":"2",{m},"y":1.5}}"#),
            format!(r#"{{"type":"measurement","v":4,"v":4,{m},"y":1.5}}"#),
            format!(r#"{{"type":"me\u0061surement","v":4,{m},"y":1.5}}"#),
            format!(r#"{{"type":"measurement","v":4,{m}}}"#),
            format!(r#"{{"type":"measurement","v":4,{m},"y":null}}"#),
            format!(r#"{{"type":"measurement","v":2,{m},"y":1.5}}"#),
            format!(r#"{{"type":"command","v":2,{m},"y":1.5}}"#),
            format!(r#"{{"type":"measurement","v":4,{m},"y":1.5,"nonce":7}}"#),
            r#"{"type":"measurement","v":4,"run":"r\u0031","step":1,"t":0.5,"y":1.5}"#.into(),
            r#"["measurement",2,"r1",1,2,0.5,1.5]"#.into(),
            r#"{"type":"commands","v":4,"lane":"l1","items":[{"run":"r1"}]}"#.into(),
            r#"{"type":"measurements","v":4,"lane":"l1","items":[],"lane":"l2"}"#.into(),
            r#"{"lane":"l1","items":[],"type":"measurements","v":2}"#.into(),
        ] {
            payloads.push(odd);
        }
        for p in &payloads {
            let bytes = p.as_bytes();
            match serde_json::from_slice::<Message>(bytes) {
                Ok(m) if m.version() == VERSION => assert_eq!(Message::decode(bytes).unwrap(), m),
                Ok(_) => assert!(matches!(
                    Message::decode(bytes),
                    Err(DecodeError::Version { .. })
                )),
                Err(_) => assert!(Message::decode(bytes).is_err(), "{p}"),
            }
        }
    }

    #[test]
    fn messages_round_trip_and_bad_payloads_are_described() {
        let m = Message::Command {
            v: VERSION,
            run: "r1".into(),
            step: 7,
            u: vec![0.5, -0.25],
            active: vec![true, false],
            y_hat: 0.1,
            y_ref: 0.2,
        };
        let bytes = m.encode();
        assert_eq!(
            String::from_utf8(bytes.clone()).unwrap(),
            r#"{"type":"command","v":4,"run":"r1","step":7,"u":[0.5,-0.25],"active":[true,false],"y_hat":0.1,"y_ref":0.2}"#
        );
        assert_eq!(Message::decode(&bytes).unwrap(), m);
        assert!(matches!(
            Message::decode(b"\xff\x00garbage"),
            Err(DecodeError::Malformed { .. })
        ));
        let old = br#"{"type":"start","v":1,"run":"r1"}"#;
        assert_eq!(
            Message::decode(old).unwrap_err(),
            DecodeError::Version {
                got: 1,
                run: Some("r1".into()),
                kind: Some("start".into())
            }
        );
        assert_eq!(
            Message::decode(old).unwrap_err().to_string(),
            "protocol version 1 received, this peer speaks version 4"
        );
        let huge = vec![b' '; MAX_MESSAGE + 1];
        assert_eq!(
            Message::decode(&huge).unwrap_err(),
            DecodeError::TooLarge(MAX_MESSAGE + 1)
        );
        let long_id = format!(r#"{{"type":"stop","v":4,"run":"{}"}}"#, "x".repeat(1000));
        let err = Message::decode(long_id.as_bytes()).unwrap_err().to_string();
        assert!(err.starts_with("bad run id") && err.len() < 200, "{err}");
    }

    #[test]
    fn lane_messages_round_trip_and_bad_ids_are_refused() {
        let item = Sealed {
            run: "r1".into(),
            n: 3,
            more: false,
            sealed: vec![0, 0, 0],
        };
        let b = Batch::Measurements {
            v: VERSION,
            lane: "l1".into(),
            items: vec![item.clone()],
        };
        let bytes = b.encode();
        assert_eq!(
            String::from_utf8(bytes.clone()).unwrap(),
            r#"{"type":"measurements","v":4,"lane":"l1","items":[{"run":"r1","n":3,"box":"AAAA"}]}"#
        );
        assert_eq!(Batch::decode(&bytes).unwrap(), b);
        let bad_run =
            br#"{"type":"commands","v":4,"lane":"l1","items":[{"run":"a/b","n":0,"box":""}]}"#;
        assert!(matches!(Batch::decode(bad_run), Err(DecodeError::Id(_))));
        let bad_lane = br#"{"type":"commands","v":4,"lane":"**","items":[]}"#;
        assert!(matches!(Batch::decode(bad_lane), Err(DecodeError::Id(_))));
        let other = br#"{"type":"commands","v":2,"lane":"l1","items":[]}"#;
        assert!(matches!(
            Batch::decode(other),
            Err(DecodeError::Version { got: 2, .. })
        ));
        // A run's own sealed message, with and without the controller's hello.
        let envelope = Envelope {
            sealed: Sealed { more: true, ..item },
            hello: Some(Hello {
                controller: "c1".into(),
                key: "k".into(),
                cert: None,
                sig: None,
            }),
        };
        let bytes = envelope.encode();
        let hello = br#"{"controller":"c1","key":"k"}"#;
        let mut frame = vec![
            FRAME,
            3,
            0,
            0,
            0,
            0,
            0,
            0,
            0,
            3,
            2,
            b'r',
            b'1',
            0,
            hello.len() as u8,
        ];
        frame.extend_from_slice(hello);
        frame.extend_from_slice(&[0, 0, 0]);
        assert_eq!(bytes, frame);
        assert_eq!(Envelope::decode(&bytes).unwrap(), envelope);
        // Every cut of a frame is refused, none panics.
        for end in 0..bytes.len() - 3 {
            assert!(Envelope::decode(&bytes[..end]).is_err(), "{end}");
        }
        let v2 = br#"{"type":"error","v":2,"run":"r1","step":null,"code":"version","message":"m"}"#;
        assert!(matches!(
            Envelope::decode(v2),
            Err(DecodeError::Version { got: 2, .. })
        ));
        let as_json = |b: &[u8]| serde_json::from_slice::<serde_json::Value>(b).unwrap();
        assert_eq!(as_json(&version_refusal(2, "r1", "m")), as_json(v2));
        let clear = br#"{"type":"command","v":4,"run":"r1","n":0,"box":""}"#;
        assert!(matches!(
            Envelope::decode(clear),
            Err(DecodeError::Malformed { .. })
        ));
        // serde's text quotes what it read: cut to the bound.
        let long = format!(
            r#"{{"type":"measurements","v":4,"{}":1}}"#,
            "q".repeat(60_000)
        );
        let err = Batch::decode(long.as_bytes()).unwrap_err().to_string();
        assert!(err.len() < 3 * SHOWN, "{} bytes: {err:.100}", err.len());
        let start = |lane: &str| Message::Start {
            v: VERSION,
            run: "r".into(),
            key: Ephemeral::new().public(),
            plant: PlantInfo {
                actuators: 10,
                dt: 1e-3,
                steps: 1,
                model: String::new(),
            },
            scenario: Box::new(esaa_cosim::scenario::paper_case(0)),
            lane: Some(lane.into()),
        };
        assert!(Message::decode(&start("l1").encode()).is_ok());
        assert!(matches!(
            Message::decode(&start("x y").encode()),
            Err(DecodeError::Id(_))
        ));
    }

    /// The largest plan the scenario bounds allow (10^5 windows of floor(200/2) = 100
    /// actuators) goes sealed in fragments that each fit a sample, and reads back whole.
    #[test]
    fn a_plan_of_the_most_windows_goes_in_fragments() {
        let set: Vec<usize> = (101..=200).collect();
        let windows = esaa_cosim::scenario::limits::MAX_WINDOWS as usize;
        let plan = PlanSummary {
            kstar: 100,
            kstar_pinned: true,
            phase1: Phase1 {
                kstar: 100,
                steps: vec![],
                floor: None,
            },
            sets: (0..windows)
                .map(|i| Window {
                    t_on: i as f64 * 0.987_654_321,
                    t_off: (i + 1) as f64 * 0.987_654_321,
                    set: set.clone(),
                })
                .collect(),
            plan_time_s: 1.0,
        };
        let ready = Message::Ready {
            v: VERSION,
            run: "r".repeat(MAX_ID),
            controller: "c".repeat(MAX_ID),
            lane: Some("l".repeat(MAX_ID)),
            plan,
        };
        let (m, c) = (Ephemeral::new(), Ephemeral::new());
        let t = seal::transcript("r", "c", &m.public_bytes(), &c.public_bytes());
        let run = "r".repeat(MAX_ID);
        let mut master = m
            .agree(&c.public_bytes(), &t, &run, Direction::ToController)
            .unwrap();
        let mut controller = c
            .agree(&m.public_bytes(), &t, &run, Direction::ToMaster)
            .unwrap();
        let bytes = ready.encode();
        assert!(
            bytes.len() > 100 * MAX_MESSAGE && bytes.len() < seal::MAX_SEALED,
            "{}",
            bytes.len()
        );
        let mut whole = None;
        let hello = Hello {
            controller: "c".repeat(MAX_ID),
            key: c.public(),
            cert: Some("C".repeat(2000)),
            sig: Some("S".repeat(100)),
        };
        for sealed in controller.seal(&bytes) {
            let envelope = Envelope {
                sealed,
                hello: Some(hello.clone()),
            }
            .encode();
            assert!(envelope.len() <= MAX_MESSAGE, "{}", envelope.len());
            let e = Envelope::decode(&envelope).unwrap();
            whole = master.open(&e.sealed).unwrap().or(whole);
        }
        assert_eq!(Message::decode_opened(&whole.unwrap()).unwrap(), ready);
    }

    #[test]
    fn keys_are_built_and_read_back() {
        assert_eq!(lane_of(&lane_to_controller("ns", "c", "l-1")), Some("l-1"));
        assert_eq!(lane_of(&lane_to_master("ns", "c", "l-1")), None);
        assert_eq!(lane_of("esaa/ns/controller/c/lane/a/b/to_controller"), None);
        assert_eq!(controller_of(&controller_alive("ns", "c-1")), Some("c-1"));
        assert_eq!(run_of(&master_alive("ns", "r_2")), Some("r_2"));
        assert_eq!(controller_of("esaa/ns/controller/a/b/alive"), None);
        assert_eq!(run_of("esaa/ns/run/x/y"), None);
    }
}
