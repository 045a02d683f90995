//! Replays a force schedule through esaa-model's plant alone: the in-process reference that an
//! FMU run of the same schedule must match.
//!
//! Schedule CSV: `time,u[1],...,u[n]`; each row's forces hold from its time until the next row.
//! The plant is sampled every `dt` and at every row time (where forces change), as an FMI master
//! that steps to input events would.

use esaa_model::{Params, Plant};
use std::fmt::Write as _;
use std::path::Path;

#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    #[error("{file}: line {line}: {reason}")]
    Schedule {
        file: String,
        line: usize,
        reason: String,
    },
    #[error("parameter {0}")]
    Param(String),
    #[error("{0}")]
    Step(#[from] esaa_model::StepError),
    #[error("writing the output: {0}")]
    Io(#[from] std::io::Error),
}

/// Largest schedule file, bytes (about a million rows of ten forces).
const MAX_SCHEDULE: u64 = 64 << 20;

/// Most communication points of one replay (the same bound as a scenario's steps).
pub const MAX_POINTS: f64 = esaa_cosim::scenario::limits::MAX_STEPS as f64;

/// Rows (time, forces) of a schedule file, checked: increasing times from 0, n forces each.
pub fn read_schedule(file: &Path, n: usize) -> Result<Vec<(f64, Vec<f64>)>, ReplayError> {
    let name = file.display().to_string();
    let err = |line: usize, reason: String| ReplayError::Schedule {
        file: name.clone(),
        line,
        reason,
    };
    let text = esaa_cosim::scenario::read_bounded(file, MAX_SCHEDULE)
        .map_err(|e| err(0, e.to_string()))?;
    let mut rows: Vec<(f64, Vec<f64>)> = Vec::new();
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .flexible(true)
        .from_reader(text.as_bytes());
    // The line a record starts on: its position may fall on blank lines before it, which the
    // csv crate skips (and leaves out of its own line count). Counted on from the last record,
    // never from the start of the file (records come in order).
    let bytes = text.as_bytes();
    let (mut counted_to, mut lines) = (0usize, 1usize);
    let mut line_at = |p: Option<&csv::Position>| {
        p.map_or(0, |p| {
            let mut at = (p.byte() as usize).min(bytes.len());
            while bytes.get(at).is_some_and(|b| matches!(b, b'\n' | b'\r')) {
                at += 1;
            }
            if at > counted_to {
                lines += bytes[counted_to..at]
                    .iter()
                    .filter(|&&b| b == b'\n')
                    .count();
                counted_to = at;
            }
            lines
        })
    };
    let expected: Vec<String> = std::iter::once("time".to_string())
        .chain((1..=n).map(|i| format!("u[{i}]")))
        .collect();
    let header = reader.headers().map_err(|e| err(1, e.to_string()))?;
    if header.iter().ne(expected.iter().map(String::as_str)) {
        let shown: String = header
            .iter()
            .collect::<Vec<_>>()
            .join(",")
            .chars()
            .take(80)
            .collect();
        return Err(err(
            1,
            format!(
                "the header is {shown:?}; a schedule starts with the line {}",
                expected.join(",")
            ),
        ));
    }
    for record in reader.records() {
        let record = record.map_err(|e| err(line_at(e.position()), e.to_string()))?;
        let line = line_at(record.position());
        let values: Result<Vec<f64>, _> = record.iter().map(str::parse::<f64>).collect();
        let values = values.map_err(|e| err(line, format!("not a number: {e}")))?;
        if values.len() != n + 1 {
            return Err(err(
                line,
                format!("{} values, expected time and {n} forces", values.len()),
            ));
        }
        if values.iter().any(|v| !v.is_finite()) {
            return Err(err(line, "values must be finite".into()));
        }
        let t = values[0];
        let expected_first = rows.is_empty() && t != 0.0;
        if expected_first || rows.last().is_some_and(|(p, _)| t <= *p) {
            return Err(err(
                line,
                format!("times must start at 0 and increase, got {t}"),
            ));
        }
        rows.push((t, values[1..].to_vec()));
    }
    if rows.is_empty() {
        return Err(err(2, "no rows after the header".into()));
    }
    Ok(rows)
}

/// Parameters from `name=value` pairs (the scenario's `[plant]` keys, which are also the FMU's
/// parameter names).
pub fn params_from(pairs: &[String]) -> Result<Params, ReplayError> {
    let bad = |p: &str, why: &str| {
        let shown: String = p.chars().take(60).collect();
        ReplayError::Param(format!("--set {shown:?}: {why}"))
    };
    let mut table = toml::Table::new();
    for p in pairs {
        let (k, v) = p
            .split_once('=')
            .ok_or_else(|| bad(p, "expected name=value"))?;
        let k = k.trim();
        if k.is_empty() || !k.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
            return Err(bad(p, "the name is not a parameter name"));
        }
        // One value, alone: a newline in it cannot set a second parameter.
        let one: toml::Table = toml::from_str(&format!("value = {}", v.trim()))
            .ok()
            .filter(|t: &toml::Table| t.len() == 1)
            .ok_or_else(|| bad(p, "the value is not one TOML value"))?;
        table.insert(k.to_owned(), one["value"].clone());
    }
    let text = toml::to_string(&table).expect("a table serialises");
    let params: Params = esaa_cosim::scenario::from_toml(&text)
        .map_err(|e| ReplayError::Param(format!("--set {e}")))?;
    params
        .validate()
        .map_err(|e| ReplayError::Param(format!("{}: {}", e.field, e.reason)))?;
    Ok(params)
}

/// Steps the plant through the schedule to `stop`, writing the CSV `time,y,y_true,T[1..n]` to
/// `out` as it goes (a replay at its 1e7-point limit holds one row in memory, not 2 GB).
pub fn replay(
    params: Params,
    rows: &[(f64, Vec<f64>)],
    dt: f64,
    stop: f64,
    out: &mut dyn std::io::Write,
) -> Result<(), ReplayError> {
    let n = params.actuators;
    let mut plant =
        Plant::new(params).map_err(|e| ReplayError::Param(format!("{}: {}", e.field, e.reason)))?;
    let mut line = String::from("time,y,y_true");
    for i in 1..=n {
        let _ = write!(line, ",T[{i}]");
    }
    line.push('\n');
    out.write_all(line.as_bytes())?;
    let mut sample = |t: f64, p: &Plant| {
        line.clear();
        let _ = write!(line, "{t:?},{:?},{:?}", p.y(), p.y_true());
        for v in p.temperatures() {
            let _ = write!(line, ",{v:?}");
        }
        line.push('\n');
        out.write_all(line.as_bytes())
    };
    sample(0.0, &plant)?;
    // Communication points: the regular grid k dt, and the schedule's change times between.
    let (mut t, mut k, mut row) = (0.0f64, 0u64, 0usize);
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1.0);
    while t < stop && !close(t, stop) {
        while row + 1 < rows.len() && (rows[row + 1].0 < t || close(rows[row + 1].0, t)) {
            row += 1;
        }
        let regular = (k + 1) as f64 * dt;
        let mut next = regular.min(stop);
        if let Some((change, _)) = rows.get(row + 1) {
            if *change < next && !close(*change, next) {
                next = *change;
            }
        }
        plant.step(&rows[row].1, next - t)?;
        if close(next, regular) {
            k += 1;
        }
        t = next;
        sample(t, &plant)?;
    }
    Ok(())
}
