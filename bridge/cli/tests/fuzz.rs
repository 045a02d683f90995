//! Seeded mutations of valid scenario, sweep and schedule files through the commands that read
//! them: every case ends within a bound with exit 0, 1 or 2 and no panic, and writes nothing
//! outside its `--out`.
//!
//! CI runs `ESAA_FUZZ_FILES` cases of each kind (default 12); the large run is
//! `ESAA_FUZZ_FILES=800 cargo test --release -p esaa --test fuzz` (seed `ESAA_FUZZ_SEED`).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::Path;
use std::process::Stdio;
use std::time::Duration;

mod common;
use common::esaa;

fn env(name: &str, default: u64) -> u64 {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

const SCENARIO: &str = "name = \"fz\"\nduration = 0.2\ndt = 0.001\n[plant]\nactuators = 4\nseed = 3\nk1 = 4.0\n[reference]\nkind = \"sinusoid\"\namplitude = 1.0\nfrequency = 0.2\n[selection]\nmode = \"switching\"\nactive_time = 0.1\nrest_time = 0.05\nkstar = 2\nbeta = 0.004\n[controller]\nR = 0.01\nQ = 60.0\n";
const SWEEP: &str = "base = \"base.toml\"\nseeds = 2\ncombine = \"grid\"\n[axes]\n\"controller.R\" = [0.01, 0.02]\n\"plant.k1\" = [4.0]\n[run]\nin_flight = 2\nretries = 0\n";
const SCHEDULE: &str = "time,u[1],u[2]\n0,0.1,0.2\n0.01,0.3,-0.1\n0.02,0.0,0.0\n";

/// Values that have broken parsers and bounds before.
const HOSTILE: [&str; 16] = [
    "0",
    "-1",
    "1e308",
    "nan",
    "inf",
    "-inf",
    "5e-324",
    "1e-300",
    "18446744073709551616",
    "\"x\"",
    "true",
    "[]",
    "{}",
    "1e5",
    "200",
    "0.5",
];

/// A mutation of `text`: hostile values for numbers, lines dropped or repeated, bytes flipped,
/// keys of other sections moved in.
fn mutate(rng: &mut ChaCha8Rng, text: &str) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    for _ in 0..rng.random_range(1..4) {
        let i = rng.random_range(0..lines.len());
        match rng.random_range(0..6) {
            0 | 1 => {
                if let Some((k, _)) = lines[i].split_once(" = ") {
                    let v = HOSTILE[rng.random_range(0..HOSTILE.len())];
                    lines[i] = format!("{k} = {v}");
                } else if let Some((k, _)) = lines[i].split_once(',') {
                    let v = HOSTILE[rng.random_range(0..HOSTILE.len())];
                    lines[i] = format!("{k},{v}");
                }
            }
            2 => {
                lines.remove(i);
                if lines.is_empty() {
                    lines.push(String::new());
                }
            }
            3 => {
                let l = lines[i].clone();
                lines.insert(i, l);
            }
            4 => {
                let j = rng.random_range(0..lines.len());
                lines.swap(i, j);
            }
            _ => {
                let mut bytes = lines[i].clone().into_bytes();
                if !bytes.is_empty() {
                    let k = rng.random_range(0..bytes.len());
                    bytes[k] = rng.random_range(0x20..0x7f);
                }
                lines[i] = String::from_utf8(bytes).unwrap();
            }
        }
    }
    lines.join("\n") + "\n"
}

/// Runs `esaa args` to its end within `limit`; returns (exit code, stderr).
fn bounded(args: &[&str], limit: Duration) -> (i32, String) {
    // Killed and reaped if the wait panics.
    let mut child = esaa_testkit::Reap::spawn(
        esaa()
            .args(args)
            .stdout(Stdio::null())
            .stderr(Stdio::piped()),
    );
    let what = format!("{args:?} to finish within {limit:?}");
    let status = esaa_testkit::poll(what, limit, || child.0.try_wait().unwrap());
    let mut err = String::new();
    std::io::Read::read_to_string(&mut child.0.stderr.take().unwrap(), &mut err).unwrap();
    (status.code().expect("exited, not killed"), err)
}

/// Whatever a case wrote, it wrote under `out` (and its staging beside it, since removed).
fn only(dir: &Path, allowed: &[&str]) {
    let names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| !allowed.contains(&n.as_str()))
        .collect();
    assert!(names.is_empty(), "written outside --out: {names:?}");
}

/// Runs one case; counts its exit code in `codes` (0, 1, 2).
fn case(codes: &mut [usize; 3], args: &[&str], text: &str) {
    let limit = Duration::from_secs(120);
    let (code, err) = bounded(args, limit);
    assert!(
        [0, 1, 2].contains(&code) && !err.contains("panicked"),
        "{args:?} exit {code}: {err}\n--- input:\n{text}"
    );
    codes[code as usize] += 1;
}

#[test]
fn mutated_scenario_sweep_and_schedule_files_end_cleanly() {
    let cases = env("ESAA_FUZZ_FILES", 12);
    let mut rng = ChaCha8Rng::seed_from_u64(env("ESAA_FUZZ_SEED", 1));
    let mut codes = [0usize; 3];
    for _ in 0..cases {
        let dir = tempfile::tempdir().unwrap();
        let d = |n: &str| dir.path().join(n).to_str().unwrap().to_owned();
        let (file, out) = (d("base.toml"), d("o"));
        let text = mutate(&mut rng, SCENARIO);
        std::fs::write(&file, &text).unwrap();
        case(
            &mut codes,
            &["run", &file, "--in-process", "--out", &out],
            &text,
        );
        case(&mut codes, &["phase1", &file], &text);
        only(dir.path(), &["base.toml", "o"]);

        std::fs::write(&file, SCENARIO).unwrap();
        let sweep = mutate(&mut rng, SWEEP);
        std::fs::write(d("s.toml"), &sweep).unwrap();
        case(
            &mut codes,
            &["sweep", &d("s.toml"), "--in-process", "--out", &out],
            &sweep,
        );
        only(dir.path(), &["base.toml", "s.toml", "o"]);

        let schedule = mutate(&mut rng, SCHEDULE);
        std::fs::write(d("u.csv"), &schedule).unwrap();
        let set = [
            "actuators=2",
            "noise=false",
            "seed=7",
            "a=5e-324",
            "u_max=0.1",
        ];
        let extra = set[rng.random_range(0..set.len())];
        let args = [
            "replay",
            &d("u.csv"),
            "--stop",
            "0.05",
            "--set",
            "actuators=2",
            "--set",
            extra,
            "--out",
            &d("o.csv"),
        ];
        case(&mut codes, &args, &schedule);
        only(dir.path(), &["base.toml", "s.toml", "o", "u.csv", "o.csv"]);
    }
    eprintln!("exit codes 0, 1, 2: {codes:?}");
}
