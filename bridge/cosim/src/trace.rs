//! The run's trace (one row per communication step) and the metrics computed from it.
//!
//! A trace that fits its memory budget is held whole. A longer one (1e7 steps, or many
//! actuators) is spooled: every row goes to an anonymous temporary file as it is recorded, and
//! memory keeps only every s-th row, enough to draw the plots. Metrics are summed as rows arrive,
//! in row order, so they are the same either way, to the last bit.

use crate::contract::{Reply, Sample};
use serde::Serialize;
use std::fs::File;
use std::io::{BufReader, BufWriter, Read, Seek, Write};
use std::path::Path;

/// Bytes of rows a trace holds in memory at most: beyond, it spools to disk.
pub const MEMORY_BUDGET: usize = 64 << 20;
/// Rows a spooled trace keeps in memory for the plots, about (plots draw 3000 points a line).
const KEPT_ROWS: usize = 30_000;
/// Bytes of spooled rows gathered before they are written out.
const SPOOL_CHUNK: usize = 1 << 20;

/// Columns t, y, y_ref, y_true, y_hat, then u_i, g_i, T_i for every actuator.
///
/// The columns hold every row, or, once [`Trace::spooled`], every `stride`-th row (the whole
/// trace is in the spool, and [`Trace::write_csv`] writes it from there).
#[derive(Debug)]
pub struct Trace {
    pub n: usize,
    pub t: Vec<f64>,
    pub y: Vec<f64>,
    pub y_ref: Vec<f64>,
    pub y_true: Vec<f64>,
    pub y_hat: Vec<f64>,
    /// Row-major, n per step.
    pub u: Vec<f64>,
    pub g: Vec<bool>,
    pub temps: Vec<f64>,
    totals: Totals,
    spool: Option<Spool>,
}

/// Every row in binary (f64 little-endian; the flags as one byte each), in an unnamed file
/// that the system removes when the trace is dropped or the process dies: the rows written,
/// then the last ones still in `buf`.
#[derive(Debug)]
struct Spool {
    file: File,
    written: u64,
    buf: Vec<u8>,
    stride: usize,
    /// The first write that failed (a full disk): the CSV then fails with it.
    failed: Option<std::io::Error>,
}

/// The sums the metrics need, accumulated in row order.
#[derive(Clone, Copy, Debug)]
struct Totals {
    steps: usize,
    se_est: f64,
    se_true: f64,
    peak: f64,
    temp_sum: f64,
    u_sq: f64,
    u_peak: f64,
}

impl Default for Totals {
    fn default() -> Self {
        // The values an empty sum and fold give (`Iterator::sum` of f64 starts at -0.0).
        Self {
            steps: 0,
            se_est: -0.0,
            se_true: -0.0,
            peak: f64::NEG_INFINITY,
            temp_sum: -0.0,
            u_sq: -0.0,
            u_peak: 0.0,
        }
    }
}

/// Bytes of one row in memory and in the spool.
fn row_bytes(n: usize) -> usize {
    8 * (5 + 2 * n) + n
}

impl Trace {
    /// A trace for `steps` rows of `n` actuators, spooled when they exceed [`MEMORY_BUDGET`].
    pub fn new(n: usize, steps: usize) -> Self {
        Self::within(n, steps, MEMORY_BUDGET)
    }

    /// [`Trace::new`] with a memory budget of `bytes`. Where no temporary file can be made,
    /// the trace is held in memory (as before spooling existed) rather than lost.
    pub fn within(n: usize, steps: usize, bytes: usize) -> Self {
        let whole = steps.saturating_mul(row_bytes(n)) <= bytes;
        let spool = (!whole)
            .then(tempfile::tempfile)
            .and_then(|f| match f {
                Ok(file) => Some(file),
                Err(e) => {
                    log::warn!("trace: no temporary file ({e}): holding {steps} rows in memory");
                    None
                }
            })
            .map(|file| Spool {
                file,
                written: 0,
                buf: Vec::with_capacity(SPOOL_CHUNK + row_bytes(n)),
                stride: steps.div_ceil(KEPT_ROWS).max(1),
                failed: None,
            });
        let kept = match &spool {
            Some(s) => steps.div_ceil(s.stride),
            None => steps,
        };
        Self {
            n,
            t: Vec::with_capacity(kept),
            y: Vec::with_capacity(kept),
            y_ref: Vec::with_capacity(kept),
            y_true: Vec::with_capacity(kept),
            y_hat: Vec::with_capacity(kept),
            u: Vec::with_capacity(kept * n),
            g: Vec::with_capacity(kept * n),
            temps: Vec::with_capacity(kept * n),
            totals: Totals::default(),
            spool,
        }
    }

    /// Whether the rows are on disk and the columns hold every `stride`-th.
    pub fn spooled(&self) -> bool {
        self.spool.is_some()
    }

    pub fn push(&mut self, t: f64, s: &Sample, r: &Reply) {
        let tot = &mut self.totals;
        tot.se_est += (r.y_hat - r.y_ref).powi(2);
        tot.se_true += (s.y_true - r.y_ref).powi(2);
        for &v in &s.temperatures {
            tot.peak = tot.peak.max(v);
            tot.temp_sum += v;
        }
        for &v in &r.u {
            tot.u_sq += v * v;
            tot.u_peak = tot.u_peak.max(v.abs());
        }
        let k = tot.steps;
        tot.steps += 1;
        if let Some(spool) = &mut self.spool {
            spool.record(t, s, r);
            if !k.is_multiple_of(spool.stride) {
                return;
            }
        }
        self.t.push(t);
        self.y.push(s.y);
        self.y_ref.push(r.y_ref);
        self.y_true.push(s.y_true);
        self.y_hat.push(r.y_hat);
        self.u.extend_from_slice(&r.u);
        self.g.extend_from_slice(&r.active);
        self.temps.extend_from_slice(&s.temperatures);
    }

    /// Rows held in the columns (every row, unless spooled).
    pub fn len(&self) -> usize {
        self.t.len()
    }

    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Rows recorded, held or spooled.
    pub fn steps(&self) -> usize {
        self.totals.steps
    }

    /// Writes the CSV of every row; full precision (shortest round-trip form) so traces can be
    /// compared. A spooled trace is read back from its file (which this rewinds).
    pub fn write_csv(&self, path: &Path) -> std::io::Result<()> {
        let mut w = BufWriter::new(File::create(path)?);
        writeln!(w, "{}", columns(self.n).join(","))?;
        self.for_each_row(|row| csv_row(&mut w, &row))?;
        w.flush()
    }

    /// Calls `f` with every row recorded, in order: from memory, or read back from the spool
    /// (which this rewinds). One reader for every format a trace is written in.
    pub fn for_each_row(
        &self,
        mut f: impl FnMut(Row<'_>) -> std::io::Result<()>,
    ) -> std::io::Result<()> {
        let n = self.n;
        let Some(spool) = &self.spool else {
            for k in 0..self.t.len() {
                let at = k * n..(k + 1) * n;
                f(Row {
                    head: [
                        self.t[k],
                        self.y[k],
                        self.y_ref[k],
                        self.y_true[k],
                        self.y_hat[k],
                    ],
                    u: &self.u[at.clone()],
                    g: &self.g[at.clone()],
                    temps: &self.temps[at],
                })?;
            }
            return Ok(());
        };
        if let Some(e) = &spool.failed {
            return Err(std::io::Error::new(e.kind(), format!("trace spool: {e}")));
        }
        // The file's cursor is shared: back to the end once read, where rows go next.
        let mut file = &spool.file;
        file.rewind()?;
        let written = BufReader::with_capacity(SPOOL_CHUNK, file.take(spool.written));
        let mut rows = written.chain(&spool.buf[..]);
        let mut bytes = vec![0u8; row_bytes(n)];
        let (mut u, mut g, mut temps) = (vec![0.0; n], vec![false; n], vec![0.0; n]);
        for _ in 0..self.totals.steps {
            rows.read_exact(&mut bytes)?;
            let x = |i: usize| {
                let at = 8 * i;
                f64::from_le_bytes(bytes[at..at + 8].try_into().expect("8 bytes"))
            };
            let head = [x(0), x(1), x(2), x(3), x(4)];
            for i in 0..n {
                u[i] = x(5 + i);
                temps[i] = x(5 + n + i);
                g[i] = bytes[8 * (5 + 2 * n) + i] != 0;
            }
            f(Row {
                head,
                u: &u,
                g: &g,
                temps: &temps,
            })?;
        }
        file.seek(std::io::SeekFrom::End(0))?;
        Ok(())
    }

    /// The run's figures, from every row recorded.
    pub fn metrics(&self) -> Metrics {
        let t = &self.totals;
        let rows = t.steps.max(1) as f64;
        Metrics {
            mse_est_cm2: t.se_est / rows,
            mse_true_cm2: t.se_true / rows,
            peak_temperature: t.peak,
            mean_temperature: t.temp_sum / (t.steps * self.n).max(1) as f64,
            u_rms: (t.u_sq / rows).sqrt(),
            u_peak: t.u_peak,
            steps: t.steps,
        }
    }
}

impl Spool {
    /// One row: t, y, y_ref, y_true, y_hat, u, T as f64, then the flags as bytes. After a
    /// failed write nothing more is written: the CSV reports the failure.
    fn record(&mut self, t: f64, s: &Sample, r: &Reply) {
        if self.failed.is_some() {
            return;
        }
        for v in [t, s.y, r.y_ref, s.y_true, r.y_hat]
            .iter()
            .chain(&r.u)
            .chain(&s.temperatures)
        {
            self.buf.extend_from_slice(&v.to_le_bytes());
        }
        self.buf.extend(r.active.iter().map(|&a| u8::from(a)));
        if self.buf.len() >= SPOOL_CHUNK {
            match self.file.write_all(&self.buf) {
                Ok(()) => self.written += self.buf.len() as u64,
                Err(e) => self.failed = Some(e),
            }
            self.buf.clear();
        }
    }
}

/// The names of a trace's columns for `n` actuators, in order: trace.csv's header, and every
/// other format's.
pub fn columns(n: usize) -> Vec<String> {
    let head = ["t", "y", "y_ref", "y_true", "y_hat"].map(String::from);
    let per = |p: &'static str| (1..=n).map(move |i| format!("{p}{i}"));
    head.into_iter()
        .chain(per("u"))
        .chain(per("g"))
        .chain(per("T"))
        .collect()
}

/// One row of a trace: t, y, y_ref, y_true, y_hat, then each actuator's force, flag and
/// temperature.
pub struct Row<'a> {
    pub head: [f64; 5],
    pub u: &'a [f64],
    pub g: &'a [bool],
    pub temps: &'a [f64],
}

fn csv_row(w: &mut impl Write, row: &Row<'_>) -> std::io::Result<()> {
    let [t, y, y_ref, y_true, y_hat] = row.head;
    write!(w, "{t},{y},{y_ref},{y_true},{y_hat}")?;
    for v in row.u {
        write!(w, ",{v}")?;
    }
    for g in row.g {
        write!(w, ",{}", u8::from(*g))?;
    }
    for v in row.temps {
        write!(w, ",{v}")?;
    }
    writeln!(w)
}

/// Figures of one run.
#[derive(Clone, Debug, Serialize)]
pub struct Metrics {
    /// The paper's MSE: mean of (C z^ - y_d)², estimated output vs reference, cm².
    pub mse_est_cm2: f64,
    /// Mean of (C z - y_d)², true output vs reference, cm².
    pub mse_true_cm2: f64,
    pub peak_temperature: f64,
    /// Mean over actuators and time.
    pub mean_temperature: f64,
    /// sqrt(mean_k ||u_k||²), cN.
    pub u_rms: f64,
    /// max_k,i |u_i|, cN.
    pub u_peak: f64,
    pub steps: usize,
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// `steps` rows of random values (negative zeros and tiny values among them) for `n` actuators.
    fn rows(n: usize, steps: usize) -> Vec<(f64, Sample, Reply)> {
        let mut rng = rand::rngs::StdRng::seed_from_u64(3);
        let v = |rng: &mut rand::rngs::StdRng| match rng.random_range(0..50) {
            0 => -0.0,
            1 => 1e-300,
            _ => rng.random_range(-1e3..1e3),
        };
        (0..steps)
            .map(|k| {
                let s = Sample {
                    y: v(&mut rng),
                    y_true: v(&mut rng),
                    temperatures: (0..n).map(|_| v(&mut rng)).collect(),
                };
                let r = Reply {
                    u: (0..n).map(|_| v(&mut rng)).collect(),
                    active: (0..n).map(|_| rng.random_bool(0.5)).collect(),
                    y_hat: v(&mut rng),
                    y_ref: v(&mut rng),
                };
                (k as f64 * 1e-3, s, r)
            })
            .collect()
    }

    fn csv(trace: &Trace) -> String {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("trace.csv");
        trace.write_csv(&path).unwrap();
        std::fs::read_to_string(path).unwrap()
    }

    #[test]
    fn a_spooled_trace_writes_the_same_csv_and_metrics_as_one_held_whole() {
        let (n, steps) = (3, 100_000);
        let mut whole = Trace::within(n, steps, usize::MAX);
        // A budget of 1 KB: the rows go to disk, every 4th is kept for the plots.
        let mut spooled = Trace::within(n, steps, 1000);
        assert!(!whole.spooled() && spooled.spooled());
        for (t, s, r) in rows(n, steps) {
            whole.push(t, &s, &r);
            spooled.push(t, &s, &r);
        }
        assert_eq!(spooled.steps(), steps);
        assert_eq!(whole.len(), steps);
        assert_eq!(spooled.len(), steps.div_ceil(4));
        assert_eq!(spooled.t[1], whole.t[4]);
        assert!(spooled.temps.len() <= KEPT_ROWS * n);
        let text = csv(&whole);
        assert_eq!(text.lines().count(), steps + 1);
        assert_eq!(csv(&spooled), text);
        // Written twice, the same (the spool's cursor is back at its end).
        assert_eq!(csv(&spooled), text);
        let json = |m: Metrics| serde_json::to_string(&m).unwrap();
        assert_eq!(json(spooled.metrics()), json(whole.metrics()));
    }

    #[test]
    fn metrics_are_the_sums_over_every_row_in_row_order() {
        // The formulas as they were computed from the columns before metrics were summed
        // online: the paper's table depends on them to the last bit.
        let (n, steps) = (4, 5_000);
        let mut tr = Trace::new(n, steps);
        for (t, s, r) in rows(n, steps) {
            tr.push(t, &s, &r);
        }
        let len = tr.len() as f64;
        let mse = |a: &[f64]| {
            a.iter()
                .zip(&tr.y_ref)
                .map(|(y, r)| (y - r).powi(2))
                .sum::<f64>()
                / len
        };
        let m = tr.metrics();
        assert_eq!(m.mse_est_cm2.to_bits(), mse(&tr.y_hat).to_bits());
        assert_eq!(m.mse_true_cm2.to_bits(), mse(&tr.y_true).to_bits());
        let peak = tr.temps.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        assert_eq!(m.peak_temperature.to_bits(), peak.to_bits());
        let mean = tr.temps.iter().sum::<f64>() / tr.temps.len() as f64;
        assert_eq!(m.mean_temperature.to_bits(), mean.to_bits());
        let u_sq: f64 = tr.u.iter().map(|v| v * v).sum();
        assert_eq!(m.u_rms.to_bits(), (u_sq / len).sqrt().to_bits());
        let u_peak = tr.u.iter().map(|v| v.abs()).fold(0.0, f64::max);
        assert_eq!(m.u_peak.to_bits(), u_peak.to_bits());
        let empty = Trace::new(n, 0).metrics();
        assert_eq!(
            (empty.steps, empty.mse_true_cm2.to_bits()),
            (0, (-0.0f64).to_bits())
        );
    }
}
