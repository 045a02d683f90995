//! `esaa`: run scenarios, reproduce the paper, inspect Phase 1.

mod args;
mod link;
mod replay;

use args::{ControllerArgs, Exit, NetworkArgs, BAD_INPUT, RUN_FAILED};
use clap::{Parser, Subcommand};
use esaa_cosim::run::{self, Report};
use esaa_cosim::scenario::{paper_case, PAPER_CASES};
use esaa_cosim::Scenario;
use esaa_experiment::results::RunError;
use esaa_experiment::{claims, folder, results, sweep};
use esaa_fmu_package::Fmi;
use esaa_master::{Coupling, Runs};
use link::LinkArgs;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "esaa",
    version,
    about = "Control of an electromagnetic soft actuator array"
)]
struct Cli {
    #[command(subcommand)]
    action: Action,
}

#[derive(Subcommand)]
enum Action {
    /// Run one scenario file as a co-simulation (plant FMU here, controller peer over Zenoh);
    /// writes trace.csv, metrics.json and plots.
    Run {
        file: PathBuf,
        /// Output folder [default: results/<scenario name>].
        #[arg(long)]
        out: Option<PathBuf>,
        #[command(flatten)]
        link: LinkArgs,
        /// With --in-process: each command reaches the plant this many steps late (1: what the
        /// plant gets beside the controller FMU under a Jacobi master such as libcosim).
        #[arg(long, value_name = "STEPS", default_value_t = 0, requires = "in_process",
              value_parser = clap::value_parser!(u32).range(0..=1000))]
        input_delay: u32,
    },
    /// Reproduce the paper's five cases; writes one folder per case and summary.json. With
    /// --seeds N, each case over noise seeds 1..=N as a sweep: every metric as mean ± 95% CI and
    /// each of the paper's claims as a paired test over seeds.
    Paper {
        #[arg(long, default_value = "results")]
        out: PathBuf,
        /// Noise seeds per case (1: the cases as their files give them).
        #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..=1000))]
        seeds: u64,
        #[command(flatten)]
        sweep: SweepArgs,
        #[command(flatten)]
        link: LinkArgs,
    },
    /// Run a sweep file: a base scenario over axes (seeds, any scenario field) as concurrent
    /// co-simulations; resumable; writes runs/, sweep.csv, summary.json and plots/.
    Sweep {
        file: PathBuf,
        /// Output folder [default: results/<sweep file name>]; a rerun into it resumes.
        #[arg(long)]
        out: Option<PathBuf>,
        #[command(flatten)]
        sweep: SweepArgs,
        #[command(flatten)]
        link: LinkArgs,
    },
    /// A zenoh router for masters and controllers on several machines: forwards between the
    /// peers connected to it, under the access control of its --zenoh-config
    /// (docs/secure/router.json5). Runs until killed.
    Router {
        #[command(flatten)]
        network: NetworkArgs,
    },
    /// Serve as the controller peer (the same as the esaa-controller binary).
    Controller {
        #[command(flatten)]
        args: ControllerArgs,
    },
    /// Package the plant (or, with --controller, the controller) as an FMI 2.0 (or, with --fmi
    /// 3, 3.0) Co-Simulation FMU from its library (beside this binary, $ESAA_PLANT_LIBRARY /
    /// $ESAA_CONTROLLER_LIBRARY or --binary).
    Fmu {
        /// Number of actuators n of the FMU [default: 10; with --controller, the scenario's].
        #[arg(long)]
        actuators: Option<usize>,
        /// The controller FMU (docs/controller-fmu.md) instead of the plant's.
        #[arg(long)]
        controller: bool,
        /// With --controller: the scenario packaged as the `scenario` parameter's start value,
        /// a file or an embedded paper case [default: paper-case4].
        #[arg(long, requires = "controller")]
        scenario: Option<PathBuf>,
        /// With --controller: a start value of a String parameter, NAME=VALUE (repeatable), e.g.
        /// --set endpoint=tls/host:7447 for masters that cannot set Strings.
        #[arg(long = "set", value_name = "NAME=VALUE", requires = "controller")]
        set: Vec<String>,
        /// With --controller: the package's modelIdentifier and library name [default:
        /// esaa_control]; give packages of different scenarios their own for masters that cache
        /// FMUs by identifier (FMI++).
        #[arg(long, value_name = "NAME", requires = "controller")]
        identifier: Option<String>,
        /// [default: esaa_plant.fmu, with --controller esaa_controller.fmu]
        #[arg(long)]
        out: Option<PathBuf>,
        /// The library to package [default: $ESAA_PLANT_LIBRARY (with --controller
        /// $ESAA_CONTROLLER_LIBRARY), else libesaa_plant.so (libesaa_control.so) beside this
        /// binary].
        #[arg(long)]
        binary: Option<PathBuf>,
        /// Write only modelDescription.xml to this file (e.g. the committed
        /// modelDescription/modelDescription.xml), no FMU.
        #[arg(long)]
        description: Option<PathBuf>,
        /// The FMI version: 2 (FMI 2.0) or 3 (FMI 3.0, its arrays as arrays; the library is
        /// libesaa_plant3.so, libesaa_control3.so, or $ESAA_PLANT3_LIBRARY,
        /// $ESAA_CONTROLLER3_LIBRARY) [default: esaa_plant_fmi3.fmu, esaa_controller_fmi3.fmu].
        #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u8).range(2..=3))]
        fmi: u8,
    },
    /// Step the plant alone through a force schedule (CSV time,u[1..n]); prints
    /// time,y,y_true,T[1..n] every DT and at each schedule change.
    Replay {
        schedule: PathBuf,
        /// Plant parameter, as in a scenario's [plant] section (repeatable): --set noise=false.
        #[arg(long = "set")]
        set: Vec<String>,
        #[arg(long, default_value_t = 1e-3)]
        dt: f64,
        #[arg(long)]
        stop: f64,
        /// Output CSV [default: stdout].
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Simulate any FMI 2.0 or 3.0 Co-Simulation FMU alone at a fixed communication step: CSV
    /// of time, every output and the variables --record names, in fmpy's columns (an FMI 3.0
    /// array in one column of space-separated values), at every communication point.
    Simulate {
        fmu: PathBuf,
        /// Stop time [default: the FMU's DefaultExperiment, else start + 1 s].
        #[arg(long)]
        stop: Option<f64>,
        /// Communication step [default: the FMU's DefaultExperiment, else a 500th of the run].
        #[arg(long)]
        step: Option<f64>,
        /// A start value set before initialisation, NAME=VALUE (repeatable).
        #[arg(long = "set", value_name = "NAME=VALUE")]
        set: Vec<String>,
        /// A variable recorded besides the outputs (repeatable; an FMI 3.0 array by its name).
        #[arg(long, value_name = "NAME")]
        record: Vec<String>,
        /// Wall-time budget in seconds, checked between steps; past it the simulation fails
        /// (exit 1) and nothing is written [default: 600].
        #[arg(long, value_name = "SECONDS")]
        timeout: Option<f64>,
        /// A library loaded with its symbols global before the FMU's binary (repeatable):
        /// libpython3.X.so for a pythonfmu FMU, as a scenario's fmu.preload.
        #[arg(long, value_name = "LIBRARY")]
        preload: Vec<PathBuf>,
        /// Output CSV [default: stdout].
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// What full actuation does in expectation, computed from the exact mean and covariance of
    /// the sampled loop from rest (docs/thermal.md): each actuator's expected peak
    /// temperature and the expected MSE of the true output, for the scenario's uniform R or
    /// the force weights given.
    Predict {
        file: PathBuf,
        /// The force weights R_1,..,R_n (R = diag) [default: the scenario's R for every force].
        #[arg(long, value_delimiter = ',', value_name = "R1,..,Rn")]
        weights: Option<Vec<f64>>,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Phase 1 of the plan a run makes: the greedy sets, their costs and K*. The whole plan is
    /// made and certified as `run` makes it, so phase1 refuses exactly what run refuses.
    Phase1 {
        file: PathBuf,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
}

/// Overrides of a sweep file's [run] settings.
#[derive(Clone, Debug, clap::Args)]
struct SweepArgs {
    /// Co-simulations in flight [sweep file's run.in_flight, else 8].
    #[arg(long)]
    in_flight: Option<usize>,
    /// Attempts beyond the first for a failed run [run.retries, else 2].
    #[arg(long)]
    retries: Option<u32>,
    /// Local controller processes, without a network given [run.controllers, else 2].
    #[arg(long)]
    controllers: Option<usize>,
    /// Run only the K-th of N shares of the runs (every N-th from the K-th), e.g. one per job of
    /// a Slurm array, each into its own --out; --merge brings the shares together.
    #[arg(long, value_name = "K/N", conflicts_with = "merge")]
    shard: Option<sweep::Shard>,
    /// Run nothing: bring the finished runs of these folders (shards' --out) into --out by run
    /// identity, then write the tables, front and plots (repeatable).
    #[arg(long, value_name = "DIR")]
    merge: Vec<PathBuf>,
}

impl SweepArgs {
    /// The options given, checked under their own names before they override a file's.
    fn check(&self) -> Result<(), sweep::BadSetting> {
        let d = sweep::Settings::default();
        sweep::Settings {
            in_flight: self.in_flight.unwrap_or(d.in_flight),
            retries: self.retries.unwrap_or(d.retries),
            controllers: self.controllers.unwrap_or(d.controllers),
        }
        .validate_as(|name| format!("--{}", name.replace('_', "-")))
    }

    /// The runs this invocation is about: a shard's, or all of them.
    fn share(&self, plan: sweep::Sweep) -> sweep::Sweep {
        match self.shard {
            Some(shard) => plan.shard(shard),
            None => plan,
        }
    }

    fn over(&self, mut s: sweep::Settings) -> sweep::Settings {
        s.in_flight = self.in_flight.unwrap_or(s.in_flight);
        s.retries = self.retries.unwrap_or(s.retries);
        s.controllers = self.controllers.unwrap_or(s.controllers);
        s
    }
}

fn main() -> ExitCode {
    let action = Cli::parse().action;
    if let Action::Controller { args } = &action {
        args.init_log();
    } else {
        // Warnings of the FMI importer (an FMU's fmi2Warning) and the like, and where the master
        // listens; RUST_LOG overrides.
        env_logger::Builder::from_env(
            env_logger::Env::default().default_filter_or("warn,esaa_master=info"),
        )
        .format_timestamp(None)
        .init();
    }
    folder::on_interrupt();
    // Before any thread starts: commands that step one run at a time get zenoh's I/O on one
    // thread; a controller by its capacity.
    match &action {
        Action::Run { .. } | Action::Paper { seeds: 1, .. } => {
            esaa_link::transport::one_io_thread()
        }
        Action::Controller { args } => esaa_service::prepare_process(args.capacity, args.child),
        _ => {}
    }
    match action {
        Action::Run {
            file,
            out,
            link,
            input_delay,
        } => run_file(&file, out, &link, input_delay as usize),
        Action::Paper {
            out,
            seeds: 1,
            link,
            ..
        } => match link::children(1, 1).and_then(|c| Runs::open(&link.coupling(), &c)) {
            Ok(link) => paper(&link, &out),
            Err(e) => fail(e.code(), &e),
        },
        Action::Paper {
            out,
            seeds,
            sweep,
            link,
        } => paper_seeds(seeds, &sweep, &out, &link),
        Action::Sweep {
            file,
            out,
            sweep,
            link,
        } => sweep_file(&file, out, &sweep, &link),
        Action::Router { network } => router(&network),
        Action::Controller { args } => match args.serve() {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => fail(e.code(), &e),
        },
        Action::Phase1 { file, json } => phase1(&file, json),
        Action::Predict {
            file,
            weights,
            json,
        } => predict(&file, weights, json),
        Action::Fmu {
            actuators,
            controller,
            scenario,
            set,
            identifier,
            out,
            binary,
            description,
            fmi,
        } => {
            let fmi = if fmi == 3 { Fmi::V3 } else { Fmi::V2 };
            let package = if controller {
                controller_package(
                    scenario.as_deref(),
                    actuators,
                    &set,
                    identifier.as_deref(),
                    fmi,
                )
            } else {
                esaa_fmu_package::plant_as(actuators.unwrap_or(10), fmi).map_err(|e| e.to_string())
            };
            match package {
                Ok(p) => fmu(
                    &p,
                    out.as_deref(),
                    binary.as_deref(),
                    description.as_deref(),
                ),
                Err(e) => fail(BAD_INPUT, &e),
            }
        }
        Action::Simulate {
            fmu,
            stop,
            step,
            set,
            record,
            timeout,
            preload,
            out,
        } => simulate(
            &fmu,
            (stop, step, timeout),
            &set,
            (record, &preload),
            out.as_deref(),
        ),
        Action::Replay {
            schedule,
            set,
            dt,
            stop,
            out,
        } => replay(&schedule, &set, dt, stop, out.as_deref()),
    }
}

/// `esaa run FILE`: the scenario's results into `out` (default results/NAME).
fn run_file(file: &Path, out: Option<PathBuf>, link: &LinkArgs, input_delay: usize) -> ExitCode {
    let s = match Scenario::load(file) {
        Ok(s) => s,
        Err(e) => return fail(BAD_INPUT, &e),
    };
    let dir = out.unwrap_or_else(|| Path::new("results").join(&s.name));
    // The network cannot be reached (or a controller started): the run failed.
    let coupling = match link.coupling() {
        Coupling::InProcess { .. } => Coupling::InProcess { input_delay },
        cosim => cosim,
    };
    let link = match link::children(1, 1).and_then(|c| Runs::open(&coupling, &c)) {
        Ok(l) => l,
        Err(e) => return fail(e.code(), &e),
    };
    match run_one(&link, &s, file, &dir) {
        Ok(r) => {
            print_table(&[r]);
            ExitCode::SUCCESS
        }
        Err(code) => code,
    }
}

/// `esaa paper --seeds N`: the five cases over seeds as a sweep, then the claims.
fn paper_seeds(seeds: u64, sweep: &SweepArgs, out: &Path, link: &LinkArgs) -> ExitCode {
    if let Err(e) = sweep.check() {
        return fail(BAD_INPUT, &e);
    }
    let plan = sweep.share(sweep::Sweep::paper(
        seeds,
        sweep.over(sweep::Settings::default()),
    ));
    match run_sweep(&plan, out, sweep, link) {
        // A share of the runs makes no claims: the merged sweep does.
        Ok(_) if sweep.shard.is_some() => ExitCode::SUCCESS,
        // The claims are the command's result: one not written is a failure.
        Ok(runs) => {
            let (shown, written) = claims::report(&plan, out, &runs);
            print!("{shown}");
            match written {
                Ok(()) => ExitCode::SUCCESS,
                Err(e) => fail(RUN_FAILED, &e.to_string()),
            }
        }
        Err(code) => code,
    }
}

/// `esaa sweep FILE`: its runs into `out` (default results/FILE-STEM).
fn sweep_file(file: &Path, out: Option<PathBuf>, sweep: &SweepArgs, link: &LinkArgs) -> ExitCode {
    if let Err(e) = sweep.check() {
        return fail(BAD_INPUT, &e);
    }
    let mut plan = match sweep::Sweep::load(file) {
        Ok(p) => p,
        Err(e) => return fail(BAD_INPUT, &e),
    };
    plan.settings = sweep.over(plan.settings);
    let plan = sweep.share(plan);
    let out = out.unwrap_or_else(|| {
        let stem = file
            .file_stem()
            .map_or("sweep".into(), |s| s.to_string_lossy());
        Path::new("results").join(stem.as_ref())
    });
    match run_sweep(&plan, &out, sweep, link) {
        Ok(_) => ExitCode::SUCCESS,
        Err(code) => code,
    }
}

/// `esaa router`: serves until killed.
fn router(network: &NetworkArgs) -> ExitCode {
    match esaa_link::transport::open_router(&network.settings()) {
        Ok(session) => {
            // The endpoints as bound: a listener on port 0 is reached through these.
            let at = esaa_link::transport::listening(&session).join(" ");
            eprintln!("esaa router: listening on {at}");
            loop {
                std::thread::park();
            }
        }
        Err(e) => fail(e.code(), &e),
    }
}

/// The controller FMU of `scenario` (a file or an embedded paper case), with its array resized
/// to `actuators` if given.
fn controller_package(
    scenario: Option<&Path>,
    actuators: Option<usize>,
    set: &[String],
    identifier: Option<&str>,
    fmi: Fmi,
) -> Result<esaa_fmu_package::Package, String> {
    let mut parameters = std::collections::BTreeMap::new();
    for s in set {
        let Some((name, value)) = s.split_once('=') else {
            return Err(format!("--set {s}: NAME=VALUE expected"));
        };
        parameters.insert(name.to_string(), value.to_string());
    }
    let name = scenario.unwrap_or(Path::new("paper-case4"));
    let embedded = PAPER_CASES.iter().position(|(n, _)| Path::new(n) == name);
    let mut s = match embedded {
        Some(i) => paper_case(i),
        None => Scenario::load(name).map_err(|e| e.to_string())?,
    };
    if let Some(n) = actuators {
        s.plant.actuators = n;
        s.validate()
            .map_err(|e| format!("{} with --actuators {n}: {e}", name.display()))?;
    }
    esaa_fmu_package::controller_as(&s, parameters, identifier, fmi).map_err(|e| e.to_string())
}

fn fmu(
    package: &esaa_fmu_package::Package,
    out: Option<&Path>,
    binary: Option<&Path>,
    description: Option<&Path>,
) -> ExitCode {
    use esaa_fmu_package::PackageError;
    if let Some(file) = description {
        return match folder::write_atomic(file, package.description.as_bytes()) {
            Ok(()) => {
                eprintln!("wrote {}", file.display());
                ExitCode::SUCCESS
            }
            Err(e) => fail(io_code(&e), &e),
        };
    }
    let out = out.unwrap_or(Path::new(package.file));
    let result = package
        .library(binary)
        .and_then(|lib| package.write(&lib, out));
    match result {
        Ok(()) => {
            eprintln!(
                "wrote {} ({} actuators, GUID {})",
                out.display(),
                package.actuators,
                package.guid
            );
            ExitCode::SUCCESS
        }
        Err(
            e @ (PackageError::Actuators(_)
            | PackageError::NoSuchLibrary(_)
            | PackageError::NotALibrary { .. }
            | PackageError::NotAFile(_)),
        ) => fail(BAD_INPUT, &e),
        Err(e) => fail(RUN_FAILED, &e),
    }
}

/// `esaa simulate FMU`: the FMU alone, its outputs as CSV (to `out`, written whole or not at
/// all, else stdout). A bad option, archive or start value is bad input; the FMU failing a
/// call once it runs is a failed run.
fn simulate(
    path: &Path,
    (stop, step, timeout): (Option<f64>, Option<f64>, Option<f64>),
    set: &[String],
    (record, preload): (Vec<String>, &[PathBuf]),
    out: Option<&Path>,
) -> ExitCode {
    use esaa_cosim::scenario::limits::MAX_PRELOAD;
    use esaa_fmi::simulate::{Options, SimulateError};
    if preload.len() > MAX_PRELOAD {
        return fail(
            BAD_INPUT,
            &format!("--preload: at most {MAX_PRELOAD} libraries"),
        );
    }
    let mut pairs = Vec::new();
    for s in set {
        match s.split_once('=') {
            Some((name, value)) if !name.is_empty() => pairs.push((name.into(), value.into())),
            _ => return fail(BAD_INPUT, &format!("--set {s}: NAME=VALUE")),
        }
    }
    let timeout = match timeout.map(std::time::Duration::try_from_secs_f64) {
        None => None,
        Some(Ok(d)) if !d.is_zero() => Some(d),
        Some(_) => {
            return fail(
                BAD_INPUT,
                &format!(
                    "--timeout {}: seconds, finite and > 0",
                    timeout.unwrap_or_default()
                ),
            )
        }
    };
    let options = Options {
        stop,
        step,
        set: pairs,
        record,
        timeout,
    };
    watchdog(
        path,
        out,
        timeout.unwrap_or(esaa_fmi::simulate::DEFAULT_TIMEOUT),
    );
    if let Some(out) = out {
        if let Err(e) = folder::check_output(out) {
            return fail(io_code(&e), &e);
        }
    }
    // Loaded before the FMU's binary, dropped after it (declared first).
    let mut _preloaded = Vec::with_capacity(preload.len());
    for lib in preload {
        match esaa_fmi::library::preload(lib) {
            Ok(l) => _preloaded.push(l),
            Err(e) => return fail(BAD_INPUT, &format!("--preload {}: {e}", lib.display())),
        }
    }
    let fmu = match esaa_fmi::Fmu::open(path) {
        Ok(f) => f,
        Err(e) => return fail(BAD_INPUT, &e),
    };
    let bar = indicatif::ProgressBar::new(1000);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "simulate [{bar:30}] {percent}% {elapsed} elapsed, ETA {eta}",
        )
        .expect("a valid template")
        .progress_chars("=> "),
    );
    let mut progress = |f: f64| bar.set_position((f * 1000.0) as u64);
    let mut skipped = Vec::new();
    let mut ended = None;
    let mut run = |w: &mut dyn std::io::Write| {
        esaa_fmi::simulate::simulate(&fmu, &options, w, &mut progress, &mut skipped)
            .map(|(_, at)| ended = at)
    };
    let result = match out {
        Some(file) => folder::write_atomic_with(file, |w| run(w)),
        None => {
            let stdout = std::io::stdout();
            let mut w = std::io::BufWriter::new(stdout.lock());
            run(&mut w).and_then(|()| Ok(std::io::Write::flush(&mut w)?))
        }
    };
    bar.finish_and_clear();
    let at = |e: &dyn std::fmt::Display| format!("{}: {e}", path.display());
    if !skipped.is_empty() {
        eprintln!(
            "not recorded (fmpy records no variable of these types either): {}",
            skipped.join(", ")
        );
    }
    match result {
        Ok(()) => {
            if let Some(t) = ended {
                eprintln!("the FMU ended the simulation at t = {t}");
            }
            if let Some(file) = out {
                eprintln!("wrote {}", file.display());
            }
            ExitCode::SUCCESS
        }
        Err(e @ SimulateError::Input(_)) => fail(BAD_INPUT, &at(&e)),
        // Refused before it ran (instantiation, start values, initialisation): the FMU or the
        // values given are at fault, not a run.
        Err(e @ SimulateError::Fmu { at: None, .. }) => {
            let text = e.to_string();
            let hint = if esaa_fmi::library::wants_libpython(&text) {
                " (a pythonfmu FMU: --preload <path of libpython3.X.so>)"
            } else {
                ""
            };
            fail(BAD_INPUT, &at(&format!("{text}{hint}")))
        }
        Err(SimulateError::Io(e)) => fail(io_code(&e), &e),
        Err(e) => fail(RUN_FAILED, &at(&e)),
    }
}

/// The budget is checked between steps; a step that never returns is stopped here, a few
/// seconds past it: the process exits 1 (the FMU's call cannot be interrupted), its partial
/// output removed.
fn watchdog(fmu: &Path, out: Option<&Path>, budget: std::time::Duration) {
    const GRACE: std::time::Duration = std::time::Duration::from_secs(5);
    let (fmu, out) = (fmu.to_path_buf(), out.map(Path::to_path_buf));
    std::thread::spawn(move || {
        std::thread::sleep(budget + GRACE);
        if let Some(out) = out {
            let name = out.file_name().unwrap_or_default().to_string_lossy();
            let partial = format!(".{name}.partial-{}-", std::process::id());
            let dir = out.parent().filter(|d| !d.as_os_str().is_empty());
            let dir = dir.unwrap_or(Path::new("."));
            for entry in std::fs::read_dir(dir).into_iter().flatten().flatten() {
                if entry.file_name().to_string_lossy().starts_with(&partial) {
                    let _ = std::fs::remove_file(entry.path());
                }
            }
        }
        eprintln!(
            "esaa: error: {}: a step ran past the wall-time budget of {budget:?} and has not returned; stopped, nothing written (raise --timeout)",
            fmu.display()
        );
        std::process::exit(RUN_FAILED.into());
    });
}

fn replay(schedule: &Path, set: &[String], dt: f64, stop: f64, out: Option<&Path>) -> ExitCode {
    if !(dt.is_finite() && dt > 0.0 && stop.is_finite() && stop > 0.0) {
        return fail(
            BAD_INPUT,
            &format!("--dt {dt} and --stop {stop} must be finite and > 0"),
        );
    }
    if stop / dt > replay::MAX_POINTS {
        return fail(
            BAD_INPUT,
            &format!(
                "--stop / --dt = {:.3e} points, at most {:e}",
                stop / dt,
                replay::MAX_POINTS
            ),
        );
    }
    let params = match replay::params_from(set) {
        Ok(p) => p,
        Err(e) => return fail(BAD_INPUT, &e),
    };
    let rows = match replay::read_schedule(schedule, params.actuators) {
        Ok(r) => r,
        Err(e) => return fail(BAD_INPUT, &e),
    };
    let failed = |e: &dyn std::fmt::Display| fail(RUN_FAILED, e);
    match out {
        // Into a file beside the target, renamed once whole: a failed replay keeps what was there.
        Some(file) => {
            // Refused before the replay runs: what is there is not a regular file.
            if let Err(e) = folder::check_output(file) {
                return fail(io_code(&e), &e);
            }
            let written =
                folder::write_atomic_with(file, |w| replay::replay(params, &rows, dt, stop, w));
            if let Err(e) = written {
                return failed(&format!("{}: {e}", file.display()));
            }
            ExitCode::SUCCESS
        }
        None => {
            let stdout = std::io::stdout();
            let mut w = std::io::BufWriter::new(stdout.lock());
            match replay::replay(params, &rows, dt, stop, &mut w)
                .and_then(|()| Ok(std::io::Write::flush(&mut w)?))
            {
                Ok(()) => ExitCode::SUCCESS,
                Err(e) => failed(&e),
            }
        }
    }
}

fn fail(code: u8, e: &dyn std::fmt::Display) -> ExitCode {
    eprintln!("esaa: error: {e}");
    ExitCode::from(code)
}

/// Runs, writes results (also after a failure: the trace so far is kept), returns the report.
/// `origin` is the scenario's file, which every message names.
fn run_one(link: &Runs, s: &Scenario, origin: &Path, dir: &Path) -> Result<Report, ExitCode> {
    match results::run_into(dir, s, |s| link.run(s)) {
        Ok((report, _)) => {
            eprintln!("{}: results in {}", s.name, dir.display());
            Ok(report)
        }
        Err(RunError::Folder(e)) => Err(fail(io_code(&e), &e)),
        Err(RunError::Run(e)) => Err(fail(e.code(), &format!("{}: {e}", origin.display()))),
        Err(e @ (RunError::Write(_) | RunError::Failed { .. })) => Err(fail(RUN_FAILED, &e)),
    }
}

/// The exit code of an I/O error: 2 for a path esaa refuses to write, 1 otherwise.
fn io_code(e: &std::io::Error) -> u8 {
    if folder::is_refused(e) {
        BAD_INPUT
    } else {
        RUN_FAILED
    }
}

fn paper(link: &Runs, out: &Path) -> ExitCode {
    if let Err(e) = folder::real_dir(out) {
        return fail(io_code(&e), &e);
    }
    let mut reports = Vec::new();
    for (i, (name, _)) in PAPER_CASES.iter().enumerate() {
        let s = paper_case(i);
        let origin = PathBuf::from(format!("scenarios/{name}.toml"));
        match run_one(link, &s, &origin, &out.join(name)) {
            Ok(r) => reports.push(r),
            Err(code) => return code,
        }
    }
    let summary = serde_json::to_string_pretty(&reports).expect("reports serialise") + "\n";
    if let Err(e) = folder::write_atomic(&out.join("summary.json"), summary.as_bytes()) {
        return fail(io_code(&e), &e);
    }
    print_table(&reports);
    eprintln!("summary in {}", out.join("summary.json").display());
    ExitCode::SUCCESS
}

/// Runs a sweep's unfinished runs (with `--merge`, brings them from the shares' folders) and
/// writes its tables and plots; a run that failed every attempt, or is missing from every
/// share, makes it fail (exit 1) after the tables are written.
/// Returns the runs' metrics (as [`sweep::report`]).
fn run_sweep(
    plan: &sweep::Sweep,
    out: &Path,
    args: &SweepArgs,
    link: &LinkArgs,
) -> Result<Vec<Option<sweep::Metrics>>, ExitCode> {
    if let Err(e) = plan.settings.validate() {
        return Err(fail(BAD_INPUT, &e));
    }
    let unfinished = if args.merge.is_empty() {
        let done = match sweep::execute(plan, out, &link.coupling(), &link::children) {
            Ok(d) => d,
            Err(e) => return Err(fail(e.code(), &e)),
        };
        eprintln!(
            "sweep: {} runs: {} finished before, {} ran now, {} failed; results in {}",
            plan.jobs.len(),
            done.skipped,
            done.ran,
            done.failed.len(),
            out.display()
        );
        let ids: Vec<String> = done.failed.into_iter().map(|(id, _)| id).collect();
        (!ids.is_empty()).then(|| {
            format!(
                "runs {} failed; rerun the same command to retry them",
                ids.join(", ")
            )
        })
    } else {
        let merged = match sweep::merge(plan, out, &args.merge) {
            Ok(m) => m,
            Err(e) => return Err(fail(e.code(), &e)),
        };
        eprintln!(
            "sweep: {} runs: {} finished before, {} taken from {} folders, {} missing; results in {}",
            plan.jobs.len(),
            merged.kept,
            merged.taken,
            args.merge.len(),
            merged.missing.len(),
            out.display()
        );
        (!merged.missing.is_empty()).then(|| {
            format!(
                "runs {} are finished in none of the folders merged",
                merged.missing.join(", ")
            )
        })
    };
    let runs = match sweep::report(plan, out) {
        Ok(runs) => runs,
        Err(e) => return Err(fail(RUN_FAILED, &e)),
    };
    match unfinished {
        Some(why) => Err(fail(RUN_FAILED, &why)),
        None => Ok(runs),
    }
}

fn print_table(reports: &[Report]) {
    println!(
        "{:<12} {:>3} {:>7} {:>12} {:>12} {:>9} {:>9} {:>8}",
        "case", "K*", "pinned", "MSE est cm2", "MSE true cm2", "peak T", "mean T", "u rms"
    );
    for r in reports {
        println!(
            "{:<12} {:>3} {:>7} {:>12.5} {:>12.5} {:>9.4} {:>9.4} {:>8.4}",
            r.scenario,
            r.plan.kstar,
            if r.plan.kstar_pinned { "yes" } else { "no" },
            r.metrics.mse_est_cm2,
            r.metrics.mse_true_cm2,
            r.metrics.peak_temperature,
            r.metrics.mean_temperature,
            r.metrics.u_rms
        );
    }
}

fn predict(file: &Path, weights: Option<Vec<f64>>, json: bool) -> ExitCode {
    let s = match Scenario::load(file) {
        Ok(s) => s,
        Err(e) => return fail(BAD_INPUT, &e),
    };
    let n = s.plant.actuators;
    let weights = weights.unwrap_or_else(|| vec![s.controller.r; n]);
    let Some(predicted) = run::predict_full_actuation(&s, &weights) else {
        return fail(
            BAD_INPUT,
            &format!(
                "{}: fmu.path: the prediction is of esaa's own plant, not of an [fmu] one",
                file.display()
            ),
        );
    };
    match predicted {
        Ok(p) => {
            if json {
                let out = serde_json::json!({
                    "weights": weights,
                    "peak": p.peak,
                    "mse_true_cm2": p.mse,
                    "stationary_from_step": p.stationary_from,
                });
                println!("{out}");
            } else {
                println!("{:>3} {:>10} {:>12}", "i", "R_i", "peak E[T_i]");
                for (i, (r, t)) in weights.iter().zip(&p.peak).enumerate() {
                    println!("{:>3} {:>10.4} {:>12.5}", i + 1, r, t);
                }
                println!("expected MSE of the true output: {:.6e} cm2", p.mse);
            }
            ExitCode::SUCCESS
        }
        Err(e) if e.is_bad_input() => fail(BAD_INPUT, &format!("--{e}")),
        Err(e) => fail(
            RUN_FAILED,
            &format!("{}: cannot predict: {e}", file.display()),
        ),
    }
}

fn phase1(file: &Path, json: bool) -> ExitCode {
    let s = match Scenario::load(file) {
        Ok(s) => s,
        Err(e) => return fail(BAD_INPUT, &e),
    };
    // The plant a run would load, checked as the run checks it.
    if let Err(e) = esaa_master::check_plant(&s) {
        return fail(e.code(), &format!("{}: {e}", file.display()));
    }
    match run::phase1(&s) {
        Ok(report) => {
            if json {
                println!("{}", serde_json::to_string(&report).expect("serialises"));
            } else {
                println!("{:>3} {:>14} {:>14}  set", "k", "J*(G)", "J_k");
                for st in &report.steps {
                    println!(
                        "{:>3} {:>14.6} {:>14.6}  {:?}",
                        st.k, st.performance, st.total, st.set
                    );
                }
                if let Some(f) = report.floor {
                    let next = report.steps.len() + 1;
                    println!("stopped: every k >= {next} has J*(G) >= {f:.6} (proven), too much");
                }
                println!("K* = {}", report.kstar);
            }
            ExitCode::SUCCESS
        }
        Err(e) => fail(RUN_FAILED, &format!("{}: cannot plan: {e}", file.display())),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two arguments sharing one id are not caught by clap in a release build: the value of
    /// one goes to the other's parser.
    #[test]
    fn controller_and_its_timeout_are_two_options() {
        let cli = Cli::try_parse_from([
            "esaa",
            "run",
            "x.toml",
            "--controller",
            "nobody",
            "--controller-timeout",
            "3",
        ])
        .unwrap_or_else(|e| panic!("{e}"));
        let Action::Run { link, .. } = cli.action else {
            panic!("not a run");
        };
        assert_eq!(link.controller.as_deref(), Some("nobody"));
        assert_eq!(link.timeouts.controller, 3.0);
    }
}
