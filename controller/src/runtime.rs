//! The control tick: estimator update, tracking law, mask, prediction. Allocation-free.

use crate::estimator::{kalman_gains, KalmanGains};
use crate::plan::one_based;
use crate::solvers::dense::spectral_radius;
use crate::{Design, Mode, Plan, PlanError, Reference, Selection, TrackingProblem};
use esaa_model::{discretize, Lti, Params, Thermal};
use nalgebra::{DMatrix, DVector};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::{Arc, Condvar, Mutex, PoisonError};
use std::time::{Duration, Instant};

/// What the controller answers to measurement k.
#[derive(Clone, Copy, Debug)]
pub struct Actuation<'a> {
    pub step: u64,
    /// Forces, cN, zero for inactive actuators.
    pub u: &'a [f64],
    pub active: &'a [bool],
    /// Estimated output C z^ after the measurement update, cm.
    pub y_hat: f64,
    /// Reference y_d(t_k), cm.
    pub y_ref: f64,
}

#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum TickError {
    #[error("measurement for step {got} arrived, step {expected} was expected")]
    OutOfOrder { expected: u64, got: u64 },
    #[error("measurement for step {step} is not finite ({value})")]
    NonFinite { step: u64, value: f64 },
    /// The thermal mode's gain for new weights did not solve, or would not hold the sampled
    /// loop stable: the run stops rather than go on with a gain it cannot vouch for.
    #[error(
        "step {step}: the gain for the weights R = {} {reason}",
        Weights(weights)
    )]
    Reweight {
        step: u64,
        weights: Vec<f64>,
        reason: String,
    },
}

/// Weights as an error shows them: every one for a small array, their range for a large one.
struct Weights<'a>(&'a [f64]);

impl std::fmt::Display for Weights<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let w = self.0;
        if w.len() <= 10 {
            return write!(f, "{w:?}");
        }
        let (lo, hi) = w
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &x| {
                (l.min(x), h.max(x))
            });
        write!(f, "[{} actuators, from {lo} to {hi}]", w.len())
    }
}

/// What evolves in a [`Controller`] from tick to tick: with the same plan, a controller restored
/// to it answers exactly as the one it was taken from (an FMU state).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TickState {
    /// The next step expected.
    pub step: u64,
    pub segment: usize,
    /// The prior estimate for `step`.
    pub zhat: Vec<f64>,
    /// The reference generator's state at `step`.
    pub r: Vec<f64>,
    /// The last command.
    pub u: Vec<f64>,
    /// Thermal mode: the predicted temperatures after the last command.
    #[serde(default)]
    pub temperatures: Vec<f64>,
    /// Thermal mode: the weights of the gain in use.
    #[serde(default)]
    pub weights: Vec<f64>,
    /// Thermal mode: the weights whose gain is being solved, to take effect at the end of the
    /// period under way (empty: none).
    #[serde(default)]
    pub pending: Vec<f64>,
}

/// Why a [`TickState`] does not fit a controller ([`Controller::restore`]).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum RestoreError {
    #[error("a state of another controller (its dimensions or segments differ)")]
    Shape,
    #[error("segment {segment} is not the one of step {step}")]
    Segment { segment: usize, step: u64 },
    #[error("a state holding non-finite values")]
    NonFinite,
    #[error("a state whose weights give no certified gain")]
    Weights,
}

/// The thermal mode ([`Mode::Thermal`]): the controller predicts every actuator's temperature
/// from its own commands with the plant's thermal model, and at the end of every period of
/// `every` steps asks for the gain with R_i from [`Selection::thermal_weight`]. That gain is
/// solved on a thread of its own while the run goes on, and takes effect one period later
/// (from the first step of the period after next), so the gain sequence is a function of the
/// commands alone: any master, in process or over the wire, gets the same one.
#[derive(Clone)]
struct Reweighting {
    solver: Arc<Solver>,
    selection: Selection,
    r: f64,
    heat: Thermal,
    h: f64,
    decay: f64,
    every: u64,
    temperatures: Vec<f64>,
    weights: Vec<f64>,
    pending: Option<Pending>,
}

/// What a re-solve needs, shared with the thread that solves it.
struct Solver {
    problem: TrackingProblem,
    sampled: Arc<Sampled>,
}

/// The sampled plant x+ = Ad x + Bd u: the tick's prediction, and a re-solve's certificate.
struct Sampled {
    ad: DMatrix<f64>,
    bd: DMatrix<f64>,
}

impl Solver {
    /// The gain of every actuator under weights R = diag(`weights`), certified as
    /// [`Controller::new`] certifies the plan's: the sampled state feedback Ad - Bd K_z of
    /// spectral radius < 1.
    fn gain(&self, weights: &[f64]) -> Result<DMatrix<f64>, String> {
        let all: Vec<usize> = (0..weights.len()).collect();
        let tracker = self
            .problem
            .solve_weighted(&all, weights)
            .map_err(|e| format!("did not solve: {e}"))?;
        let Sampled { ad, bd } = &*self.sampled;
        let closed = ad - bd * tracker.gain.columns(0, ad.nrows());
        match spectral_radius(&closed) {
            Some(r) if r < 1.0 => Ok(tracker.gain),
            r => Err(format!(
                "leaves the sampled loop unstable (spectral radius {})",
                r.unwrap_or(f64::NAN)
            )),
        }
    }
}

/// A gain being solved: its weights, the step it was asked at, and the real-time instant by
/// which the tick that puts it in must have it.
#[derive(Clone)]
struct Pending {
    weights: Vec<f64>,
    asked: u64,
    deadline: Instant,
    slot: Arc<Slot>,
}

/// Where the solving thread leaves its gain.
#[derive(Default)]
struct Slot {
    gain: Mutex<Option<Result<DMatrix<f64>, String>>>,
    ready: Condvar,
}

impl Reweighting {
    /// The real time a re-solve has: the period it runs through.
    fn period(&self) -> Duration {
        Duration::from_secs_f64(self.every as f64 * self.h)
    }

    /// Starts solving the gain for `weights`, asked at `step`, on a thread of its own.
    fn ask(&mut self, weights: Vec<f64>, step: u64) -> Result<(), String> {
        let slot = Arc::new(Slot::default());
        let (solver, into, w) = (self.solver.clone(), slot.clone(), weights.clone());
        std::thread::Builder::new()
            .name("esaa-reweigh".into())
            .spawn(move || {
                let gain = catch_unwind(AssertUnwindSafe(|| solver.gain(&w)))
                    .unwrap_or_else(|_| Err("failed inside its solver".into()));
                *into.gain.lock().unwrap_or_else(PoisonError::into_inner) = Some(gain);
                into.ready.notify_all();
            })
            .map_err(|e| format!("could not be solved: no thread for it ({e})"))?;
        self.pending = Some(Pending {
            weights,
            asked: step,
            deadline: Instant::now() + self.period(),
            slot,
        });
        Ok(())
    }

    /// The gain asked for one period ago, waited for at most until its deadline: a loop that
    /// runs ahead of real time may wait here, one at real time finds it solved.
    fn take(&self, p: &Pending) -> Result<DMatrix<f64>, String> {
        let lock = p.slot.gain.lock().unwrap_or_else(PoisonError::into_inner);
        let left = p.deadline.saturating_duration_since(Instant::now());
        let (gain, _) = p
            .slot
            .ready
            .wait_timeout_while(lock, left, |g| g.is_none())
            .unwrap_or_else(PoisonError::into_inner);
        gain.clone().unwrap_or_else(|| {
            Err(format!(
                "asked at step {} was not solved within the {} s of real time it had (one \
                 reweight_period): this array needs a longer selection.reweight_period",
                p.asked,
                self.period().as_secs_f64()
            ))
        })
    }

    /// Whether `weights` are weights the law can give: one per actuator, each between R and
    /// its cap.
    fn lawful(&self, weights: &[f64]) -> bool {
        let most = self.selection.thermal_weight(self.r, f64::INFINITY);
        weights.len() == self.temperatures.len()
            && weights.iter().all(|w| (self.r..=most).contains(w))
    }
}

#[derive(Clone)]
struct Segment {
    start: u64,
    gain: usize,
    mask: Vec<bool>,
}

/// The controller of one run, with everything prepared by [`Plan`].
#[derive(Clone)]
pub struct Controller {
    sampled: Arc<Sampled>,
    output: usize,
    kalman: KalmanGains,
    fd: DMatrix<f64>,
    gains: Vec<DMatrix<f64>>,
    segments: Vec<Segment>,
    u_max: Option<f64>,
    reweighting: Option<Reweighting>,
    // Per-tick state and scratch.
    step: u64,
    segment: usize,
    zhat: DVector<f64>,
    aug: DVector<f64>,
    r: DVector<f64>,
    r_next: DVector<f64>,
    u: DVector<f64>,
}

impl Controller {
    /// Bytes it holds for its run (the Kalman gains, the tracker gains, the model and, in the
    /// thermal mode, what its re-solves keep), to within the allocator's rounding: what a
    /// service that admits runs by memory counts.
    pub fn held_bytes(&self) -> usize {
        let f = std::mem::size_of::<f64>();
        let matrix = |m: &DMatrix<f64>| m.len() * f;
        let gains: usize = self.kalman.gains.iter().map(|g| g.len() * f).sum();
        let overhead = self.kalman.gains.len() * std::mem::size_of::<DVector<f64>>();
        let trackers: usize = self.gains.iter().map(matrix).sum();
        let segments: usize = self.segments.iter().map(|s| s.mask.len() + 24).sum();
        let solver = (self.reweighting.as_ref()).map_or(0, |w| w.solver.problem.held_bytes());
        gains
            + overhead
            + trackers
            + segments
            + solver
            + matrix(&self.sampled.ad)
            + matrix(&self.sampled.bd)
            + matrix(&self.fd)
    }

    /// Prepares a run of `steps` ticks of length `h` on the array `plant` (whose model the
    /// controller knows: `u_max`, if any, is applied to the command so that the estimator knows
    /// the force the plant really gets; the thermal mode predicts temperatures with its
    /// thermal constants).
    ///
    /// Certifies the sampled loop it will run (docs/numerics.md): the estimator's error
    /// dynamics (I - L C) Ad with its last gain, and for every active set G the state feedback
    /// Ad - Bd diag(g) K_z, each of spectral radius < 1. By the separation of estimator and
    /// feedback these are the closed loop's eigenvalues (the reference is autonomous), so a
    /// plan it refuses would have diverged, and one it accepts does not.
    ///
    /// The Kalman gains are computed by the plan's deadline ([`Plan::deadline`]), else the
    /// result is [`PlanError::Budget`].
    pub fn new(
        plan: &Plan,
        lti: &Lti,
        reference: &Reference,
        design: &Design,
        h: f64,
        steps: u64,
        plant: &Params,
    ) -> Result<Self, PlanError> {
        let disc = discretize(lti, design.v, h);
        let ns = lti.states();
        let n = lti.inputs();
        let output = ns / 2 - 1;
        // One gain a step until they converge: bounded in memory as in time, so that gains
        // that never converge (V = 0 on an undamped chain) cannot fill the memory.
        let per_gain = ns * std::mem::size_of::<f64>() + std::mem::size_of::<DVector<f64>>();
        let most = (plan.gain_bytes / per_gain).max(1);
        let kalman = kalman_gains(
            &disc,
            output,
            design.w,
            design.p0,
            (steps as usize).min(most),
            plan.deadline,
        )
        .map_err(|_| PlanError::Budget(0.0))?;
        if !kalman.converged && (steps as usize) > most {
            return Err(PlanError::Gains {
                steps: most,
                mib: plan.gain_bytes >> 20,
            });
        }
        let segments = plan
            .segments
            .iter()
            .map(|s| Segment {
                start: (s.t_start / h - 1e-9).ceil().max(0.0) as u64,
                gain: s.tracker,
                mask: (0..n).map(|i| s.set.contains(&i)).collect(),
            })
            .collect();
        let p = reference.dim();
        let unstable = |what: String, radius: Option<f64>| match radius {
            Some(r) if r < 1.0 => Ok(()),
            r => Err(PlanError::Unstable {
                what,
                radius: r.unwrap_or(f64::NAN),
                h,
            }),
        };
        let l = kalman.gains.last().expect("at least one gain");
        let mut error = DMatrix::identity(ns, ns);
        error.column_mut(output).axpy(-1.0, l, 1.0);
        unstable(
            "in its estimator".into(),
            spectral_radius(&(&error * &disc.ad)),
        )?;
        for (tracker, seg) in plan.trackers.iter().zip(0..) {
            let Some(s) = plan.segments.iter().find(|s| s.tracker == seg) else {
                continue;
            };
            let mut bg = disc.bd.clone();
            for i in (0..n).filter(|i| !s.set.contains(i)) {
                bg.column_mut(i).fill(0.0);
            }
            let closed = &disc.ad - bg * tracker.gain.columns(0, ns);
            unstable(
                format!("for actuators {}", one_based(&s.set)),
                spectral_radius(&closed),
            )?;
        }
        let sampled = Arc::new(Sampled {
            ad: disc.ad,
            bd: disc.bd,
        });
        let reweighting = (plan.selection.mode == Mode::Thermal).then(|| {
            let heat = Thermal::of(plant);
            Reweighting {
                solver: Arc::new(Solver {
                    problem: TrackingProblem::new(lti, reference, design),
                    sampled: sampled.clone(),
                }),
                selection: plan.selection.clone(),
                r: design.r,
                heat,
                h,
                decay: heat.decay(h),
                every: plan.selection.reweight_steps(h),
                temperatures: vec![0.0; n],
                weights: vec![design.r; n],
                pending: None,
            }
        });
        Ok(Self {
            fd: (reference.f() * h).exp(),
            sampled,
            output,
            kalman,
            gains: plan.trackers.iter().map(|t| t.gain.clone()).collect(),
            segments,
            u_max: plant.u_max,
            reweighting,
            step: 0,
            segment: 0,
            zhat: DVector::zeros(ns),
            aug: DVector::zeros(ns + p),
            r: reference.r0(),
            r_next: DVector::zeros(p),
            u: DVector::zeros(n),
        })
    }

    /// Answers measurement `y[k]` with the command for `[t_k, t_k + h)`. Ticks come in order.
    pub fn tick(&mut self, step: u64, y: f64) -> Result<Actuation<'_>, TickError> {
        if step != self.step {
            return Err(TickError::OutOfOrder {
                expected: self.step,
                got: step,
            });
        }
        if !y.is_finite() {
            return Err(TickError::NonFinite { step, value: y });
        }
        // Measurement update of the prior (zhat holds the prediction from the last tick).
        let innovation = y - self.zhat[self.output];
        let l = self.kalman.at(step as usize);
        self.zhat.axpy(innovation, l, 1.0);

        while self.segment + 1 < self.segments.len()
            && self.segments[self.segment + 1].start <= step
        {
            self.segment += 1;
        }
        let ns = self.zhat.len();
        self.aug.rows_mut(0, ns).copy_from(&self.zhat);
        self.aug.rows_mut(ns, self.r.len()).copy_from(&self.r);
        let gain = self.segments[self.segment].gain;
        self.u.gemv(-1.0, &self.gains[gain], &self.aug, 0.0);
        if let Some(lim) = self.u_max {
            self.u.apply(|v| *v = v.clamp(-lim, lim));
        }
        let y_hat = self.zhat[self.output];
        let y_ref = self.r[0];
        self.reweigh(step)?;

        // Prediction to the next sample with the force actually applied; aug still holds z^.
        self.zhat
            .gemv(1.0, &self.sampled.ad, &self.aug.rows(0, ns), 0.0);
        self.zhat.gemv(1.0, &self.sampled.bd, &self.u, 1.0);
        self.r_next.gemv(1.0, &self.fd, &self.r, 0.0);
        std::mem::swap(&mut self.r, &mut self.r_next);
        self.step += 1;
        Ok(Actuation {
            step,
            u: self.u.as_slice(),
            active: &self.segments[self.segment].mask,
            y_hat,
            y_ref,
        })
    }

    /// Thermal mode: advances the predicted temperatures by this step's command and, at the
    /// end of every period, puts in the gain asked for at the end of the last one, then asks
    /// for the gain of the weights the temperatures now call for.
    fn reweigh(&mut self, step: u64) -> Result<(), TickError> {
        let Some(w) = self.reweighting.as_mut() else {
            return Ok(());
        };
        for (t, u) in w.temperatures.iter_mut().zip(self.u.iter()) {
            *t = w.heat.step(*t, *u, w.h, w.decay);
        }
        if !(step + 1).is_multiple_of(w.every) {
            return Ok(());
        }
        if let Some(p) = w.pending.take() {
            let gain = w.take(&p).map_err(|reason| TickError::Reweight {
                step,
                weights: p.weights.clone(),
                reason,
            })?;
            w.weights = p.weights;
            self.gains[self.segments[self.segment].gain] = gain;
        }
        let weights: Vec<f64> = w
            .temperatures
            .iter()
            .map(|t| w.selection.thermal_weight(w.r, t - w.heat.t_amb))
            .collect();
        if weights != w.weights {
            w.ask(weights.clone(), step)
                .map_err(|reason| TickError::Reweight {
                    step,
                    weights,
                    reason,
                })?;
        }
        Ok(())
    }

    /// Thermal mode: the predicted temperatures after the last command and the weights of the
    /// gain in use (empty in the other modes).
    pub fn thermal(&self) -> (&[f64], &[f64]) {
        self.reweighting
            .as_ref()
            .map_or((&[], &[]), |w| (&w.temperatures, &w.weights))
    }

    /// Thermal mode: the weights whose gain is being solved (empty when none is).
    pub fn pending_weights(&self) -> &[f64] {
        self.reweighting
            .as_ref()
            .and_then(|w| w.pending.as_ref())
            .map_or(&[], |p| &p.weights)
    }

    /// The state between ticks.
    pub fn tick_state(&self) -> TickState {
        let (temperatures, weights) = self.thermal();
        TickState {
            step: self.step,
            segment: self.segment,
            zhat: self.zhat.as_slice().to_vec(),
            r: self.r.as_slice().to_vec(),
            u: self.u.as_slice().to_vec(),
            temperatures: temperatures.to_vec(),
            weights: weights.to_vec(),
            pending: self.pending_weights().to_vec(),
        }
    }

    /// Restores a state taken from a controller of the same plan; refuses one of another shape
    /// (and changes nothing then).
    pub fn restore(&mut self, s: &TickState) -> Result<(), RestoreError> {
        let shape = (self.zhat.len(), self.r.len(), self.u.len());
        if (s.zhat.len(), s.r.len(), s.u.len()) != shape || s.segment >= self.segments.len() {
            return Err(RestoreError::Shape);
        }
        let next = self
            .segments
            .get(s.segment + 1)
            .map_or(u64::MAX, |g| g.start);
        if !((s.segment == 0 || self.segments[s.segment].start <= s.step) && s.step < next) {
            return Err(RestoreError::Segment {
                segment: s.segment,
                step: s.step,
            });
        }
        let (temperatures, weights) = self.thermal();
        if (s.temperatures.len(), s.weights.len()) != (temperatures.len(), weights.len())
            || !(s.pending.is_empty() || s.pending.len() == weights.len())
        {
            return Err(RestoreError::Shape);
        }
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        if !(finite(&s.zhat) && finite(&s.r) && finite(&s.u) && finite(&s.temperatures)) {
            return Err(RestoreError::NonFinite);
        }
        if let Some(w) = self.reweighting.as_mut() {
            let pending = !s.pending.is_empty();
            if !(w.lawful(&s.weights) && (!pending || w.lawful(&s.pending))) {
                return Err(RestoreError::Weights);
            }
            if s.weights != w.weights {
                let gain = w
                    .solver
                    .gain(&s.weights)
                    .map_err(|_| RestoreError::Weights)?;
                self.gains[self.segments[s.segment].gain] = gain;
            }
            w.temperatures.copy_from_slice(&s.temperatures);
            w.weights.copy_from_slice(&s.weights);
            w.pending = None;
            if pending {
                // Asked at the end of the period before the one of s.step.
                let asked = (s.step / w.every * w.every).saturating_sub(1);
                w.ask(s.pending.clone(), asked)
                    .map_err(|_| RestoreError::Weights)?;
            }
        }
        self.step = s.step;
        self.segment = s.segment;
        self.zhat.copy_from_slice(&s.zhat);
        self.r.copy_from_slice(&s.r);
        self.u.copy_from_slice(&s.u);
        Ok(())
    }

    /// Number of Kalman gains precomputed before steady state (or the cap).
    pub fn kalman_steps(&self) -> (usize, bool) {
        (self.kalman.gains.len(), self.kalman.converged)
    }
}
