//! `esaa`: run scenarios, reproduce the paper, inspect Phase 1.

use clap::{Parser, Subcommand};
use esaa_bridge::experiment::{self, one_based, Phase1Report, Report};
use esaa_bridge::scenario::{paper_case, PAPER_CASES};
use esaa_bridge::Scenario;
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
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run one scenario file; writes trace.csv, metrics.json and plots.
    Run {
        file: PathBuf,
        /// Output folder [default: results/<scenario name>].
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Reproduce the paper's five cases; writes one folder per case and summary.json.
    Paper {
        #[arg(long, default_value = "results")]
        out: PathBuf,
    },
    /// Package the plant as an FMI 2.0 Co-Simulation FMU (builds the plant library if needed).
    Fmu {
        /// Number of actuators n of the FMU.
        #[arg(long, default_value_t = 10)]
        actuators: usize,
        #[arg(long, default_value = "esaa_plant.fmu")]
        out: PathBuf,
        /// Use this shared library instead of building libesaa_plant.so.
        #[arg(long)]
        binary: Option<PathBuf>,
        /// Write only modelDescription.xml to this file (e.g. the committed
        /// modelDescription/modelDescription.xml), no FMU.
        #[arg(long)]
        description: Option<PathBuf>,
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
    /// Phase 1 only: the greedy sets, their costs and K*.
    Phase1 {
        file: PathBuf,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
}

/// Exit code for input the user must fix (a scenario, a setting).
const BAD_INPUT: u8 = 2;
/// Exit code for a run that started and failed.
const RUN_FAILED: u8 = 1;

fn main() -> ExitCode {
    match Cli::parse().command {
        Command::Run { file, out } => match Scenario::load(&file) {
            Ok(s) => {
                let dir = out.unwrap_or_else(|| Path::new("results").join(&s.name));
                match run_one(&s, &dir) {
                    Ok(r) => {
                        print_table(&[r]);
                        ExitCode::SUCCESS
                    }
                    Err(code) => code,
                }
            }
            Err(e) => fail(BAD_INPUT, &e),
        },
        Command::Paper { out } => paper(&out),
        Command::Phase1 { file, json } => phase1(&file, json),
        Command::Fmu {
            actuators,
            out,
            binary,
            description,
        } => fmu(actuators, &out, binary.as_deref(), description.as_deref()),
        Command::Replay {
            schedule,
            set,
            dt,
            stop,
            out,
        } => replay(&schedule, &set, dt, stop, out.as_deref()),
    }
}

fn fmu(
    actuators: usize,
    out: &Path,
    binary: Option<&Path>,
    description: Option<&Path>,
) -> ExitCode {
    use esaa_bridge::package;
    if let Some(file) = description {
        if !(1..=esaa_plant::variables::MAX_ACTUATORS).contains(&actuators) {
            return fail(BAD_INPUT, &package::PackageError::Actuators(actuators));
        }
        let xml = esaa_plant::description::model_description(actuators);
        return match std::fs::write(file, xml) {
            Ok(()) => {
                eprintln!("wrote {}", file.display());
                ExitCode::SUCCESS
            }
            Err(e) => fail(RUN_FAILED, &format!("{}: {e}", file.display())),
        };
    }
    let result =
        package::plant_binary(binary).and_then(|lib| package::write_fmu(actuators, &lib, out));
    match result {
        Ok(()) => {
            eprintln!(
                "wrote {} ({actuators} actuators, GUID {})",
                out.display(),
                esaa_plant::description::guid(actuators)
            );
            ExitCode::SUCCESS
        }
        Err(e @ package::PackageError::Actuators(_)) => fail(BAD_INPUT, &e),
        Err(e) => fail(RUN_FAILED, &e),
    }
}

fn replay(schedule: &Path, set: &[String], dt: f64, stop: f64, out: Option<&Path>) -> ExitCode {
    use esaa_bridge::replay;
    if !(dt.is_finite() && dt > 0.0 && stop.is_finite() && stop > 0.0) {
        return fail(
            BAD_INPUT,
            &format!("--dt {dt} and --stop {stop} must be finite and > 0"),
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
    let csv = match replay::replay(params, &rows, dt, stop) {
        Ok(c) => c,
        Err(e) => return fail(RUN_FAILED, &e),
    };
    match out {
        Some(file) => match std::fs::write(file, csv) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => fail(RUN_FAILED, &format!("{}: {e}", file.display())),
        },
        None => {
            print!("{csv}");
            ExitCode::SUCCESS
        }
    }
}

fn fail(code: u8, e: &dyn std::fmt::Display) -> ExitCode {
    eprintln!("esaa: error: {e}");
    ExitCode::from(code)
}

/// Runs, writes results (also after a failure: the trace so far is kept), returns the report.
fn run_one(s: &Scenario, dir: &Path) -> Result<Report, ExitCode> {
    let (report, outcome) = match experiment::run_in_process(s) {
        Ok(r) => r,
        Err(e) => return Err(fail(BAD_INPUT, &format!("{}: {e}", s.name))),
    };
    if let Err(e) = experiment::write_results(dir, s, &report, &outcome) {
        return Err(fail(RUN_FAILED, &e));
    }
    if let Some(e) = &outcome.error {
        return Err(fail(
            RUN_FAILED,
            &format!(
                "{}: {e} (trace up to the failure in {})",
                s.name,
                dir.display()
            ),
        ));
    }
    eprintln!("{}: results in {}", s.name, dir.display());
    Ok(report)
}

fn paper(out: &Path) -> ExitCode {
    let mut reports = Vec::new();
    for (i, (name, _)) in PAPER_CASES.iter().enumerate() {
        let s = paper_case(i);
        match run_one(&s, &out.join(name)) {
            Ok(r) => reports.push(r),
            Err(code) => return code,
        }
    }
    let summary = serde_json::to_string_pretty(&reports).expect("reports serialise");
    if let Err(e) = std::fs::write(out.join("summary.json"), summary + "\n") {
        return fail(
            RUN_FAILED,
            &format!("{}: {e}", out.join("summary.json").display()),
        );
    }
    print_table(&reports);
    eprintln!("summary in {}", out.join("summary.json").display());
    ExitCode::SUCCESS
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
            r.kstar,
            if r.kstar_pinned { "yes" } else { "no" },
            r.metrics.mse_est_cm2,
            r.metrics.mse_true_cm2,
            r.metrics.peak_temperature,
            r.metrics.mean_temperature,
            r.metrics.u_rms
        );
    }
}

fn phase1(file: &Path, json: bool) -> ExitCode {
    let s = match Scenario::load(file) {
        Ok(s) => s,
        Err(e) => return fail(BAD_INPUT, &e),
    };
    let lti = esaa_model::Lti::new(&s.plant);
    let problem = esaa_controller::TrackingProblem::new(&lti, &s.reference, &s.controller);
    let result = esaa_controller::selection::phase1(lti.inputs(), s.selection.beta, |set| {
        problem
            .solve(set)
            .map(|t| t.cost)
            .map_err(|e| (set.to_vec(), e))
    });
    match result {
        Ok(p) => {
            let report = Phase1Report::from(&p);
            if json {
                println!("{}", serde_json::to_string(&report).expect("serialises"));
            } else {
                println!("{:>3} {:>14} {:>14}  set", "k", "J*(G)", "J_k");
                for st in &report.steps {
                    println!(
                        "{:>3} {:>14.6} {:>14.6}  {:?}",
                        st.k, st.performance, st.jstar, st.set
                    );
                }
                println!("K* = {}", report.kstar);
            }
            ExitCode::SUCCESS
        }
        Err((set, e)) => fail(
            RUN_FAILED,
            &format!(
                "{}: tracker for actuators {:?}: {e}",
                file.display(),
                one_based(&set)
            ),
        ),
    }
}
