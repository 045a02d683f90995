//! The controller as a Zenoh peer: waits for a run, plans it (Phase 1, Phase 2, every gain),
//! then answers each measurement with a command until the run stops, its master disappears or
//! falls silent; then waits for the next run. Bad messages are answered with an error message
//! and never end the peer.

use esaa_controller::Controller;
use esaa_cosim::protocol::{self, Message, PlantInfo, VERSION};
use esaa_cosim::run::{peak_rss_mib, plan_run, Planned};
use esaa_cosim::transport::{self, Event, Network};
use esaa_cosim::Scenario;
use std::sync::mpsc::{self, RecvTimeoutError};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use zenoh::pubsub::Publisher;
use zenoh::Wait;

pub struct PeerOptions {
    /// A run with no message for this long is abandoned.
    pub idle_timeout: Duration,
    /// Serve this many runs, then return (None: forever).
    pub runs: Option<u64>,
    /// Log each run's start and end on stderr (errors are always logged).
    pub verbose: bool,
}

/// Seconds without a message after which a run is abandoned, by default.
pub const IDLE_TIMEOUT_S: f64 = 10.0;

impl Default for PeerOptions {
    fn default() -> Self {
        Self {
            idle_timeout: Duration::from_secs_f64(IDLE_TIMEOUT_S),
            runs: None,
            verbose: true,
        }
    }
}

struct Run {
    id: String,
    controller: Controller,
    next: u64,
    steps: u64,
}

fn log(message: &str) {
    eprintln!("esaa-controller: {message}");
}

/// Plans a run from its Start message.
fn plan_start(plant: &PlantInfo, scenario: &Scenario) -> Result<(Controller, Message), String> {
    scenario.validate()?;
    if plant.actuators != scenario.plant.actuators {
        return Err(format!(
            "the plant has {} inputs, the scenario's model {} actuators",
            plant.actuators, scenario.plant.actuators
        ));
    }
    if (plant.dt - scenario.dt).abs() > 1e-12 * scenario.dt {
        return Err(format!(
            "plant step {} s differs from the scenario's dt {} s",
            plant.dt, scenario.dt
        ));
    }
    let Planned {
        controller,
        summary,
    } = plan_run(scenario, plant.steps).map_err(|e| e.to_string())?;
    let ready = Message::Ready {
        v: VERSION,
        run: String::new(),
        plan: summary,
    };
    Ok((controller, ready))
}

/// The run being served, shared by the main loop (start, stop, faults) and the subscriber
/// callback, which answers in-order measurements itself: the command goes out from zenoh's own
/// thread without a hop to another thread, as fast as a raw ping-pong.
struct Shared {
    current: Option<Run>,
    last_activity: Option<Instant>,
    /// The command message, reused step after step.
    reply: Message,
}

/// Answers `bytes` if it is the next measurement of the current run; `false` leaves it to the
/// main loop (anything else, and every error case).
fn fast_path(shared: &Mutex<Shared>, bytes: &[u8], publisher: &Publisher<'_>) -> bool {
    let Ok(Message::Measurement { run, step, y, .. }) = Message::decode(bytes) else {
        return false;
    };
    let mut guard = shared.lock().unwrap_or_else(|p| p.into_inner());
    let st = &mut *guard;
    let Some(r) = st
        .current
        .as_mut()
        .filter(|r| r.id == run && r.next == step)
    else {
        return false;
    };
    let Ok(c) = r.controller.tick(step, y) else {
        return false;
    };
    if let Message::Command {
        run: rr,
        step: s,
        u,
        active,
        y_hat,
        y_ref,
        ..
    } = &mut st.reply
    {
        rr.clone_from(&run);
        *s = step;
        u.clear();
        u.extend_from_slice(c.u);
        active.clear();
        active.extend_from_slice(c.active);
        *y_hat = c.y_hat;
        *y_ref = c.y_ref;
    }
    r.next += 1;
    st.last_activity = Some(Instant::now());
    let bytes = st.reply.encode();
    drop(guard);
    if let Err(e) = publisher.put(bytes).wait() {
        log(&format!("publish failed: {e}"));
    }
    true
}

/// Serves runs until `opts.runs` are done (or forever); errors only when the session fails.
pub fn serve(net: &Network, opts: &PeerOptions) -> Result<(), String> {
    let session = transport::open(net)?;
    let ns = net.namespace.clone();
    let publisher = Arc::new(
        session
            .declare_publisher(protocol::to_master(&ns))
            .express(true)
            .wait()
            .map_err(|e| format!("publisher: {e}"))?,
    );
    let shared = Arc::new(Mutex::new(Shared {
        current: None,
        last_activity: None,
        reply: Message::Command {
            v: VERSION,
            run: String::new(),
            step: 0,
            u: Vec::new(),
            active: Vec::new(),
            y_hat: 0.0,
            y_ref: 0.0,
        },
    }));
    let (tx, rx) = mpsc::channel();
    let _messages = {
        let (shared, publisher, tx) = (shared.clone(), publisher.clone(), tx.clone());
        session
            .declare_subscriber(protocol::to_controller(&ns))
            .callback(move |sample| {
                let bytes = sample.payload().to_bytes();
                if !fast_path(&shared, &bytes, &publisher) {
                    let _ = tx.send(Event::Message(bytes.into_owned()));
                }
            })
            .wait()
            .map_err(|e| format!("subscribe: {e}"))?
    };
    let _masters = transport::watch_liveliness(&session, &protocol::master_tokens(&ns), tx)?;
    let _token = session
        .liveliness()
        .declare_token(protocol::controller_token(&ns))
        .wait()
        .map_err(|e| format!("liveliness token: {e}"))?;
    let send = |m: &Message| {
        if let Err(e) = publisher.put(m.encode()).wait() {
            log(&format!("publish failed: {e}"));
        }
    };
    let error = |run: &str, step: Option<u64>, message: String| {
        log(&format!("run {run}: {message}"));
        send(&Message::Error {
            v: VERSION,
            run: run.into(),
            step,
            message,
        });
    };
    if opts.verbose {
        log(&format!("waiting for runs on namespace {ns:?}"));
    }
    let lock = || shared.lock().unwrap_or_else(|p| p.into_inner());
    // Ends the current run (whatever the reason) and counts it.
    let mut served = 0u64;
    let mut end = |why: Option<String>| {
        let mut st = lock();
        if let Some(run) = st.current.take() {
            served += 1;
            match why {
                Some(w) => log(&format!("run {}: {w}", run.id)),
                None if opts.verbose => log(&format!(
                    "run {}: finished after {} steps (peak resident memory {:.1} MiB)",
                    run.id,
                    run.next,
                    peak_rss_mib().unwrap_or(f64::NAN)
                )),
                None => {}
            }
        }
        served
    };
    let poll = opts.idle_timeout.min(Duration::from_millis(200));
    loop {
        let in_run = lock().current.is_some();
        if !in_run && opts.runs.is_some_and(|r| end(None) >= r) {
            return Ok(());
        }
        let event = if in_run {
            match rx.recv_timeout(poll) {
                Ok(e) => e,
                Err(RecvTimeoutError::Timeout) => {
                    let idle = lock()
                        .last_activity
                        .is_some_and(|t| t.elapsed() > opts.idle_timeout);
                    if idle {
                        end(Some(format!(
                            "no message for {:.1} s, abandoned; waiting for the next run",
                            opts.idle_timeout.as_secs_f64()
                        )));
                    }
                    continue;
                }
                Err(RecvTimeoutError::Disconnected) => {
                    return Err("the zenoh session closed".into())
                }
            }
        } else {
            rx.recv()
                .map_err(|_| "the zenoh session closed".to_string())?
        };
        let bytes = match event {
            Event::Gone(key) => {
                let st = lock();
                let Some(run) = st
                    .current
                    .as_ref()
                    .filter(|r| key == protocol::master_token(&ns, &r.id))
                else {
                    continue;
                };
                let why = (run.next < run.steps).then(|| {
                    format!(
                        "the master went away at step {}; waiting for the next run",
                        run.next
                    )
                });
                drop(st);
                end(why);
                continue;
            }
            Event::Alive(_) => continue,
            Event::Message(bytes) => bytes,
        };
        let message = match Message::decode(&bytes) {
            Ok(m) => m,
            Err(e) => {
                let run = lock()
                    .current
                    .as_ref()
                    .map_or(String::new(), |r| r.id.clone());
                error(&run, None, format!("rejected: {e}"));
                continue;
            }
        };
        match message {
            Message::Start {
                run,
                plant,
                scenario,
                ..
            } => {
                if let Some(busy) = lock().current.as_ref().map(|r| r.id.clone()) {
                    error(&run, None, format!("busy with run {busy}"));
                    continue;
                }
                match plan_start(&plant, &scenario) {
                    Ok((controller, mut ready)) => {
                        if let Message::Ready { run: r, plan, .. } = &mut ready {
                            r.clone_from(&run);
                            if opts.verbose {
                                log(&format!(
                                    "run {run} ({}): planned in {:.2} s, K* = {}, {} steps",
                                    scenario.name, plan.plan_time_s, plan.kstar, plant.steps
                                ));
                            }
                        }
                        let mut st = lock();
                        st.current = Some(Run {
                            id: run,
                            controller,
                            next: 0,
                            steps: plant.steps,
                        });
                        st.last_activity = Some(Instant::now());
                        drop(st);
                        send(&ready);
                    }
                    Err(e) => error(&run, None, format!("cannot plan: {e}")),
                }
            }
            Message::Measurement { run, step, y, .. } => {
                // Only what the fast path declined arrives here.
                let mut st = lock();
                let Some(active) = st.current.as_mut().filter(|r| r.id == run) else {
                    drop(st);
                    error(&run, Some(step), "no such run on this controller".into());
                    continue;
                };
                let why = if step != active.next {
                    format!(
                        "measurement for step {step}, expected step {}; run abandoned",
                        active.next
                    )
                } else {
                    match active.controller.tick(step, y) {
                        Ok(_) => "answered out of order".into(),
                        Err(e) => format!("{e}; run abandoned"),
                    }
                };
                drop(st);
                error(&run, Some(step), why);
                end(None);
            }
            Message::Stop { run, .. } => {
                if lock().current.as_ref().is_some_and(|r| r.id == run) {
                    end(None);
                }
            }
            Message::Ready { .. } | Message::Command { .. } | Message::Error { .. } => {}
        }
    }
}

/// `esaa controller` / `esaa-controller`: the peer's command line.
#[derive(Clone, Debug, clap::Args)]
pub struct ControllerArgs {
    #[command(flatten)]
    pub network: Network,
    /// Serve this many runs, then exit (default: serve forever).
    #[arg(long)]
    pub runs: Option<u64>,
    /// Abandon a run after this many seconds without a message from its master.
    #[arg(long, default_value_t = IDLE_TIMEOUT_S)]
    pub idle_timeout: f64,
    /// Log only errors.
    #[arg(long)]
    pub quiet: bool,
}

impl ControllerArgs {
    pub fn serve(&self) -> Result<(), String> {
        if !(self.idle_timeout.is_finite() && self.idle_timeout > 0.0) {
            return Err(format!(
                "--idle-timeout must be > 0, got {}",
                self.idle_timeout
            ));
        }
        serve(
            &self.network,
            &PeerOptions {
                idle_timeout: Duration::from_secs_f64(self.idle_timeout),
                runs: self.runs,
                verbose: !self.quiet,
            },
        )
    }
}
