//! The controller as a Zenoh service, protocol version 4 (docs/protocol.md): an identity in its
//! liveliness token and start key, many runs at once up to a capacity, each planned by a worker
//! thread on its own thread pool within a time and memory budget, then served on its own keys.
//!
//! Every message is untrusted. The service answers every `start` on its own start key whose
//! master holds the run's token, once and at once (sealed under the run's key agreed from the
//! start: `accepted`, then `ready`, or an error naming the field or the cause), and the next
//! measurement of a run it serves that opens under the run's key (a command, published from the
//! subscriber's own thread as fast as a raw ping-pong). Anything else is counted and ignored,
//! logged at most once a second in bounded form: garbage, other versions, other runs' traffic, a
//! second start of an active run under the same key, starts whose master holds no token. A
//! start of an active run's id under another key is another run, answered on its own. A run ends when its
//! master's liveliness token goes away, when it falls silent for the idle timeout, or after its
//! last step; `stop` alone never ends one early.

mod answer;
mod intake;
mod quiet;

use answer::{bounded_subscriber, on_lane, on_message, Lanes, Stepping};
use esaa_controller::Budget;
use esaa_cosim::run::{peak_rss_mib, plan_run_within, Planned};
use esaa_cosim::Scenario;
use esaa_link::identity::Identity;
use esaa_link::transport::{self, Event, Network};
use esaa_link::LinkError;
use esaa_wire::seal::{public_key, transcript};
use esaa_wire::{
    self as protocol, check_id, DecodeError, Direction, Envelope, Ephemeral, ErrorCode, Hello,
    Message, PlantInfo, RunKey, StartError, VERSION,
};
use intake::{Intake, PerSecond, BUSY_REPEAT};
use log::Level;
use quiet::{flush_run_lines, run_line, Ignored, Warm};
use std::collections::{HashMap, HashSet};
use std::sync::mpsc::{self, RecvTimeoutError};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use zenoh::pubsub::Subscriber;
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
/// MiB one plan may keep of solved trackers, and of Kalman gains, by default.
pub const PLAN_MEMORY_MIB: u64 = 256;
/// Microseconds a core is kept awake after each answer, by default (docs/benchmarks-log.md).
pub const SPIN_US: u32 = 0;
pub use esaa_cosim::run::PLAN_BUDGET_S;

/// The controller-wide memory budget by default, MiB: half of this machine's memory (4 GiB
/// where it cannot be read).
pub fn default_memory_mib() -> u64 {
    let total_kib = std::fs::read_to_string("/proc/meminfo").ok().and_then(|m| {
        let line = m.lines().find(|l| l.starts_with("MemTotal:"))?;
        line.split_whitespace().nth(1)?.parse::<u64>().ok()
    });
    total_kib.map_or(4096, |kib| (kib / 1024 / 2).max(256))
}

/// The smallest grant a plan is admitted with, bytes (unless `plan_memory` is smaller).
const MIN_GRANT: usize = 8 << 20;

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
    /// Bytes one plan may keep of solved trackers, and separately of Kalman gains.
    pub plan_memory: usize,
    /// Bytes all runs together may hold: a plan is admitted with a grant of its own within
    /// what is left (at most `plan_memory` each for trackers and gains), a served run holds
    /// what its controller keeps; a start that does not fit is answered `busy`.
    pub memory: usize,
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
            plan_memory: (PLAN_MEMORY_MIB as usize) << 20,
            memory: (default_memory_mib() as usize) << 20,
            idle_timeout: Duration::from_secs_f64(IDLE_TIMEOUT_S),
            runs: None,
            spin: Duration::from_micros(SPIN_US.into()),
        }
    }
}

/// A run as this controller holds it: its id and its master's public key. Only the master holds
/// that key's secret, so a start of the same id under another key (a peer that saw the run's
/// token and was quicker) is another run, served on its own and read by its own sender only.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
struct Slot {
    run: String,
    master: [u8; 32],
}

struct Served {
    run: Arc<Mutex<Stepping>>,
    name: String,
    /// Bytes its controller keeps, against `--memory`.
    held: usize,
    /// On the run's own keys; none for a run on a lane.
    own_keys: Option<Subscriber<()>>,
}

/// A run being planned: its key, and the memory its plan was granted (for trackers, and again
/// for gains).
struct Planning {
    key: RunKey,
    grant: usize,
}

/// How long a start waits for its master's token to reach this controller (it is declared
/// before the start is sent, but may travel another path); then it is dropped unanswered.
const TOKEN_WAIT: Duration = Duration::from_secs(5);

/// Refusals other than `busy` (errors answering starts) sent per second at most; beyond, such
/// starts are ignored.
const REFUSALS_PER_S: u32 = 50;
/// `busy` answers sent per second at most. A master must hear `busy` from a full controller, so
/// this quota is its own, and each run id hears at most one `busy` in [`BUSY_REPEAT`] (its
/// repeats are dropped unread, [`Intake`]): a flood of starts from a few tokens cannot spend it.
/// One from many tokens is a token flood: zenoh's cost, bounded by the access control
/// (docs/protocol.md, "Threat model").
const BUSY_PER_S: u32 = 5000;

/// A start taken off the start key: the run (its id and master's key), and what to do.
struct Start {
    slot: Slot,
    what: Asked,
    since: Instant,
}

/// What a start asks for.
enum Asked {
    Plan {
        plant: PlantInfo,
        scenario: Box<Scenario>,
        lane: Option<String>,
    },
    /// Not a valid start; answered with this.
    Refuse(ErrorCode, String),
}

/// What the main loop waits for.
enum Work {
    Net(Event),
    /// A `start` of version 1, on version 1's key.
    OldStart(Vec<u8>),
    Planned {
        slot: Slot,
        name: String,
        steps: u64,
        dt: f64,
        lane: Option<String>,
        result: Box<Result<Planned, (ErrorCode, String)>>,
    },
}

/// Checks a `start` against the plant it describes: the one validation of scenarios, then the
/// plant's inputs and step. Each message names its field by its path in the start.
fn check_start(plant: &PlantInfo, scenario: &Scenario) -> Result<(), String> {
    scenario.validate().map_err(|e| format!("scenario.{e}"))?;
    if plant.actuators != scenario.plant.actuators {
        return Err(format!(
            "plant.actuators: the plant has {} inputs, scenario.plant.actuators {}",
            plant.actuators, scenario.plant.actuators
        ));
    }
    // dt is validated finite and > 0; a NaN plant.dt fails the comparison and is refused.
    let close = (plant.dt - scenario.dt).abs() <= 1e-12 * scenario.dt;
    if !close {
        return Err(format!(
            "plant.dt: the plant's step {} s differs from scenario.dt {} s",
            plant.dt, scenario.dt
        ));
    }
    if plant.steps != scenario.steps() {
        return Err(format!(
            "plant.steps: the plant runs {} steps, the scenario {} (round(duration / dt))",
            plant.steps,
            scenario.steps()
        ));
    }
    Ok(())
}

/// The service: its session, identity and the runs it plans and serves.
struct Service<'a> {
    session: Session,
    ns: String,
    cid: String,
    opts: &'a ServiceOptions,
    tx: mpsc::Sender<Work>,
    /// The certificate that signs this controller's hellos, if it holds one.
    identity: Option<Identity>,
    /// Starts waiting for their master's token, oldest first (bounded).
    waiting: Vec<Start>,
    /// Runs being planned.
    planning: HashMap<Slot, Planning>,
    /// Runs whose master went away while they were being planned.
    abandoned: HashSet<Slot>,
    /// Runs whose master's token is alive: a plan is served only to a master that is there.
    masters: HashSet<String>,
    serving: HashMap<Slot, Served>,
    ignored: Arc<Mutex<Ignored>>,
    lanes: Arc<Mutex<Lanes>>,
    warm: Arc<Warm>,
    ended: u64,
    last_refusal: Option<Instant>,
    /// Refusals other than `busy` sent, by the second.
    refusals: PerSecond,
    /// `busy` answers sent, by the second.
    busy: PerSecond,
    /// The start key's intake: who heard `busy`, what waits to be read.
    intake: Arc<Intake>,
}

impl Service<'_> {
    /// Publishes `m` sealed under `key` on the run's key to its master; `hello` introduces
    /// this controller in its first message.
    fn send(&self, run: &str, key: &mut RunKey, hello: Option<Hello>, m: &Message) {
        self.publish(run, Envelope::frames(key, hello, m));
    }

    /// Publishes `frames` on the run's key to its master, in order.
    fn publish(&self, run: &str, frames: Vec<Vec<u8>>) {
        for bytes in frames {
            let key = protocol::to_master(&self.ns, run);
            if let Err(e) = transport::put(&self.session, key, bytes) {
                run_line(Level::Warn, || format!("run {run}: publish failed: {e}"));
                return;
            }
        }
    }

    /// Refuses `run` with `code`: sealed, logged (busy only verbosely: masters retry it).
    fn reply_error(
        &self,
        run: &str,
        key: &mut RunKey,
        hello: Option<Hello>,
        code: ErrorCode,
        message: String,
    ) {
        let level = if code == ErrorCode::Busy {
            Level::Info
        } else {
            Level::Warn
        };
        run_line(level, || format!("run {run}: {message}"));
        let m = Message::Error {
            v: VERSION,
            run: run.into(),
            step: None,
            code,
            message,
        };
        self.send(run, key, hello, &m);
    }

    fn ignore(&self, why: impl FnOnce() -> String) {
        self.ignored
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .note(why);
    }

    fn on_start(&mut self, bytes: &[u8]) {
        let (run, key, what) = match protocol::decode_start(bytes) {
            Ok(Message::Start {
                run,
                key,
                plant,
                scenario,
                lane,
                ..
            }) => (
                run,
                key,
                Asked::Plan {
                    plant,
                    scenario,
                    lane,
                },
            ),
            Ok(_) => unreachable!("decode_start reads starts only"),
            Err(StartError::Unreadable(DecodeError::Version {
                got,
                run: Some(run),
                kind: Some(k),
            })) if k == "start" => {
                return self.refuse_version(&run, got, false);
            }
            Err(StartError::Field { run, key, why }) => (
                run,
                key,
                Asked::Refuse(ErrorCode::BadScenario, format!("not a valid start: {why}")),
            ),
            Err(StartError::Unreadable(e)) => return self.ignore(|| e.to_string()),
        };
        let Ok(master_key) = public_key(&key) else {
            // Nothing to seal an answer with.
            return self.ignore(|| format!("run {run}: a start without a valid key"));
        };
        let slot = Slot {
            run,
            master: master_key,
        };
        if self.planning.contains_key(&slot) || self.serving.contains_key(&slot) {
            return self.ignore(|| format!("a second start of active run {}", slot.run));
        }
        let start = Start {
            slot,
            what,
            since: Instant::now(),
        };
        if self.masters.contains(&start.slot.run) {
            self.answer(start);
        } else {
            // Its token may still be on its way; beyond the bound the oldest goes.
            self.waiting.retain(|w| w.slot != start.slot);
            if self.waiting.len() >= self.opts.capacity.max(16) * 4 {
                let old = self.waiting.remove(0);
                self.ignore(|| format!("run {}: its master holds no token", old.slot.run));
            }
            self.waiting.push(start);
        }
    }

    /// The memory a plan admitted now may keep of trackers, and of gains: at most
    /// `plan_memory`, within half of what the runs leave of `memory`; None when less than
    /// [`MIN_GRANT`] is left.
    fn grant(&self) -> Option<usize> {
        let held = self.held();
        let free = self.opts.memory.saturating_sub(held);
        let grant = self.opts.plan_memory.min(free / 2);
        (grant >= MIN_GRANT.min(self.opts.plan_memory)).then_some(grant)
    }

    /// Bytes the runs hold against `opts.memory`: twice its grant for a run being planned, what
    /// its controller keeps for one served.
    fn held(&self) -> usize {
        let planning: usize = self.planning.values().map(|p| 2 * p.grant).sum();
        planning + self.serving.values().map(|s| s.held).sum::<usize>()
    }

    /// Whether a refusal with `code` may go out now to `run`: at most [`REFUSALS_PER_S`] a
    /// second, `busy` at most [`BUSY_PER_S`] and once per run id in [`BUSY_REPEAT`].
    fn may_refuse(&mut self, run: &str, code: ErrorCode) -> bool {
        if code != ErrorCode::Busy {
            return self.refusals.count() <= REFUSALS_PER_S;
        }
        if self.intake.told_busy(run) || self.busy.count() > BUSY_PER_S {
            return false;
        }
        // At most this many ids can have heard `busy` within BUSY_REPEAT.
        let most = (f64::from(BUSY_PER_S) * BUSY_REPEAT.as_secs_f64()).ceil() as usize + 1;
        self.intake.telling_busy(run, most);
        true
    }

    /// Answers a start whose master holds the run's token: the key agreed and this controller
    /// introduced in the first message, then a refusal, or `accepted` and the plan begun.
    fn answer(&mut self, start: Start) {
        let Start { slot, what, .. } = start;
        let (run, master_key) = (slot.run.clone(), slot.master);
        // A run its master has just stopped frees its place for this one.
        self.idle_runs();
        let grant = self.grant();
        let refusal = match &what {
            Asked::Refuse(code, message) => Some((*code, message.clone())),
            Asked::Plan { .. }
                if self.planning.len() + self.serving.len() >= self.opts.capacity =>
            {
                self.intake.turn_away();
                Some((
                    ErrorCode::Busy,
                    format!(
                        "busy: controller {} serves {} runs, its capacity, and turned away {} \
                         starts in the last second",
                        self.cid,
                        self.opts.capacity,
                        self.intake.turned_away()
                    ),
                ))
            }
            Asked::Plan { .. } if grant.is_none() => {
                self.intake.turn_away();
                let held = self.held();
                Some((
                    ErrorCode::Busy,
                    format!(
                        "busy: controller {}'s runs hold {} MiB of its {} MiB memory budget",
                        self.cid,
                        held >> 20,
                        self.opts.memory >> 20
                    ),
                ))
            }
            Asked::Plan {
                plant, scenario, ..
            } => check_start(plant, scenario)
                .err()
                .map(|e| (ErrorCode::BadScenario, format!("not a valid start: {e}"))),
        };
        if let Some((code, _)) = &refusal {
            if !self.may_refuse(&run, *code) {
                return self.ignore(|| format!("run {run}: refused within the second's quota"));
            }
        }
        let ours = Ephemeral::new();
        let t = transcript(&run, &self.cid, &master_key, &ours.public_bytes());
        let Ok(mut key) = ours.agree(&master_key, &t, &run, Direction::ToMaster) else {
            return self.ignore(|| format!("run {run}: a start with a low-order key"));
        };
        let (cert, sig) = match &self.identity {
            Some(id) => {
                let (c, s) = id.sign(&t);
                (Some(c), Some(s))
            }
            None => (None, None),
        };
        let hello = Some(Hello {
            controller: self.cid.clone(),
            key: ours.public(),
            cert,
            sig,
        });
        if let Some((code, message)) = refusal {
            return self.reply_error(&run, &mut key, hello, code, message);
        }
        let Asked::Plan {
            plant,
            scenario,
            mut lane,
        } = what
        else {
            unreachable!("refused above")
        };
        // A lane holds one run per id: another run of this id steps on its own keys.
        let twin = |s: &Slot| s.run == run;
        if self.planning.keys().chain(self.serving.keys()).any(twin) {
            lane = None;
        }
        let accepted = Message::Accepted {
            v: VERSION,
            run: run.clone(),
        };
        self.send(&run, &mut key, hello, &accepted);
        let (tx, budget) = (self.tx.clone(), self.opts.plan_budget);
        let grant = grant.expect("admitted with a grant");
        let name = scenario.name.clone();
        let spawned = std::thread::Builder::new()
            .name(format!("plan-{}", &run[..run.len().min(8)]))
            .spawn({
                let slot = slot.clone();
                move || {
                    esaa_cosim::sched::lower_priority();
                    let budget = Budget {
                        memo_bytes: grant,
                        gain_bytes: grant,
                        ..Budget::ending_in(budget)
                    };
                    let result = plan_alone(|| plan_run_within(&scenario, plant.steps, budget))
                        .map_err(|e| {
                            let code = match e {
                                esaa_controller::PlanError::Budget(_)
                                | esaa_controller::PlanError::Forecast { .. }
                                | esaa_controller::PlanError::Gains { .. } => ErrorCode::Budget,
                                _ => ErrorCode::CannotPlan,
                            };
                            (code, format!("cannot plan: {e}"))
                        });
                    let _ = tx.send(Work::Planned {
                        slot,
                        name: scenario.name.clone(),
                        steps: plant.steps,
                        dt: scenario.dt,
                        lane,
                        result: Box::new(result),
                    });
                }
            });
        match spawned {
            Err(e) => self.reply_error(
                &run,
                &mut key,
                None,
                ErrorCode::Busy,
                format!("busy: cannot start a planner: {e}"),
            ),
            Ok(_) => {
                run_line(Level::Info, || format!("run {run} ({name}): planning"));
                self.planning.insert(slot, Planning { key, grant });
            }
        }
    }

    /// Starts whose master's token has come are answered; those waiting too long dropped.
    fn on_tokens(&mut self) {
        for start in std::mem::take(&mut self.waiting) {
            if self.masters.contains(&start.slot.run) {
                self.answer(start);
            } else if start.since.elapsed() > TOKEN_WAIT {
                self.ignore(|| format!("run {}: its master holds no token", start.slot.run));
            } else {
                self.waiting.push(start);
            }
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
        run_line(Level::Warn, || format!("run {run}: {message}"));
        let key = if old_keys {
            protocol::v1::to_master(&self.ns)
        } else {
            protocol::to_master(&self.ns, run)
        };
        // In the form the master reads: a master of version 1 or 2 reads JSON of its own
        // version; one of version 3 or later reads a JSON message as the refusal of the version
        // it names (it cannot open a frame sealed as this version seals).
        let form = if got < 3 { got } else { VERSION };
        let m = protocol::version_refusal(form, run, &message);
        let _ = transport::put(&self.session, key, m);
    }

    fn on_planned(
        &mut self,
        slot: Slot,
        name: String,
        (steps, dt): (u64, f64),
        lane: Option<String>,
        result: Result<Planned, (ErrorCode, String)>,
    ) -> Result<(), LinkError> {
        let Some(Planning { mut key, .. }) = self.planning.remove(&slot) else {
            return Ok(());
        };
        let run = slot.run.clone();
        if self.abandoned.remove(&slot) || !self.masters.contains(&run) {
            self.ended += 1;
            self.ignore(|| format!("run {run}: no master holds its token; plan dropped"));
            return Ok(());
        }
        let planned = match result {
            Ok(p) => p,
            Err((code, message)) => {
                self.ended += 1;
                self.reply_error(&run, &mut key, None, code, message);
                return Ok(());
            }
        };
        let publisher =
            transport::lockstep_publisher(&self.session, protocol::to_master(&self.ns, &run))?;
        let held = planned.controller.held_bytes();
        let ready = Message::Ready {
            v: VERSION,
            run: run.clone(),
            controller: self.cid.clone(),
            lane: lane.clone(),
            plan: planned.summary,
        };
        if let Message::Ready { plan, .. } = &ready {
            run_line(Level::Info, || {
                format!(
                    "run {run} ({name}): planned in {:.2} s, K* = {}, {steps} steps",
                    plan.plan_time_s, plan.kstar
                )
            });
        }
        // Sealed now (in fragments if it is long), since the run's key goes to its stepping; sent
        // once the run's measurements are taken, or the first could come before its subscriber.
        let ready = Envelope::frames(&mut key, None, &ready);
        let stepping = Arc::new(Mutex::new(Stepping {
            controller: planned.controller,
            next: 0,
            steps,
            last_activity: Instant::now(),
            stopped: false,
            failed: None,
            key,
            dt,
            reply: Message::Command {
                v: VERSION,
                run: run.clone(),
                step: 0,
                u: Vec::new(),
                active: Vec::new(),
                y_hat: 0.0,
                y_ref: 0.0,
            },
            publisher,
            announce: log::log_enabled!(log::Level::Info),
        }));
        let own_keys = match lane {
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
        self.publish(&run, ready);
        self.serving.insert(
            slot,
            Served {
                run: stepping,
                name,
                held,
                own_keys,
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
    fn end(&mut self, slot: &Slot, why: Option<String>) {
        let Some(served) = self.serving.remove(slot) else {
            return;
        };
        let run = &slot.run;
        if served.own_keys.is_none() {
            self.lanes
                .lock()
                .unwrap_or_else(|p| p.into_inner())
                .remove(run);
        }
        self.ended += 1;
        let (next, steps, stopped) = {
            let st = served.run.lock().unwrap_or_else(|p| p.into_inner());
            (st.next, st.steps, st.stopped)
        };
        let name = &served.name;
        match why {
            Some(w) => run_line(Level::Warn, || format!("run {run} ({name}): {w}")),
            None if next >= steps => run_line(Level::Info, || {
                format!(
                    "run {run} ({name}): finished after {next} steps (peak resident memory {:.1} MiB)",
                    peak_rss_mib().unwrap_or(f64::NAN)
                )
            }),
            None if stopped => run_line(Level::Info, || {
                format!("run {run} ({name}): stopped by its master at step {next} of {steps}")
            }),
            None => run_line(Level::Warn, || {
                format!("run {run} ({name}): the master went away at step {next}")
            }),
        }
    }

    fn on_gone(&mut self, key: &str) {
        let Some(run) = protocol::run_of(key).map(str::to_owned) else {
            return;
        };
        self.masters.remove(&run);
        let of_run = |s: &&Slot| s.run == run;
        let planning: Vec<Slot> = self.planning.keys().filter(of_run).cloned().collect();
        let serving: Vec<Slot> = self.serving.keys().filter(of_run).cloned().collect();
        self.abandoned.extend(planning);
        for slot in serving {
            self.end(&slot, None);
        }
    }

    /// Ends the runs their masters stopped, those its errors ended and those silent for the
    /// idle timeout.
    fn idle_runs(&mut self) {
        let (mut stopped, mut idle, mut failed) = (Vec::new(), Vec::new(), Vec::new());
        for (slot, s) in &self.serving {
            let st = s.run.lock().unwrap_or_else(|p| p.into_inner());
            if let Some(why) = &st.failed {
                failed.push((slot.clone(), format!("ended by its error: {why}")));
            } else if st.stopped {
                stopped.push(slot.clone());
            } else if st.last_activity.elapsed() > self.opts.idle_timeout {
                idle.push(slot.clone());
            }
        }
        for slot in stopped {
            self.end(&slot, None);
        }
        for (slot, why) in failed {
            self.end(&slot, Some(why));
        }
        for slot in idle {
            self.end(
                &slot,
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
    let ignored = Arc::new(Mutex::new(Ignored::new()));
    let intake = Intake::new(ignored.clone());
    let _starts = {
        let (intake, tx, ignored) = (intake.clone(), net_tx.clone(), ignored.clone());
        transport::on_messages(
            &session,
            &protocol::controller_start(&ns, &cid),
            move |_, bytes| intake.admit(bytes, &tx),
            move |key, n| {
                ignored
                    .lock()
                    .unwrap_or_else(|p| p.into_inner())
                    .note(|| format!("{}: a message of {n} bytes", protocol::bounded(key)))
            },
        )?
    };
    let _masters = transport::watch_liveliness(&session, &protocol::masters_alive(&ns), net_tx)?;
    // Version-1 masters publish their start on one shared key: tell them to upgrade.
    let (old_tx, old_rx) = mpsc::channel::<Event>();
    let _old = transport::subscribe(&session, &protocol::v1::to_controller(&ns), old_tx)?;
    forward(net_rx, old_rx, &tx);
    // Every lane's measurements, on one subscriber answering from zenoh's thread.
    let lanes = Arc::new(Mutex::new(Lanes::default()));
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
    let identity = Identity::load(&net.security)?;
    if identity.is_none() {
        log::info!("no certificate: this controller's hellos are unsigned");
    }
    let mut svc = Service {
        session,
        ns,
        cid,
        opts,
        tx,
        identity,
        waiting: Vec::new(),
        planning: HashMap::new(),
        abandoned: HashSet::new(),
        masters: HashSet::new(),
        serving: HashMap::new(),
        ignored,
        lanes,
        warm,
        ended: 0,
        last_refusal: None,
        refusals: PerSecond::new(),
        busy: PerSecond::new(),
        intake,
    };
    svc.run(&rx)
}

/// One channel for the main loop: zenoh's events and version-1 starts join the planners'
/// results.
fn forward(net_rx: mpsc::Receiver<Event>, old_rx: mpsc::Receiver<Event>, tx: &mpsc::Sender<Work>) {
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

impl Service<'_> {
    /// The main loop: every event and plan in arrival order, silent runs dropped, until the
    /// runs asked for are served.
    fn run(&mut self, rx: &mpsc::Receiver<Work>) -> Result<(), ServiceError> {
        let poll = self.opts.idle_timeout.min(Duration::from_millis(200));
        loop {
            let busy = !self.planning.is_empty() || !self.serving.is_empty();
            if !busy && self.opts.runs.is_some_and(|r| self.ended >= r) {
                return Ok(());
            }
            match rx.recv_timeout(poll) {
                Ok(work) => self.on_work(work)?,
                Err(RecvTimeoutError::Timeout) => {}
                Err(RecvTimeoutError::Disconnected) => {
                    return Err(ServiceError::Link(LinkError::Zenoh {
                        what: "the zenoh session".into(),
                        reason: "closed".into(),
                    }))
                }
            }
            // A steady stream of starts must not keep silent runs alive.
            self.idle_runs();
            self.on_tokens();
            flush_run_lines();
            let full = self.planning.len() + self.serving.len() >= self.opts.capacity;
            self.intake
                .full
                .store(full, std::sync::atomic::Ordering::Relaxed);
        }
    }

    fn on_work(&mut self, work: Work) -> Result<(), LinkError> {
        match work {
            Work::Net(Event::Message(bytes)) => {
                self.intake.read(bytes.len());
                self.on_start(&bytes);
            }
            Work::Net(Event::Gone(key)) => self.on_gone(&key),
            Work::Net(Event::Sealed(_)) => {} // no lane delivers here
            Work::Net(Event::Alive(key)) => {
                // Bounded by what the network holds; ids are checked.
                if let Some(run) = protocol::run_of(&key) {
                    self.masters.insert(run.to_owned());
                    self.on_tokens();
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
                        self.refuse_version(&run, got, true);
                        return Ok(());
                    }
                }
                self.ignore(|| format!("{} on version 1's key", protocol::bounded_head(&bytes)));
            }
            Work::Planned {
                slot,
                name,
                steps,
                dt,
                lane,
                result,
            } => self.on_planned(slot, name, (steps, dt), lane, *result)?,
        }
        Ok(())
    }
}

/// Runs `plan` on a thread pool of its own: a heavy plan keeps its helpers busy for minutes, and
/// on one shared pool a light plan's work would queue behind them (an n = 10 plan of 0.18 s was
/// refused after 138 s beside a 200-actuator one). Each plan's threads then share the cores with
/// every other plan's, at the planners' low priority.
fn plan_alone<T: Send>(plan: impl FnOnce() -> T + Send) -> T {
    match rayon::ThreadPoolBuilder::new()
        .num_threads(esaa_cosim::sched::cpus())
        .start_handler(|_| esaa_cosim::sched::lower_priority())
        .build()
    {
        Ok(pool) => pool.install(plan),
        // No threads to be had: the plan runs on this one.
        Err(_) => plan(),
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
