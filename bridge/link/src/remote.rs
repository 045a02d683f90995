//! The master's end of the Zenoh link (protocol version 4): a [`ControllerLink`] that picks a
//! controller (the first free one, or the one named), starts a run on it and exchanges
//! measurement(k) -> command(k) on the run's own keys, noticing at once when the controller goes
//! away (its liveliness token disappears) and within `command_timeout` when it goes silent.
//!
//! Everything after the start is sealed under the run's key, agreed with the controller asked
//! (and, where the master holds the deployment's CA, signed by a controller's certificate:
//! [`crate::identity`]); anything that does not open under it is ignored, so nobody else can
//! read, forge, replay or race the run. What opens is still checked: a `ready` must be a
//! plausible plan for the scenario, a command must be for the step asked with the active set the
//! plan gives for that time and zero force on every inactive actuator.

use crate::identity::Trust;
use crate::lane::{Lanes, Seat, LINGER};
use crate::transport::{self, Event};
use crate::LinkError;
use esaa_cosim::contract::{ControllerLink, Failure, Reply};
use esaa_cosim::Scenario;
use esaa_wire::seal::{public_key, transcript};
use esaa_wire::{
    self as protocol, DecodeError, Direction, Envelope, Ephemeral, ErrorCode, Message, PlanSummary,
    PlantInfo, RunKey, Sealed, Window, VERSION,
};
use std::sync::{mpsc, Arc, Mutex};
use std::time::{Duration, Instant};
use zenoh::liveliness::LivelinessToken;
use zenoh::pubsub::{Publisher, Subscriber};
use zenoh::{Session, Wait};

/// How long the master waits, s: for a controller to appear, for its plan, for each command.
/// The one home of these defaults, the command line's included.
#[derive(Clone, Copy, Debug)]
pub struct Timeouts {
    /// Seconds to wait for a controller peer to appear.
    pub controller: f64,
    /// Seconds to wait for a controller's first answer to a start (it answers at once, before
    /// planning): a controller silent for this long is passed over for the next.
    pub answer: f64,
    /// Seconds to wait for the controller's plan.
    pub plan: f64,
    /// Seconds without a command after which the controller counts as dead.
    pub command: f64,
    /// Microseconds to busy-wait for each command before sleeping (0: sleep at once). A
    /// sleeping thread takes longer to wake on a small machine than the round trip;
    /// the spin costs up to that much CPU per step. Off when this process may use one CPU
    /// only (taskset): the spin would then hold the core the controller needs.
    pub spin_us: u32,
}

impl Timeouts {
    pub const DEFAULT: Timeouts = Timeouts {
        controller: 20.0,
        answer: 5.0,
        plan: 300.0,
        command: 1.0,
        spin_us: SPIN_US,
    };
}

/// The default spin (`bench/cosim.sh`; the measurements in docs/benchmarks-log.md).
const SPIN_US: u32 = 5000;

impl Default for Timeouts {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// The master's spin for a setting of `us`: none where this process may run on one CPU only
/// (pinned with the controller on one core, spinning doubled the step time).
fn spin_window(us: u32) -> Duration {
    if esaa_cosim::sched::cpus() > 1 {
        Duration::from_micros(us.into())
    } else {
        Duration::ZERO
    }
}

fn duration(s: f64) -> Duration {
    Duration::from_secs_f64(s)
}

pub struct RemoteController {
    run: String,
    /// The controller serving this run.
    cid: String,
    events: mpsc::Receiver<Event>,
    publisher: Publisher<'static>,
    command_timeout: Duration,
    spin: Duration,
    /// The plan's windows, to check each command's active set.
    windows: Vec<Window>,
    dt: f64,
    /// The run's key, once agreed with the controller asked.
    key: Option<RunKey>,
    stopped: bool,
    /// The run's place on a lane, when its measurements and commands travel on one.
    seat: Option<Seat>,
    /// The measurement awaiting its command.
    asked: Option<Asked>,
    // Kept alive for the run; dropped (undeclared) before the session.
    _token: LivelinessToken,
    _subscribers: (Subscriber<()>, Registration),
    session: Session,
}

/// Most controller tokens remembered while one controller plans (more are dropped).
const MAX_SEEN: usize = 1024;

/// A controller's answer to a start.
enum Offer {
    Planned(PlanSummary, Option<String>),
    /// At capacity (its words, bounded): the next controller may take the run, and this one
    /// later.
    Busy(String),
    /// Its token went away: offered again only if it comes back.
    Gone,
    /// Silent, or its answers refused (not signed by a controller's certificate, say): another
    /// peer may hold the same token, so the id is offered again, with a fresh key, after the
    /// others. A refused hello rules out that hello, not the id.
    Passed(String),
    /// Refused `budget`: this controller could not plan it in time, which may be its load;
    /// another may, and it is not asked again.
    OverBudget(Failure),
}

/// A measurement sent, awaiting its command.
struct Asked {
    k: u64,
    t: f64,
    /// The command timeout runs out.
    deadline: Instant,
    /// On a lane: when to send the round without the runs still missing from it.
    hurry: Option<Instant>,
}

/// What every run of a master shares: its session and namespace, and one watch on the
/// controllers' liveliness tokens. A liveliness subscriber per run, declared and undeclared as
/// runs came and went, made a zenoh 1.10 router drop the controller's token from the other runs
/// of the same client session now and then, mid-run (and so fail them); one per session does not.
pub struct Hub {
    pub session: Session,
    pub ns: String,
    watch: Watch,
    /// The deployment's CA, when the master holds one: every controller must then prove its
    /// identity.
    trust: Option<Trust>,
}

impl Hub {
    /// The hub of `session` on `ns`; with `trust`, only controllers whose certificate it
    /// vouches for serve its runs.
    pub fn new(session: &Session, ns: &str, trust: Option<Trust>) -> Result<Self, LinkError> {
        Ok(Self {
            session: session.clone(),
            ns: ns.into(),
            watch: Watch::new(session, ns)?,
            trust,
        })
    }
}

/// The controllers' tokens: which are alive, and the runs to tell of each change.
struct Watch {
    state: Arc<Mutex<WatchState>>,
    _subscriber: Subscriber<()>,
}

#[derive(Default)]
struct WatchState {
    alive: std::collections::BTreeSet<String>,
    runs: Vec<(u64, mpsc::Sender<Event>)>,
    next: u64,
}

impl Watch {
    fn new(session: &Session, ns: &str) -> Result<Self, LinkError> {
        let state: Arc<Mutex<WatchState>> = Arc::default();
        let fan = state.clone();
        let subscriber =
            transport::on_liveliness(session, &protocol::controllers_alive(ns), move |event| {
                let mut st = fan.lock().unwrap_or_else(|p| p.into_inner());
                match &event {
                    Event::Alive(k) => st.alive.insert(k.clone()),
                    Event::Gone(k) => st.alive.remove(k),
                    _ => return,
                };
                for (_, tx) in &st.runs {
                    let _ = tx.send(event.clone());
                }
            })?;
        Ok(Self {
            state,
            _subscriber: subscriber,
        })
    }

    /// Tells `tx` of every controller alive now, then of each change, until the registration
    /// is dropped.
    fn register(&self, tx: mpsc::Sender<Event>) -> Registration {
        let mut st = self.state.lock().unwrap_or_else(|p| p.into_inner());
        for key in &st.alive {
            let _ = tx.send(Event::Alive(key.clone()));
        }
        let id = st.next;
        st.next += 1;
        st.runs.push((id, tx));
        Registration {
            id,
            state: self.state.clone(),
        }
    }
}

/// A run's place in the [`Watch`]; dropping it ends the run's notices.
struct Registration {
    id: u64,
    state: Arc<Mutex<WatchState>>,
}

impl Drop for Registration {
    fn drop(&mut self) {
        let mut st = self.state.lock().unwrap_or_else(|p| p.into_inner());
        st.runs.retain(|(id, _)| *id != self.id);
    }
}

/// What an offer of the run is made with, and the end of the whole search.
#[derive(Clone, Copy)]
struct Offering<'a> {
    scenario: &'a Scenario,
    /// The controller asked for, if one is.
    choice: Option<&'a str>,
    timeouts: &'a Timeouts,
    lanes: Option<(&'a Lanes, usize)>,
    deadline: Instant,
}

/// What each controller asked answered, when none took the run.
type Answers = Vec<(String, Offer)>;

/// A controller asked, while its first answer is awaited.
struct Candidate {
    cid: String,
    ours: Ephemeral,
    seat: Option<Seat>,
    /// Agreed from its hello, once an answer of its opened under it.
    key: Option<RunKey>,
    /// Why answers claiming to be its were not taken, for the message when none is.
    refused: Option<String>,
    asked_at: Instant,
    /// Passed over if it has not answered by then.
    answer_by: Instant,
}

/// The candidate `bytes` answer and what they say, if they open under a key agreed with it:
/// from its hello (checked against the deployment's CA, if any), or the key already agreed.
/// A hello that is refused, or an answer that does not open, changes nothing but `refused`.
fn open_among(
    hub: &Hub,
    run: &str,
    asking: &mut [Candidate],
    bytes: &[u8],
) -> Option<(usize, Message)> {
    let envelope = match Envelope::decode(bytes) {
        Ok(e) if e.sealed.run == run => e,
        Err(e) => {
            // A refusal in another version's form names no controller: each not yet heard
            // from may have sent it.
            if let Some(why) = other_version(run, &e) {
                for c in asking.iter_mut().filter(|c| c.key.is_none()) {
                    c.refused = Some(why.clone());
                }
            }
            return None;
        }
        Ok(_) => return None,
    };
    if let Some(hello) = &envelope.hello {
        let i = asking
            .iter()
            .position(|c| c.cid == hello.controller && c.key.is_none())?;
        let c = &mut asking[i];
        let agreed = (|| {
            let theirs = public_key(&hello.key).map_err(|e| e.to_string())?;
            let t = transcript(run, &c.cid, &c.ours.public_bytes(), &theirs);
            if let Some(trust) = &hub.trust {
                trust.check(hello, &t).map_err(|e| e.to_string())?;
            }
            let mut key = c
                .ours
                .agree(&theirs, &t, run, Direction::ToController)
                .map_err(|e| e.to_string())?;
            // Kept only if the answer opens under it: a forgery uses up nothing.
            let plain = key
                .open_with_hello(&envelope.sealed)
                .map_err(|e| e.to_string())?;
            Ok::<_, String>((key, plain))
        })();
        return match agreed {
            Ok((key, Some(plain))) => {
                c.key = Some(key);
                match inner(&plain) {
                    Ok(m) => Some((i, m)),
                    Err(why) => {
                        c.refused = Some(why);
                        None
                    }
                }
            }
            Ok((key, None)) => {
                c.key = Some(key); // the first fragment of a long answer
                None
            }
            Err(why) => {
                c.refused = Some(why);
                None
            }
        };
    }
    asking.iter_mut().enumerate().find_map(|(i, c)| {
        let plain = c.key.as_mut()?.open(&envelope.sealed).ok()??;
        inner(&plain).ok().map(|m| (i, m))
    })
}

/// Why a message of run `run` in another protocol version is not taken, if `e` says it is one.
fn other_version(run: &str, e: &DecodeError) -> Option<String> {
    match e {
        DecodeError::Version {
            got, run: Some(r), ..
        } if r == run => Some(format!(
            "a message of protocol version {got} (this master speaks {VERSION})"
        )),
        _ => None,
    }
}

/// While no controller asked has accepted, the next one is asked after this long: an honest
/// controller accepts within milliseconds, so a hedge is rarely taken, and a silent one
/// delays the run by this much instead of an answer timeout.
const HEDGE: Duration = Duration::from_millis(250);

/// Pause before offering a run again to controllers that were all busy.
const BUSY_RETRY: Duration = Duration::from_millis(200);

/// 128 random bits: a run id nobody can guess before the run starts.
fn new_run_id() -> String {
    format!("{:032x}", rand::random::<u128>())
}

/// Whether `active` is the plan's active set at time t (true within half a step of a window's
/// edge, where the controller's switch may fall on either step). Allocation-free: it runs
/// every step.
fn planned_active(windows: &[Window], t: f64, dt: f64, active: &[bool]) -> bool {
    let near = |edge: f64| (t - edge).abs() < 0.5 * dt + 1e-9 * t.abs().max(1.0);
    if windows.iter().any(|w| near(w.t_on) || near(w.t_off)) {
        return true;
    }
    let on_at = |i: usize| {
        windows
            .iter()
            .any(|w| w.t_on <= t && t < w.t_off && w.set.contains(&(i + 1)))
    };
    active.iter().enumerate().all(|(i, &a)| a == on_at(i))
}

impl RemoteController {
    /// Picks a controller (`choice`, or the first to accept) on the hub's namespace, starts the
    /// run there and waits for its plan; all bounded by `timeouts`. The session may
    /// serve other runs at the same time. With `lanes` (and a lane size), the run steps on a
    /// lane it shares with up to that many runs on the same controller instead of on its own
    /// keys.
    pub fn start(
        hub: &Hub,
        scenario: &Scenario,
        plant: PlantInfo,
        timeouts: &Timeouts,
        choice: Option<&str>,
        lanes: Option<(&Lanes, usize)>,
    ) -> Result<(Self, PlanSummary), Failure> {
        if let Some(name) = choice {
            protocol::check_id(name)
                .map_err(|e| Failure::BadInput(format!("--controller: {e}")))?;
        }
        let (session, ns) = (&hub.session, hub.ns.as_str());
        let run = new_run_id();
        let (tx, events) = mpsc::channel();
        let messages = transport::subscribe(session, &protocol::to_master(ns, &run), tx.clone())?;
        let controllers = hub.watch.register(tx.clone());
        let token = session
            .liveliness()
            .declare_token(protocol::master_alive(ns, &run))
            .wait()
            .map_err(|e| LinkError::zenoh("liveliness token", e))?;
        let publisher = transport::lockstep_publisher(session, protocol::to_controller(ns, &run))?;
        let start = Message::Start {
            v: VERSION,
            run: run.clone(),
            key: String::new(),
            plant,
            scenario: Box::new(Scenario {
                // The master's own business: FMU path and preload libraries stay here.
                fmu: Default::default(),
                ..scenario.clone()
            }),
            lane: None,
        };
        let mut link = Self {
            run,
            cid: String::new(),
            events,
            publisher,
            command_timeout: duration(timeouts.command + scenario.selection.hold(scenario.dt)),
            spin: spin_window(timeouts.spin_us),
            windows: Vec::new(),
            dt: scenario.dt,
            key: None,
            stopped: false,
            seat: None,
            asked: None,
            _token: token,
            _subscribers: (messages, controllers),
            session: session.clone(),
        };
        let plan = link.claim(hub, start, scenario, timeouts, choice, lanes)?;
        if let Some(seat) = &link.seat {
            seat.join(tx);
        }
        link.windows = plan.sets.clone();
        Ok((link, plan))
    }

    /// Offers the run to the controllers as they appear until one plans it.
    fn claim(
        &mut self,
        hub: &Hub,
        mut start: Message,
        scenario: &Scenario,
        timeouts: &Timeouts,
        choice: Option<&str>,
        lanes: Option<(&Lanes, usize)>,
    ) -> Result<PlanSummary, Failure> {
        let ns = hub.ns.as_str();
        let deadline = Instant::now() + duration(timeouts.controller);
        let mut waiting: Vec<String> = Vec::new();
        let mut busy: Vec<String> = Vec::new();
        // The latest `busy` heard: the controller's own count of the starts it turned away tells
        // a flood of starts from a controller merely full.
        let mut last_busy: Option<String> = None;
        // Controllers passed over, and why (the latest): asked again with the busy ones.
        let mut passed: Vec<String> = Vec::new();
        let mut why_passed: Option<String> = None;
        // Controllers that refused the run for its budget: not asked again.
        let mut over: Vec<String> = Vec::new();
        // The latest such refusal: the run's, once no other controller is known.
        let mut refusal: Option<Failure> = None;
        // Tokens that came and went while a controller was being asked: looked at next.
        let mut seen: Vec<Event> = Vec::new();
        loop {
            let asked = Offering {
                scenario,
                choice,
                timeouts,
                lanes,
                deadline,
            };
            let batch = std::mem::take(&mut waiting);
            let (planned, answers) = if batch.is_empty() {
                (None, Vec::new())
            } else {
                self.offer(hub, batch, &mut start, &asked, &mut seen)?
            };
            if let Some(plan) = planned {
                return Ok(plan);
            }
            for (cid, offer) in answers {
                match offer {
                    Offer::Planned(..) => unreachable!("a plan is returned above"),
                    Offer::Busy(said) => {
                        last_busy = Some(said);
                        busy.push(cid);
                    }
                    // Offered again only if its token comes back.
                    Offer::Gone => {}
                    Offer::Passed(why) => {
                        why_passed = Some(why);
                        passed.push(cid);
                    }
                    Offer::OverBudget(f) => {
                        over.push(cid);
                        refusal = Some(f);
                    }
                }
            }
            if let Some(f) = &refusal {
                if busy.is_empty() && passed.is_empty() && seen.is_empty() {
                    // Every controller reported so far was asked: the refusal stands unless
                    // another one is already on its way.
                    match self.events.try_recv() {
                        Ok(e) => seen.push(e),
                        Err(_) => return Err(f.clone()),
                    }
                    continue;
                }
            }
            // All known controllers busy or passed over: offer the run to them again shortly.
            let retry = if busy.is_empty() && passed.is_empty() {
                deadline
            } else {
                (Instant::now() + BUSY_RETRY).min(deadline)
            };
            let left = retry.saturating_duration_since(Instant::now());
            let next = if seen.is_empty() {
                self.events.recv_timeout(left)
            } else {
                Ok(seen.remove(0))
            };
            match next {
                Ok(Event::Alive(key)) => {
                    let Some(cid) = protocol::controller_of(&key) else {
                        continue;
                    };
                    let known = (busy.iter().chain(&passed))
                        .chain(&waiting)
                        .chain(&over)
                        .any(|b| b == cid);
                    if choice.is_none_or(|c| c == cid) && !known {
                        waiting.push(cid.to_owned());
                    }
                }
                Ok(Event::Gone(key)) => {
                    // A dead controller is never offered the run again (it would not answer).
                    if let Some(cid) = protocol::controller_of(&key) {
                        busy.retain(|b| b != cid);
                        passed.retain(|b| b != cid);
                        waiting.retain(|w| w != cid);
                    }
                }
                Ok(_) => continue,
                Err(_) if Instant::now() < deadline => {
                    // Popped from the end: the busy first, then those passed over.
                    waiting = std::mem::take(&mut passed);
                    waiting.append(&mut busy);
                }
                Err(_) => {
                    let passed = why_passed
                        .filter(|_| !passed.is_empty())
                        .map(|w| (passed.len(), w));
                    let busy = (busy.len(), last_busy.filter(|_| !busy.is_empty()));
                    return Err(no_controller(choice, ns, busy, passed, timeouts));
                }
            }
        }
    }

    /// Offers the run to the controllers of `cids`, hedged: to the first now, and to the next
    /// each [`HEDGE`] while none has accepted (each with a key of its own, on a lane seat when
    /// `lanes`). An honest controller accepts within milliseconds, so mostly one is asked;
    /// silent ones cost a hedge each, not an answer timeout each. The first to accept takes the
    /// run: the others that answered are told `stop`, and one yet to answer plans a run nobody
    /// steps until its idle timeout. Returns the plan (the run is then that controller's), or,
    /// when none took it, what each answered.
    fn offer(
        &mut self,
        hub: &Hub,
        cids: Vec<String>,
        start: &mut Message,
        asked: &Offering<'_>,
        seen: &mut Vec<Event>,
    ) -> Result<(Option<PlanSummary>, Answers), Failure> {
        let Offering {
            scenario,
            choice,
            timeouts,
            lanes,
            deadline,
        } = *asked;
        let mut queue: std::collections::VecDeque<String> = cids.into();
        let mut asking: Vec<Candidate> = Vec::new();
        let mut next_ask = Instant::now();
        let mut answers = Vec::new();
        loop {
            let now = Instant::now();
            if now >= next_ask && now < deadline {
                if let Some(cid) = queue.pop_front() {
                    asking.push(self.send_start(hub, cid, start, lanes, timeouts, deadline)?);
                    next_ask = now + HEDGE;
                }
            }
            // Those silent past their answer timeout (or the search's end) are passed over.
            let now = Instant::now();
            let mut k = 0;
            while k < asking.len() {
                if asking[k].answer_by <= now {
                    let c = asking.swap_remove(k);
                    let why = c.refused.map_or_else(
                        || {
                            let waited = c.answer_by.saturating_duration_since(c.asked_at);
                            format!("no answer within {:.1} s", waited.as_secs_f64())
                        },
                        |r| format!("its answers were refused: {r}"),
                    );
                    log::warn!("controller {} passed over: {why}", c.cid);
                    answers.push((c.cid, Offer::Passed(why)));
                } else {
                    k += 1;
                }
            }
            if asking.is_empty() && (queue.is_empty() || now >= deadline) {
                break;
            }
            let wake = asking.iter().map(|c| c.answer_by).min().unwrap_or(deadline);
            let wake = if queue.is_empty() {
                wake
            } else {
                wake.min(next_ask)
            };
            let left = wake.saturating_duration_since(Instant::now());
            let (i, first) = match self.events.recv_timeout(left) {
                Ok(Event::Message(bytes)) => {
                    match open_among(hub, &self.run, &mut asking, &bytes) {
                        Some(answer) => answer,
                        None => continue,
                    }
                }
                Ok(Event::Gone(key)) => {
                    let gone = asking
                        .iter()
                        .position(|c| protocol::controller_of(&key) == Some(c.cid.as_str()));
                    match gone {
                        Some(i) => {
                            answers.push((asking.swap_remove(i).cid, Offer::Gone));
                            next_ask = Instant::now();
                        }
                        None if seen.len() < MAX_SEEN => seen.push(Event::Gone(key)),
                        None => {}
                    }
                    continue;
                }
                // A controller appearing meanwhile joins the queue (bounded: tokens come from
                // the network).
                Ok(Event::Alive(key)) => {
                    let Some(cid) = protocol::controller_of(&key) else {
                        continue;
                    };
                    let known =
                        queue.iter().any(|q| q == cid) || asking.iter().any(|c| c.cid == cid);
                    if choice.is_none_or(|c| c == cid) && !known && queue.len() < MAX_SEEN {
                        queue.push_back(cid.to_owned());
                    }
                    continue;
                }
                Ok(_) | Err(_) => continue,
            };
            let c = asking.swap_remove(i);
            if !matches!(first, Message::Accepted { .. } | Message::Ready { .. }) {
                if let Some(offer) = self.answered(&c.cid, first, scenario)? {
                    answers.push((c.cid, offer));
                }
                // Refused: the next one is asked at once.
                next_ask = Instant::now();
                continue;
            }
            for other in asking.drain(..) {
                self.release(other);
            }
            self.key = c.key;
            let offer = match self.answered(&c.cid, first, scenario)? {
                Some(offer) => offer,
                None => self.wait_for_plan(&c.cid, scenario, timeouts, seen)?,
            };
            if let Offer::Planned(plan, lane) = offer {
                self.cid = c.cid;
                // On the lane only if the controller says it serves it there.
                self.seat = c.seat.filter(|s| lane.as_deref() == Some(s.lane()));
                return Ok((Some(plan), answers));
            }
            // Accepted, then no plan: the rest of the queue is asked at once.
            answers.push((c.cid, offer));
            self.key = None;
            next_ask = Instant::now();
        }
        // What is left in the queue is left for the search's end, which has come.
        Ok((None, answers))
    }

    /// Sends the run's start to `cid`, with a fresh key (each controller asked agrees its own
    /// run key) and a seat on a lane when `lanes`.
    fn send_start(
        &self,
        hub: &Hub,
        cid: String,
        start: &mut Message,
        lanes: Option<(&Lanes, usize)>,
        timeouts: &Timeouts,
        deadline: Instant,
    ) -> Result<Candidate, Failure> {
        let seat = lanes
            .map(|(lanes, size)| lanes.seat(&cid, &self.run, size))
            .transpose()?;
        let ours = Ephemeral::new();
        if let Message::Start { lane, key, .. } = start {
            *lane = seat.as_ref().map(|s| s.lane().to_owned());
            *key = ours.public();
        }
        transport::put(
            &self.session,
            protocol::controller_start(&hub.ns, &cid),
            start.encode(),
        )?;
        let asked_at = Instant::now();
        Ok(Candidate {
            cid,
            ours,
            seat,
            key: None,
            refused: None,
            asked_at,
            answer_by: (asked_at + duration(timeouts.answer)).min(deadline),
        })
    }

    /// Tells a controller that answered, but was not taken, that the run is not its: a `stop`
    /// sealed under its own key frees its place at once.
    fn release(&self, c: Candidate) {
        let Some(mut key) = c.key else { return };
        let stop = Message::Stop {
            v: VERSION,
            run: self.run.clone(),
        };
        let frame = Envelope::from(key.seal_one(&stop.encode())).encode();
        if let Err(e) = self.publisher.put(frame).wait() {
            log::info!("controller {}: stop not sent: {e}", c.cid);
        }
    }

    /// What an answer of `cid` says: the offer it ends (a plan, `busy`, a refusal for the
    /// budget), a failure for any other refusal, None for `accepted` (the plan follows).
    fn answered(
        &self,
        cid: &str,
        m: Message,
        scenario: &Scenario,
    ) -> Result<Option<Offer>, Failure> {
        match m {
            Message::Ready {
                run,
                controller,
                plan,
                lane,
                ..
            } if run == self.run && controller == cid => {
                esaa_cosim::summary::plausible(&plan, scenario).map_err(|e| {
                    Failure::Injection(format!("controller {cid}: an implausible plan: {e}"))
                })?;
                Ok(Some(Offer::Planned(plan, lane)))
            }
            Message::Error { code, message, .. } => {
                if code == ErrorCode::Busy {
                    let said = esaa_wire::bounded_reason(&message);
                    log::info!("controller {cid}: {said}");
                    return Ok(Some(Offer::Busy(said)));
                }
                let refused = Failure::Refused {
                    code: code.name().into(),
                    message: format!(
                        "controller {cid} refused the run: {}",
                        esaa_wire::bounded_reason(&message)
                    ),
                };
                if code == ErrorCode::Budget {
                    return Ok(Some(Offer::OverBudget(refused)));
                }
                Err(refused)
            }
            // `accepted` (or anything else that opened): the plan is awaited.
            _ => Ok(None),
        }
    }

    /// The plan of `cid`, which has accepted the run (its key is agreed): the plan and the lane
    /// it serves the run on, gone, or a refusal; within the plan timeout. Only what opens under
    /// the run's key counts. Other controllers' tokens seen meanwhile are kept in `others`, in
    /// order, for the caller's next offers.
    fn wait_for_plan(
        &mut self,
        cid: &str,
        scenario: &Scenario,
        timeouts: &Timeouts,
        others: &mut Vec<Event>,
    ) -> Result<Offer, Failure> {
        let ready_by = Instant::now() + duration(timeouts.plan);
        // Why answers were not taken, for the message when none comes.
        let mut refused: Option<String> = None;
        loop {
            let left = ready_by.saturating_duration_since(Instant::now());
            match self.events.recv_timeout(left) {
                Ok(Event::Message(bytes)) => {
                    let sealed = match Envelope::decode(&bytes) {
                        Ok(e) if e.sealed.run == self.run => e.sealed,
                        Err(e) => {
                            if let Some(why) = other_version(&self.run, &e) {
                                refused = Some(why);
                            }
                            continue;
                        }
                        Ok(_) => continue,
                    };
                    let m = match self.opened(&sealed) {
                        Ok(Some(m)) => m,
                        Ok(None) => continue,
                        Err(why) => {
                            refused = Some(why);
                            continue;
                        }
                    };
                    if let Some(offer) = self.answered(cid, m, scenario)? {
                        return Ok(offer);
                    }
                }
                Ok(Event::Gone(key)) if protocol::controller_of(&key) == Some(cid) => {
                    return Ok(Offer::Gone)
                }
                // Bounded: tokens come from the network.
                Ok(e @ (Event::Alive(_) | Event::Gone(_))) if others.len() < MAX_SEEN => {
                    others.push(e)
                }
                Ok(_) => continue,
                Err(_) => {
                    let why = refused.map_or_else(String::new, |r| format!(" ({r})"));
                    return Err(Failure::Timeout(format!(
                        "no plan from controller {cid} after {:.0} s{why}",
                        timeouts.plan
                    )));
                }
            }
        }
    }

    /// The message `sealed` completes if it opens under the run's key; None for what does not
    /// open (nobody's we know) or is not whole yet, Err for a malformed message that opens.
    fn opened(&mut self, sealed: &Sealed) -> Result<Option<Message>, String> {
        match self.key.as_mut().map(|k| k.open(sealed)) {
            Some(Ok(Some(plain))) => inner(&plain).map(Some),
            _ => Ok(None),
        }
    }

    /// As [`Self::opened`] once the plan is in: a controller then sends only whole messages, and
    /// a fragment is dropped unopened (it uses up no counter; see `RunKey::open_whole`).
    fn opened_whole(&mut self, sealed: &Sealed) -> Result<Option<Message>, String> {
        match self.key.as_mut().map(|k| k.open_whole(sealed)) {
            Some(Ok(plain)) => inner(&plain).map(Some),
            _ => Ok(None),
        }
    }

    /// The id of the controller serving this run.
    pub fn controller(&self) -> &str {
        &self.cid
    }

    /// Seals `m` under the run's key (a step's message: one fragment).
    fn seal(&mut self, m: &Message) -> Option<Sealed> {
        Some(self.key.as_mut()?.seal_one(&m.encode()))
    }

    fn send(&mut self, m: &Message) -> Result<(), LinkError> {
        let Some(sealed) = self.seal(m) else {
            return Ok(()); // no run key: nothing was started
        };
        self.publisher
            .put(Envelope::from(sealed).encode())
            .wait()
            .map_err(|e| LinkError::zenoh("publish", e))
    }

    /// Tells the controller the run is over (also done on drop).
    pub fn stop(&mut self) {
        // Off the lane at once: its later rounds go without this run.
        self.seat = None;
        if !self.stopped {
            self.stopped = true;
            let _ = self.send(&Message::Stop {
                v: VERSION,
                run: self.run.clone(),
            });
        }
    }

    /// Checks a command for step k at t against the plan; `None` if acceptable.
    fn check_command(&self, t: f64, u: &[f64], active: &[bool]) -> Option<String> {
        if u.iter().any(|v| !v.is_finite()) {
            return Some("a force is not finite".into());
        }
        if u.iter().zip(active).any(|(&f, &on)| !on && f != 0.0) {
            return Some("force on an inactive actuator".into());
        }
        if planned_active(&self.windows, t, self.dt, active) {
            None
        } else {
            Some("its active set is not the plan's for this time".into())
        }
    }
}

impl Drop for RemoteController {
    fn drop(&mut self) {
        self.stop();
    }
}

impl RemoteController {
    /// The next event before `deadline`: polled for up to `spin`, then waited for asleep.
    fn next_event(&self, deadline: Instant) -> Option<Event> {
        let spun = Instant::now()
            + self
                .spin
                .min(deadline.saturating_duration_since(Instant::now()));
        loop {
            match self.events.try_recv() {
                Ok(e) => return Some(e),
                Err(mpsc::TryRecvError::Disconnected) => return None,
                Err(mpsc::TryRecvError::Empty) if Instant::now() < spun => std::thread::yield_now(),
                Err(mpsc::TryRecvError::Empty) => break,
            }
        }
        let left = deadline.saturating_duration_since(Instant::now());
        self.events.recv_timeout(left).ok()
    }
}

impl ControllerLink for RemoteController {
    fn end(&mut self) {
        self.stop();
    }

    fn ask(&mut self, k: u64, t: f64, y: f64) -> Result<(), Failure> {
        let m = Message::Measurement {
            v: VERSION,
            run: self.run.clone(),
            step: k,
            t,
            y,
        };
        if self.seat.is_some() {
            let sealed = self
                .seal(&m)
                .ok_or_else(|| Failure::Failed("no run key".into()))?;
            self.seat.as_ref().expect("on a lane").submit(sealed)?;
        } else {
            self.send(&m)?;
        }
        let now = Instant::now();
        self.asked = Some(Asked {
            k,
            t,
            deadline: now + self.command_timeout,
            hurry: self.seat.as_ref().map(|_| now + LINGER),
        });
        Ok(())
    }

    fn answer(&mut self, reply: &mut Reply) -> Result<(), Failure> {
        let Some(Asked {
            k,
            t,
            deadline,
            mut hurry,
        }) = self.asked.take()
        else {
            return Err(Failure::Failed("no measurement asked".into()));
        };
        loop {
            let event = match self.next_event(hurry.map_or(deadline, |h| h.min(deadline))) {
                Some(e) => e,
                None if hurry.is_some() && Instant::now() < deadline => {
                    hurry = None;
                    if let Some(seat) = &self.seat {
                        seat.hurry()?;
                    }
                    continue;
                }
                None => {
                    return Err(Failure::Timeout(format!(
                        "no command from the controller within {:.3} s",
                        self.command_timeout.as_secs_f64()
                    )))
                }
            };
            let sealed = match event {
                Event::Message(bytes) => match Envelope::decode(&bytes) {
                    Ok(e) => e.sealed,
                    Err(_) => continue,
                },
                Event::Sealed(s) => s,
                Event::Gone(key) if protocol::controller_of(&key) == Some(self.cid.as_str()) => {
                    return Err(Failure::ControllerGone(
                        "the controller went away (its liveliness token was dropped)".into(),
                    ))
                }
                _ => continue,
            };
            let opened = self.opened_whole(&sealed).map_err(|e| {
                Failure::Failed(format!("the controller sent a malformed message: {e}"))
            })?;
            let Some(m) = opened else {
                continue;
            };
            match m {
                Message::Command { .. } => {
                    let command = protocol::Commanded::from_message(m).expect("a command");
                    if self.take(command, (k, t), reply)? {
                        return Ok(());
                    }
                }
                Message::Error { code, message, .. } => {
                    // Sealed: the controller's own word, which nobody else can forge.
                    return Err(Failure::Refused {
                        code: code.name().into(),
                        message: format!(
                            "the controller stopped the run: {}",
                            esaa_wire::bounded_reason(&message)
                        ),
                    });
                }
                _ => continue,
            }
        }
    }
}

/// A run's message opened under its key, of this version and run.
fn inner(plain: &[u8]) -> Result<Message, String> {
    Message::decode_opened(plain).map_err(|e| e.to_string())
}

/// No controller took the run within `timeouts.controller`.
fn no_controller(
    choice: Option<&str>,
    ns: &str,
    (busy, said): (usize, Option<String>),
    passed: Option<(usize, String)>,
    timeouts: &Timeouts,
) -> Failure {
    let whom = choice.map_or("free controller".to_string(), |c| {
        format!("controller {c:?}")
    });
    let mut seen: Vec<String> = Vec::new();
    if busy > 0 {
        seen.push(match said {
            Some(said) => format!("{busy} busy, the last: {said}"),
            None => format!("{busy} busy"),
        });
    }
    if let Some((n, why)) = passed {
        seen.push(format!("{n} passed over, the last: {why}"));
    }
    let seen = if seen.is_empty() {
        String::new()
    } else {
        format!(" ({})", seen.join("; "))
    };
    Failure::ControllerGone(format!(
        "no {whom} on namespace {ns:?} after {:.1} s{seen} (is esaa-controller running, and are the endpoints right?)",
        timeouts.controller
    ))
}

impl RemoteController {
    /// Applies `c` (opened under the run's key) into `reply` if it answers the measurement of
    /// step k at t: true then, false for another step's (never applied), a failure for one no
    /// correct controller sends.
    fn take(
        &mut self,
        c: protocol::Commanded,
        (k, t): (u64, f64),
        reply: &mut Reply,
    ) -> Result<bool, Failure> {
        let protocol::Commanded {
            step,
            u,
            active,
            y_hat,
            y_ref,
            ..
        } = c;
        if step != k {
            return Ok(false); // not the step asked: never applied
        }
        if u.len() != reply.u.len() || active.len() != reply.active.len() {
            return Err(Failure::Injection(format!(
                "malformed command: {} forces, {} flags (expected {})",
                u.len(),
                active.len(),
                reply.u.len()
            )));
        }
        if let Some(why) = self.check_command(t, &u, &active) {
            return Err(Failure::Injection(format!(
                "command for step {k} refused: {why}"
            )));
        }
        reply.u.copy_from_slice(&u);
        reply.active.copy_from_slice(&active);
        reply.y_hat = y_hat;
        reply.y_ref = y_ref;
        Ok(true)
    }
}

#[cfg(test)]
// The test pins its thread through libc; each unsafe block says why it is sound.
#[allow(unsafe_code)]
mod tests {
    use super::*;

    #[test]
    fn no_spin_when_pinned_to_one_cpu() {
        // available_parallelism reads the calling thread's affinity: pin this thread alone.
        // SAFETY: plain libc calls on a zeroed cpu_set_t owned by this frame, for this thread.
        let (mut before, mut one): (libc::cpu_set_t, libc::cpu_set_t) =
            unsafe { (std::mem::zeroed(), std::mem::zeroed()) };
        let size = std::mem::size_of::<libc::cpu_set_t>();
        // SAFETY: plain libc calls on cpu_set_t values owned by this frame, for this thread.
        assert_eq!(unsafe { libc::sched_getaffinity(0, size, &mut before) }, 0);
        let first = (0..libc::CPU_SETSIZE as usize)
            // SAFETY: plain libc calls on cpu_set_t values owned by this frame, for this thread.
            .find(|&c| unsafe { libc::CPU_ISSET(c, &before) })
            .expect("some CPU");
        // SAFETY: plain libc calls on cpu_set_t values owned by this frame, for this thread.
        unsafe { libc::CPU_SET(first, &mut one) };
        // SAFETY: plain libc calls on cpu_set_t values owned by this frame, for this thread.
        assert_eq!(unsafe { libc::sched_setaffinity(0, size, &one) }, 0);
        let pinned = spin_window(5000);
        // SAFETY: plain libc calls on cpu_set_t values owned by this frame, for this thread.
        assert_eq!(unsafe { libc::sched_setaffinity(0, size, &before) }, 0);
        assert_eq!(pinned, Duration::ZERO);
        // SAFETY: plain libc calls on cpu_set_t values owned by this frame, for this thread.
        if unsafe { libc::CPU_COUNT(&before) } > 1 {
            assert_eq!(spin_window(5000), Duration::from_micros(5000));
        }
    }
}
