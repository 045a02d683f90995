//! The run's trace (one row per communication step) and the metrics computed from it.

use crate::contract::{Reply, Sample};
use serde::Serialize;
use std::io::Write;
use std::path::Path;

/// Columns t, y, y_ref, y_true, y_hat, then u_i, g_i, T_i for every actuator.
#[derive(Clone, Debug)]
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
}

impl Trace {
    pub fn new(n: usize, capacity: usize) -> Self {
        Self {
            n,
            t: Vec::with_capacity(capacity),
            y: Vec::with_capacity(capacity),
            y_ref: Vec::with_capacity(capacity),
            y_true: Vec::with_capacity(capacity),
            y_hat: Vec::with_capacity(capacity),
            u: Vec::with_capacity(capacity * n),
            g: Vec::with_capacity(capacity * n),
            temps: Vec::with_capacity(capacity * n),
        }
    }

    pub fn push(&mut self, t: f64, s: &Sample, r: &Reply) {
        self.t.push(t);
        self.y.push(s.y);
        self.y_ref.push(r.y_ref);
        self.y_true.push(s.y_true);
        self.y_hat.push(r.y_hat);
        self.u.extend_from_slice(&r.u);
        self.g.extend_from_slice(&r.active);
        self.temps.extend_from_slice(&s.temperatures);
    }

    pub fn len(&self) -> usize {
        self.t.len()
    }

    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    pub fn u_row(&self, k: usize) -> &[f64] {
        &self.u[k * self.n..(k + 1) * self.n]
    }

    /// Writes the CSV; full precision (shortest round-trip form) so traces can be compared.
    pub fn write_csv(&self, path: &Path) -> std::io::Result<()> {
        let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
        write!(w, "t,y,y_ref,y_true,y_hat")?;
        for prefix in ["u", "g", "T"] {
            for i in 1..=self.n {
                write!(w, ",{prefix}{i}")?;
            }
        }
        writeln!(w)?;
        for k in 0..self.len() {
            write!(
                w,
                "{},{},{},{},{}",
                self.t[k], self.y[k], self.y_ref[k], self.y_true[k], self.y_hat[k]
            )?;
            let row = k * self.n..(k + 1) * self.n;
            for v in &self.u[row.clone()] {
                write!(w, ",{v}")?;
            }
            for g in &self.g[row.clone()] {
                write!(w, ",{}", u8::from(*g))?;
            }
            for v in &self.temps[row] {
                write!(w, ",{v}")?;
            }
            writeln!(w)?;
        }
        w.flush()
    }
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

impl Metrics {
    pub fn of(trace: &Trace) -> Self {
        let n = trace.len().max(1) as f64;
        let mse = |a: &[f64]| {
            a.iter()
                .zip(&trace.y_ref)
                .map(|(y, r)| (y - r).powi(2))
                .sum::<f64>()
                / n
        };
        let peak = trace
            .temps
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max);
        let mean_t = trace.temps.iter().sum::<f64>() / trace.temps.len().max(1) as f64;
        let u_sq: f64 = trace.u.iter().map(|v| v * v).sum();
        Self {
            mse_est_cm2: mse(&trace.y_hat),
            mse_true_cm2: mse(&trace.y_true),
            peak_temperature: peak,
            mean_temperature: mean_t,
            u_rms: (u_sq / n).sqrt(),
            u_peak: trace.u.iter().map(|v| v.abs()).fold(0.0, f64::max),
            steps: trace.len(),
        }
    }
}
