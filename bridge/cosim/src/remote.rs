//! The master's end of the Zenoh link: a [`ControllerLink`] that starts a run on a controller
//! peer and exchanges measurement(k) -> command(k) with it, noticing at once when the controller
//! goes away (its liveliness token disappears) and within `command_timeout` when it goes silent.

use crate::contract::{ControllerLink, Error, Reply};
use crate::protocol::{self, Message, PlanSummary, PlantInfo, VERSION};
use crate::transport::{self, Event, Network};
use crate::Scenario;
use std::sync::mpsc;
use std::time::{Duration, Instant};
use zenoh::liveliness::LivelinessToken;
use zenoh::pubsub::{Publisher, Subscriber};
use zenoh::{Session, Wait};

/// Why a run could not start: the controller refused its scenario (the user's to fix), or the
/// controller could not be reached or failed.
#[derive(Debug, thiserror::Error)]
pub enum StartError {
    #[error("the controller refused the run: {0}")]
    Refused(String),
    #[error("{0}")]
    Failed(String),
}

impl From<String> for StartError {
    fn from(s: String) -> Self {
        StartError::Failed(s)
    }
}

/// How long the master waits, s: for a controller to appear, for its plan, for each command.
/// The one home of these defaults, the command line's included.
#[derive(Clone, Copy, Debug, clap::Args)]
pub struct Timeouts {
    /// Seconds to wait for a controller peer to appear.
    #[arg(long = "controller-timeout", default_value_t = Timeouts::DEFAULT.controller, value_parser = seconds)]
    pub controller: f64,
    /// Seconds to wait for the controller's plan.
    #[arg(skip = Timeouts::DEFAULT.plan)]
    pub plan: f64,
    /// Seconds without a command after which the controller counts as dead.
    #[arg(long = "command-timeout", default_value_t = Timeouts::DEFAULT.command, value_parser = seconds)]
    pub command: f64,
}

impl Timeouts {
    pub const DEFAULT: Timeouts = Timeouts {
        controller: 20.0,
        plan: 300.0,
        command: 1.0,
    };
}

impl Default for Timeouts {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// A duration option in seconds: finite and > 0.
pub fn seconds(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 && v <= 1e9 => Ok(v),
        _ => Err(format!("{text:?}: seconds, a number > 0")),
    }
}

fn duration(s: f64) -> Duration {
    Duration::from_secs_f64(s)
}

pub struct RemoteController {
    run: String,
    events: mpsc::Receiver<Event>,
    publisher: Publisher<'static>,
    command_timeout: Duration,
    stopped: bool,
    // Kept alive for the run; dropped (undeclared) before the session.
    _token: LivelinessToken,
    _subscribers: (Subscriber<()>, Subscriber<()>),
    _session: Session,
}

fn new_run_id() -> String {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    format!("{:x}-{:x}", std::process::id(), nanos)
}

impl RemoteController {
    /// Opens a session, waits (bounded) for a controller, starts the run and waits for its plan.
    pub fn start(
        net: &Network,
        scenario: &Scenario,
        plant: PlantInfo,
        timeouts: &Timeouts,
    ) -> Result<(Self, PlanSummary), StartError> {
        let session = transport::open(net)?;
        let ns = &net.namespace;
        let run = new_run_id();
        let (tx, events) = mpsc::channel();
        let subscribers = transport::feed(
            &session,
            &protocol::to_master(ns),
            &protocol::controller_token(ns),
            tx,
        )?;
        let token = session
            .liveliness()
            .declare_token(protocol::master_token(ns, &run))
            .wait()
            .map_err(|e| format!("liveliness token: {e}"))?;
        let publisher = session
            .declare_publisher(protocol::to_controller(ns))
            .express(true)
            .wait()
            .map_err(|e| format!("publisher: {e}"))?;
        let mut link = Self {
            run: run.clone(),
            events,
            publisher,
            command_timeout: duration(timeouts.command),
            stopped: false,
            _token: token,
            _subscribers: subscribers,
            _session: session,
        };
        link.wait_for_controller(duration(timeouts.controller), ns)?;
        link.send(&Message::Start {
            v: VERSION,
            run: run.clone(),
            plant,
            scenario: Box::new(Scenario {
                // The master's own business: FMU path and preload libraries stay here.
                fmu: Default::default(),
                ..scenario.clone()
            }),
        })?;
        let ready = link.wait_for_ready(duration(timeouts.plan))?;
        Ok((link, ready))
    }

    fn send(&self, m: &Message) -> Result<(), String> {
        self.publisher
            .put(m.encode())
            .wait()
            .map_err(|e| format!("publish: {e}"))
    }

    fn wait_for_controller(&mut self, timeout: Duration, ns: &str) -> Result<(), String> {
        let deadline = Instant::now() + timeout;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            match self.events.recv_timeout(left) {
                Ok(Event::Alive(_)) => return Ok(()),
                Ok(_) => continue,
                Err(_) => {
                    return Err(format!(
                        "no controller on namespace {ns:?} after {:.1} s (is esaa-controller running, and are the endpoints right?)",
                        timeout.as_secs_f64()
                    ))
                }
            }
        }
    }

    fn wait_for_ready(&mut self, timeout: Duration) -> Result<PlanSummary, StartError> {
        let deadline = Instant::now() + timeout;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            match self.events.recv_timeout(left) {
                Ok(Event::Message(bytes)) => match Message::decode(&bytes)? {
                    Message::Ready { run, plan, .. } if run == self.run => return Ok(plan),
                    Message::Error { run, message, .. } if run == self.run => {
                        return Err(StartError::Refused(message))
                    }
                    _ => continue, // another run's traffic
                },
                Ok(Event::Gone(_)) => {
                    return Err(StartError::Failed(
                        "the controller went away while planning".into(),
                    ))
                }
                Ok(Event::Alive(_)) => continue,
                Err(_) => {
                    return Err(StartError::Failed(format!(
                        "no plan from the controller after {:.0} s",
                        timeout.as_secs_f64()
                    )))
                }
            }
        }
    }

    /// Tells the controller the run is over (also done on drop).
    pub fn stop(&mut self) {
        if !self.stopped {
            self.stopped = true;
            let _ = self.send(&Message::Stop {
                v: VERSION,
                run: self.run.clone(),
            });
        }
    }
}

impl Drop for RemoteController {
    fn drop(&mut self) {
        self.stop();
    }
}

impl ControllerLink for RemoteController {
    fn command(&mut self, k: u64, t: f64, y: f64, reply: &mut Reply) -> Result<(), Error> {
        self.send(&Message::Measurement {
            v: VERSION,
            run: self.run.clone(),
            step: k,
            t,
            y,
        })?;
        let deadline = Instant::now() + self.command_timeout;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            let event = self.events.recv_timeout(left).map_err(|_| {
                format!(
                    "no command from the controller within {:.3} s",
                    self.command_timeout.as_secs_f64()
                )
            })?;
            let bytes = match event {
                Event::Message(bytes) => bytes,
                Event::Gone(_) => {
                    return Err(
                        "the controller went away (its liveliness token was dropped)".into(),
                    )
                }
                Event::Alive(_) => continue,
            };
            match Message::decode(&bytes)? {
                Message::Command {
                    run,
                    step,
                    u,
                    active,
                    y_hat,
                    y_ref,
                    ..
                } if run == self.run => {
                    if step != k {
                        return Err(
                            format!("command for step {step} while step {k} was asked").into()
                        );
                    }
                    if u.len() != reply.u.len()
                        || active.len() != reply.active.len()
                        || u.iter().any(|v| !v.is_finite())
                    {
                        return Err(format!(
                            "malformed command: {} forces, {} flags (expected {}), all finite",
                            u.len(),
                            active.len(),
                            reply.u.len()
                        )
                        .into());
                    }
                    reply.u.copy_from_slice(&u);
                    reply.active.copy_from_slice(&active);
                    reply.y_hat = y_hat;
                    reply.y_ref = y_ref;
                    return Ok(());
                }
                Message::Error { run, message, .. } if run == self.run => {
                    return Err(format!("the controller stopped the run: {message}").into())
                }
                _ => continue,
            }
        }
    }
}
