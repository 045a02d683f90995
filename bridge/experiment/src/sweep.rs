//! `esaa sweep SWEEP.toml`: one base scenario over axes (seeds and any scenario field), as a
//! grid or a list, run as concurrent co-simulations against a pool of controllers, each run's
//! folder written atomically so that a rerun resumes; then sweep.csv, summary.json (mean,
//! standard deviation and 95% confidence interval per group of seeds) and plots.

use crate::folder::{self, at_path};
use crate::front;
use crate::results;

use crate::stats::Stats;
use esaa_cosim::closed_loop::Outcome;
use esaa_cosim::contract::Failure;
use esaa_cosim::run::{Metric, Report};
use esaa_cosim::scenario::{paper_case, read_bounded, PAPER_CASES};
use esaa_cosim::Scenario;
use esaa_master::{Children, CosimOptions, Coupling, Fmus, Master};
use indicatif::{ProgressBar, ProgressStyle};
use serde::Deserialize;
use std::collections::{BTreeMap, VecDeque};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Runs in one sweep, at most.
pub const MAX_RUNS: usize = 10_000;
/// Values of one axis, at most.
pub const MAX_VALUES: usize = 1_000;
/// Axes, at most: more than a scenario has fields (about 50), so any more name nothing, and
/// the grid is built in time linear in the file.
pub const MAX_AXES: usize = 64;
/// Co-simulations in flight, at most (each holds an FMU instance and a zenoh session).
pub const MAX_IN_FLIGHT: usize = 64;
/// Local controller processes, at most.
pub const MAX_CONTROLLERS: usize = 16;
/// Attempts beyond the first for a run that failed, at most.
pub const MAX_RETRIES: u32 = 10;
/// The axis that `seeds = N` adds, and the one groups are formed over.
pub const SEED: &str = "plant.seed";
/// The axis whose value names a group's family in front.md and front.png.
pub const FAMILY: &str = "selection.mode";

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SweepFile {
    /// A scenario file, relative to the sweep file, or an embedded paper case ("paper-case4").
    base: String,
    #[serde(default)]
    combine: Combine,
    /// Adds the axis plant.seed = 1..=N, crossed with the others.
    seeds: Option<u64>,
    /// `"section.field" = [values]`, in the scenario file's names (plant.seed, controller.R ...).
    #[serde(default)]
    axes: toml::Table,
    #[serde(default)]
    run: Settings,
}

#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq)]
#[serde(rename_all = "lowercase")]
enum Combine {
    /// Every combination of the axes' values.
    #[default]
    Grid,
    /// The i-th value of every axis together (all axes of one length).
    List,
}

/// `[run]`: how the sweep runs; each may be overridden on the command line.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(default, deny_unknown_fields)]
pub struct Settings {
    /// Co-simulations in flight.
    pub in_flight: usize,
    /// Attempts beyond the first for a failed run.
    pub retries: u32,
    /// Local controller processes started when no network is given.
    pub controllers: usize,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            in_flight: 8,
            retries: 2,
            controllers: 2,
        }
    }
}

/// A `[run]` setting out of its range, named as its origin names it.
#[derive(Debug, PartialEq, thiserror::Error)]
#[error("{name}: {value}, {range}")]
pub struct BadSetting {
    /// `run.in_flight` in a sweep file, `--in-flight` on the command line.
    pub name: String,
    pub value: u64,
    /// "must be 1..=64", "at most 10".
    pub range: String,
}

impl Settings {
    /// The settings checked, an error naming the field of the sweep file's `[run]`.
    pub fn validate(&self) -> Result<(), BadSetting> {
        self.validate_as(|name| format!("run.{name}"))
    }

    /// The settings checked, an error naming each as `named` names it (`run.in_flight` in a
    /// sweep file, `--in-flight` on the command line).
    pub fn validate_as(&self, named: impl Fn(&str) -> String) -> Result<(), BadSetting> {
        let bad = |name: &str, value: u64, range: String| BadSetting {
            name: named(name),
            value,
            range,
        };
        let within = |name: &str, v: usize, max: usize| {
            if (1..=max).contains(&v) {
                Ok(())
            } else {
                Err(bad(name, v as u64, format!("must be 1..={max}")))
            }
        };
        within("in_flight", self.in_flight, MAX_IN_FLIGHT)?;
        within("controllers", self.controllers, MAX_CONTROLLERS)?;
        if self.retries > MAX_RETRIES {
            let range = format!("at most {MAX_RETRIES}");
            return Err(bad("retries", u64::from(self.retries), range));
        }
        Ok(())
    }
}

/// One co-simulation of a sweep.
#[derive(Clone, Debug)]
pub struct Job {
    /// r0000, r0001, ...: its folder under runs/.
    pub id: String,
    pub scenario: Scenario,
    /// (axis, value), in the sweep's axis order, the seed included.
    pub point: Vec<(String, toml::Value)>,
    /// What its results depend on: the scenario and the files it names (hashed at load).
    pub identity: folder::Identity,
}

/// A loaded sweep: its runs and how to run them.
pub struct Sweep {
    pub axes: Vec<String>,
    pub jobs: Vec<Job>,
    pub settings: Settings,
}

/// The id of the `i`-th run: its folder under runs/.
fn run_id(i: usize) -> String {
    format!("r{i:04}")
}

/// The scenario of an embedded paper case by name.
pub fn embedded(name: &str) -> Option<Scenario> {
    PAPER_CASES
        .iter()
        .position(|(n, _)| *n == name)
        .map(paper_case)
}

impl Sweep {
    /// Reads and checks a sweep file: every run's scenario is built and validated before any
    /// runs, and an error names the file, the run and its values, and the field.
    pub fn load(path: &Path) -> Result<Self, String> {
        let text = read_bounded(path, esaa_cosim::scenario::limits::MAX_FILE)
            .map_err(|e| format!("{}: {e}", path.display()))?;
        Self::parse(&text, path)
    }

    /// [`Sweep::load`] of a sweep file's text; `path` names it in messages, and a base file is
    /// looked for beside it.
    pub fn parse(text: &str, path: &Path) -> Result<Self, String> {
        let at = |e: String| format!("{}: {e}", path.display());
        let file: SweepFile =
            esaa_cosim::scenario::from_toml(text).map_err(|e| at(e.to_string()))?;
        file.run.validate().map_err(|e| at(e.to_string()))?;
        let base_file = path.parent().unwrap_or(Path::new("")).join(&file.base);
        let base = if base_file.is_file() {
            Scenario::load(&base_file).map_err(|e| at(format!("base: {e}")))?
        } else {
            embedded(&file.base).ok_or_else(|| {
                at(format!(
                    "base: {} is neither a file nor a paper case",
                    base_file.display()
                ))
            })?
        };
        if file.axes.len() > MAX_AXES {
            return Err(at(format!(
                "axes: {} axes, at most {MAX_AXES}",
                file.axes.len()
            )));
        }
        let mut axes: Vec<(String, Vec<toml::Value>)> = Vec::new();
        for (name, values) in &file.axes {
            if name == "name" {
                return Err(at(
                    "axes.name: a sweep names its runs (the base's name and the run's id); \
                     vary a field that changes the run"
                        .into(),
                ));
            }
            let toml::Value::Array(values) = values else {
                return Err(at(format!("axes.{name}: a list of values")));
            };
            if values.is_empty() || values.len() > MAX_VALUES {
                return Err(at(format!(
                    "axes.{name}: {} values, must be 1..={MAX_VALUES}",
                    values.len()
                )));
            }
            axes.push((name.clone(), values.clone()));
        }
        let points = combine(&axes, file.combine).map_err(at)?;
        let points = match file.seeds {
            None => points,
            Some(n) if (1..=MAX_VALUES as u64).contains(&n) => {
                if axes.iter().any(|(a, _)| a == SEED) {
                    return Err(at(format!("seeds and axes.{SEED}: give one of them")));
                }
                axes.push((SEED.into(), Vec::new()));
                cross_seeds(points, n).map_err(at)?
            }
            Some(n) => return Err(at(format!("seeds: {n}, must be 1..={MAX_VALUES}"))),
        };
        if points.len() > MAX_RUNS {
            return Err(at(format!("{} runs, at most {MAX_RUNS}", points.len())));
        }
        let names: Vec<String> = axes.into_iter().map(|(a, _)| a).collect();
        let mut hashed = BTreeMap::new();
        let jobs = points
            .into_iter()
            .enumerate()
            .map(|(i, point)| {
                let id = run_id(i);
                let run = |e: String| at(format!("run {id} ({}): {e}", describe(&point)));
                let scenario = apply(&base, &id, &point).map_err(run)?;
                let identity =
                    folder::Identity::of(&scenario, &mut hashed).map_err(|e| run(e.to_string()))?;
                Ok(Job {
                    id,
                    scenario,
                    point,
                    identity,
                })
            })
            .collect::<Result<Vec<_>, String>>()?;
        Ok(Self {
            axes: names,
            jobs,
            settings: file.run,
        })
    }
}

/// A share of a sweep's runs, the `k`-th of `n` (1-based): what `esaa sweep --shard K/N` runs,
/// one share per job of a batch scheduler's array.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    pub k: usize,
    pub n: usize,
}

impl std::str::FromStr for Shard {
    type Err = String;

    fn from_str(text: &str) -> Result<Self, String> {
        let bad = || format!("{text:?}: K/N expected, 1 <= K <= N <= {MAX_RUNS}");
        let (k, n) = text.split_once('/').ok_or_else(bad)?;
        let (k, n) = (k.parse().map_err(|_| bad())?, n.parse().map_err(|_| bad())?);
        if k == 0 || k > n || n > MAX_RUNS {
            return Err(bad());
        }
        Ok(Self { k, n })
    }
}

impl Sweep {
    /// Only the runs of `shard`: the i-th run where i % n = k - 1, so that every share holds
    /// runs of every group and takes about as long. Runs keep their ids and identities: the
    /// shares' folders merge into the whole sweep by run ([`merge`]).
    pub fn shard(mut self, shard: Shard) -> Self {
        let jobs = std::mem::take(&mut self.jobs);
        self.jobs = (jobs.into_iter().enumerate())
            .filter(|(i, _)| i % shard.n == shard.k - 1)
            .map(|(_, j)| j)
            .collect();
        self
    }
}

impl Sweep {
    /// These scenarios as a sweep of their own, without axes, run as `esaa sweep` runs its
    /// runs ([`execute`], in flight on lanes): a cluster worker's share of another sweep's runs
    /// ([`run_share`]).
    pub fn of_scenarios(scenarios: Vec<Scenario>, settings: Settings) -> Result<Self, String> {
        settings.validate().map_err(|e| e.to_string())?;
        let mut hashed = BTreeMap::new();
        let jobs = (scenarios.into_iter().enumerate())
            .map(|(i, scenario)| {
                let identity = folder::Identity::of(&scenario, &mut hashed)
                    .map_err(|e| format!("{}: {e}", scenario.name))?;
                Ok(Job {
                    id: run_id(i),
                    scenario,
                    point: Vec::new(),
                    identity,
                })
            })
            .collect::<Result<_, String>>()?;
        Ok(Self {
            axes: Vec::new(),
            jobs,
            settings,
        })
    }
}

/// A run made away from its sweep's folder: its identity and files (done.json aside), for
/// [`commit_files`]; or why it failed every attempt.
pub type Made = Result<(folder::Identity, Vec<(String, Vec<u8>)>), String>;

/// Runs `share` (a sweep of other runs' scenarios, [`Sweep::of_scenarios`]) in a temporary
/// folder here, as `esaa sweep` runs them, and returns each run's files, in order.
pub fn run_share(
    share: &Sweep,
    via: &Coupling,
    controllers: &dyn Fn(usize, usize) -> Result<Children, Failure>,
) -> Result<Vec<Made>, SweepError> {
    let work = tempfile::Builder::new()
        .prefix(&folder::temp_prefix("share"))
        .tempdir()
        .map_err(|e| std::io::Error::other(format!("temporary folder: {e}")))?;
    let done = execute(share, work.path(), via, controllers)?;
    let read = |job: &Job| -> Made {
        if let Some((_, e)) = done.failed.iter().find(|(id, _)| *id == job.id) {
            return Err(e.clone());
        }
        let dir = run_dir(work.path(), &job.id);
        let mut files = Vec::new();
        for entry in std::fs::read_dir(&dir).map_err(|e| format!("{}: {e}", dir.display()))? {
            let path = entry.map_err(|e| format!("{}: {e}", dir.display()))?.path();
            let name = path.file_name().map(|n| n.to_string_lossy().into_owned());
            if let Some(name) = name.filter(|n| n != "done.json") {
                let bytes = std::fs::read(&path).map_err(|e| format!("{}: {e}", path.display()))?;
                files.push((name, bytes));
            }
        }
        files.sort();
        Ok((job.identity.clone(), files))
    };
    Ok(share.jobs.iter().map(read).collect())
}

/// What [`merge`] brought together.
pub struct Merged {
    /// Runs already finished in the merged folder.
    pub kept: usize,
    /// Runs copied from the shares' folders.
    pub taken: usize,
    /// Runs finished in none of them.
    pub missing: Vec<String>,
}

/// Brings the finished runs of `shares` (the `--out` folders of shards of `sweep`, or of any
/// earlier sweep of the same runs) into `out` by run identity: a run is taken from the first
/// folder where its done.json proves it finished (its scenario, its input files and every file's
/// hash), copied and sealed anew ([`folder::adopt`]). A folder that holds a run of another
/// scenario under the same id contributes nothing for it. Nothing is run.
pub fn merge(sweep: &Sweep, out: &Path, shares: &[PathBuf]) -> Result<Merged, SweepError> {
    let (_lock, todo) = prepare(sweep, out)?;
    let mut merged = Merged {
        kept: sweep.jobs.len() - todo.len(),
        taken: 0,
        missing: Vec::new(),
    };
    for i in todo {
        let job = &sweep.jobs[i];
        let mut found = false;
        for share in shares {
            let from = run_dir(share, &job.id);
            if folder::adopt(&from, &job.identity, &run_dir(out, &job.id))
                .map_err(|e| at_path(&from, e))?
            {
                found = true;
                break;
            }
        }
        if found {
            merged.taken += 1;
        } else {
            merged.missing.push(job.id.clone());
        }
    }
    Ok(merged)
}

impl Sweep {
    /// The paper's five cases, each over noise seeds 1..=`seeds`: the axes `case` and plant.seed.
    pub fn paper(seeds: u64, settings: Settings) -> Self {
        let mut jobs = Vec::new();
        for (i, (name, _)) in PAPER_CASES.iter().enumerate() {
            let base = paper_case(i);
            for seed in 1..=seeds {
                let id = run_id(jobs.len());
                let seed_point = vec![(SEED.to_string(), toml::Value::Integer(seed as i64))];
                let scenario = apply(&base, &id, &seed_point).expect("seeds are valid");
                let mut point = vec![("case".to_string(), toml::Value::String(name.to_string()))];
                point.extend(seed_point);
                let identity = folder::Identity::of(&scenario, &mut BTreeMap::new())
                    .expect("an embedded case names no file");
                jobs.push(Job {
                    id,
                    scenario,
                    point,
                    identity,
                });
            }
        }
        Self {
            axes: vec!["case".into(), SEED.into()],
            jobs,
            settings,
        }
    }
}

/// "a = 1, b = x": a point for messages and labels.
pub fn describe(point: &[(String, toml::Value)]) -> String {
    point
        .iter()
        .map(|(a, v)| format!("{a} = {v}"))
        .collect::<Vec<_>>()
        .join(", ")
}

type Point = Vec<(String, toml::Value)>;

/// The points of the axes, grid or list, in order (the first axis varies slowest).
fn combine(axes: &[(String, Vec<toml::Value>)], how: Combine) -> Result<Vec<Point>, String> {
    match how {
        Combine::Grid => {
            let total = axes.iter().try_fold(1usize, |acc, (_, v)| {
                acc.checked_mul(v.len()).filter(|&t| t <= MAX_RUNS)
            });
            if total.is_none() {
                return Err(format!("the grid has more than {MAX_RUNS} runs"));
            }
            let mut points: Vec<Point> = vec![Vec::new()];
            for (name, values) in axes {
                points = points
                    .into_iter()
                    .flat_map(|p| {
                        values.iter().map(move |v| {
                            let mut q = p.clone();
                            q.push((name.clone(), v.clone()));
                            q
                        })
                    })
                    .collect();
            }
            Ok(points)
        }
        Combine::List => {
            let len = axes.first().map_or(1, |(_, v)| v.len());
            if let Some((name, v)) = axes.iter().find(|(_, v)| v.len() != len) {
                return Err(format!(
                    "axes.{name}: {} values; a list needs {len} in every axis",
                    v.len()
                ));
            }
            Ok((0..len)
                .map(|i| {
                    axes.iter()
                        .map(|(a, v)| (a.clone(), v[i].clone()))
                        .collect()
                })
                .collect())
        }
    }
}

fn cross_seeds(points: Vec<Point>, n: u64) -> Result<Vec<Point>, String> {
    let total = points.len().saturating_mul(n as usize);
    if total > MAX_RUNS {
        return Err(format!("{total} runs, at most {MAX_RUNS}"));
    }
    Ok(points
        .into_iter()
        .flat_map(|p| {
            (1..=n).map(move |seed| {
                let mut q = p.clone();
                q.push((SEED.into(), toml::Value::Integer(seed as i64)));
                q
            })
        })
        .collect())
}

/// A dotted path through a section the scenario does not have.
#[derive(Debug, thiserror::Error)]
#[error("{path}: the scenario has no section {section}")]
pub struct NoSection {
    pub path: String,
    pub section: String,
}

/// Sets the field a dotted `path` names (`controller.R`) in a scenario as a TOML table; its
/// sections must exist. Checked by the scenario's validation afterwards, not here.
pub fn set_at(scenario: &mut toml::Value, path: &str, v: toml::Value) -> Result<(), NoSection> {
    let (parents, field) = match path.rsplit_once('.') {
        Some((p, f)) => (p.split('.').collect::<Vec<_>>(), f),
        None => (Vec::new(), path),
    };
    let mut table = scenario.as_table_mut().expect("a scenario is a table");
    for key in parents {
        table = match table.get_mut(key) {
            Some(toml::Value::Table(t)) => t,
            _ => {
                return Err(NoSection {
                    path: path.into(),
                    section: key.into(),
                })
            }
        };
    }
    table.insert(field.to_string(), v);
    Ok(())
}

/// The base scenario with the point's values set, named `{base}-{id}`, validated.
pub fn apply(
    base: &Scenario,
    id: &str,
    point: &[(String, toml::Value)],
) -> Result<Scenario, String> {
    let mut value = toml::Value::try_from(base).map_err(|e| e.to_string())?;
    for (path, v) in point {
        set_at(&mut value, path, v.clone()).map_err(|e| e.to_string())?;
    }
    let mut s: Scenario = value
        .try_into()
        .map_err(|e: toml::de::Error| e.message().to_string())?;
    // The run's id survives a base name near the length limit (names are ASCII).
    let keep = esaa_cosim::scenario::limits::MAX_NAME.saturating_sub(id.len() + 1);
    s.name = format!("{}-{id}", &base.name[..base.name.len().min(keep)]);
    s.validate().map_err(|e| e.to_string())?;
    Ok(s)
}

/// Why a sweep did not run; its runs' own failures are counted in [`Done`] instead.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// A run that cannot be made as asked (an `[fmu]` plant in process).
    #[error("run {run}: {why}")]
    Refused { run: String, why: String },
    /// `--out` holds another sweep's results; nothing was touched.
    #[error("{}: written by another sweep (other axes, values or base); choose another --out", .0.display())]
    OtherSweep(PathBuf),
    /// Run folders in `--out` hold finished runs of other scenarios; nothing was touched.
    #[error("{}: runs {} hold runs of other scenarios (another sweep's); choose another --out", .folder.display(), .runs.join(", "))]
    ForeignRuns { folder: PathBuf, runs: Vec<String> },
    /// Reading or writing the sweep's folders (the error names the path).
    #[error(transparent)]
    Io(#[from] std::io::Error),
    /// The co-simulation's network or local controllers could not start.
    #[error("{0}")]
    Master(Failure),
    /// The plant FMU could not be packaged.
    #[error("{0}")]
    Fmu(Failure),
}

impl SweepError {
    /// Whether the input is at fault (exit 2), rather than the machine or a part of the
    /// co-simulation (exit 1).
    pub fn is_bad_input(&self) -> bool {
        matches!(
            self,
            Self::Refused { .. } | Self::OtherSweep(_) | Self::ForeignRuns { .. }
        ) || matches!(self, Self::Master(f) | Self::Fmu(f) if f.is_bad_input())
            || matches!(self, Self::Io(e) if folder::is_refused(e))
    }
}

/// What became of the runs of one invocation.
pub struct Done {
    /// Runs already finished by an earlier invocation.
    pub skipped: usize,
    pub ran: usize,
    /// Runs that failed every attempt: (id, last error).
    pub failed: Vec<(String, String)>,
}

fn run_dir(out: &Path, id: &str) -> PathBuf {
    out.join("runs").join(id)
}

impl Job {
    /// The scenario as its run folder's scenario.toml holds it.
    pub fn scenario_toml(&self) -> String {
        toml::to_string(&self.scenario).expect("a scenario serialises")
    }

    /// What its folder under `out` holds: a run is finished only by its own content (its
    /// identity and its files' hashes, in done.json), never by its folder's name.
    fn state(&self, out: &Path) -> folder::State {
        folder::state(&run_dir(out, &self.id), &self.identity)
    }
}

/// The sweep's identity in out/sweep.json: a rerun into the same folder must be the same sweep.
fn fingerprint(sweep: &Sweep) -> serde_json::Value {
    let runs: Vec<serde_json::Value> = sweep
        .jobs
        .iter()
        .map(|j| {
            serde_json::json!({
                "id": j.id,
                "point": describe(&j.point),
                "scenario": toml::to_string(&j.scenario).expect("a scenario serialises"),
            })
        })
        .collect();
    serde_json::json!({"axes": sweep.axes, "runs": runs})
}

/// Makes `out` the sweep's folder, locked for as long as the returned lock lives: new, or one
/// this same sweep wrote before (resumed); what killed invocations left (staging folders and
/// partial files, by their exact names) is removed. Everything that could refuse the sweep is
/// decided before anything is written: a refused sweep leaves the folder as it was.
pub fn prepare(sweep: &Sweep, out: &Path) -> Result<(folder::Lock, Vec<usize>), SweepError> {
    let lock = folder::Lock::take(out)?;
    let runs = out.join("runs");
    folder::real_dir(&runs)?;
    let file = out.join("sweep.json");
    let mine = fingerprint(sweep);
    let text = serde_json::to_string_pretty(&mine).expect("json") + "\n";
    let write = match folder::read_regular(&file, MAX_FINGERPRINT) {
        // A file that is not JSON was cut short (a full disk, a copy): healed, like a run's
        // files; another sweep's sweep.json parses and differs.
        Ok(theirs) => match serde_json::from_str::<serde_json::Value>(&theirs) {
            Ok(theirs) if theirs == mine => false,
            Ok(_) => return Err(SweepError::OtherSweep(file)),
            Err(e) => {
                eprintln!("{}: damaged ({e}); writing it again", file.display());
                true
            }
        },
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => true,
        Err(e) if folder::is_refused(&e) => return Err(e.into()),
        Err(e) => return Err(at_path(&file, e).into()),
    };
    let ids: std::collections::BTreeSet<&str> = sweep.jobs.iter().map(|j| j.id.as_str()).collect();
    folder::clean_stale(&runs, |name| ids.contains(name));
    folder::clean_stale(out, |name| name == PLOTS || OUR_FILES.contains(&name));
    for name in OUR_FILES {
        folder::check_output(&out.join(name))?;
    }
    if std::fs::symlink_metadata(out.join(PLOTS)).is_ok() {
        folder::real_dir(&out.join(PLOTS))?;
    }
    let todo = unfinished(sweep, out)?;
    if write {
        folder::write_atomic(&file, text.as_bytes())?;
    }
    Ok((lock, todo))
}

/// Largest sweep.json read, bytes: its runs' scenarios, at most [`MAX_RUNS`] of a bounded size.
const MAX_FINGERPRINT: u64 = 1 << 30;

/// The folder of a sweep's plots.
const PLOTS: &str = "plots";

/// The files a sweep writes into its folder, beside runs/ and plots/.
const OUR_FILES: [&str; 5] = [
    "sweep.json",
    "sweep.csv",
    "summary.json",
    "front.md",
    "claims.json",
];

/// The runs still to do: a run folder that is not a finished run of its job is cleared (esaa's
/// own files) or set aside (anything of the user's in it, said on stderr); a finished run of
/// another scenario refuses the sweep (bad input: nothing is touched).
fn unfinished(sweep: &Sweep, out: &Path) -> Result<Vec<usize>, SweepError> {
    let states: Vec<folder::State> = sweep.jobs.iter().map(|j| j.state(out)).collect();
    let foreign: Vec<String> = (sweep.jobs.iter().zip(&states))
        .filter(|(_, s)| **s == folder::State::Foreign)
        .map(|(j, _)| j.id.clone())
        .collect();
    if !foreign.is_empty() {
        return Err(SweepError::ForeignRuns {
            folder: out.join("runs"),
            runs: foreign,
        });
    }
    let mut todo = Vec::new();
    for (i, (job, state)) in sweep.jobs.iter().zip(states).enumerate() {
        let dir = run_dir(out, &job.id);
        match state {
            folder::State::Finished => continue,
            folder::State::Absent => {}
            folder::State::Damaged(why) => {
                if folder::only_ours(&dir).unwrap_or(false) {
                    eprintln!("{}: not finished ({why}); redoing it", job.id);
                    std::fs::remove_dir_all(&dir).map_err(|e| at_path(&dir, e))?;
                } else {
                    let to = folder::set_aside(&dir).map_err(|e| at_path(&dir, e))?;
                    eprintln!(
                        "{}: not finished ({why}) and holds files esaa did not write: moved to {}; redoing it",
                        job.id,
                        to.display()
                    );
                }
            }
            folder::State::Foreign => unreachable!("refused above"),
        }
        todo.push(i);
    }
    Ok(todo)
}

/// The `[fmu]` plants of a sweep's runs, each copied once into the sweep's temporary folder
/// and checked against the hash its runs' identity names: a run's results come from the bytes
/// its done.json records, whatever happens to the file while the sweep runs.
struct Pinned {
    dir: tempfile::TempDir,
    copies: Mutex<BTreeMap<String, PathBuf>>,
}

impl Pinned {
    fn new() -> std::io::Result<Self> {
        Ok(Self {
            dir: tempfile::Builder::new()
                .prefix(&folder::temp_prefix("pinned"))
                .tempdir()?,
            copies: Mutex::new(BTreeMap::new()),
        })
    }

    /// The plant FMU `job` runs: its pinned copy, or esaa's own packaged for its size.
    fn fmu(&self, job: &Job, fmus: &Fmus) -> Result<PathBuf, Failure> {
        let path = &job.scenario.fmu.path;
        if path.is_empty() {
            return fmus.for_scenario(&job.scenario);
        }
        let mut copies = self.copies.lock().unwrap_or_else(|p| p.into_inner());
        if let Some(copy) = copies.get(path) {
            return Ok(copy.clone());
        }
        let copy = self.dir.path().join(format!("{}.fmu", copies.len()));
        let hash = folder::copy_hashed(Path::new(path), &copy)
            .map_err(|e| Failure::BadInput(format!("fmu.path: {path}: {e}")))?;
        if job.identity.input(path) != Some(hash.as_str()) {
            return Err(Failure::BadInput(format!(
                "fmu.path: {path} changed after the sweep was loaded; run the sweep again"
            )));
        }
        copies.insert(path.clone(), copy.clone());
        Ok(copy)
    }
}

/// One attempt at each of `jobs`, run together (co-simulated; in process without `cosim`,
/// one after another), each written into a partial folder and renamed into place.
fn attempt(
    jobs: &[&Job],
    out: &Path,
    (fmus, pinned): (&Fmus, &Pinned),
    cosim: Option<(&Master, &CosimOptions)>,
) -> Vec<Result<(), String>> {
    let results: Vec<Result<(Report, Outcome), String>> = match cosim {
        Some((master, options)) => {
            if let Err(e) = master.revive() {
                return jobs.iter().map(|_| Err(e.to_string())).collect();
            }
            let paths: Result<Vec<PathBuf>, Failure> =
                jobs.iter().map(|j| pinned.fmu(j, fmus)).collect();
            let paths = match paths {
                Ok(p) => p,
                Err(e) => return jobs.iter().map(|_| Err(e.to_string())).collect(),
            };
            let runs: Vec<(&Scenario, &Path)> = jobs
                .iter()
                .zip(&paths)
                .map(|(j, p)| (&j.scenario, p.as_path()))
                .collect();
            master
                .run_together(&runs, options)
                .into_iter()
                .map(|r| r.map_err(|e| e.to_string()))
                .collect()
        }
        None => jobs
            .iter()
            .map(|j| {
                esaa_cosim::run::run_in_process(&j.scenario)
                    .map_err(|e| format!("cannot plan: {e}"))
            })
            .collect(),
    };
    jobs.iter()
        .zip(results)
        .map(|(job, r)| r.and_then(|(report, outcome)| write_run(job, out, &report, &outcome)))
        .collect()
}

/// A run's results into a partial folder, renamed into place: a run folder is whole or absent.
fn write_run(job: &Job, out: &Path, report: &Report, outcome: &Outcome) -> Result<(), String> {
    if let Some(e) = &outcome.error {
        return Err(e.to_string());
    }
    let dir = run_dir(out, &job.id);
    let staging = folder::Staging::in_clean(&out.join("runs"), &job.id)
        .map_err(|e| format!("{}: {e}", dir.display()))?;
    run_files(staging.path(), &job.scenario, report, outcome)?;
    staging
        .commit(&job.identity, &dir)
        .map_err(|e| format!("{}: {e}", dir.display()))
}

/// A run made elsewhere (a Dask worker) into its folder under `out`, while the caller holds
/// the lock of [`prepare`]: `files` (name, bytes) as the worker wrote them, from a run whose
/// identity the worker found to be `identity`, which must be the job's (the same scenario, the
/// same FMU bytes). Written into a partial folder and renamed: whole or absent. False, and
/// nothing written, when the run is already finished there (a task that ran twice).
pub fn commit_files(
    job: &Job,
    out: &Path,
    identity: &folder::Identity,
    files: &[(String, Vec<u8>)],
) -> Result<bool, String> {
    if *identity != job.identity {
        return Err(format!(
            "{}: the worker ran other inputs than the sweep's (its scenario or FMU differ)",
            job.id
        ));
    }
    let dir = run_dir(out, &job.id);
    if job.state(out) == folder::State::Finished {
        return Ok(false);
    }
    let staging = folder::Staging::in_clean(&out.join("runs"), &job.id)
        .map_err(|e| format!("{}: {e}", dir.display()))?;
    for (name, bytes) in files {
        let plain = Path::new(name)
            .file_name()
            .is_some_and(|n| n == name.as_str());
        if !plain || name == "done.json" {
            return Err(format!("{}: {name:?} is not a run's file", job.id));
        }
        let file = staging.path().join(name);
        std::fs::write(&file, bytes).map_err(|e| format!("{}: {e}", file.display()))?;
    }
    staging
        .commit(&job.identity, &dir)
        .map_err(|e| format!("{}: {e}", dir.display()))?;
    Ok(true)
}

/// A run's files (trace.csv and trace.parquet, metrics.json, scenario.toml; done.json is
/// added when the folder is sealed): what [`write_run`] puts in its folder.
fn run_files(dir: &Path, s: &Scenario, report: &Report, outcome: &Outcome) -> Result<(), String> {
    results::write_results(dir, s, report, outcome, false)?;
    let parquet = dir.join("trace.parquet");
    crate::columnar::write(&outcome.trace, &parquet)
        .map_err(|e| format!("{}: {e}", parquet.display()))?;
    let text = toml::to_string(s).expect("a scenario serialises");
    let toml_file = dir.join("scenario.toml");
    std::fs::write(&toml_file, &text).map_err(|e| format!("{}: {e}", toml_file.display()))
}

/// Runs every unfinished run of `sweep` into `out`, `in_flight` at a time, retrying failures up
/// to `retries` times; progress and ETA on a terminal. Err: (message, bad input?).
/// `controllers(count, capacity)` says how to start local controller processes (the CLI's
/// binary, its `controller` subcommand) when `via` names no network.
pub fn execute(
    sweep: &Sweep,
    out: &Path,
    via: &Coupling,
    controllers: &dyn Fn(usize, usize) -> Result<Children, Failure>,
) -> Result<Done, SweepError> {
    let settings = &sweep.settings;
    if let Coupling::InProcess { .. } = via {
        let refused = sweep.jobs.iter().find_map(|j| {
            esaa_cosim::run::in_process_refusal(&j.scenario).map(|why| SweepError::Refused {
                run: j.id.clone(),
                why: why.to_string(),
            })
        });
        if let Some(e) = refused {
            return Err(e);
        }
    }
    let (_lock, todo) = prepare(sweep, out)?;
    let todo: VecDeque<(usize, u32)> = todo.into_iter().map(|i| (i, 0)).collect();
    let skipped = sweep.jobs.len() - todo.len();
    if todo.is_empty() {
        return Ok(Done {
            skipped,
            ran: 0,
            failed: Vec::new(),
        });
    }
    let work = tempfile::Builder::new()
        .prefix(&folder::temp_prefix("sweep"))
        .tempdir()
        .map_err(|e| std::io::Error::other(format!("temporary folder: {e}")))?;
    // Co-simulated, runs go in groups stepped together by one thread each (one lane per
    // group and controller); in process, one run a thread.
    let (workers, group) = match via {
        Coupling::InProcess { .. } => (settings.in_flight, 1),
        Coupling::Cosim { .. } => groups(settings.in_flight),
    };
    let cosim = open_cosim(via, settings, (workers, group), controllers)?;
    // One FMU per array size, packaged before any run needs it; the scenarios' own FMUs
    // copied and checked against their hashes.
    let fmus = Fmus::new(work);
    let pinned =
        Pinned::new().map_err(|e| std::io::Error::other(format!("temporary folder: {e}")))?;
    if cosim.is_some() {
        for &(i, _) in &todo {
            pinned.fmu(&sweep.jobs[i], &fmus).map_err(SweepError::Fmu)?;
        }
    }
    let bar = progress(todo.len());
    let tally = Tally {
        queue: Mutex::new(todo),
        failed: Mutex::new(Vec::new()),
        ran: std::sync::atomic::AtomicUsize::new(0),
        bar,
        retries: settings.retries,
    };
    std::thread::scope(|scope| {
        for w in 0..workers {
            // Each group on a local controller of its own where there are several.
            let cosim = cosim.as_ref().map(|(m, o)| {
                let mut o = o.clone();
                if o.controller.is_none() {
                    o.controller = m.local_controller(w);
                }
                (m, o)
            });
            let (tally, fmus) = (&tally, (&fmus, &pinned));
            scope.spawn(move || {
                while let Some(batch) = tally.next_batch(group) {
                    let jobs: Vec<&Job> = batch.iter().map(|&(i, _)| &sweep.jobs[i]).collect();
                    let results = attempt(&jobs, out, fmus, cosim.as_ref().map(|(m, o)| (*m, o)));
                    for ((i, tries), result) in batch.into_iter().zip(results) {
                        tally.settle(&sweep.jobs[i], (i, tries), result);
                    }
                }
            });
        }
    });
    tally.bar.finish_and_clear();
    Ok(Done {
        skipped,
        ran: tally.ran.into_inner(),
        failed: tally.failed.into_inner().expect("not poisoned"),
    })
}

/// The master and run options of a co-simulated sweep of `workers` groups of `group` runs (none
/// in process).
fn open_cosim(
    via: &Coupling,
    settings: &Settings,
    (workers, group): (usize, usize),
    controllers: &dyn Fn(usize, usize) -> Result<Children, Failure>,
) -> Result<Option<(Master, CosimOptions)>, SweepError> {
    Ok(match via {
        Coupling::InProcess { .. } => None,
        Coupling::Cosim {
            network,
            timeouts,
            controller,
        } => {
            // With more waiting threads than CPUs, spinning waits take the cores from the
            // other runs and zenoh's threads (8 in flight on 2 CPUs: minutes instead of 5 s);
            // up to one per CPU they help (2 on 2: 9 500 instead of 7 000 steps/s).
            let mut timeouts = *timeouts;
            if workers > esaa_cosim::sched::cpus() {
                timeouts.spin_us = 0;
            }
            let options = CosimOptions {
                timeouts,
                controller: controller.clone(),
                progress: false,
            };
            // Group w steps on local child w % controllers: a child serves the groups that
            // share it, and no more (up to `transport::ONE_IO_MAX_RUNS`, its zenoh I/O is on
            // one thread; a group of MAX_GROUP fits).
            let capacity = group * workers.div_ceil(settings.controllers.max(1));
            let children =
                controllers(settings.controllers, capacity).map_err(SweepError::Master)?;
            let master = Master::open(network, &children).map_err(SweepError::Master)?;
            Some((master, options))
        }
    })
}

/// The sweep's progress bar (drawn only on a terminal).
fn progress(runs: usize) -> ProgressBar {
    let bar = ProgressBar::new(runs as u64);
    bar.set_style(
        ProgressStyle::with_template(
            "{prefix} [{bar:30}] {pos}/{len} runs, {elapsed} elapsed, ETA {eta} {msg}",
        )
        .expect("a valid template")
        .progress_chars("=> "),
    );
    bar.set_prefix("sweep");
    bar
}

/// The runs still to do and what became of those done, shared by a sweep's workers.
struct Tally {
    /// (job index, attempts so far).
    queue: Mutex<VecDeque<(usize, u32)>>,
    /// (run id, last error) of runs that failed every attempt.
    failed: Mutex<Vec<(String, String)>>,
    ran: std::sync::atomic::AtomicUsize,
    bar: ProgressBar,
    retries: u32,
}

impl Tally {
    /// The next `group` runs of the queue, or None when it is empty.
    fn next_batch(&self, group: usize) -> Option<Vec<(usize, u32)>> {
        // Asked to stop (a notebook's Ctrl-C): the runs not begun stay to do.
        if esaa_cosim::watch::stopped() {
            return None;
        }
        let mut queue = self.queue.lock().expect("not poisoned");
        let batch: Vec<(usize, u32)> = (0..group).map_while(|_| queue.pop_front()).collect();
        (!batch.is_empty()).then_some(batch)
    }

    /// What becomes of one attempt: counted, queued again (within the retries), or failed.
    fn settle(&self, job: &Job, (i, tries): (usize, u32), result: Result<(), String>) {
        match result {
            Ok(()) => {
                self.ran.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                self.bar.inc(1);
            }
            Err(e) if tries < self.retries => {
                let why = format!("{}: attempt {} failed, retrying: {e}", job.id, tries + 1);
                say(&self.bar, &why);
                let mut queue = self.queue.lock().expect("not poisoned");
                queue.push_back((i, tries + 1));
            }
            Err(e) => {
                let why = format!("{}: failed after {} attempts: {e}", job.id, tries + 1);
                say(&self.bar, &why);
                let mut failed = self.failed.lock().expect("not poisoned");
                failed.push((job.id.clone(), e));
                self.bar.inc(1);
            }
        }
    }
}

/// Most runs one thread steps together (one lane); more make longer rounds, not fewer wake-ups.
const MAX_GROUP: usize = 8;

/// How co-simulated runs in flight are stepped: (threads, runs each), as few threads as
/// groups of up to [`MAX_GROUP`] allow. Fuller groups share each round trip among more runs,
/// and on 2 CPUs one full group stepped more runs a second than two half groups
/// (docs/benchmarks-log.md, "third pass: lanes, groups").
fn groups(in_flight: usize) -> (usize, usize) {
    let threads = in_flight.div_ceil(MAX_GROUP).max(1);
    (threads, in_flight.div_ceil(threads))
}

/// A line on stderr above the bar; `println` would drop it where the bar is hidden (no
/// terminal: CI logs, pipes), which is where a failure most needs saying.
fn say(bar: &ProgressBar, line: &str) {
    bar.suspend(|| eprintln!("{line}"));
}

/// A run's [`Metric`]s by their names in metrics.json.
pub type Metrics = BTreeMap<&'static str, f64>;

/// A finished run's metrics (from its metrics.json), `None` for a run not finished.
pub fn metrics_of(out: &Path, job: &Job) -> Option<Metrics> {
    if job.state(out) != folder::State::Finished {
        return None;
    }
    let text = folder::read_regular(&run_dir(out, &job.id).join("metrics.json"), 1 << 20).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    Some(
        Metric::ALL
            .iter()
            .map(|m| {
                let x = v.get(m.key()).and_then(|x| x.as_f64());
                (m.key(), x.unwrap_or(f64::NAN))
            })
            .collect(),
    )
}

fn field(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// Writes sweep.csv (one row per run: axes, status, metrics), summary.json (per group of seeds:
/// mean, sd, 95% CI of each metric) and the plots into `out`; returns each run's metrics, in job
/// order (`None`: not finished), read and checked once.
pub fn report(sweep: &Sweep, out: &Path) -> std::io::Result<Vec<Option<Metrics>>> {
    let mut csv = csv::Writer::from_writer(Vec::new());
    let header = ["run"]
        .into_iter()
        .chain(sweep.axes.iter().map(String::as_str))
        .chain(["status"])
        .chain(Metric::ALL.map(Metric::key));
    csv.write_record(header)?;
    // Each group's runs, each with its seed (the seed axis's value, "" without one).
    let mut groups: BTreeMap<String, (Point, Vec<(String, Metrics)>)> = BTreeMap::new();
    let mut plotted: Vec<crate::plot::SweepRun> = Vec::new();
    let all: Vec<Option<Metrics>> = sweep.jobs.iter().map(|j| metrics_of(out, j)).collect();
    for (job, metrics) in sweep.jobs.iter().zip(all.iter().cloned()) {
        let status = if metrics.is_some() { "done" } else { "missing" };
        let record = [job.id.clone()]
            .into_iter()
            .chain(job.point.iter().map(|(_, v)| field(v)))
            .chain([status.to_string()])
            .chain(Metric::ALL.map(|m| {
                metrics
                    .as_ref()
                    .map_or(String::new(), |x| x[m.key()].to_string())
            }));
        csv.write_record(record)?;
        if let Some(x) = metrics {
            // The group: the point without its seed.
            let point: Point = job
                .point
                .iter()
                .filter(|(a, _)| a != SEED)
                .cloned()
                .collect();
            let seed = job.point.iter().find(|(a, _)| a == SEED);
            let seed = seed.map_or(String::new(), |(_, v)| field(v));
            let g = groups
                .entry(describe(&point))
                .or_insert_with(|| (point, Vec::new()));
            g.1.push((seed, x.clone()));
            plotted.push((&job.point[..], x));
        }
    }
    let file = out.join("sweep.csv");
    let csv = csv.into_inner().map_err(|e| e.into_error())?;
    folder::write_atomic(&file, &csv)?;
    let summary: Vec<serde_json::Value> = groups
        .values()
        .map(|(point, runs)| {
            let stats: serde_json::Map<String, serde_json::Value> = Metric::ALL
                .iter()
                .map(|m| {
                    let xs: Vec<f64> = runs.iter().map(|(_, r)| r[m.key()]).collect();
                    (
                        m.key().to_string(),
                        serde_json::to_value(Stats::of(&xs)).expect("json"),
                    )
                })
                .collect();
            let point: serde_json::Map<String, serde_json::Value> = point
                .iter()
                .map(|(a, v)| (a.clone(), serde_json::to_value(v).expect("json")))
                .collect();
            serde_json::json!({"point": point, "runs": runs.len(), "metrics": stats})
        })
        .collect();
    let file = out.join("summary.json");
    let text = serde_json::to_string_pretty(&summary).expect("json") + "\n";
    folder::write_atomic(&file, text.as_bytes())?;
    // A group is named by the axes that tell groups apart (and its family by its mode). Found
    // once, in one pass over the groups: a sweep may hold 10 000 of them.
    let varying: Vec<&String> = sweep
        .axes
        .iter()
        .filter(|axis| {
            let mut values = groups
                .values()
                .map(|(p, _)| p.iter().find(|(a, _)| a == *axis).map(|(_, v)| field(v)));
            let first = values.next().flatten();
            values.any(|v| v != first)
        })
        .collect();
    let front: Vec<front::Group> = groups
        .values()
        .map(|(point, runs)| {
            let of =
                |m: Metric| Stats::of(&runs.iter().map(|(_, r)| r[m.key()]).collect::<Vec<_>>());
            let named: Point = point
                .iter()
                .filter(|(a, _)| a != FAMILY && varying.contains(&a))
                .cloned()
                .collect();
            front::Group {
                name: describe(&named),
                family: point
                    .iter()
                    .find(|(a, _)| a == FAMILY)
                    .map_or("-".into(), |(_, v)| field(v)),
                peak: of(Metric::PeakTemperature),
                mse: of(Metric::MseTrue),
                seeds: (runs.iter())
                    .map(|(seed, r)| {
                        let pair = (r[Metric::PeakTemperature.key()], r[Metric::MseTrue.key()]);
                        (seed.clone(), pair)
                    })
                    .collect(),
            }
        })
        .collect();
    let file = out.join("front.md");
    folder::write_atomic(&file, front::table(&front).as_bytes())?;
    // Drawn into a folder of ours, then moved in file by file under the rule of every output:
    // a link planted in plots/ is refused, never written through.
    let plots = out.join("plots");
    folder::real_dir(&plots)?;
    let drawn = folder::Staging::in_clean(out, PLOTS)?;
    crate::plot::sweep(drawn.path(), &sweep.axes, &plotted).map_err(|e| at_path(&plots, e))?;
    crate::plot::front(&drawn.path().join("front.png"), &front).map_err(|e| at_path(&plots, e))?;
    folder::move_files(drawn.path(), &plots)?;
    Ok(all)
}
