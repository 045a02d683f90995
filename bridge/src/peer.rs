//! The controller as a Zenoh peer: waits for a run, plans it (Phase 1, Phase 2, every gain),
//! then answers each measurement with a command until the run stops, its master disappears or
//! falls silent; then waits for the next run. Bad messages are answered with an error message
//! and never end the peer.

use crate::experiment::{one_based, plan_scenario};
use crate::protocol::{self, Message, PlantInfo, VERSION};
use crate::transport::{self, Event, Network};
use crate::Scenario;
use esaa_controller::Controller;
use esaa_model::Lti;
use std::sync::mpsc::{self, RecvTimeoutError};
use std::time::{Duration, Instant};
use zenoh::Wait;

pub struct PeerOptions {
    /// A run with no message for this long is abandoned.
    pub idle_timeout: Duration,
    /// Serve this many runs, then return (None: forever).
    pub runs: Option<u64>,
    /// Log each run's start and end on stderr (errors are always logged).
    pub verbose: bool,
}

impl Default for PeerOptions {
    fn default() -> Self {
        Self {
            idle_timeout: Duration::from_secs(10),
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
fn plan_run(plant: &PlantInfo, scenario: &Scenario) -> Result<(Controller, Message), String> {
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
    let start = Instant::now();
    let plan = plan_scenario(scenario).map_err(|e| e.to_string())?;
    let lti = Lti::new(&scenario.plant);
    let controller = Controller::new(
        &plan,
        &lti,
        &scenario.reference,
        &scenario.controller,
        scenario.dt,
        plant.steps,
        scenario.plant.u_max,
    );
    let ready = Message::Ready {
        v: VERSION,
        run: String::new(),
        kstar: plan.kstar,
        kstar_pinned: scenario.selection.kstar.is_some(),
        phase1: protocol::Phase1 {
            kstar: plan.phase1.kstar,
            steps: plan
                .phase1
                .steps
                .iter()
                .map(|s| protocol::Phase1Step {
                    k: s.k,
                    set: one_based(&s.set),
                    performance: s.performance,
                    jstar: s.jstar,
                })
                .collect(),
        },
        sets: plan
            .schedule
            .windows
            .iter()
            .map(|w| protocol::Window {
                t_on: w.t_on,
                t_off: w.t_off.min(scenario.duration),
                set: one_based(&w.set),
            })
            .collect(),
        plan_time_s: start.elapsed().as_secs_f64(),
    };
    Ok((controller, ready))
}

/// Serves runs until `opts.runs` are done (or forever); errors only when the session fails.
pub fn serve(net: &Network, opts: &PeerOptions) -> Result<(), String> {
    let session = transport::open(net)?;
    let ns = net.namespace.clone();
    let (tx, rx) = mpsc::channel();
    let _subscribers = transport::feed(
        &session,
        &protocol::to_controller(&ns),
        &format!("esaa/{ns}/alive/master/**"),
        tx,
    )?;
    let publisher = session
        .declare_publisher(protocol::to_master(&ns))
        .express(true)
        .wait()
        .map_err(|e| format!("publisher: {e}"))?;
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
    let mut current: Option<Run> = None;
    let mut served = 0u64;
    let mut reply = Message::Stop {
        v: VERSION,
        run: String::new(),
    };
    loop {
        if opts.runs.is_some_and(|r| served >= r) && current.is_none() {
            return Ok(());
        }
        let event = match &current {
            Some(_) => rx.recv_timeout(opts.idle_timeout),
            None => rx.recv().map_err(|_| RecvTimeoutError::Disconnected),
        };
        let event = match event {
            Ok(e) => e,
            Err(RecvTimeoutError::Timeout) => {
                let run = current.take().expect("timeouts only in a run");
                log(&format!(
                    "run {}: no message for {:.1} s, abandoned; waiting for the next run",
                    run.id,
                    opts.idle_timeout.as_secs_f64()
                ));
                served += 1;
                continue;
            }
            Err(RecvTimeoutError::Disconnected) => return Err("the zenoh session closed".into()),
        };
        let bytes = match event {
            Event::Gone(key) => {
                if let Some(run) = &current {
                    if key == protocol::master_token(&ns, &run.id) {
                        if run.next < run.steps {
                            log(&format!(
                                "run {}: the master went away at step {}; waiting for the next run",
                                run.id, run.next
                            ));
                        } else if opts.verbose {
                            log(&format!(
                                "run {}: finished after {} steps",
                                run.id, run.next
                            ));
                        }
                        current = None;
                        served += 1;
                    }
                }
                continue;
            }
            Event::Alive(_) => continue,
            Event::Message(bytes) => bytes,
        };
        let message = match Message::decode(&bytes) {
            Ok(m) => m,
            Err(e) => {
                let run = current.as_ref().map_or(String::new(), |r| r.id.clone());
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
                if let Some(busy) = &current {
                    error(&run, None, format!("busy with run {}", busy.id));
                    continue;
                }
                match plan_run(&plant, &scenario) {
                    Ok((controller, mut ready)) => {
                        if let Message::Ready {
                            run: r,
                            kstar,
                            plan_time_s,
                            ..
                        } = &mut ready
                        {
                            r.clone_from(&run);
                            if opts.verbose {
                                log(&format!("run {run} ({}): planned in {plan_time_s:.2} s, K* = {kstar}, {} steps", scenario.name, plant.steps));
                            }
                        }
                        send(&ready);
                        current = Some(Run {
                            id: run,
                            controller,
                            next: 0,
                            steps: plant.steps,
                        });
                    }
                    Err(e) => error(&run, None, format!("cannot plan: {e}")),
                }
            }
            Message::Measurement { run, step, y, .. } => {
                let Some(active) = current.as_mut().filter(|r| r.id == run) else {
                    error(&run, Some(step), "no such run on this controller".into());
                    continue;
                };
                if step != active.next {
                    error(
                        &run,
                        Some(step),
                        format!(
                            "measurement for step {step}, expected step {}; run abandoned",
                            active.next
                        ),
                    );
                    current = None;
                    served += 1;
                    continue;
                }
                match active.controller.tick(step, y) {
                    Ok(c) => {
                        if let Message::Command {
                            run: r,
                            step: s,
                            u,
                            active: a,
                            y_hat,
                            y_ref,
                            ..
                        } = &mut reply
                        {
                            r.clone_from(&run);
                            *s = step;
                            u.clear();
                            u.extend_from_slice(c.u);
                            a.clear();
                            a.extend_from_slice(c.active);
                            *y_hat = c.y_hat;
                            *y_ref = c.y_ref;
                        } else {
                            reply = Message::Command {
                                v: VERSION,
                                run: run.clone(),
                                step,
                                u: c.u.to_vec(),
                                active: c.active.to_vec(),
                                y_hat: c.y_hat,
                                y_ref: c.y_ref,
                            };
                        }
                        send(&reply);
                        active.next += 1;
                    }
                    Err(e) => {
                        error(&run, Some(step), format!("{e}; run abandoned"));
                        current = None;
                        served += 1;
                    }
                }
            }
            Message::Stop { run, .. } => {
                if current.as_ref().is_some_and(|r| r.id == run) {
                    let done = current.take().expect("checked");
                    if opts.verbose {
                        log(&format!("run {run}: finished after {} steps", done.next));
                    }
                    served += 1;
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
    pub network: transport::NetworkArgs,
    /// Serve this many runs, then exit (default: serve forever).
    #[arg(long)]
    pub runs: Option<u64>,
    /// Abandon a run after this many seconds without a message from its master.
    #[arg(long, default_value_t = 10.0)]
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
            &self.network.network(),
            &PeerOptions {
                idle_timeout: Duration::from_secs_f64(self.idle_timeout),
                runs: self.runs,
                verbose: !self.quiet,
            },
        )
    }
}
