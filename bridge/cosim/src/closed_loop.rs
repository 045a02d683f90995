//! The lockstep closed loop, written against two traits so that the same loop drives the
//! in-process plant and controller, an FMU, or a controller across the network:
//! measurement(k) -> command(k) -> step(t_k, h), with t_k = t0 + k h (no drift).

use crate::contract::{ControllerLink, Failure, PlantLink, Reply, Sample};
use crate::trace::Trace;
use std::time::Instant;

/// A finished or failed run: the trace holds every step completed before any failure.
pub struct Outcome {
    pub trace: Trace,
    pub error: Option<Failure>,
    pub wall_time_s: f64,
    /// CPU time of this whole process (every thread: zenoh's, a spinning wait) over the loop.
    pub cpu_time_s: f64,
}

/// One run of the loop as [`run_together`] holds it: its plant and its controller, borrowed or
/// owned.
pub trait Member {
    fn plant(&mut self) -> &mut dyn PlantLink;
    fn link(&mut self) -> &mut dyn ControllerLink;
}

/// A run's communication points: t0 + k h, k = 0..steps.
#[derive(Clone, Copy, Debug)]
pub struct Schedule {
    pub t0: f64,
    pub h: f64,
    pub steps: u64,
}

/// A run under way.
struct Going<M> {
    member: M,
    at: Schedule,
    k: u64,
    trace: Trace,
    sample: Sample,
    reply: Reply,
    error: Option<Failure>,
    start: Instant,
    cpu: f64,
    /// Wall and CPU time at the end, once it ended.
    ended: Option<(f64, f64)>,
}

impl<M: Member> Going<M> {
    fn new(mut member: M, at: Schedule) -> Self {
        let n = member.plant().actuators();
        let mut going = Self {
            trace: Trace::new(n, at.steps as usize),
            sample: Sample {
                temperatures: vec![0.0; n],
                ..Sample::default()
            },
            reply: Reply {
                u: vec![0.0; n],
                active: vec![false; n],
                ..Reply::default()
            },
            member,
            at,
            k: 0,
            error: None,
            start: Instant::now(),
            cpu: crate::sched::process_cpu_s(),
            ended: None,
        };
        if at.steps == 0 {
            going.end(None);
        }
        going
    }

    fn t(&self) -> f64 {
        self.at.t0 + self.k as f64 * self.at.h
    }

    fn going(&self) -> bool {
        self.ended.is_none()
    }

    /// Samples the plant and asks for the command of step k.
    fn ask(&mut self) {
        let (k, t) = (self.k, self.t());
        if crate::watch::stopped() {
            return self.end(Some(Failure::Failed(format!(
                "{} at step {k}",
                crate::watch::INTERRUPTED
            ))));
        }
        let asked = self
            .member
            .plant()
            .sample(&mut self.sample)
            .map_err(|e| e.at(format_args!("plant at t = {t} s (step {k})")))
            .and_then(|()| {
                self.member
                    .link()
                    .ask(k, t, self.sample.y)
                    .map_err(|e| e.at(format_args!("controller at step {k}")))
            });
        if let Err(e) = asked {
            self.end(Some(e));
        }
    }

    /// Takes the command, records the step and advances the plant to t_(k+1).
    fn apply(&mut self) {
        let (k, t, n) = (self.k, self.t(), self.reply.u.len());
        let applied = self
            .member
            .link()
            .answer(&mut self.reply)
            .map_err(|e| e.at(format_args!("controller at step {k}")))
            .and_then(|()| {
                if self.reply.u.len() != n || self.reply.active.len() != n {
                    return Err(Failure::Injection(format!(
                        "controller at step {k}: {} forces and {} flags for {n} actuators",
                        self.reply.u.len(),
                        self.reply.active.len()
                    )));
                }
                self.trace.push(t, &self.sample, &self.reply);
                self.member
                    .plant()
                    .step(t, self.at.h, &self.reply.u)
                    .map_err(|e| e.at(format_args!("plant step at t = {t} s (step {k})")))
            });
        match applied {
            Err(e) => self.end(Some(e)),
            Ok(()) => {
                self.k += 1;
                crate::watch::stepped();
                if self.k >= self.at.steps {
                    self.end(None);
                }
            }
        }
    }

    fn end(&mut self, error: Option<Failure>) {
        self.member.link().end();
        self.error = error;
        self.ended = Some((
            self.start.elapsed().as_secs_f64(),
            crate::sched::process_cpu_s() - self.cpu,
        ));
    }

    fn outcome(self) -> (M, Outcome) {
        let (wall_time_s, cpu_time_s) = self.ended.unwrap_or_default();
        let outcome = Outcome {
            trace: self.trace,
            error: self.error,
            wall_time_s,
            cpu_time_s,
        };
        (self.member, outcome)
    }
}

/// A plant and a controller borrowed for [`run`].
struct Pair<'a>(&'a mut dyn PlantLink, &'a mut dyn ControllerLink);

impl Member for Pair<'_> {
    fn plant(&mut self) -> &mut dyn PlantLink {
        self.0
    }

    fn link(&mut self) -> &mut dyn ControllerLink {
        self.1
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
    let mut one = Going::new(Pair(plant, link), Schedule { t0, h, steps });
    while one.going() {
        one.ask();
        if one.going() {
            one.apply();
        }
        progress.update(one.k);
    }
    progress.finish();
    one.outcome().1
}

/// Runs several runs together from one thread, each from the moment it arrives on `incoming`
/// until it ends; returns when `incoming` is closed and every run has ended, each with its
/// outcome, in the order they ended. Each round asks every run going for its command, then
/// applies them all: controllers reached through one lane then get one message a round for all
/// of them, and this thread wakes once a round, not once a run. A run's outcome is what [`run`]
/// gives it alone; its times run from its arrival to its end.
pub fn run_together<M: Member>(
    incoming: std::sync::mpsc::Receiver<(M, Schedule)>,
) -> Vec<(M, Outcome)> {
    use std::sync::mpsc::TryRecvError;
    let (mut going, mut ended): (Vec<Going<M>>, Vec<(M, Outcome)>) = (Vec::new(), Vec::new());
    let mut open = true;
    loop {
        // New runs join between rounds; with none going, wait for one.
        while open {
            let next = if going.is_empty() {
                incoming.recv().map_err(|_| TryRecvError::Disconnected)
            } else {
                incoming.try_recv()
            };
            match next {
                Ok((member, at)) => going.push(Going::new(member, at)),
                Err(TryRecvError::Empty) => break,
                Err(TryRecvError::Disconnected) => open = false,
            }
        }
        if going.is_empty() {
            return ended;
        }
        for g in going.iter_mut().filter(|g| g.going()) {
            g.ask();
        }
        for g in going.iter_mut().filter(|g| g.going()) {
            g.apply();
        }
        let (done, rest): (Vec<_>, Vec<_>) = going.into_iter().partition(|g| !g.going());
        going = rest;
        ended.extend(done.into_iter().map(Going::outcome));
    }
}

/// A one-line progress report on stderr (indicatif draws it only on a terminal), redrawn when
/// the percentage changes: the check per step is one division.
struct Progress {
    bar: indicatif::ProgressBar,
    total: u64,
    shown: u64,
}

impl Progress {
    fn new(label: &str, total: u64) -> Self {
        let bar = if label.is_empty() {
            indicatif::ProgressBar::hidden()
        } else {
            let bar = indicatif::ProgressBar::new(total);
            bar.set_style(
                indicatif::ProgressStyle::with_template(
                    "{prefix}: {percent:>3}% ({pos}/{len} steps)",
                )
                .expect("a valid template"),
            );
            bar.set_prefix(label.to_string());
            bar
        };
        Self {
            bar,
            total,
            shown: 0,
        }
    }

    fn update(&mut self, done: u64) {
        let pct = done * 100 / self.total.max(1);
        if pct > self.shown {
            self.shown = pct;
            self.bar.set_position(done);
        }
    }

    fn finish(&self) {
        self.bar.finish();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contract::Reply;
    use crate::inproc::{InProcess, ModelPlant};
    use std::sync::{Arc, Mutex};

    /// The in-process controller, noting each ask and the end in a log the runs share.
    struct Noted {
        name: &'static str,
        inner: InProcess,
        log: Arc<Mutex<Vec<String>>>,
    }

    impl ControllerLink for Noted {
        fn ask(&mut self, k: u64, t: f64, y: f64) -> Result<(), Failure> {
            self.log
                .lock()
                .unwrap()
                .push(format!("{} ask {k}", self.name));
            self.inner.ask(k, t, y)
        }

        fn answer(&mut self, reply: &mut Reply) -> Result<(), Failure> {
            self.inner.answer(reply)
        }

        fn end(&mut self) {
            self.log.lock().unwrap().push(format!("{} end", self.name));
        }
    }

    struct Run(ModelPlant, Noted);

    impl Member for Run {
        fn plant(&mut self) -> &mut dyn PlantLink {
            &mut self.0
        }

        fn link(&mut self) -> &mut dyn ControllerLink {
            &mut self.1
        }
    }

    #[test]
    fn a_run_that_ends_first_lets_go_of_its_link_before_the_others_step_on() {
        let s = crate::scenario::paper_case(4);
        let log = Arc::new(Mutex::new(Vec::new()));
        let (tx, rx) = std::sync::mpsc::channel();
        for (name, steps) in [("short", 3), ("long", 6)] {
            let planned = crate::run::plan_run(&s, steps).unwrap();
            let plant = ModelPlant(esaa_model::Plant::new(s.plant.clone()).unwrap());
            let link = Noted {
                name,
                inner: InProcess::new(planned.controller),
                log: log.clone(),
            };
            let at = Schedule {
                t0: 0.0,
                h: s.dt,
                steps,
            };
            tx.send((Run(plant, link), at)).unwrap();
        }
        drop(tx);
        let ended = run_together(rx);
        assert_eq!(ended.len(), 2);
        assert!(ended.iter().all(|(_, o)| o.error.is_none()));
        let log = log.lock().unwrap();
        let at = |e: &str| log.iter().position(|l| l == e).expect(e);
        assert!(
            at("short end") < at("long ask 3"),
            "the short run's link heard of its end only after the long run stepped on: {log:?}"
        );
        assert_eq!(log.iter().filter(|l| l.ends_with(" end")).count(), 2);
    }
}
