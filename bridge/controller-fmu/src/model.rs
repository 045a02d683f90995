//! The controller FMU behind the [`Model`] contract: parameters until initialisation, the plan
//! made in initialisation mode (here, or by a controller service over Zenoh), one command per
//! doStep.

use crate::description::{guid, CATEGORIES};
use crate::variables::{
    check_starts, controller_variables, index, vr, Variable, MAX_ACTUATORS, REALS, STRINGS,
};
use esaa_controller::{Budget, Controller, TickState};
use esaa_cosim::contract::{ControllerLink, Reply};
use esaa_cosim::run::{plan_run_within, PLAN_BUDGET_S};
use esaa_cosim::scenario::limits::{MAX_FILE, MAX_PATH};
use esaa_cosim::Scenario;
use esaa_fmi_export::variables::{Array, Fmi};
use esaa_fmi_export::{Log, Model, ModelError, Status};
use esaa_link::identity::Trust;
use esaa_link::remote::{Hub, RemoteController, Timeouts};
use esaa_link::transport::{self, Network, Security};
use esaa_wire::PlantInfo;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// The packaging's facts in the FMU's resources folder: `{"actuators", "stop", "step"}` (the
/// GUID depends on them).
pub const CONFIG_FILE: &str = "config.json";
/// The scenario packaged in the resources folder: the `scenario` parameter's start value.
pub const SCENARIO_FILE: &str = "scenario.toml";

/// What the FMU was packaged for.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    pub actuators: usize,
    /// The packaged scenario's duration and dt: the default experiment.
    pub stop: f64,
    pub step: f64,
    /// Start values of String parameters other than the table's (`esaa fmu --controller
    /// --set`): a deployment's endpoint, say.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub parameters: BTreeMap<String, String>,
    /// The modelIdentifier it was packaged under (`esaa fmu --controller --identifier`), when
    /// not [`MODEL_IDENTIFIER`](crate::description::MODEL_IDENTIFIER): masters that cache FMUs
    /// by identifier (FMI++) then tell two packages apart.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub identifier: Option<String>,
    /// SHA-256 of the packaged resources/scenario.toml: in the description, so the GUID of
    /// packages of different scenarios differs, and checked at instantiation.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scenario_sha256: Option<String>,
}

/// Hex SHA-256 of `bytes`: the packaged scenario's fingerprint.
pub fn sha256(bytes: &[u8]) -> String {
    use sha2::Digest;
    sha2::Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// The parameters as set (in the tables' orders).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct Settings {
    strings: Vec<String>,
    reals: Vec<f64>,
    spin_us: i32,
}

impl Settings {
    /// The start values of the FMU packaged with `config`.
    fn start(config: &Config) -> Self {
        Self {
            strings: (STRINGS.iter())
                .map(|p| {
                    config
                        .parameters
                        .get(p.name)
                        .map_or(p.start, String::as_str)
                })
                .map(String::from)
                .collect(),
            reals: REALS.iter().map(|p| p.start).collect(),
            spin_us: Timeouts::DEFAULT.spin_us as i32,
        }
    }

    fn text(&self, name: &str) -> &str {
        let i = STRINGS
            .iter()
            .position(|p| p.name == name)
            .expect("a name of the table");
        &self.strings[i]
    }

    fn real(&self, name: &str) -> f64 {
        let i = REALS
            .iter()
            .position(|p| p.name == name)
            .expect("a name of the table");
        self.reals[i]
    }

    fn optional(&self, name: &str) -> Option<&str> {
        Some(self.text(name)).filter(|s| !s.is_empty())
    }
}

/// The outputs: the last command and what came with it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct Outputs {
    u: Vec<f64>,
    g: Vec<bool>,
    y_ref: f64,
    y_hat: f64,
    kstar: i32,
    /// The `ok` output: initialised, and no step failed since.
    #[serde(default)]
    ok: bool,
}

impl Outputs {
    /// The command of a step.
    fn set(&mut self, u: &[f64], g: &[bool], y_ref: f64, y_hat: f64) {
        self.u.copy_from_slice(u);
        self.g.copy_from_slice(g);
        self.y_ref = y_ref;
        self.y_hat = y_hat;
    }

    fn zero(n: usize) -> Self {
        Self {
            u: vec![0.0; n],
            g: vec![false; n],
            y_ref: 0.0,
            y_hat: 0.0,
            kstar: 0,
            ok: false,
        }
    }
}

/// Where the commands come from.
enum Engine {
    /// This process: the tick the controller service runs.
    Local(Box<Controller>),
    /// A controller service: the run's link (dropped first: it tells the controller the run
    /// is over), then the session's hub.
    Remote(Box<(RemoteController, Hub)>),
}

/// The run made in initialisation mode.
struct Run {
    /// The parameters it was made with: a state saved under others cannot be loaded into it.
    settings: Settings,
    dt: f64,
    steps: u64,
    /// The next step.
    k: u64,
    engine: Engine,
    /// The remote mode's answer, reused step after step.
    reply: Reply,
}

pub struct ControllerFmu {
    config: Config,
    vars: Vec<Variable>,
    resources: Option<PathBuf>,
    settings: Settings,
    y: f64,
    out: Outputs,
    run: Option<Run>,
}

/// The evolving part, as saved in an FMU state.
#[derive(Serialize, Deserialize)]
struct Saved {
    settings: Settings,
    y: f64,
    out: Outputs,
    /// The next step and, in the local mode, the controller's state.
    run: Option<(u64, Option<TickState>)>,
}

fn error(message: impl std::fmt::Display) -> ModelError {
    ModelError::Error(message.to_string())
}

impl ControllerFmu {
    pub fn new(config: Config, resources: Option<PathBuf>) -> Result<Self, ModelError> {
        let n = config.actuators;
        if !(1..=MAX_ACTUATORS).contains(&n) {
            return Err(error(format!(
                "actuators must be 1..={MAX_ACTUATORS}, got {n}"
            )));
        }
        check_starts(&config.parameters).map_err(|e| error(format!("{CONFIG_FILE}: {e}")))?;
        Ok(Self {
            vars: controller_variables(n, &config.parameters),
            out: Outputs::zero(n),
            settings: Settings::start(&config),
            config,
            resources,
            y: 0.0,
            run: None,
        })
    }

    /// A file parameter: absolute, else in the resources folder if there, else from the
    /// working directory.
    fn file(&self, name: &str) -> Option<PathBuf> {
        let p = Path::new(self.settings.optional(name)?);
        Some(match &self.resources {
            Some(r) if p.is_relative() && r.join(p).exists() => r.join(p),
            _ => p.to_path_buf(),
        })
    }

    /// The scenario parameter read and validated; errors name the parameter, file and field.
    fn scenario(&self) -> Result<Scenario, ModelError> {
        let text = self.settings.text("scenario");
        let named =
            |e: esaa_cosim::scenario::ScenarioError| error(format!("parameter scenario: {e}"));
        let mut s = if text.contains('\n') || text.contains('=') {
            Scenario::parse(text, Path::new("(the TOML text)")).map_err(named)?
        } else {
            let Some(file) = self.file("scenario") else {
                return Err(error("parameter scenario: empty; give a TOML file or text"));
            };
            Scenario::load(&file).map_err(named)?
        };
        let n = self.config.actuators;
        if s.plant.actuators != n {
            return Err(error(format!(
                "parameter scenario: plant.actuators is {}, this FMU was packaged for {n} (esaa fmu --controller --actuators)",
                s.plant.actuators
            )));
        }
        // The plant is the master's: the scenario's FMU section is not this FMU's business.
        s.fmu = Default::default();
        Ok(s)
    }

    /// The plan, made here within the in-process budget.
    fn plan_here(&self, s: &Scenario, log: &dyn Log) -> Result<(Engine, usize), ModelError> {
        let budget = Budget::ending_in(Duration::from_secs_f64(PLAN_BUDGET_S));
        let planned = plan_run_within(s, s.steps(), budget)
            .map_err(|e| error(format!("cannot plan: {e}")))?;
        let p = &planned.summary;
        log.log(
            Status::Ok,
            "logEvents",
            &format!(
                "planned in {:.3} s (budget {PLAN_BUDGET_S} s): K* = {}, {} windows",
                p.plan_time_s,
                p.kstar,
                p.sets.len()
            ),
        );
        Ok((Engine::Local(Box::new(planned.controller)), p.kstar))
    }

    /// A run started on a controller service, its plan awaited.
    fn plan_remote(&self, s: &Scenario, log: &dyn Log) -> Result<(Engine, usize), ModelError> {
        let remote = |e: &dyn std::fmt::Display| error(format!("remote mode: {e}"));
        let set = &self.settings;
        let namespace = set.text("namespace");
        esaa_wire::check_id(namespace).map_err(|e| error(format!("parameter namespace: {e}")))?;
        if let Some(c) = set.optional("controller") {
            esaa_wire::check_id(c).map_err(|e| error(format!("parameter controller: {e}")))?;
        }
        let net = Network {
            namespace: namespace.into(),
            config: self.file("zenoh_config"),
            listen: Vec::new(),
            connect: (set.text("endpoint").split(','))
                .map(|e| e.trim().to_string())
                .filter(|e| !e.is_empty())
                .collect(),
            multicast: false,
            security: Security {
                tls_ca: self.file("tls_ca"),
                tls_cert: self.file("tls_cert"),
                tls_key: self.file("tls_key"),
                user: set.optional("user").map(String::from),
                password_file: self.file("password_file"),
                users: None,
            },
            // A master inside someone's tool connects; it offers nobody a port.
            listen_nowhere: true,
        };
        // As esaa's own master steps: zenoh's I/O on one thread, which wakes no other thread
        // in a round trip (docs/benchmarks.md, "The controller FMU's one I/O thread").
        transport::one_io_thread_in_library();
        let session = transport::open(&net).map_err(|e| remote(&e))?;
        let trust = Trust::load(&net.security).map_err(|e| remote(&e))?;
        if trust.is_none() {
            log.log(
                Status::Warning,
                "logStatusWarning",
                "remote mode without tls_ca: controllers cannot prove who they are, so whoever sees the run's start could answer it as its controller (docs/protocol.md, \"Threat model\")",
            );
        }
        let hub = Hub::new(&session, namespace, trust).map_err(|e| remote(&e))?;
        let timeouts = Timeouts {
            controller: set.real("controller_timeout"),
            answer: set.real("answer_timeout"),
            plan: set.real("plan_timeout"),
            command: set.real("command_timeout"),
            spin_us: set.spin_us as u32,
        };
        let plant = PlantInfo {
            actuators: self.config.actuators,
            dt: s.dt,
            steps: s.steps(),
            model: "an FMI master's plant (esaa controller FMU)".into(),
        };
        let started = Instant::now();
        let (link, plan) =
            RemoteController::start(&hub, s, plant, &timeouts, set.optional("controller"), None)
                .map_err(|e| remote(&e))?;
        log.log(
            Status::Ok,
            "logEvents",
            &format!(
                "run on controller {}: planned there in {:.3} s ({:.3} s with the start): K* = {}, {} windows",
                link.controller(),
                plan.plan_time_s,
                started.elapsed().as_secs_f64(),
                plan.kstar,
                plan.sets.len()
            ),
        );
        Ok((Engine::Remote(Box::new((link, hub))), plan.kstar))
    }
}

impl Model for ControllerFmu {
    const CATEGORIES: &'static [(&'static str, &'static str)] = CATEGORIES;

    fn instantiate(resources: Option<&Path>) -> Result<Self, ModelError> {
        let Some(dir) = resources else {
            return Err(error(
                "no resources folder: the FMU's resources/config.json says what it was packaged for",
            ));
        };
        let file = dir.join(CONFIG_FILE);
        let text = std::fs::read_to_string(&file)
            .map_err(|e| error(format!("{}: {e}", file.display())))?;
        let config: Config =
            serde_json::from_str(&text).map_err(|e| error(format!("{}: {e}", file.display())))?;
        if let Some(expected) = &config.scenario_sha256 {
            let packaged = dir.join(SCENARIO_FILE);
            let bytes = std::fs::read(&packaged)
                .map_err(|e| error(format!("{}: {e}", packaged.display())))?;
            if &sha256(&bytes) != expected {
                return Err(error(format!(
                    "{}: not the scenario this FMU was packaged with (its GUID names another); package it again with esaa fmu --controller",
                    packaged.display()
                )));
            }
        }
        Self::new(config, Some(dir.to_path_buf()))
    }

    const ARRAYS: &'static [Array] = crate::variables::ARRAYS;

    fn guid(&self, fmi: Fmi) -> String {
        guid(&self.config, fmi)
    }

    fn variables(&self) -> &[Variable] {
        &self.vars
    }

    fn get_real(&mut self, r: u32) -> Result<f64, ModelError> {
        let n = self.config.actuators;
        if let Some(i) = index(r, vr::REALS - 1, REALS.len()) {
            return Ok(self.settings.reals[i]);
        }
        if let Some(i) = index(r, vr::U, n) {
            return Ok(self.out.u[i]);
        }
        if let Some(i) = index(r, vr::G, n) {
            return Ok(f64::from(u8::from(self.out.g[i])));
        }
        match r {
            vr::Y => Ok(self.y),
            vr::Y_REF => Ok(self.out.y_ref),
            vr::Y_HAT => Ok(self.out.y_hat),
            vr::ACTIVE => Ok(self.out.g.iter().filter(|&&g| g).count() as f64),
            vr::KSTAR => Ok(f64::from(self.out.kstar)),
            vr::OK => Ok(f64::from(u8::from(self.out.ok))),
            _ => Err(ModelError::unknown(r)),
        }
    }

    fn set_real(&mut self, r: u32, value: f64) -> Result<(), ModelError> {
        if let Some(i) = index(r, vr::REALS - 1, REALS.len()) {
            if !(value > 0.0 && value <= 1e6) {
                return Err(error(format!(
                    "{} must be > 0 and <= 1e6 s, got {value}",
                    REALS[i].name
                )));
            }
            self.settings.reals[i] = value;
            return Ok(());
        }
        match r {
            vr::Y => {
                self.y = value;
                Ok(())
            }
            _ => Err(ModelError::unknown(r)),
        }
    }

    fn get_integer(&mut self, r: u32) -> Result<i32, ModelError> {
        Ok(match r {
            vr::SPIN_US => self.settings.spin_us,
            vr::ACTUATORS => self.config.actuators as i32,
            _ => return Err(ModelError::unknown(r)),
        })
    }

    fn set_integer(&mut self, r: u32, value: i32) -> Result<(), ModelError> {
        match r {
            vr::SPIN_US if (0..=100_000).contains(&value) => {
                self.settings.spin_us = value;
                Ok(())
            }
            vr::SPIN_US => Err(error(format!("spin_us must be 0..=100000, got {value}"))),
            _ => Err(ModelError::unknown(r)),
        }
    }

    fn get_boolean(&mut self, r: u32) -> Result<bool, ModelError> {
        Err(ModelError::unknown(r))
    }

    fn set_boolean(&mut self, r: u32, _: bool) -> Result<(), ModelError> {
        Err(ModelError::unknown(r))
    }

    fn get_string(&mut self, r: u32) -> Result<String, ModelError> {
        let i = index(r, vr::STRINGS - 1, STRINGS.len()).ok_or_else(|| ModelError::unknown(r))?;
        Ok(self.settings.strings[i].clone())
    }

    fn set_string(&mut self, r: u32, value: &str) -> Result<(), ModelError> {
        let i = index(r, vr::STRINGS - 1, STRINGS.len()).ok_or_else(|| ModelError::unknown(r))?;
        let most = if STRINGS[i].name == "scenario" {
            MAX_FILE as usize
        } else {
            MAX_PATH
        };
        if value.len() > most {
            return Err(error(format!(
                "{} is {} bytes long, at most {most} are taken",
                STRINGS[i].name,
                value.len()
            )));
        }
        self.settings.strings[i] = value.into();
        Ok(())
    }

    fn initialize(&mut self, log: &dyn Log) -> Result<(), ModelError> {
        let s = self.scenario()?;
        let (engine, kstar) = if self.settings.optional("endpoint").is_none() {
            self.plan_here(&s, log)?
        } else {
            self.plan_remote(&s, log)?
        };
        let n = self.config.actuators;
        self.out = Outputs::zero(n);
        self.out.kstar = kstar as i32;
        self.out.ok = true;
        self.run = Some(Run {
            settings: self.settings.clone(),
            dt: s.dt,
            steps: s.steps(),
            k: 0,
            engine,
            reply: Reply {
                u: vec![0.0; n],
                active: vec![false; n],
                ..Reply::default()
            },
        });
        Ok(())
    }

    fn do_step(&mut self, h: f64) -> Result<(), ModelError> {
        let Some(run) = self.run.as_mut() else {
            return Err(error("not initialised"));
        };
        if (h - run.dt).abs() > 1e-6 * run.dt {
            return Err(error(format!(
                "a step of {h} s: the controller is planned at the scenario's dt = {} s; step it at dt",
                run.dt
            )));
        }
        let k = run.k;
        if k >= run.steps {
            return Err(error(format!(
                "the scenario's {} steps ({} s) are done: a longer run needs a scenario as long",
                run.steps,
                run.steps as f64 * run.dt
            )));
        }
        let t = k as f64 * run.dt;
        let out = &mut self.out;
        let commanded = match &mut run.engine {
            Engine::Local(c) => c.tick(k, self.y).map_err(error).map(|a| {
                out.set(a.u, a.active, a.y_ref, a.y_hat);
            }),
            Engine::Remote(remote) => {
                let (link, r) = (&mut remote.0, &mut run.reply);
                link.ask(k, t, self.y)
                    .and_then(|()| link.answer(r))
                    .map(|()| out.set(&r.u, &r.active, r.y_ref, r.y_hat))
                    .map_err(|e| error(format!("step {k} (t = {t} s): {e}")))
            }
        };
        if let Err(e) = commanded {
            // No command: the actuators are released, never held at the last one, for a
            // master that steps on past the error (ECOS does).
            self.out.u.fill(0.0);
            self.out.g.fill(false);
            self.out.ok = false;
            return Err(e);
        }
        run.k += 1;
        Ok(())
    }

    fn terminate(&mut self) {
        if let Some(Run {
            engine: Engine::Remote(remote),
            ..
        }) = &mut self.run
        {
            remote.0.stop();
        }
    }

    fn elapsed(&self) -> f64 {
        self.run.as_ref().map_or(0.0, |r| r.k as f64 * r.dt)
    }

    fn reset(&mut self) {
        self.run = None;
        self.settings = Settings::start(&self.config);
        self.y = 0.0;
        self.out = Outputs::zero(self.config.actuators);
    }

    fn save(&self) -> Vec<u8> {
        let saved = Saved {
            settings: self.settings.clone(),
            y: self.y,
            out: self.out.clone(),
            run: self.run.as_ref().map(|r| {
                let tick = match &r.engine {
                    Engine::Local(c) => Some(c.tick_state()),
                    Engine::Remote(_) => None,
                };
                (r.k, tick)
            }),
        };
        serde_json::to_vec(&saved).expect("plain data")
    }

    fn load(&mut self, bytes: &[u8]) -> Result<(), ModelError> {
        let saved: Saved = serde_json::from_slice(bytes)
            .map_err(|e| error(format!("not a state of this FMU: {e}")))?;
        let n = self.config.actuators;
        let shaped = saved.settings.strings.len() == STRINGS.len()
            && saved.settings.reals.len() == REALS.len()
            && saved.out.u.len() == n
            && saved.out.g.len() == n;
        if !shaped {
            return Err(error("a state of another FMU (its variables differ)"));
        }
        match (&saved.run, &mut self.run) {
            (None, _) => self.run = None,
            (Some((k, tick)), Some(run)) if run.settings == saved.settings => {
                match (&mut run.engine, tick) {
                    (Engine::Local(c), Some(tick)) if tick.step == *k => {
                        c.restore(tick).map_err(error)?
                    }
                    (Engine::Remote(_), None) if *k == run.k => {}
                    (Engine::Remote(_), None) => {
                        return Err(error(format!(
                            "the remote mode cannot go back or forth in time: a state of step {k} does not load at step {}",
                            run.k
                        )))
                    }
                    _ => return Err(error("a state of the other mode (local or remote)")),
                }
                run.k = *k;
            }
            (Some(_), _) => {
                return Err(error(
                    "a state saved after initialisation loads only into an instance initialised with the same parameters",
                ))
            }
        }
        self.settings = saved.settings;
        self.y = saved.y;
        self.out = saved.out;
        Ok(())
    }
}
