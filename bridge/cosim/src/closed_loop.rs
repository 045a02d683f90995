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

/// One run of the loop: its plant and controller, and where it stands.
pub struct Lockstep<'a> {
    pub plant: &'a mut dyn PlantLink,
    pub link: &'a mut dyn ControllerLink,
    /// Communication points t0 + k h, k = 0..steps.
    pub t0: f64,
    pub h: f64,
    pub steps: u64,
}

/// A [`Lockstep`] under way.
struct Going<'a> {
    run: Lockstep<'a>,
    k: u64,
    trace: Trace,
    sample: Sample,
    reply: Reply,
    error: Option<Error>,
    start: Instant,
    cpu: f64,
    /// Wall and CPU time at the end, once it ended.
    ended: Option<(f64, f64)>,
}

impl<'a> Going<'a> {
    fn new(run: Lockstep<'a>) -> Self {
        let n = run.plant.actuators();
        Self {
            trace: Trace::new(n, run.steps as usize),
            sample: Sample {
                temperatures: vec![0.0; n],
                ..Sample::default()
            },
            reply: Reply {
                u: vec![0.0; n],
                active: vec![false; n],
                ..Reply::default()
            },
            run,
            k: 0,
            error: None,
            start: Instant::now(),
            cpu: process_cpu_s(),
            ended: None,
        }
    }

    fn t(&self) -> f64 {
        self.run.t0 + self.k as f64 * self.run.h
    }

    fn going(&self) -> bool {
        self.ended.is_none()
    }

    /// Samples the plant and asks for the command of step k.
    fn ask(&mut self) {
        let (k, t) = (self.k, self.t());
        let asked = self
            .run
            .plant
            .sample(&mut self.sample)
            .map_err(|e| format!("plant at t = {t} s (step {k}): {e}").into())
            .and_then(|()| {
                self.run
                    .link
                    .ask(k, t, self.sample.y)
                    .map_err(|e| Error::from(format!("controller at step {k}: {e}")))
            });
        if let Err(e) = asked {
            self.end(Some(e));
        }
    }

    /// Takes the command, records the step and advances the plant to t_(k+1).
    fn apply(&mut self) {
        let (k, t, n) = (self.k, self.t(), self.reply.u.len());
        let applied = self
            .run
            .link
            .answer(&mut self.reply)
            .map_err(|e| Error::from(format!("controller at step {k}: {e}")))
            .and_then(|()| {
                if self.reply.u.len() != n || self.reply.active.len() != n {
                    return Err(format!(
                        "controller at step {k}: {} forces and {} flags for {n} actuators",
                        self.reply.u.len(),
                        self.reply.active.len()
                    )
                    .into());
                }
                self.trace.push(t, &self.sample, &self.reply);
                self.run
                    .plant
                    .step(t, self.run.h, &self.reply.u)
                    .map_err(|e| format!("plant step at t = {t} s (step {k}): {e}").into())
            });
        match applied {
            Err(e) => self.end(Some(e)),
            Ok(()) => {
                self.k += 1;
                if self.k >= self.run.steps {
                    self.end(None);
                }
            }
        }
    }

    fn end(&mut self, error: Option<Error>) {
        self.error = error;
        self.ended = Some((
            self.start.elapsed().as_secs_f64(),
            process_cpu_s() - self.cpu,
        ));
    }

    fn outcome(self) -> Outcome {
        let (wall_time_s, cpu_time_s) = self.ended.unwrap_or_default();
        Outcome {
            trace: self.trace,
            error: self.error,
            wall_time_s,
            cpu_time_s,
        }
    }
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
    let mut progress = Progress::new(label, steps);
    let mut one = Going::new(Lockstep {
        plant,
        link,
        t0,
        h,
        steps,
    });
    if steps == 0 {
        one.end(None);
    }
    while one.going() {
        one.ask();
        if one.going() {
            one.apply();
        }
        progress.update(one.k);
    }
    progress.finish();
    one.outcome()
}

/// Runs several runs together from one thread: each round asks every run still going for its
/// command, then applies them all. Controllers reached through one lane then get one message a
/// round for all of them, and this thread wakes once a round, not once a run. Each run's
/// outcome is what [`run`] gives it alone; its times run from the start to its own end.
pub fn run_together(runs: Vec<Lockstep<'_>>) -> Vec<Outcome> {
    let mut all: Vec<Going> = runs.into_iter().map(Going::new).collect();
    for g in all.iter_mut().filter(|g| g.run.steps == 0) {
        g.end(None);
    }
    let mut asked = Vec::with_capacity(all.len());
    loop {
        asked.clear();
        for (i, g) in all.iter_mut().enumerate().filter(|(_, g)| g.going()) {
            g.ask();
            if g.going() {
                asked.push(i);
            }
        }
        if asked.is_empty() {
            break;
        }
        for &i in &asked {
            all[i].apply();
        }
    }
    all.into_iter().map(Going::outcome).collect()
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
