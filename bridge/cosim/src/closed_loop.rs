//! The lockstep closed loop, written against two traits so that the same loop drives the
//! in-process plant and controller, an FMU, or a controller across the network:
//! measurement(k) -> command(k) -> step(t_k, h), with t_k = t0 + k h (no drift).

use crate::contract::{ControllerLink, Error, PlantLink, Reply, Sample};
use crate::trace::Trace;
use std::io::{IsTerminal, Write};
use std::time::Instant;

/// A finished or failed run: the trace holds every step completed before any failure.
pub struct Outcome {
    pub trace: Trace,
    pub error: Option<Error>,
    pub wall_time_s: f64,
    /// CPU time of this whole process (every thread: zenoh's, a spinning wait) over the loop.
    pub cpu_time_s: f64,
}

/// CPU time this process has used so far, s (0 where the clock is missing).
pub fn process_cpu_s() -> f64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes one timespec into the valid pointer given.
    if unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut ts) } != 0 {
        return 0.0;
    }
    ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
}

/// Runs `steps` lockstep steps of length `h` from `t0`, showing progress on a terminal unless
/// `label` is empty (a sweep shows its own).
pub fn run(
    plant: &mut dyn PlantLink,
    link: &mut dyn ControllerLink,
    t0: f64,
    h: f64,
    steps: u64,
    label: &str,
) -> Outcome {
    let n = plant.actuators();
    let mut trace = Trace::new(n, steps as usize);
    let mut sample = Sample {
        temperatures: vec![0.0; n],
        ..Sample::default()
    };
    let mut reply = Reply {
        u: vec![0.0; n],
        active: vec![false; n],
        ..Reply::default()
    };
    let mut progress = Progress::new(label, steps);
    let start = Instant::now();
    let cpu = process_cpu_s();
    let mut error = None;
    for k in 0..steps {
        let t = t0 + k as f64 * h;
        let result = plant
            .sample(&mut sample)
            .map_err(|e| format!("plant at t = {t} s (step {k}): {e}").into())
            .and_then(|()| {
                link.command(k, t, sample.y, &mut reply)
                    .map_err(|e| Error::from(format!("controller at step {k}: {e}")))
            })
            .and_then(|()| {
                if reply.u.len() != n || reply.active.len() != n {
                    return Err(format!(
                        "controller at step {k}: {} forces and {} flags for {n} actuators",
                        reply.u.len(),
                        reply.active.len()
                    )
                    .into());
                }
                trace.push(t, &sample, &reply);
                plant
                    .step(t, h, &reply.u)
                    .map_err(|e| format!("plant step at t = {t} s (step {k}): {e}").into())
            });
        if let Err(e) = result {
            error = Some(e);
            break;
        }
        progress.update(k + 1);
    }
    progress.finish();
    Outcome {
        trace,
        error,
        wall_time_s: start.elapsed().as_secs_f64(),
        cpu_time_s: process_cpu_s() - cpu,
    }
}

/// A one-line progress report on stderr, only when it is a terminal.
struct Progress {
    label: String,
    total: u64,
    shown: u64,
    enabled: bool,
}

impl Progress {
    fn new(label: &str, total: u64) -> Self {
        Self {
            label: label.into(),
            total,
            shown: 0,
            enabled: !label.is_empty() && std::io::stderr().is_terminal(),
        }
    }

    fn update(&mut self, done: u64) {
        let pct = done * 100 / self.total.max(1);
        if self.enabled && pct > self.shown {
            self.shown = pct;
            eprint!("\r{}: {pct:3}% ({done}/{} steps)", self.label, self.total);
            let _ = std::io::stderr().flush();
        }
    }

    fn finish(&self) {
        if self.enabled {
            eprintln!();
        }
    }
}
