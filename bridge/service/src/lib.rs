//! The controller as a Zenoh service, protocol version 2 (docs/protocol.md): an identity in its
//! liveliness token and start key, many runs at once up to a capacity, each planned by a worker
//! thread within a time and memory budget, then served on its own keys.
//!
//! Every message is untrusted. The service answers only a well-formed `start` sent to its own
//! start key (ready, or an error naming the run that asked) and the next measurement of a run it
//! serves (a command, published from the subscriber's own thread as fast as a raw ping-pong).
//! Anything else is counted and ignored, logged at most once a second in bounded form: garbage,
//! other versions, other runs' traffic, out-of-order or repeated measurements, a second start of
//! an active run. A run ends when its master's liveliness token goes away, when it falls silent
//! for the idle timeout, or after its last step; `stop` alone never ends one early.

use esaa_controller::{Budget, Controller};
use esaa_cosim::run::{peak_rss_mib, plan_run_within, Planned};
use esaa_cosim::Scenario;
use esaa_link::transport::{self, Event, Network};
use esaa_link::LinkError;
use esaa_wire::{
    self as protocol, bounded, check_id, Batch, DecodeError, ErrorCode, Message, PlantInfo, VERSION,
};
use std::collections::{HashMap, HashSet};
use std::sync::atomic::Ordering;
use std::sync::mpsc::{self, RecvTimeoutError};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use zenoh::pubsub::{Publisher, Subscriber};
use zenoh::{Session, Wait};

/// Seconds without a message after which a run is abandoned, by default.
pub const IDLE_TIMEOUT_S: f64 = 10.0;
/// Runs served (planning or stepping) at once, by default.
pub const CAPACITY: usize = 16;
/// The log target of the line saying where the service listens, kept by a quiet log too: a
/// listener on port 0 is reached through the port it names.
pub const LISTENING: &str = "esaa_service::listening";
/// The most runs one controller serves at once.
pub const MAX_CAPACITY: usize = 1024;
/// Microseconds a core is kept awake after each answer, by default (docs/benchmarks.md).
pub const SPIN_US: u32 = 0;
pub use esaa_cosim::run::PLAN_BUDGET_S;

/// Why the service stopped or could not start.
#[derive(Debug, thiserror::Error)]
pub enum ServiceError {
    /// A setting the user must fix (a capacity, a name).
    #[error("{0}")]
    BadInput(String),
    #[error(transparent)]
    Link(#[from] LinkError),
}

pub struct ServiceOptions {
    /// The controller's id in its keys; default: the zenoh session id.
    pub name: Option<String>,
    pub capacity: usize,
    pub plan_budget: Duration,
    /// A run with no message for this long is abandoned.
    pub idle_timeout: Duration,
    /// Serve this many runs, then return (None: forever).
    pub runs: Option<u64>,
    /// Keep a core awake this long after each answer (zero: never).
    pub spin: Duration,
}

impl Default for ServiceOptions {
    fn default() -> Self {
        Self {
            name: None,
            capacity: CAPACITY,
            plan_budget: Duration::from_secs_f64(PLAN_BUDGET_S),
            idle_timeout: Duration::from_secs_f64(IDLE_TIMEOUT_S),
            runs: None,
            spin: Duration::from_micros(SPIN_US.into()),
        }
    }
}

/// Keeps a core busy (yielding, never blocking anyone) for `window` after each answer: a
/// sleeping core takes 50-200 us to wake on a small machine, longer than the round trip, and
/// the next measurement arrives within the window. Parked outside runs; costs up to a core.
struct Warm {
    window: Duration,
    origin: Instant,
    /// Nanoseconds since `origin` of the latest answer.
    last: std::sync::atomic::AtomicU64,
    parked: std::sync::atomic::AtomicBool,
    spinner: std::sync::OnceLock<std::thread::Thread>,
}

impl Warm {
    fn start(window: Duration) -> Arc<Self> {
        let warm = Arc::new(Self {
            window,
            origin: Instant::now(),
            last: 0.into(),
            parked: true.into(),
            spinner: std::sync::OnceLock::new(),
        });
        if !window.is_zero() {
            let w = Arc::downgrade(&warm);
            let handle = std::thread::spawn(move || {
                while let Some(warm) = w.upgrade() {
                    let now = warm.origin.elapsed().as_nanos() as u64;
                    let since = now.saturating_sub(warm.last.load(Ordering::Relaxed));
                    if since < warm.window.as_nanos() as u64 {
                        std::thread::yield_now();
                    } else {
                        warm.parked.store(true, Ordering::Release);
                        drop(warm);
                        std::thread::park_timeout(Duration::from_secs(1));
                    }
                }
            });
            let _ = warm.spinner.set(handle.thread().clone());
        }
        warm
    }

    /// An answer went out: keep warm for the window (nothing to do without one).
    fn touch(&self) {
        if self.window.is_zero() {
            return;
        }
        self.last
            .store(self.origin.elapsed().as_nanos() as u64, Ordering::Relaxed);
        if self.parked.swap(false, Ordering::AcqRel) {
            if let Some(t) = self.spinner.get() {
                t.unpark();
            }
        }
    }
}

/// Counts what was ignored and says so at most once a second, in bounded form.
struct Ignored {
    count: u64,
    latest: String,
    logged: Option<Instant>,
}

impl Ignored {
    fn new() -> Self {
        Self {
            count: 0,
            latest: String::new(),
            logged: None,
        }
    }

    fn note(&mut self, why: impl FnOnce() -> String) {
        self.count += 1;
        if self
            .logged
            .is_none_or(|t| t.elapsed() >= Duration::from_secs(1))
        {
            self.latest = why();
            log::warn!(
                "ignored {} message(s) so far; latest: {}",
                self.count,
                self.latest
            );
            self.logged = Some(Instant::now());
        }
    }
}

/// A run being stepped, shared by the main loop and its subscriber's callback.
struct Stepping {
    controller: Controller,
    next: u64,
    steps: u64,
    last_activity: Instant,
    /// The command message, reused step after step.
    reply: Message,
    publisher: Publisher<'static>,
    /// Say when the first command goes out (verbose): the run is then under way.
    announce: bool,
}

struct Served {
    run: Arc<Mutex<Stepping>>,
    name: String,
    /// On the run's own keys; none for a run on a lane.
    _subscriber: Option<Subscriber<()>>,
}

/// What the main loop waits for.
enum Work {
    Net(Event),
    /// A `start` of version 1, on version 1's key.
    OldStart(Vec<u8>),
    Planned {
        run: String,
        name: String,
        steps: u64,
        lane: Option<String>,
        result: Box<Result<Planned, (ErrorCode, String)>>,
    },
}

/// Checks a `start` against the plant it describes: the one validation of scenarios, then the
/// plant's inputs and step.
fn check_start(plant: &PlantInfo, scenario: &Scenario) -> Result<(), String> {
    scenario.validate().map_err(|e| e.to_string())?;
    if plant.actuators != scenario.plant.actuators {
        return Err(format!(
            "the plant has {} inputs, the scenario's model {} actuators",
            plant.actuators, scenario.plant.actuators
        ));
    }
    // dt is validated finite and > 0; a NaN plant.dt fails the comparison and is refused.
    let close = (plant.dt - scenario.dt).abs() <= 1e-12 * scenario.dt;
    if !close {
        return Err(format!(
            "plant step {} s differs from the scenario's dt {} s",
            plant.dt, scenario.dt
        ));
    }
    if plant.steps != scenario.steps() {
        return Err(format!(
            "the plant runs {} steps, the scenario {}",
            plant.steps,
            scenario.steps()
        ));
    }
    Ok(())
}

/// Ticks the run for the measurement `(step, nonce, y)` into its command message `st.reply`:
/// the one path from a measurement to its command, on a run's own keys and on lanes. Err with
/// a reason: not the step awaited, ignored; without: the tick refused it, and the run's master
/// has been told.
fn advance(
    id: &str,
    st: &mut Stepping,
    step: u64,
    nonce: u64,
    y: f64,
) -> Result<(), Option<String>> {
    if step != st.next {
        return Err(Some(format!(
            "measurement for step {step}, expected {}",
            st.next
        )));
    }
    let c = match st.controller.tick(step, y) {
        Ok(c) => c,
        Err(e) => {
            let error = Message::Error {
                v: VERSION,
                run: id.into(),
                step: Some(step),
                code: ErrorCode::Other,
                message: e.to_string(),
            };
            let _ = st.publisher.put(error.encode()).wait();
            return Err(None);
        }
    };
    if let Message::Command {
        step: s,
        nonce: n,
        u,
        active,
        y_hat,
        y_ref,
        ..
    } = &mut st.reply
    {
        *s = step;
        *n = nonce;
        u.clear();
        u.extend_from_slice(c.u);
        active.clear();
        active.extend_from_slice(c.active);
        *y_hat = c.y_hat;
        *y_ref = c.y_ref;
    }
    st.next += 1;
    st.last_activity = Instant::now();
    if step == 0 && st.announce {
        log::info!("run {id}: stepping");
    }
    Ok(())
}

/// Answers the next measurement of `run` (called on zenoh's thread); anything else is ignored.
fn on_message(
    id: &str,
    run: &Mutex<Stepping>,
    bytes: &[u8],
    ignored: &Mutex<Ignored>,
    warm: &Warm,
) {
    let ignore = |why: String| {
        ignored
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .note(|| format!("run {id}: {why}"))
    };
    let (step, nonce, y) = match Message::decode(bytes) {
        Ok(Message::Measurement {
            run: r,
            step,
            nonce,
            y,
            ..
        }) if r == id => (step, nonce, y),
        Ok(Message::Stop { .. }) => return, // advisory: the token ends the run
        Ok(other) => return ignore(format!("a {} message", other.kind())),
        Err(e) => return ignore(e.to_string()),
    };
    let mut st = run.lock().unwrap_or_else(|p| p.into_inner());
    match advance(id, &mut st, step, nonce, y) {
        Ok(()) => {
            if let Err(e) = st.publisher.put(st.reply.encode()).wait() {
                log::warn!("run {id}: publish failed: {e}");
            }
            // Only answers keep the core awake: ignored messages cost no spinning.
            warm.touch();
        }
        Err(Some(why)) => {
            drop(st);
            ignore(why)
        }
        Err(None) => {}
    }
}

/// A subscriber on `key` handing each message (with its key) to `take`; one over
/// [`protocol::MAX_MESSAGE`] is counted as ignored before it is copied.
fn bounded_subscriber(
    session: &Session,
    key: &str,
    ignored: &Arc<Mutex<Ignored>>,
    take: impl Fn(&str, &[u8]) + Send + Sync + 'static,
) -> Result<Subscriber<()>, LinkError> {
    let ignored = ignored.clone();
    transport::on_messages(session, key, take, move |key, n| {
        ignored
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .note(|| format!("{}: a message of {n} bytes", bounded(key)))
    })
}

/// The runs served on lanes and each lane's publisher, shared by the main loop (which adds and
/// ends runs) and the lanes' one subscriber (which steps them). Bounded by the capacity: a lane
/// exists here only while a run served on it does.
#[derive(Default)]
struct Lanes {
    /// run -> (its lane, its state).
    runs: HashMap<String, (String, Arc<Mutex<Stepping>>)>,
    /// lane -> (its publisher, runs on it).
    publishers: HashMap<String, (Publisher<'static>, usize)>,
}

impl Lanes {
    fn remove(&mut self, run: &str) {
        let Some((lane, _)) = self.runs.remove(run) else {
            return;
        };
        if let Some((_, count)) = self.publishers.get_mut(&lane) {
            *count -= 1;
            if *count == 0 {
                self.publishers.remove(&lane);
            }
        }
    }
}

/// Commands of one lane as messages of at most [`protocol::MAX_MESSAGE`] bytes: halved until
/// they fit (a master decides how many runs share a lane; no item comes near the bound).
fn commands_within(lane: &str, items: Vec<protocol::Commanded>, out: &mut Vec<Vec<u8>>) {
    let batch = Batch::Commands {
        v: VERSION,
        lane: lane.into(),
        items,
    };
    let bytes = batch.encode();
    let Batch::Commands { mut items, .. } = batch else {
        unreachable!("built above")
    };
    if bytes.len() <= protocol::MAX_MESSAGE || items.len() < 2 {
        out.push(bytes);
        return;
    }
    let rest = items.split_off(items.len() / 2);
    commands_within(lane, items, out);
    commands_within(lane, rest, out);
}

/// Answers a lane's measurements (on zenoh's thread) with one message of commands: each item
/// is taken as the run's own measurement would be, if the run is served on this lane.
fn on_lane(key: &str, bytes: &[u8], lanes: &Mutex<Lanes>, ignored: &Mutex<Ignored>, warm: &Warm) {
    let ignore = |why: String| {
        ignored
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .note(|| why)
    };
    let (lane, items) = match Batch::decode(bytes) {
        Ok(Batch::Measurements { lane, items, .. }) if protocol::lane_of(key) == Some(&lane) => {
            (lane, items)
        }
        Ok(_) => return ignore(format!("lane {}: not its measurements", bounded(key))),
        Err(e) => return ignore(format!("lane: {e}")),
    };
    let lanes = lanes.lock().unwrap_or_else(|p| p.into_inner());
    let Some((publisher, _)) = lanes.publishers.get(&lane) else {
        return ignore(format!("lane {lane}: no run of it is served"));
    };
    let mut answers = Vec::with_capacity(items.len());
    for m in items {
        let Some((_, run)) = lanes.runs.get(&m.run).filter(|(l, _)| *l == lane) else {
            ignore(format!("lane {lane}: run {} is not served on it", m.run));
            continue;
        };
        let mut st = run.lock().unwrap_or_else(|p| p.into_inner());
        match advance(&m.run, &mut st, m.step, m.nonce, m.y) {
            Ok(()) => {
                if let Message::Command {
                    u,
                    active,
                    y_hat,
                    y_ref,
                    ..
                } = &st.reply
                {
                    answers.push(protocol::Commanded {
                        run: m.run,
                        step: m.step,
                        nonce: m.nonce,
                        u: u.clone(),
                        active: active.clone(),
                        y_hat: *y_hat,
                        y_ref: *y_ref,
                    });
                }
            }
            Err(Some(why)) => ignore(format!("run {}: {why}", m.run)),
            Err(None) => {}
        }
    }
    if answers.is_empty() {
        return;
    }
    let mut messages = Vec::new();
    commands_within(&lane, answers, &mut messages);
    for bytes in messages {
        if let Err(e) = publisher.put(bytes).wait() {
            log::warn!("lane {lane}: publish failed: {e}");
        }
    }
    warm.touch();
}

/// The service: its session, identity and the runs it plans and serves.
struct Service<'a> {
    session: Session,
    ns: String,
    cid: String,
    opts: &'a ServiceOptions,
    tx: mpsc::Sender<Work>,
    planning: HashSet<String>,
    /// Runs whose master went away while they were being planned.
    abandoned: HashSet<String>,
    /// Runs whose master's token is alive: a plan is served only to a master that is there.
    masters: HashSet<String>,
    serving: HashMap<String, Served>,
    ignored: Arc<Mutex<Ignored>>,
    lanes: Arc<Mutex<Lanes>>,
    warm: Arc<Warm>,
    ended: u64,
    last_refusal: Option<Instant>,
}

impl Service<'_> {
    fn reply_error(&self, run: &str, code: ErrorCode, message: String) {
        // Busy answers repeat while masters wait for a free slot: verbose only.
        if code == ErrorCode::Busy {
            log::info!("run {run}: {message}");
        } else {
            log::warn!("run {run}: {message}");
        }
        let m = Message::Error {
            v: VERSION,
            run: run.into(),
            step: None,
            code,
            message,
        };
        if let Err(e) = self
            .session
            .put(protocol::to_master(&self.ns, run), m.encode())
            .wait()
        {
            log::warn!("publish failed: {e}");
        }
    }

    fn ignore(&self, why: impl FnOnce() -> String) {
        self.ignored
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .note(why);
    }

    fn on_start(&mut self, bytes: &[u8]) {
        let (run, plant, scenario, lane) = match Message::decode(bytes) {
            Ok(Message::Start {
                run,
                plant,
                scenario,
                lane,
                ..
            }) => (run, plant, scenario, lane),
            Ok(other) => return self.ignore(|| format!("a {} on the start key", other.kind())),
            Err(DecodeError::Version {
                got,
                run: Some(run),
                kind: Some(k),
            }) if k == "start" => {
                return self.refuse_version(&run, got, false);
            }
            Err(e) => return self.ignore(|| e.to_string()),
        };
        if self.planning.contains(&run) || self.serving.contains_key(&run) {
            return self.ignore(|| format!("a second start of active run {run}"));
        }
        if self.planning.len() + self.serving.len() >= self.opts.capacity {
            return self.reply_error(
                &run,
                ErrorCode::Busy,
                format!(
                    "busy: controller {} serves {} runs, its capacity",
                    self.cid, self.opts.capacity
                ),
            );
        }
        if let Err(e) = check_start(&plant, &scenario) {
            return self.reply_error(&run, ErrorCode::BadScenario, format!("scenario {e}"));
        }
        self.planning.insert(run.clone());
        let (tx, budget) = (self.tx.clone(), self.opts.plan_budget);
        let name = scenario.name.clone();
        let spawned = std::thread::Builder::new()
            .name(format!("plan-{}", &run[..run.len().min(8)]))
            .spawn({
                let run = run.clone();
                move || {
                    esaa_cosim::sched::lower_priority();
                    let budget = Budget::ending_in(budget);
                    let result = plan_run_within(&scenario, plant.steps, budget).map_err(|e| {
                        let code = match e {
                            esaa_controller::PlanError::Budget(_)
                            | esaa_controller::PlanError::Forecast { .. } => ErrorCode::Budget,
                            _ => ErrorCode::CannotPlan,
                        };
                        (code, format!("cannot plan: {e}"))
                    });
                    let _ = tx.send(Work::Planned {
                        run,
                        name: scenario.name.clone(),
                        steps: plant.steps,
                        lane,
                        result: Box::new(result),
                    });
                }
            });
        if let Err(e) = spawned {
            self.planning.remove(&run);
            self.reply_error(
                &run,
                ErrorCode::Other,
                format!("cannot start a planner: {e}"),
            );
        } else {
            log::info!("run {run} ({name}): planning");
        }
    }

    /// A start of another version: one clear refusal a second at most.
    fn refuse_version(&mut self, run: &str, got: u32, old_keys: bool) {
        if self
            .last_refusal
            .is_some_and(|t| t.elapsed() < Duration::from_secs(1))
        {
            return self.ignore(|| format!("a version-{got} start (refused within the second)"));
        }
        self.last_refusal = Some(Instant::now());
        let message = format!(
            "this controller speaks protocol version {VERSION}, the master version {got}: upgrade the master (docs/protocol.md)"
        );
        log::warn!("run {run}: {message}");
        let m = Message::Error {
            v: VERSION,
            run: run.into(),
            step: None,
            code: ErrorCode::Version,
            message,
        };
        let key = if old_keys {
            protocol::v1::to_master(&self.ns)
        } else {
            protocol::to_master(&self.ns, run)
        };
        let _ = self.session.put(key, m.encode()).wait();
    }

    fn on_planned(
        &mut self,
        run: String,
        name: String,
        steps: u64,
        lane: Option<String>,
        result: Result<Planned, (ErrorCode, String)>,
    ) -> Result<(), LinkError> {
        self.planning.remove(&run);
        if self.abandoned.remove(&run) || !self.masters.contains(&run) {
            self.ended += 1;
            self.ignore(|| format!("run {run}: no master holds its token; plan dropped"));
            return Ok(());
        }
        let planned = match result {
            Ok(p) => p,
            Err((code, message)) => {
                self.ended += 1;
                self.reply_error(&run, code, message);
                return Ok(());
            }
        };
        let publisher =
            transport::lockstep_publisher(&self.session, protocol::to_master(&self.ns, &run))?;
        let ready = Message::Ready {
            v: VERSION,
            run: run.clone(),
            controller: self.cid.clone(),
            lane: lane.clone(),
            plan: planned.summary,
        };
        if let Message::Ready { plan, .. } = &ready {
            log::info!(
                "run {run} ({name}): planned in {:.2} s, K* = {}, {steps} steps",
                plan.plan_time_s,
                plan.kstar
            );
        }
        let stepping = Arc::new(Mutex::new(Stepping {
            controller: planned.controller,
            next: 0,
            steps,
            last_activity: Instant::now(),
            reply: Message::Command {
                v: VERSION,
                run: run.clone(),
                step: 0,
                nonce: 0,
                u: Vec::new(),
                active: Vec::new(),
                y_hat: 0.0,
                y_ref: 0.0,
            },
            publisher,
            announce: log::log_enabled!(log::Level::Info),
        }));
        let subscriber = match lane {
            Some(lane) => {
                let mut lanes = self.lanes.lock().unwrap_or_else(|p| p.into_inner());
                if !lanes.publishers.contains_key(&lane) {
                    let key = protocol::lane_to_master(&self.ns, &self.cid, &lane);
                    let publisher = transport::lockstep_publisher(&self.session, key)?;
                    lanes.publishers.insert(lane.clone(), (publisher, 0));
                }
                lanes.publishers.get_mut(&lane).expect("just made").1 += 1;
                lanes.runs.insert(run.clone(), (lane, stepping.clone()));
                None
            }
            None => Some(self.own_keys(&run, &stepping)?),
        };
        let st = stepping.lock().unwrap_or_else(|p| p.into_inner());
        let sent = st.publisher.put(ready.encode()).wait();
        drop(st);
        if let Err(e) = sent {
            log::warn!("run {run}: publish failed: {e}");
        }
        self.serving.insert(
            run,
            Served {
                run: stepping,
                name,
                _subscriber: subscriber,
            },
        );
        Ok(())
    }

    /// Steps `run` on its own keys: a subscriber answering its measurements.
    fn own_keys(
        &self,
        run: &str,
        stepping: &Arc<Mutex<Stepping>>,
    ) -> Result<Subscriber<()>, LinkError> {
        let (id, st, ignored) = (run.to_owned(), stepping.clone(), self.ignored.clone());
        let warm = self.warm.clone();
        let key = protocol::to_controller(&self.ns, run);
        bounded_subscriber(&self.session, &key, &self.ignored, move |_, bytes| {
            on_message(&id, &st, bytes, &ignored, &warm)
        })
    }

    /// Ends a served run; `why` is logged (always when the run did not finish).
    fn end(&mut self, run: &str, why: Option<String>) {
        let Some(served) = self.serving.remove(run) else {
            return;
        };
        self.lanes
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .remove(run);
        self.ended += 1;
        let (next, steps) = {
            let st = served.run.lock().unwrap_or_else(|p| p.into_inner());
            (st.next, st.steps)
        };
        match why {
            Some(w) => log::warn!("run {run} ({}): {w}", served.name),
            None if next >= steps => log::info!(
                "run {run} ({}): finished after {next} steps (peak resident memory {:.1} MiB)",
                served.name,
                peak_rss_mib().unwrap_or(f64::NAN)
            ),
            None => log::warn!(
                "run {run} ({}): the master went away at step {next}",
                served.name
            ),
        }
    }

    fn on_gone(&mut self, key: &str) {
        let Some(run) = protocol::run_of(key).map(str::to_owned) else {
            return;
        };
        self.masters.remove(&run);
        if self.planning.contains(&run) {
            self.abandoned.insert(run);
        } else {
            self.end(&run, None);
        }
    }

    fn idle_runs(&mut self) {
        let idle: Vec<String> = self
            .serving
            .iter()
            .filter(|(_, s)| {
                let st = s.run.lock().unwrap_or_else(|p| p.into_inner());
                st.last_activity.elapsed() > self.opts.idle_timeout
            })
            .map(|(r, _)| r.clone())
            .collect();
        for run in idle {
            self.end(
                &run,
                Some(format!(
                    "no message for {:.1} s, abandoned",
                    self.opts.idle_timeout.as_secs_f64()
                )),
            );
        }
    }
}

/// Serves runs until `opts.runs` have ended (or forever); errors only when the session fails.
pub fn serve(net: &Network, opts: &ServiceOptions) -> Result<(), ServiceError> {
    if !(1..=MAX_CAPACITY).contains(&opts.capacity) {
        return Err(ServiceError::BadInput(format!(
            "--capacity must be 1..={MAX_CAPACITY}, got {}",
            opts.capacity
        )));
    }
    // Plans solve their candidates on rayon's pool: its threads get the planners' low priority
    // too. (Already built, e.g. by an embedding program: then its own.)
    let _ = rayon::ThreadPoolBuilder::new()
        .start_handler(|_| esaa_cosim::sched::lower_priority())
        .build_global();
    let session = transport::open(net)?;
    let ns = net.namespace.clone();
    let cid = match &opts.name {
        Some(name) => {
            check_id(name).map_err(|e| ServiceError::BadInput(format!("--name: {e}")))?;
            name.clone()
        }
        None => session.zid().to_string(),
    };
    let (tx, rx) = mpsc::channel::<Work>();
    let (net_tx, net_rx) = mpsc::channel::<Event>();
    let _starts = transport::subscribe(
        &session,
        &protocol::controller_start(&ns, &cid),
        net_tx.clone(),
    )?;
    let _masters = transport::watch_liveliness(&session, &protocol::masters_alive(&ns), net_tx)?;
    // Version-1 masters publish their start on one shared key: tell them to upgrade.
    let (old_tx, old_rx) = mpsc::channel::<Event>();
    let _old = transport::subscribe(&session, &protocol::v1::to_controller(&ns), old_tx)?;
    {
        // One channel for the main loop: zenoh's events and the planners' results.
        let net = tx.clone();
        std::thread::spawn(move || {
            while let Ok(e) = net_rx.recv() {
                if net.send(Work::Net(e)).is_err() {
                    return;
                }
            }
        });
        let tx = tx.clone();
        std::thread::spawn(move || {
            while let Ok(Event::Message(bytes)) = old_rx.recv() {
                if tx.send(Work::OldStart(bytes)).is_err() {
                    return;
                }
            }
        });
    }
    // Every lane's measurements, on one subscriber answering from zenoh's thread.
    let lanes = Arc::new(Mutex::new(Lanes::default()));
    let ignored = Arc::new(Mutex::new(Ignored::new()));
    let warm = Warm::start(opts.spin);
    let _lanes = {
        let (lanes, ignored, warm) = (lanes.clone(), ignored.clone(), warm.clone());
        let key = protocol::lanes_to_controller(&ns, &cid);
        bounded_subscriber(&session, &key, &ignored.clone(), move |key, bytes| {
            on_lane(key, bytes, &lanes, &ignored, &warm)
        })?
    };
    let _token = session
        .liveliness()
        .declare_token(protocol::controller_alive(&ns, &cid))
        .wait()
        .map_err(|e| LinkError::Zenoh {
            what: "liveliness token".into(),
            reason: e.to_string(),
        })?;
    log::info!(
        "controller {cid} waiting for runs on namespace {ns:?} (capacity {})",
        opts.capacity
    );
    if !net.listen.is_empty() {
        // A listener on port 0 is reached through the port read back here.
        log::info!(target: LISTENING, "listening on {}", transport::listening(&session).join(" "));
    }
    let mut svc = Service {
        session,
        ns,
        cid,
        opts,
        tx,
        planning: HashSet::new(),
        abandoned: HashSet::new(),
        masters: HashSet::new(),
        serving: HashMap::new(),
        ignored,
        lanes,
        warm,
        ended: 0,
        last_refusal: None,
    };
    let poll = opts.idle_timeout.min(Duration::from_millis(200));
    loop {
        let busy = !svc.planning.is_empty() || !svc.serving.is_empty();
        if !busy && opts.runs.is_some_and(|r| svc.ended >= r) {
            return Ok(());
        }
        let work = match rx.recv_timeout(poll) {
            Ok(w) => w,
            Err(RecvTimeoutError::Timeout) => {
                svc.idle_runs();
                continue;
            }
            Err(RecvTimeoutError::Disconnected) => {
                return Err(ServiceError::Link(LinkError::Zenoh {
                    what: "the zenoh session".into(),
                    reason: "closed".into(),
                }))
            }
        };
        match work {
            Work::Net(Event::Message(bytes)) => svc.on_start(&bytes),
            Work::Net(Event::Gone(key)) => svc.on_gone(&key),
            Work::Net(Event::Decoded(_)) => {} // no lane delivers here
            Work::Net(Event::Alive(key)) => {
                // Bounded by what the network holds; ids are checked.
                if let Some(run) = protocol::run_of(&key) {
                    svc.masters.insert(run.to_owned());
                }
            }
            Work::OldStart(bytes) => {
                if let Err(DecodeError::Version {
                    got,
                    run: Some(run),
                    kind: Some(k),
                }) = Message::decode(&bytes)
                {
                    if k == "start" {
                        svc.refuse_version(&run, got, true);
                        continue;
                    }
                }
                svc.ignore(|| format!("{} on version 1's key", protocol::bounded_head(&bytes)));
            }
            Work::Planned {
                run,
                name,
                steps,
                lane,
                result,
            } => svc.on_planned(run, name, steps, lane, *result)?,
        }
        // A steady stream of starts must not keep silent runs alive.
        svc.idle_runs();
    }
}

/// What a controller's `main` does before any thread starts: a controller of capacity 1, or a
/// master's child of up to [`transport::ONE_IO_MAX_RUNS`], gets zenoh's I/O on one thread
/// ([`transport::one_io_thread`]). Any other keeps zenoh's pools: a master that stops reading
/// would block the callback answering it, and on one thread that callback holds every run's
/// I/O. A child's only master is the process that started it.
pub fn prepare_process(capacity: usize, child: bool) {
    if capacity == 1 || (child && capacity <= transport::ONE_IO_MAX_RUNS) {
        transport::one_io_thread();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_lane_reply_too_large_for_one_message_goes_in_several() {
        let item = |i: usize| protocol::Commanded {
            run: format!("run{i:028}"),
            step: u64::MAX,
            nonce: (1 << 53) - 1,
            u: vec![-1.234_567_890_123_456_7e-300; 200],
            active: vec![false; 200],
            y_hat: f64::MIN_POSITIVE,
            y_ref: -f64::MAX,
        };
        let items: Vec<_> = (0..100).map(item).collect();
        let mut out = Vec::new();
        commands_within("l", items.clone(), &mut out);
        assert!(out.len() > 1);
        let mut back = Vec::new();
        for bytes in &out {
            assert!(bytes.len() <= protocol::MAX_MESSAGE, "{}", bytes.len());
            let Ok(Batch::Commands { items, .. }) = Batch::decode(bytes) else {
                panic!("a lane's commands")
            };
            back.extend(items);
        }
        assert_eq!(back, items);
    }
}
