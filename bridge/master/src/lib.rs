//! The co-simulation master: the plant in an FMU stepped through the FMI importer, the
//! controller a separate Zenoh peer (a child process on loopback unless the user points at
//! one), both coupled by the lockstep loop. The master knows the plant only through FMI.

use esaa_cosim::closed_loop::{self, Outcome};
use esaa_cosim::contract::{Failure, PlantLink, Sample};
use esaa_cosim::run::Report;
use esaa_cosim::scenario::FmuSection;
use esaa_cosim::Scenario;
use esaa_fmi::{Access, Causality, Fmu, Instance, Kind, ScalarVariable};
use esaa_link::identity::Trust;
use esaa_link::lane::Lanes;
use esaa_link::remote::{Hub, RemoteController, Timeouts};
use esaa_link::transport::{self, Network};
use esaa_model::Params;
use esaa_wire::PlantInfo;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

/// An FMU as the loop's [`PlantLink`]: forces in, measured (and, when present, true) output and
/// temperatures out, drift-free communication points t0 + k h.
pub struct FmuPlant {
    instance: Instance,
    /// Libraries preloaded for the FMU's binary; unloaded after the instance (field order).
    _preloaded: Vec<libloading::os::unix::Library>,
    /// u[1..n] (FMI 3.0: of an array, written whole in one call per step).
    inputs: Access,
    true_output: bool,
    temperatures: bool,
    saturations: Option<u32>,
    /// y, y_true (if mapped), T[1..n] (if mapped): read in one call per step.
    outputs: Access,
    outputs_buf: Vec<f64>,
}

fn pattern(p: &str, i: usize) -> String {
    p.replace("{i}", &i.to_string())
}

/// The `[plant]` values as (name, number) under their scenario keys, which are also the esaa
/// FMU's parameter names (both come from the serde names of [`Params`]); booleans as 0/1, an
/// unset option left out.
fn parameter_values(p: &Params) -> Vec<(String, f64)> {
    let serde_json::Value::Object(fields) = serde_json::to_value(p).expect("plain data") else {
        return Vec::new();
    };
    fields
        .into_iter()
        .filter_map(|(name, v)| match v {
            serde_json::Value::Number(x) => x.as_f64().map(|x| (name, x)),
            serde_json::Value::Bool(b) => Some((name, f64::from(u8::from(b)))),
            _ => None,
        })
        .collect()
}

/// Where the loop's signals are in an FMU: the variables the `[fmu]` section names (scalars,
/// or elements of FMI 3.0 arrays).
struct Mapping {
    inputs: Vec<ScalarVariable>,
    output: ScalarVariable,
    true_output: Option<ScalarVariable>,
    temperatures: Option<Vec<ScalarVariable>>,
    saturations: Option<u32>,
}

impl Mapping {
    /// The section's variables in `fmu` for `n` actuators; a name the FMU lacks or a variable
    /// of the wrong kind is bad input.
    fn of(fmu: &Fmu, n: usize, section: &FmuSection) -> Result<Self, Failure> {
        let md = &fmu.description;
        let bad =
            |e: &dyn std::fmt::Display| Failure::BadInput(format!("{}: {e}", fmu.source.display()));
        let real =
            |field: &str, name: &str, causality: &[Causality]| -> Result<ScalarVariable, Failure> {
                let v = md.variable(name).ok_or_else(|| {
                    bad(&format!("fmu.{field}: the FMU has no variable {name:?}"))
                })?;
                if v.kind() != Kind::Real || !causality.contains(&v.causality) {
                    let names: Vec<String> = causality
                        .iter()
                        .map(|c| format!("{c:?}").to_lowercase())
                        .collect();
                    return Err(bad(&format!(
                        "fmu.{field}: {name:?} must be a Real {}",
                        names.join(" or ")
                    )));
                }
                Ok(v.clone())
            };
        let outputs = [Causality::Output, Causality::Local];
        let inputs = (1..=n)
            .map(|i| real("input", &pattern(&section.input, i), &[Causality::Input]))
            .collect::<Result<Vec<_>, _>>()?;
        let output = real("output", &section.output, &outputs)?;
        let true_output = (!section.true_output.is_empty())
            .then(|| real("true_output", &section.true_output, &outputs))
            .transpose()?;
        let temperatures = (!section.temperature.is_empty())
            .then(|| {
                (1..=n)
                    .map(|i| real("temperature", &pattern(&section.temperature, i), &outputs))
                    .collect::<Result<Vec<_>, _>>()
            })
            .transpose()?;
        let saturations = md
            .variable("saturations")
            .filter(|v| v.kind() == Kind::Integer && v.element.is_none())
            .map(|v| v.value_reference);
        Ok(Self {
            inputs,
            output,
            true_output,
            temperatures,
            saturations,
        })
    }
}

/// Checks the scenario's `[fmu]` plant as a run would before its first step: the archive
/// opened, the section's variables found, the preloads loaded, the FMU instantiated and
/// initialised (Ok for esaa's own plant, which `path = ""` names). What a run refuses, this
/// refuses with the same failure.
pub fn check_plant(s: &Scenario) -> Result<(), Failure> {
    if s.fmu.path.is_empty() {
        return Ok(());
    }
    let fmu = Fmu::open(Path::new(&s.fmu.path)).map_err(|e| Failure::BadInput(e.to_string()))?;
    FmuPlant::new(&fmu, s.plant.actuators, &s.plant, &s.fmu, s.duration).map(drop)
}

impl FmuPlant {
    /// Instantiates and initialises the FMU for a run from 0 to `stop`, with `params` set on
    /// its parameters of the same names when `section.parameters`. A mistake in the scenario's
    /// `[fmu]` section (a name the FMU lacks, a variable of the wrong kind, a preload that does
    /// not load) is bad input; the FMU failing its own calls is a failed run.
    pub fn new(
        fmu: &Fmu,
        n: usize,
        params: &Params,
        section: &FmuSection,
        stop: f64,
    ) -> Result<Self, Failure> {
        let at = |e: &dyn std::fmt::Display| format!("{}: {e}", fmu.source.display());
        let bad = |e: &dyn std::fmt::Display| Failure::BadInput(at(e));
        let plant = |e: &dyn std::fmt::Display| Failure::Plant(at(e));
        // FMI 3.0's structural parameters of the `[plant]` names (the plant's `actuators`), set
        // in configuration mode; the variables are mapped at the sizes set.
        let sizes: Vec<(u32, u64)> = if section.parameters {
            let md = &fmu.description;
            parameter_values(params)
                .into_iter()
                .filter_map(|(name, value)| {
                    let v = md.variable(&name)?;
                    (v.causality == Causality::StructuralParameter && value >= 0.0)
                        .then_some((v.value_reference, value as u64))
                })
                .collect()
        } else {
            Vec::new()
        };
        let fmu = fmu.sized(&sizes).map_err(|e| bad(&e))?;
        let md = &fmu.description;
        let Mapping {
            inputs,
            output,
            true_output,
            temperatures,
            saturations,
        } = Mapping::of(&fmu, n, section)?;
        let mut preloaded = Vec::new();
        for lib in &section.preload {
            let l = esaa_fmi::library::preload(Path::new(lib))
                .map_err(|e| Failure::BadInput(format!("fmu.preload {lib}: {e}")))?;
            preloaded.push(l);
        }
        let mut instance = Instance::new(&fmu, "plant").map_err(|e| {
            let text = e.to_string();
            let hint = if esaa_fmi::library::wants_libpython(&text) {
                " (a pythonfmu FMU: set fmu.preload = [\"<path of libpython3.X.so>\"] in the scenario)"
            } else {
                ""
            };
            bad(&format!("{text}{hint}"))
        })?;
        if !sizes.is_empty() {
            instance.configure(&sizes).map_err(|e| bad(&e))?;
        }
        instance
            .setup_experiment(0.0, Some(stop))
            .map_err(|e| plant(&e))?;
        instance
            .enter_initialization_mode()
            .map_err(|e| plant(&e))?;
        if section.parameters {
            for (name, value) in parameter_values(params) {
                let Some(v) = md
                    .variable(&name)
                    .filter(|v| v.causality == Causality::Parameter && v.element.is_none())
                else {
                    continue;
                };
                let vr = [v.value_reference];
                let result = match v.kind() {
                    Kind::Real => instance.set_real(&vr, &[value]),
                    Kind::Integer => instance.set_integer(&vr, &[value as i32]),
                    Kind::Boolean => instance.set_boolean(&vr, &[value != 0.0]),
                    Kind::String | Kind::Other => continue,
                };
                result.map_err(|e| plant(&format!("setting {name}: {e}")))?;
            }
        }
        instance.exit_initialization_mode().map_err(|e| plant(&e))?;
        let mut outputs = vec![&output];
        outputs.extend(&true_output);
        outputs.extend(temperatures.iter().flatten());
        let inputs: Vec<&ScalarVariable> = inputs.iter().collect();
        let inputs = Access::of(&inputs);
        let outputs = Access::of(&outputs);
        Ok(Self {
            instance,
            _preloaded: preloaded,
            inputs,
            true_output: true_output.is_some(),
            temperatures: temperatures.is_some(),
            saturations,
            outputs_buf: vec![0.0; outputs.len()],
            outputs,
        })
    }

    /// Force samples the FMU reports as clipped (0 when it has no `saturations` variable).
    pub fn saturations(&mut self) -> u64 {
        let Some(vr) = self.saturations else { return 0 };
        let mut v = [0];
        self.instance
            .get_integer(&[vr], &mut v)
            .map_or(0, |()| v[0].max(0) as u64)
    }
}

impl PlantLink for FmuPlant {
    fn actuators(&self) -> usize {
        self.inputs.len()
    }

    /// One fmi2GetReal for all outputs: y, then y_true and the temperatures when mapped.
    fn sample(&mut self, out: &mut Sample) -> Result<(), Failure> {
        let values = &mut self.outputs_buf[..self.outputs.len()];
        self.instance
            .get_reals(&self.outputs, values)
            .map_err(|e| Failure::Plant(e.to_string()))?;
        out.y = values[0];
        let rest = &values[1..];
        let (y_true, temps) = match self.true_output {
            true => (rest[0], &rest[1..]),
            false => (out.y, rest),
        };
        out.y_true = y_true;
        match self.temperatures {
            true => out.temperatures.copy_from_slice(temps),
            false => out.temperatures.fill(0.0),
        }
        Ok(())
    }

    fn step(&mut self, t: f64, h: f64, u: &[f64]) -> Result<(), Failure> {
        let plant = |e: esaa_fmi::FmiError| Failure::Plant(e.to_string());
        self.instance.set_reals(&self.inputs, u).map_err(plant)?;
        self.instance.do_step(t, h).map_err(plant)
    }
}

/// How one run meets its controller.
#[derive(Clone, Debug, Default)]
pub struct CosimOptions {
    pub timeouts: Timeouts,
    /// Run on this controller (by its id) instead of the first free one.
    pub controller: Option<String>,
    /// Show the run's progress on a terminal (a sweep shows its own instead).
    pub progress: bool,
}

/// What every co-simulated run of one command shares: one zenoh session, so that a run starts
/// without a handshake (a new session takes long to meet its controller) and runs in
/// flight share one link per controller; and, unless the user's network names the way to a
/// controller, controller peers started for it on loopback.
pub struct Master {
    /// Opened by the first run on a network of the user's (see [`Master::session`]); at once
    /// for local controllers, which connect to it.
    session: std::sync::Mutex<Option<std::sync::Arc<Hub>>>,
    network: Network,
    local: Option<LocalControllers>,
}

impl Master {
    /// Opens the session on `network`. A network without endpoints or config of the user's
    /// gets the `children` controllers, connected to this session, which listens for them on
    /// a loopback port the system picks.
    pub fn open(network: &Network, children: &Children) -> Result<Self, Failure> {
        if network.is_explicit() {
            return Ok(Self {
                session: std::sync::Mutex::new(None),
                network: network.clone(),
                local: None,
            });
        }
        let mut net = network.clone();
        net.listen = vec!["tcp/127.0.0.1:0".into()];
        let session = transport::open(&net)?;
        let endpoint = transport::listening(&session)
            .into_iter()
            .find(|l| l.starts_with("tcp/"))
            .ok_or_else(|| {
                Failure::Failed(
                    "the master's session listens on no TCP endpoint for its controllers".into(),
                )
            })?;
        // Its own children, reached on loopback only: nothing to check their hellos against.
        let hub = Hub::new(&session, &network.namespace, None)?;
        let spawned = (0..children.count)
            .map(|i| ChildController::spawn(&network.namespace, children, &endpoint, i))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self {
            session: std::sync::Mutex::new(Some(std::sync::Arc::new(hub))),
            network: net,
            local: Some(LocalControllers {
                endpoint,
                spec: children.clone(),
                children: std::sync::Mutex::new(spawned),
            }),
        })
    }

    /// The shared session, opened now if no run has opened it yet: just before its first use,
    /// as each run's own session was, not ahead of the FMU's packaging and loading. Opened
    /// early, a client session of a router (bridge/cli/tests/secure.rs, under load) saw master and
    /// controller lose each other's tokens at step 0 in 2 of 12 runs, and 0 of 10 opened late;
    /// why is not understood (zenoh 1.10).
    fn hub(&self) -> Result<std::sync::Arc<Hub>, Failure> {
        let mut slot = self.session.lock().unwrap_or_else(|p| p.into_inner());
        if slot.is_none() {
            let session = transport::open(&self.network)?;
            if !self.network.listen.is_empty() {
                // A listener on port 0 is reached through the port named here.
                let at = transport::listening(&session).join(" ");
                log::info!("listening on {at}");
            }
            let trust = Trust::load(&self.network.security)?;
            if trust.is_none() {
                log::warn!(
                    "no --tls-ca: controllers cannot prove who they are, so whoever sees a run's start could answer it as its controller (docs/protocol.md, \"Threat model\")"
                );
            }
            *slot = Some(std::sync::Arc::new(Hub::new(
                &session,
                &self.network.namespace,
                trust,
            )?));
        }
        Ok(slot.as_ref().expect("just opened").clone())
    }

    /// Starts again every local controller that has exited (they connect to this same session).
    pub fn revive(&self) -> Result<(), Failure> {
        let Some(local) = &self.local else {
            return Ok(());
        };
        let mut children = local.children.lock().unwrap_or_else(|p| p.into_inner());
        for (i, child) in children.iter_mut().enumerate() {
            if child.exited() {
                *child = ChildController::spawn(
                    &self.network.namespace,
                    &local.spec,
                    &local.endpoint,
                    i,
                )?;
            }
        }
        Ok(())
    }

    /// The id of the `i`-th local controller (cycling), so that callers can spread runs over
    /// them; `None` when the controllers are the user's.
    pub fn local_controller(&self, i: usize) -> Option<String> {
        let local = self.local.as_ref()?;
        let count = local
            .children
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .len();
        (count > 0).then(|| ChildController::name(i % count))
    }

    /// Runs a scenario as a co-simulation: FMU plant here, the controller a peer on this
    /// master's network, on the run's own keys.
    pub fn run(
        &self,
        s: &Scenario,
        fmu_path: &Path,
        options: &CosimOptions,
    ) -> Result<(Report, Outcome), Failure> {
        let mut run = self.start(s, fmu_path, options, None)?;
        let label = if options.progress {
            s.name.as_str()
        } else {
            ""
        };
        let outcome = closed_loop::run(&mut run.plant, &mut run.link, 0.0, s.dt, s.steps(), label);
        Ok(run.finish(s, outcome))
    }

    /// Runs several scenarios at once from this thread (each with its FMU), on one lane per
    /// controller they land on: one message a round each way for all of them (a run alone on
    /// its own keys). Each run steps from the moment its plan is ready, so that no planned run
    /// waits for another's plan (its controller would drop it after its idle timeout). Results
    /// in the order given.
    pub fn run_together(
        &self,
        jobs: &[(&Scenario, &Path)],
        options: &CosimOptions,
    ) -> Vec<Result<(Report, Outcome), Failure>> {
        let lanes = match self.hub() {
            Ok(hub) => Lanes::new(&hub.session, &hub.ns),
            Err(e) => return jobs.iter().map(|_| Err(e.clone())).collect(),
        };
        // A run alone keeps its own keys: a lane would only add its bookkeeping.
        let lane = (jobs.len() > 1).then_some((&lanes, jobs.len()));
        let mut results: Vec<Option<Result<(Report, Outcome), Failure>>> =
            jobs.iter().map(|_| None).collect();
        std::thread::scope(|scope| {
            let (tx, rx) = std::sync::mpsc::channel();
            // Started side by side, each handed to the loop once planned.
            let starts: Vec<_> = jobs
                .iter()
                .enumerate()
                .map(|(i, &(s, fmu))| {
                    let tx = tx.clone();
                    scope.spawn(move || {
                        // Loading an FMU (unzipping its library) and waiting for a plan must
                        // not take the cores from the runs of the group already stepping.
                        esaa_cosim::sched::lower_priority();
                        let mut run = self.start(s, fmu, options, lane)?;
                        run.index = i;
                        let at = closed_loop::Schedule {
                            t0: 0.0,
                            h: s.dt,
                            steps: s.steps(),
                        };
                        tx.send((run, at))
                            .map_err(|e| Failure::Failed(e.to_string()))
                    })
                })
                .collect();
            drop(tx);
            for (run, outcome) in closed_loop::run_together(rx) {
                let i = run.index;
                results[i] = Some(Ok(run.finish(jobs[i].0, outcome)));
            }
            for (i, start) in starts.into_iter().enumerate() {
                match start.join() {
                    Ok(Ok(())) => {}
                    Ok(Err(e)) => results[i] = Some(Err(e)),
                    Err(_) => {
                        results[i] = Some(Err(Failure::Failed("a run's start panicked".into())))
                    }
                }
            }
        });
        results
            .into_iter()
            .map(|r| r.unwrap_or_else(|| Err(Failure::Failed("the run never ended".into()))))
            .collect()
    }

    /// Loads the FMU, starts the run on a controller and waits for its plan.
    fn start(
        &self,
        s: &Scenario,
        fmu_path: &Path,
        options: &CosimOptions,
        lanes: Option<(&Lanes, usize)>,
    ) -> Result<Started, Failure> {
        let fmu = Fmu::open(fmu_path).map_err(|e| Failure::BadInput(e.to_string()))?;
        let n = s.plant.actuators;
        let plant = FmuPlant::new(&fmu, n, &s.plant, &s.fmu, s.duration)?;
        let info = PlantInfo {
            actuators: n,
            dt: s.dt,
            steps: s.steps(),
            model: fmu.description.model_name.clone(),
        };
        let hub = self.hub()?;
        let (link, ready) = RemoteController::start(
            &hub,
            s,
            info,
            &options.timeouts,
            options.controller.as_deref(),
            lanes,
        )?;
        Ok(Started {
            plant,
            link,
            ready,
            index: 0,
        })
    }
}

/// A run planned by its controller, ready for step 0.
struct Started {
    plant: FmuPlant,
    link: RemoteController,
    ready: esaa_wire::PlanSummary,
    /// Its place among the runs started together.
    index: usize,
}

impl closed_loop::Member for Started {
    fn plant(&mut self) -> &mut dyn PlantLink {
        &mut self.plant
    }

    fn link(&mut self) -> &mut dyn esaa_cosim::contract::ControllerLink {
        &mut self.link
    }
}

impl Started {
    fn finish(mut self, s: &Scenario, outcome: Outcome) -> (Report, Outcome) {
        self.link.stop();
        let saturations = self.plant.saturations();
        (Report::new(s, self.ready, &outcome, saturations), outcome)
    }
}

/// The controllers a [`Master`] started, and how to start one again.
struct LocalControllers {
    /// The master's listening endpoint, which every child connects to.
    endpoint: String,
    spec: Children,
    children: std::sync::Mutex<Vec<ChildController>>,
}

/// The controller services a master starts for itself when the user names no network: `count`
/// children of `program args... --connect ...`, each serving up to `capacity` runs at once.
#[derive(Clone, Debug)]
pub struct Children {
    /// The program and the arguments that make it the controller service (for the `esaa`
    /// binary: itself and `controller`).
    pub program: PathBuf,
    pub args: Vec<String>,
    pub count: usize,
    pub capacity: usize,
}

/// A controller peer started for this master, stopped when dropped.
struct ChildController(Child);

impl ChildController {
    /// The `i`-th child's id: only this master's session reaches it, so the index is unique.
    fn name(i: usize) -> String {
        format!("local-{i}")
    }

    /// Starts the `i`-th child of `spec`, connected to the master at `endpoint`. On Linux it
    /// is killed with this process, however this process ends.
    fn spawn(namespace: &str, spec: &Children, endpoint: &str, i: usize) -> Result<Self, Failure> {
        let mut command = Command::new(&spec.program);
        command.args(&spec.args);
        command.args([
            "--connect",
            endpoint,
            // Reached through this master's session only: no listener (zenoh's default for
            // a peer is every interface), and zenoh's I/O on one thread up to
            // `transport::ONE_IO_MAX_RUNS` runs.
            "--child",
            "--namespace",
            namespace,
            "--capacity",
            &spec.capacity.to_string(),
            "--name",
            &Self::name(i),
            "--quiet",
        ]);
        command
            .stdin(Stdio::null())
            // The master reports what goes wrong (the peer sends its errors over the protocol).
            .stderr(Stdio::null());
        let child = esaa_cosim::sched::spawn_dying_with_parent(command)
            .map_err(|e| Failure::Failed(format!("cannot start the controller service: {e}")))?;
        Ok(Self(child))
    }

    /// Whether the child has exited (it is reaped if so).
    fn exited(&mut self) -> bool {
        !matches!(self.0.try_wait(), Ok(None))
    }
}

impl Drop for ChildController {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// How a command's runs couple plant and controller: in this process (no FMU, no Zenoh), or
/// the plant's FMU co-simulated against a controller service on `network`.
#[derive(Clone, Debug)]
pub enum Coupling {
    /// Each command reaches the plant `input_delay` steps late (0: at once).
    InProcess { input_delay: usize },
    Cosim {
        /// Without endpoints or a config file, the master starts its own controllers.
        network: Box<Network>,
        timeouts: Timeouts,
        /// Every run on this controller (its id), else the first free one.
        controller: Option<String>,
    },
}

impl Coupling {
    /// The in-process input delay (none in a co-simulation).
    pub fn input_delay(&self) -> usize {
        match self {
            Coupling::InProcess { input_delay } => *input_delay,
            Coupling::Cosim { .. } => 0,
        }
    }
}

/// The plant FMUs of one command's runs: the one a scenario names, or esaa's plant FMU,
/// packaged once per array size into a temporary folder that goes with this value.
pub struct Fmus {
    work: tempfile::TempDir,
    packaged: std::sync::Mutex<std::collections::BTreeMap<usize, PathBuf>>,
}

impl Fmus {
    pub fn new(work: tempfile::TempDir) -> Self {
        Self {
            work,
            packaged: Default::default(),
        }
    }

    /// The FMU `s` runs: its `[fmu] path`, or esaa's plant FMU for its array size (packaged
    /// now if no run of that size has needed it yet).
    pub fn for_scenario(&self, s: &Scenario) -> Result<PathBuf, Failure> {
        if !s.fmu.path.is_empty() {
            return Ok(PathBuf::from(&s.fmu.path));
        }
        let n = s.plant.actuators;
        let mut packaged = self.packaged.lock().unwrap_or_else(|p| p.into_inner());
        if let Some(path) = packaged.get(&n) {
            return Ok(path.clone());
        }
        let dir = self.work.path().join(format!("n{n}"));
        std::fs::create_dir_all(&dir)
            .map_err(|e| Failure::Failed(format!("{}: {e}", dir.display())))?;
        let out = dir.join("esaa_plant.fmu");
        let lib =
            esaa_fmu_package::plant_library(None).map_err(|e| Failure::Failed(e.to_string()))?;
        esaa_fmu_package::plant(n)
            .and_then(|p| p.write_packed(&lib, &out, esaa_fmu_package::Packing::Stored))
            .map_err(|e| Failure::Failed(e.to_string()))?;
        packaged.insert(n, out.clone());
        Ok(out)
    }
}

/// What a command that runs its scenarios one at a time holds open: for co-simulation one
/// session and one controller child (unless the user named the network, capacity 1) and the
/// packaged FMUs; nothing in process.
pub struct Runs {
    cosim: Option<(Box<Master>, CosimOptions, Fmus)>,
    input_delay: usize,
}

impl Runs {
    /// Opens what `coupling` needs; a co-simulation without a named network starts one
    /// controller child as `children` says (its count and capacity are set to 1 here).
    pub fn open(coupling: &Coupling, children: &Children) -> Result<Self, Failure> {
        let Coupling::Cosim {
            network,
            timeouts,
            controller,
        } = coupling
        else {
            return Ok(Self {
                cosim: None,
                input_delay: coupling.input_delay(),
            });
        };
        let options = CosimOptions {
            timeouts: *timeouts,
            controller: controller.clone(),
            progress: true,
        };
        let work = tempfile::Builder::new()
            .prefix(&temp_prefix("run"))
            .tempdir()
            .map_err(|e| Failure::Failed(format!("temporary folder: {e}")))?;
        let one = Children {
            count: 1,
            capacity: 1,
            ..children.clone()
        };
        let master = Master::open(network, &one)?;
        Ok(Self {
            cosim: Some((Box::new(master), options, Fmus::new(work))),
            input_delay: 0,
        })
    }

    pub fn run(&self, s: &Scenario) -> Result<(Report, Outcome), Failure> {
        match &self.cosim {
            None => {
                if let Some(e) = esaa_cosim::run::in_process_refusal(s) {
                    return Err(Failure::BadInput(e));
                }
                // A scenario that validates but cannot be planned: a failed run, as remotely.
                esaa_cosim::run::run_in_process_delayed(s, self.input_delay)
                    .map_err(|e| Failure::Failed(format!("cannot plan: {e}")))
            }
            Some((master, options, fmus)) => master.run(s, &fmus.for_scenario(s)?, options),
        }
    }
}

/// The prefix of this process's temporary folders (`esaa-run-<pid>-...`): the interrupt handler
/// finds them by it, whichever crate made them (the importer's are `esaa-fmu-<pid>-`).
pub fn temp_prefix(kind: &str) -> String {
    format!("esaa-{kind}-{}-", std::process::id())
}
